"""The seed's Tables 1–2 in potential flow: every theory × method × ε beside the seed's lab/SPH and labwave's SGN.

    nice python -m benchmarks.studies.potential_seed_tables      # ≈ 10 min on 2 cores

Runs the seed's scene (flume iitb_hr_wallingford, d = 0.3 m, gauges 10 d … 80 d,
recorded 8 wave half-lengths past the crest at 80 d, as benchmarks/studies/sgn_seed_tables.py)
for B, R, G, F by GM and MMTM at ε = 0.1, 0.3, 0.6 in the potential model, at the
resolution its stored law sizes for an amplitude tolerance of 1e-3 on each scene
(--tolerance), and measures a′/A at 80 d (Table 1), δ % from the exact celerity
(Table 2), A(80 d)/A and A_R with labwave.analysis. Prints them beside the seed's SPH
values and labwave's SGN ones (docs/validation/sgn_seed_tables.csv), ranks the drives
by a′/A at each ε, and writes docs/validation/potential_seed_tables.csv (with
--epsilon, the stored rows of the other ε values are kept). A case the potential
model cannot run (SimulationError) is written with its cause.
"""

from __future__ import annotations

import dataclasses
import time

import pandas as pd

from benchmarks._common import SEED_FLUME, VALIDATION, machine, parser, today, write_csv
from benchmarks.studies.sgn_seed_tables import SEED_SPH, TAIL_LENGTHS, THEORIES
from labwave.analysis.compare import compare_table
from labwave.errors import SimulationError
from labwave.flume import load_flume
from labwave.twin.potential import run_potential
from labwave.twin.scene import make_scene
from labwave.twin.sizing import size_for_tolerance

RUNS = VALIDATION / "potential_seed_tables.csv"
SGN_RUNS = VALIDATION / "sgn_seed_tables.csv"


def main(argv=None):
    ap = parser(__doc__)
    ap.add_argument("--tolerance", type=float, default=1e-3, help="amplitude tolerance that sizes each run")
    ap.add_argument("--epsilon", type=float, nargs="+", default=sorted(SEED_SPH), help="ε values (default all)")
    args = ap.parse_args(argv)
    flume = load_flume(SEED_FLUME)
    sgn = pd.read_csv(SGN_RUNS).set_index(["epsilon", "case"]) if SGN_RUNS.exists() else None
    rows = []
    t0 = time.perf_counter()
    for eps in args.epsilon:
        for case, (tr_sph, delta_sph) in SEED_SPH[eps].items():
            letter, method = case.split()
            scene = dataclasses.replace(make_scene(flume, THEORIES[letter], method.lower(), 0.3, eps),
                                        tail_lengths=TAIL_LENGTHS)
            ppd = size_for_tolerance("potential", args.tolerance, scene)
            row = {"epsilon": eps, "case": case, "points_per_depth": ppd,
                   "sph_trailing_ratio_seed": tr_sph, "sph_delta_percent_seed": delta_sph}
            if sgn is not None and (eps, case) in sgn.index:
                s = sgn.loc[(eps, case)]
                row.update(sgn_trailing_ratio=s.sgn_trailing_ratio, sgn_delta_percent=s.sgn_delta_percent,
                           sgn_A80_over_target=s.sgn_A80_over_target)
            displaced = scene.depth * float(scene.trajectory.x_end - scene.trajectory.x_start)    # d S [m²]
            try:
                ds = run_potential(scene, resolution=ppd, progress=False)
            except SimulationError as exc:
                row.update(failure=str(exc))
                print(f"ε = {eps}, {case:7s}: potential model failed: {exc}", flush=True)
                rows.append(row)
                continue
            r = compare_table([ds]).iloc[0]
            row.update(trailing_ratio=r.trailing_ratio, delta_percent=r.delta_percent,
                       A80_over_target=r.A_last_over_target, A_R_percent=r.A_R_percent,
                       # ∫η dx at the end against d S (the dataset's volume_error divides by the still tank)
                       volume_error=(float(ds["volume"][-1]) - displaced) / displaced,
                       energy_error=ds.attrs["energy_error"],
                       wall_s=ds.attrs["wall_s"])
            rows.append(row)
            print(f"ε = {eps}, {case:7s} ({ppd:g}/d, {ds.attrs['wall_s']:.0f} s): a'/A = {r.trailing_ratio:.4f} "
                  f"(SGN {row.get('sgn_trailing_ratio', float('nan')):.4f}, seed SPH {tr_sph:.4f}), "
                  f"δ = {r.delta_percent:+.2f} % (seed SPH {delta_sph:+.2f} %), A(80d)/A = {r.A_last_over_target:.4f}"
                  f" (SGN {row.get('sgn_A80_over_target', float('nan')):.4f})", flush=True)
    df = pd.DataFrame(rows)
    df["date"], df["machine"] = today(), machine()
    if RUNS.exists():  # keep the stored rows of the ε values not run now
        kept = pd.read_csv(RUNS)
        df = pd.concat([kept[~kept.epsilon.isin(args.epsilon)], df], ignore_index=True).sort_values(
            "epsilon", kind="stable")
    write_csv(df, RUNS, float_format="%.5g")
    if "trailing_ratio" in df:
        for eps, sub in df.groupby("epsilon"):
            # a case with no trailing wave above the detection level is the purest: it ranks first
            failed = sub["failure"].notna() if "failure" in sub else False
            none = list(sub.case[sub.trailing_ratio.isna() & ~failed])
            order = list(sub.dropna(subset=["trailing_ratio"]).sort_values("trailing_ratio").case)
            seed = sub.sort_values("sph_trailing_ratio_seed").case
            print(f"ε = {eps}: trailing waves from smallest, potential flow: {', '.join(none + order)} "
                  f"(none detected: {', '.join(none) or '-'}); seed SPH: {', '.join(seed)}")
    print(f"{len(df)} runs in {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
