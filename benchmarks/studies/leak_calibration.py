"""The leak model's discharge coefficient C_d, calibrated against labwave's SPH gap runs.

Reads docs/validation/leak_sph_runs.csv (``python -m benchmarks.studies.leak_sph_runs``).
For every SPH run with a gap and the run without one at the same resolution and
scene, the amplitude kept at each gauge is A_gap/A_0 (SPH's own generation and
propagation errors cancel in the ratio). The same scene runs in the SGN twin with
the leak model and no boundary layers (SPH's walls are free-slip) at C_d on
:data:`CD_GRID`; the C_d that gives SPH's ratio at 10 d is read back by
interpolation. Then, at the finest resolution measured, the calibrated C_d is
the mean over the gaps and its spread their standard deviation; the fast model
run with that C_d is set beside SPH at 10 d and 80 d, and the largest
difference is the leak model's error (``LEAK_AMPLITUDE_ERROR``).

Also: the C_d that would reproduce the seed's Fig. 16 (5 mm gap, ε = 0.3: about
14 % of the amplitude lost by 80 d, seed's SPH at ny = 64).

Writes docs/validation/leak_calibration.csv. Usage (SGN runs, about a minute):
  python -m benchmarks.studies.leak_calibration
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from benchmarks._common import VALIDATION, parser, write_csv
from benchmarks.studies.leak_sph_runs import OUT as SPH_RUNS, SCENES, short_tail_scene
from labwave.twin.run import run_twin

OUT = VALIDATION / "leak_calibration.csv"
CD_GRID = (0.0, 0.1, 0.2, 0.3, 0.5, 0.7, 0.9, 1.2, 1.6, 2.0)
"""C_d at which the fast model runs (0: no leak, the run without a gap; above 1 only to place the seed's figure)."""
SEED_FIG16_LOSS = 0.14
"""The seed's SPH (ny = 64, 5 mm gap, ε = 0.3): about 14 % of the amplitude lost at 80 d (seed §6.3, Fig. 16) [-]."""


def fast_ratios(scene_name: str, gap: float, cds, resolution: float = 6.0) -> dict:
    """A_gap/A_0 per gauge of the SGN twin with the leak model (no boundary layers) for each C_d."""
    base = run_twin(short_tail_scene(0.0, SCENES[scene_name]), "sgn", progress=False, resolution=resolution,
                    losses="none")
    a0 = np.asarray(base["eta"].max("time"))
    out = {}
    for cd in cds:
        if cd == 0.0:
            out[0.0] = np.ones_like(a0)
            continue
        ds = run_twin(short_tail_scene(gap, SCENES[scene_name]), "sgn", progress=False, resolution=resolution,
                      losses="none", leak=True, discharge_coefficient=float(cd))
        out[float(cd)] = np.asarray(ds["eta"].max("time")) / a0
    return out


def main(argv=None):
    ap = parser(__doc__)
    ap.parse_args(argv)
    sph = pd.read_csv(SPH_RUNS)
    sph = sph[sph.failed.isna() | (sph.failed == "")]
    rows = []
    curves = {}
    for (ny, scene), group in sph.groupby(["ny", "scene"]):
        zero = group[group.gap_m == 0.0]
        if zero.empty:
            continue
        gauges = [f"{g:g}d" for g in SCENES[scene]]
        for _, run in group[group.gap_m > 0].iterrows():
            key = (scene, float(run.gap_m))
            if key not in curves:
                curves[key] = fast_ratios(scene, float(run.gap_m), CD_GRID)
            curve = curves[key]
            for gauge_i, g in enumerate(gauges):
                col = f"A_{g}"
                if col not in run or not np.isfinite(run[col]):
                    continue
                ratio = float(run[col] / zero.iloc[0][col])
                fast = np.array([curve[cd][gauge_i] for cd in CD_GRID])
                order = np.argsort(fast)
                cd = float(np.interp(ratio, fast[order], np.array(CD_GRID)[order])) if fast.min() <= ratio <= fast.max() \
                    else float("nan")
                rows.append(dict(ny=int(ny), scene=scene, gap_m=float(run.gap_m), gauge=g, sph_ratio=ratio,
                                 cd_at_gauge=cd, **{f"fast_ratio_cd{c:g}": float(curve[c][gauge_i]) for c in CD_GRID}))
    table = pd.DataFrame(rows)
    # calibration: the 10 d gauge of the finest resolution that has gap runs
    at10 = table[table.gauge == "10d"]
    finest = int(at10.ny.max())
    cal = at10[at10.ny == finest]
    cd_mean, cd_std = float(cal.cd_at_gauge.mean()), float(cal.cd_at_gauge.std(ddof=1)) if len(cal) > 1 else float("nan")
    print(f"calibrated at ny = {finest} (10 d): C_d = {cd_mean:.3f} ± {cd_std:.3f} over gaps "
          f"{', '.join(f'{g * 1e3:g}' for g in cal.gap_m)} mm")
    for ny, sub in at10.groupby("ny"):
        print(f"  ny = {ny}: C_d at 10 d by gap: " + ", ".join(f"{r.gap_m * 1e3:g} mm {r.cd_at_gauge:.3f}"
                                                           for r in sub.itertuples()))
    # the fast model with the calibrated C_d beside SPH, every gauge and resolution
    table["fast_ratio_calibrated"] = [
        float(np.interp(cd_mean, CD_GRID, [r[f"fast_ratio_cd{c:g}"] for c in CD_GRID])) for _, r in table.iterrows()]
    table["error"] = table.fast_ratio_calibrated - table.sph_ratio
    worst = float(table[table.ny == finest].error.abs().max())
    print(f"fast (C_d = {cd_mean:.3f}) against SPH at ny = {finest}: largest |difference| {worst:.4f} of A")
    for r in table.itertuples():
        print(f"  ny = {r.ny:>3} {r.scene:>5} gap {r.gap_m * 1e3:4.1f} mm at {r.gauge:>4}: SPH {r.sph_ratio:.4f}, "
              f"fast {r.fast_ratio_calibrated:.4f}")
    # seed Fig. 16: which C_d would lose 14 % by 80 d with 5 mm?
    long = fast_ratios("long", 0.005, CD_GRID)
    at80 = np.array([long[c][-1] for c in CD_GRID])
    lost = 1.0 - at80
    seed_cd = float(np.interp(SEED_FIG16_LOSS, lost, CD_GRID)) if lost.max() >= SEED_FIG16_LOSS else float("nan")
    print("fast model, 5 mm, loss at 80 d by C_d: " + ", ".join(f"{c:g}: {100 * v:.1f} %" for c, v in zip(CD_GRID, lost)))
    print(f"seed Fig. 16 (14 % at 80 d): C_d = {seed_cd:.2f}" if np.isfinite(seed_cd) else
          f"seed Fig. 16 (14 % at 80 d): beyond C_d = {CD_GRID[-1]} (largest loss {100 * lost.max():.1f} %)")
    table.attrs = {}
    summary = pd.DataFrame([dict(ny=finest, scene="calibration", gap_m=float("nan"), gauge="10d", sph_ratio=float("nan"),
                                 cd_at_gauge=cd_mean, cd_std=cd_std, error=worst)])
    seed = pd.DataFrame([dict(ny=64, scene="seed_fig16", gap_m=0.005, gauge="80d", sph_ratio=1 - SEED_FIG16_LOSS,
                              cd_at_gauge=seed_cd, **{f"fast_ratio_cd{c:g}": float(long[c][-1]) for c in CD_GRID})])
    write_csv(pd.concat([table, summary, seed], ignore_index=True), OUT)


if __name__ == "__main__":
    main()
