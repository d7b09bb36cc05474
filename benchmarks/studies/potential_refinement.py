"""The potential-flow twin on the seed's scene under grid refinement, and its time against SGN's.

Scene: Rayleigh by GM, d = 0.3 m, ε = 0.3 on the bundled flume, gauges at 10 d … 80 d
(benchmarks._common.seed_scene). The potential model (labwave.twin.potential) runs at
each of --ppd grid intervals per depth along the tank, with 8 Chebyshev levels (the
law's; the error of fewer levels is measured apart, potential_levels.py) and CFL at its
default; the error of each run is |A_80(run)/A_80(finest) − 1| of the amplitude at the
last gauge. The SGN model runs the same scene at the resolution its own stored
law sizes for the same tolerance (--tolerance), in the same process, for the time ratio.

Prints one line per run (resolution, amplitude at each gauge over the target, error
against the finest, volume and energy closure, wall time) and the ratio of the
potential run that meets --tolerance against the finest to SGN's wall time. Writes
docs/validation/potential_refinement.csv (one row per run, with date and machine),
from which ``python -m benchmarks.studies.convergence_laws --write`` fits the
potential model's convergence law. About 7 minutes on 2 cores with the default --ppd.

    python -m benchmarks.studies.potential_refinement
    python -m benchmarks.studies.potential_refinement --ppd 2 3 4 6 8 --tolerance 1e-3
"""

from __future__ import annotations

import time

import numpy as np
import pandas as pd

from benchmarks._common import VALIDATION, machine, parser, seed_scene, today, write_csv
from labwave.analysis.pulse import main_pulse
from labwave.twin.potential import DEFAULT_CFL, DEFAULT_LEVELS, run_potential
from labwave.twin.sgn import run_sgn
from labwave.twin.sizing import size_for_tolerance

RUNS = VALIDATION / "potential_refinement.csv"


def amplitudes(ds) -> np.ndarray:
    """Main-pulse amplitude at every gauge [m]."""
    t = ds["time"].values
    return np.array([main_pulse(t, ds["eta"].values[g].astype(float)).amplitude for g in range(ds.sizes["gauge"])])


def main(argv=None) -> None:
    ap = parser(__doc__)
    ap.add_argument("--ppd", type=float, nargs="+", default=[2, 3, 4, 6, 8],
                    help="grid intervals per depth, the last is the reference (default 2 3 4 6 8)")
    ap.add_argument("--tolerance", type=float, default=1e-3,
                    help="amplitude tolerance for the time comparison with SGN (default 1e-3)")
    args = ap.parse_args(argv)
    scene = seed_scene()
    displaced = scene.depth * float(scene.trajectory.x_end - scene.trajectory.x_start)    # d S [m²]
    rows = []
    for ppd in sorted(args.ppd):
        start = time.perf_counter()
        ds = run_potential(scene, resolution=ppd, levels=DEFAULT_LEVELS, cfl=DEFAULT_CFL, progress=False)
        wall = time.perf_counter() - start
        rows.append({"points_per_depth": ppd, "nodes": ds.attrs["nodes"], "levels": ds.attrs["levels"],
                     "steps": ds.attrs["steps"], "wall_s": wall,
                     **{f"A_{x / scene.depth:.0f}d_over_target": a / scene.wave.amplitude
                        for x, a in zip(scene.gauge_x, amplitudes(ds))},
                     # ∫η dx at the end against d S (the dataset's volume_error divides by the still tank)
                     "volume_error": (float(ds["volume"][-1]) - displaced) / displaced,
                     "energy_error": ds.attrs["energy_error"]})
        print(f"ppd {ppd:g}: {ds.attrs['nodes']} nodes × {ds.attrs['levels']} levels, {ds.attrs['steps']} steps, "
              f"{wall:.1f} s", flush=True)
    df = pd.DataFrame(rows)
    last = [c for c in df.columns if c.endswith("d_over_target")][-1]
    df["amplitude_error"] = (df[last] / df[last].iloc[-1] - 1.0).abs()
    df["beta_dx"] = scene.wave.decay * scene.depth / df["points_per_depth"]
    df["date"], df["machine"] = today(), machine()
    for _, r in df.iterrows():
        print(f"ppd {r.points_per_depth:4g}  βΔx {r.beta_dx:.3f}  " + " ".join(
            f"{c.split('_')[1]} {r[c]:.5f}" for c in df.columns if c.endswith("d_over_target"))
            + f"  error {r.amplitude_error:.1e}  volume {r.volume_error:.1e}  energy {r.energy_error:.1e}"
              f"  {r.wall_s:.1f} s")
    meets = df[(df.amplitude_error <= args.tolerance) & (df.index < len(df) - 1)]
    n_sgn = size_for_tolerance("sgn", args.tolerance, scene)
    start = time.perf_counter()
    run_sgn(scene, resolution=n_sgn, progress=False)
    sgn_wall = time.perf_counter() - start
    if len(meets):
        best = meets.iloc[0]
        print(f"tolerance {args.tolerance:g} at 80 d: potential {best.points_per_depth:g} per depth "
              f"{best.wall_s:.1f} s; SGN {n_sgn:g} cells per depth {sgn_wall:.1f} s; ratio "
              f"{best.wall_s / sgn_wall:.1f}")
    else:
        print(f"no run but the reference meets {args.tolerance:g}; SGN took {sgn_wall:.1f} s")
    write_csv(df, RUNS, index=False, float_format="%.10g")


if __name__ == "__main__":
    main()
