"""How many Chebyshev levels over the depth the potential model needs: the gauges against 12 levels.

Scenes: Rayleigh by GM on the bundled flume at d = 0.3 m, ε = 0.1, 0.3 and 0.6 (β d 0.52, 0.83,
1.06), each at the grid the sizing picks for each --tolerances (points per depth; CFL 0.5, the grid law's:
``labwave.twin.potential.DEFAULT_CFL``), run with each of --levels Chebyshev levels over the depth (the last is the reference),
without losses. The level error of a run is the largest over the gauges of |A(run)/A(ref) − 1|
of the main pulse's amplitude, against the run with the reference levels on the same grid (so
the grid's error cancels). The wall time per node and step (``wall_s`` over ``nodes`` × ``steps``) per level count is the
sizing's cost of a level count (the same law's ``relative_cost``). The largest level error over the scenes and grids, per level count,
is what ``python -m benchmarks.studies.convergence_laws --write`` stores as the potential law's
``levels`` entry, from which :func:`labwave.twin.sizing.potential_levels` picks the fewest
levels whose error is at most a tenth of the tolerance.

Prints one line per run and the largest error per level count. Writes
docs/validation/potential_levels.csv. About 4 minutes on 2 cores.

    python -m benchmarks.studies.potential_levels
    python -m benchmarks.studies.potential_levels --levels 5 6 8 12 --tolerances 1e-2 1e-3
    python -m benchmarks.studies.potential_levels --grids 0.3:4,4.25 0.6:7    # add grids to the CSV

The stored CSV: the grids sized for 1 % and 1e-3 when the levels were sized apart (ε = 0.1: 1.5, 2;
0.3: 2, 3.5; 0.6: 6, 14 points per depth), and, added with ``--grids``, those the joint sizing picks
(0.3: 4, 4.25; 0.6: 7).
"""

from __future__ import annotations

import time

import numpy as np
import pandas as pd

from benchmarks._common import VALIDATION, machine, parser, seed_scene, today, write_csv
from benchmarks.studies.potential_refinement import amplitudes
from labwave.twin.potential import DEFAULT_CFL, run_potential
from labwave.twin.sizing import size_for_tolerance

RUNS = VALIDATION / "potential_levels.csv"


def main(argv=None) -> None:
    ap = parser(__doc__)
    ap.add_argument("--levels", type=int, nargs="+", default=[5, 6, 8, 12],
                    help="Chebyshev levels over the depth, the last (largest) is the reference (default 5 6 8 12)")
    ap.add_argument("--epsilons", type=float, nargs="+", default=[0.1, 0.3, 0.6], help="ε of the scenes")
    ap.add_argument("--tolerances", type=float, nargs="+", default=[1e-2, 1e-3],
                    help="tolerances whose sized grids are run (default 1e-2 1e-3)")
    ap.add_argument("--grids", nargs="+", default=None,
                    help="epsilon:ppd,ppd,... grids to run instead of the sized ones; their rows are added to "
                         "the stored CSV's (a grid run again replaces its rows)")
    args = ap.parse_args(argv)
    levels = sorted(args.levels)
    if args.grids:
        grids = {float(e): [float(p) for p in ppds.split(",")] for e, ppds in (g.split(":") for g in args.grids)}
    else:
        grids = {eps: sorted({size_for_tolerance("potential", tol, seed_scene(epsilon=eps)) for tol in args.tolerances})
                 for eps in args.epsilons}
    rows = []
    for eps, ladder in grids.items():
        scene = seed_scene(epsilon=eps)
        for ppd in ladder:
            found = {}
            for n in levels[::-1]:                                    # the reference first
                start = time.perf_counter()
                ds = run_potential(scene, resolution=ppd, levels=n, cfl=DEFAULT_CFL, progress=False)
                wall = time.perf_counter() - start
                found[n] = amplitudes(ds) / scene.wave.amplitude
                error = float(np.max(np.abs(found[n] / found[levels[-1]] - 1.0)))
                rows.append({"epsilon": eps, "beta_d": scene.wave.decay * scene.depth, "points_per_depth": ppd,
                             "nodes": ds.attrs["nodes"], "levels": n, "A_last_over_target": found[n][-1], "level_error": error,
                             "energy_error": ds.attrs["energy_error"], "steps": ds.attrs["steps"], "wall_s": wall})
                print(f"eps {eps:g} ppd {ppd:g} levels {n:2d}: A(last)/A {found[n][-1]:.6f}, level error "
                      f"{error:.2e}, energy error {ds.attrs['energy_error']:.2e}, {wall:.1f} s", flush=True)
    df = pd.DataFrame(rows)
    df["date"], df["machine"] = today(), machine()
    if args.grids and RUNS.exists():
        kept = pd.read_csv(RUNS)
        ran = set(zip(df.epsilon, df.points_per_depth))
        kept = kept[[(e, p) not in ran for e, p in zip(kept.epsilon, kept.points_per_depth)]]
        df = pd.concat([kept, df], ignore_index=True).sort_values(["epsilon", "points_per_depth", "levels"],
                                                                  ascending=[True, True, False])
    for n, err in df.groupby("levels").level_error.max().items():
        print(f"{n:2d} levels: largest level error {err:.2e}")
    write_csv(df, RUNS, float_format="%.10g")


if __name__ == "__main__":
    main()
