"""The seed's Tables 1–2 from the SGN twin: every theory × method × ε beside the seed's SPH values.

    nice python -m benchmarks.studies.sgn_seed_tables          # ≈ 1–2 min on 2 cores

Runs the seed's scene (flume iitb_hr_wallingford, d = 0.3 m, gauges 10 d…80 d,
recorded 8 wave half-lengths past the crest at 80 d)
for B, R, G, F by GM and MMTM at ε = 0.1, 0.3, 0.6 in the SGN twin at 6 cells
per depth, measures a′/A at 80 d (Table 1), δ % (Table 2), A(80 d)/A and A_R
with labwave.analysis (as for lab data), and prints them beside the seed's SPH
columns. Writes docs/validation/sgn_seed_tables.csv.

The seed's values below are Francis et al. (2020), Table 1 (a′/A_est, SPH
simulations) and Table 2 (δ %, SPH simulations), transcribed from
the paper's text (Table 2 repeats an "F GM" row under
each ε: the first F row is taken as GM, the second as MMTM).
"""

from __future__ import annotations

import dataclasses
import time

import pandas as pd

from benchmarks._common import SEED_FLUME, VALIDATION as OUT, parser, write_csv
from labwave.analysis.compare import compare_table
from labwave.flume import load_flume
from labwave.twin.scene import make_scene
from labwave.twin.sgn import run_sgn

CELLS = 6
TAIL_LENGTHS = 8.0  # record 8 wave half-lengths behind the crest at 80 d (the scene's default 3 cuts
#                     the trailing wave off at ε = 0.6, where it separates slowly)
THEORIES = {"B": "boussinesq", "R": "rayleigh", "G": "grimshaw", "F": "fenton"}
# (a'/A SPH, δ % SPH) from the seed's Tables 1 and 2
SEED_SPH = {
    0.1: {"B GM": (0.0334, -0.9), "B MMTM": (0.0371, -0.33), "R GM": (0.0310, -0.04),
          "R MMTM": (0.0324, -0.14), "G GM": (0.0331, -0.52), "G MMTM": (0.0327, -0.14),
          "F GM": (0.0331, -0.4), "F MMTM": (0.0291, -0.14)},
    0.3: {"B GM": (0.0628, -2.83), "B MMTM": (0.0693, -2.39), "R GM": (0.0243, 0.15),
          "R MMTM": (0.0359, -1.24), "G GM": (0.0349, -2.30), "G MMTM": (0.0464, -1.95),
          "F GM": (0.0319, -2.12), "F MMTM": (0.0421, -1.86)},
    0.6: {"B GM": (0.0937, -5.91), "B MMTM": (0.0918, -5.43), "R GM": (0.0033, 2.34),
          "R MMTM": (0.0115, -1.97), "G GM": (0.0731, -5.59), "G MMTM": (0.0805, -4.78),
          "F GM": (0.0626, -5.35), "F MMTM": (0.0717, -4.46)},
}


def main(argv=None):
    parser(__doc__).parse_args(argv)
    flume = load_flume(SEED_FLUME)
    rows = []
    t0 = time.perf_counter()
    for eps, cases in SEED_SPH.items():
        for case, (tr_sph, delta_sph) in cases.items():
            letter, method = case.split()
            scene = dataclasses.replace(make_scene(flume, THEORIES[letter], method.lower(), 0.3, eps),
                                        tail_lengths=TAIL_LENGTHS)
            ds = run_sgn(scene, resolution=CELLS, progress=False)
            r = compare_table([ds]).iloc[0]
            rows.append({"epsilon": eps, "case": case, "sgn_trailing_ratio": r.trailing_ratio,
                         "sph_trailing_ratio_seed": tr_sph, "sgn_delta_percent": r.delta_percent,
                         "sph_delta_percent_seed": delta_sph, "sgn_A80_over_target": r.A_last_over_target,
                         "sgn_A_R_percent": r.A_R_percent, "wall_s": ds.attrs["wall_s"]})
            print(f"ε = {eps}, {case:7s}: SGN a'/A = {r.trailing_ratio:.4f} (seed SPH {tr_sph:.4f}), "
                  f"δ = {r.delta_percent:+.2f} % (seed SPH {delta_sph:+.2f} %), "
                  f"A(80d)/A = {r.A_last_over_target:.4f}, A_R = {r.A_R_percent:+.2f} %")
    df = pd.DataFrame(rows)
    write_csv(df, OUT / "sgn_seed_tables.csv", float_format="%.5g")
    for eps, sub in df.groupby("epsilon"):
        sgn = sub.sort_values("sgn_trailing_ratio")
        none = list(sgn.case[sgn.sgn_trailing_ratio.isna()])
        ranked = list(sgn.case[sgn.sgn_trailing_ratio.notna()])
        rank_sph = list(sub.sort_values("sph_trailing_ratio_seed").case)
        print(f"ε = {eps}: SGN trailing waves from smallest: {', '.join(none + ranked)} "
              f"(none detected: {', '.join(none) or '-'}); seed SPH: {', '.join(rank_sph)}")
    print(f"{len(df)} runs in {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
