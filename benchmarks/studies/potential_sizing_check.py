"""The potential model's sizing (grid, levels and time step together) against converged runs, scene by scene.

Scenes: Rayleigh by GM on the bundled flume at the scenes the laws were measured on — d = 0.3 m at
ε = 0.1, 0.3 (the seed's) and 0.6, and d = 0.25 m at ε = 0.3 — and d = 0.4 m at ε = 0.3 (a depth no law was
measured at). Each scene's converged answer is the Richardson extrapolate, in the grid at a fixed
CFL 0.5 (its time error falls as (βΔx)^4 with the grid too), of two runs with the reference levels (12:
no level error) on the finest grid of its refinement ladder (:data:`REFERENCES`) and on
:data:`RICHARDSON_RATIO` of it, with the order p of the grid law at the scene's ε; the reference's own
error is bounded by the whole Richardson correction, |A_fine/A_converged − 1| (``reference_bound``: the
extrapolate's remainder is of higher order). Each scene then runs as the twin sizes it
(:func:`labwave.twin.sizing.potential_settings`: points per depth, levels and CFL) at each --tolerances;
the error of a sized run is A_last(sized)/A_last(converged) − 1 of the main pulse's amplitude at the last
gauge, and it is ``within`` where |error| + reference_bound is within the tolerance and within the error
the sizing predicts (grid + levels + time step) over :data:`~labwave.twin.sizing.POTENTIAL_BUDGET` (the
share of the tolerance the prediction may take; the rest is the reserve for the laws' own error). A sized run not coarser than its scene's converged one
is not run; one less than :data:`INDEPENDENT` times coarser is run but marked ``independent = False``
(ε = 0.6 at 1e-3: 15.75 points per depth against the converged 16, whose own error is about 3e-4: no check).

Prints one line per run and writes docs/validation/potential_sizing_check.csv (the scenes run replace
their rows; the other scenes' rows measured the same way stay). The
seed's scene alone (--scenes 0.3:0.3) takes about 6 minutes on 2 shared cores (the 12-level 8-points-per-depth
run is most of it).

    python -m benchmarks.studies.potential_sizing_check [--tolerances 1e-2 1e-3]
    python -m benchmarks.studies.potential_sizing_check --stored-references   # sized runs only (~2 min)

``--stored-references`` takes each scene's two reference amplitudes from the stored CSV (the same grids
and levels) instead of running them again: for a change of the sizing, which leaves the references as
they are.
"""

from __future__ import annotations

import time

import pandas as pd

from benchmarks._common import VALIDATION, machine, parser, seed_scene, today, write_csv
from benchmarks.studies.potential_refinement import amplitudes
from labwave.twin.potential import DEFAULT_CFL, run_potential
from labwave.twin.sizing import POTENTIAL_BUDGET, convergence_laws, grid_law, potential_settings

RUNS = VALIDATION / "potential_sizing_check.csv"
INDEPENDENT = 1.5
"""Least ratio of the converged run's points per depth to a sized run's for the comparison to check it."""

RICHARDSON_RATIO = 0.75
"""The coarser reference run's points per depth over the finer's (8 → 6 points per depth)."""

REFERENCES = {(0.3, 0.1): 6.0, (0.3, 0.3): 8.0, (0.3, 0.6): 16.0, (0.25, 0.3): 8.0, (0.4, 0.3): 8.0}
"""(depth [m], ε [-]) → points per depth of the converged run (the finest of the refinement studies' ladders;
d = 0.4 m: as d = 0.3 m's at ε = 0.3)."""


def main(argv=None) -> None:
    ap = parser(__doc__)
    ap.add_argument("--tolerances", type=float, nargs="+", default=[1e-2, 1e-3], help="tolerances sized for")
    ap.add_argument("--scenes", nargs="+", default=[f"{d:g}:{e:g}" for d, e in REFERENCES],
                    help="depth:epsilon of the scenes (default all of REFERENCES)")
    ap.add_argument("--stored-references", action="store_true",
                    help="the reference runs' amplitudes from the stored CSV (not run again)")
    args = ap.parse_args(argv)
    stored = pd.read_csv(RUNS) if args.stored_references else None
    rows = []
    for spec in args.scenes:
        depth, eps = map(float, spec.split(":"))
        finest = REFERENCES[(depth, eps)]
        scene = seed_scene(depth=depth, epsilon=eps)
        levels = int(convergence_laws()["potential"]["levels"]["reference"])
        order = float(grid_law("potential", scene)["p"])
        coarse = RICHARDSON_RATIO * finest
        ladder = {}
        if stored is not None:
            mine = stored[(stored.depth == depth) & (stored.epsilon == eps) & (stored.reference_levels == levels)
                          & (stored.reference_points_per_depth == finest)]
            if mine.empty:
                raise SystemExit(f"no stored reference for d {depth:g} eps {eps:g} at {finest:g} points per depth "
                                 f"x {levels} levels in {RUNS}: run without --stored-references")
            ladder = {coarse: float(mine.A_last_coarse.iloc[0]), finest: float(mine.A_last_fine.iloc[0])}
            print(f"d {depth:g} eps {eps:g}: reference runs from {RUNS.name}: A(last)/A {ladder[coarse]:.8f} "
                  f"({coarse:g} ppd), {ladder[finest]:.8f} ({finest:g} ppd)", flush=True)
        for ppd in (coarse, finest) if not ladder else ():
            start = time.perf_counter()
            ref = run_potential(scene, resolution=ppd, levels=levels, cfl=DEFAULT_CFL, progress=False)
            ladder[ppd] = amplitudes(ref)[-1] / scene.wave.amplitude
            print(f"d {depth:g} eps {eps:g}: reference run {ppd:g} points per depth x {levels} levels, "
                  f"CFL {DEFAULT_CFL:g}: A(last)/A {ladder[ppd]:.8f}, {time.perf_counter() - start:.1f} s", flush=True)
        converged = ladder[finest] + (ladder[finest] - ladder[coarse]) / ((finest / coarse) ** order - 1.0)
        bound = abs(ladder[finest] / converged - 1.0)
        print(f"  Richardson (order {order:.3f}): A(last)/A {converged:.8f}; the {finest:g}-point run "
              f"{ladder[finest] / converged - 1.0:+.2e} from it, the {coarse:g}-point "
              f"{ladder[coarse] / converged - 1.0:+.2e}: reference bound {bound:.2e}", flush=True)
        for tol in args.tolerances:
            chosen = potential_settings(tol, seed_scene(depth=depth, epsilon=eps, tolerance=tol))
            row = {"depth": depth, "epsilon": eps, "tolerance": tol, "points_per_depth": chosen.points_per_depth,
                   "levels": chosen.levels, "cfl": chosen.cfl, "grid_error": chosen.grid_error,
                   "level_error": chosen.level_error, "time_error": chosen.time_error,
                   "predicted_error": chosen.predicted, "reference_points_per_depth": finest,
                   "reference_coarse_points_per_depth": coarse, "reference_levels": levels,
                   "reference_cfl": DEFAULT_CFL, "richardson_order": order, "A_last_fine": ladder[finest],
                   "A_last_coarse": ladder[coarse], "A_last_converged": converged, "reference_bound": bound}
            if chosen.points_per_depth >= finest:
                print(f"  tol {tol:g}: sized {chosen.points_per_depth:g} points per depth, not finer than the "
                      f"converged run: not run", flush=True)
                continue
            sized_scene = seed_scene(depth=depth, epsilon=eps, tolerance=tol)
            start = time.perf_counter()
            ds = run_potential(sized_scene, progress=False)
            wall = time.perf_counter() - start
            a_last = amplitudes(ds)[-1] / scene.wave.amplitude
            error = a_last / converged - 1.0
            within = abs(error) + bound <= min(tol, chosen.predicted / POTENTIAL_BUDGET)
            rows.append({**row, "nodes": ds.attrs["nodes"], "steps": ds.attrs["steps"], "wall_s": wall,
                         "A_last_over_target": a_last, "error": error,
                         "within": within,
                         "independent": finest >= INDEPENDENT * chosen.points_per_depth})
            print(f"  tol {tol:g}: {chosen.points_per_depth:g} ppd x {chosen.levels} levels, CFL {chosen.cfl:g} "
                  f"({ds.attrs['nodes']} x {ds.attrs['levels']}, {ds.attrs['steps']} steps, {wall:.1f} s): "
                  f"error {error:+.2e} (+ reference bound {bound:.1e}), predicted {chosen.predicted:.2e} "
                  f"({'within' if within else 'NOT within'} the tolerance and the prediction over {POTENTIAL_BUDGET:g})",
                  flush=True)
    df = pd.DataFrame(rows)
    df["date"], df["machine"] = today(), machine()
    if RUNS.exists():
        # the rows of scenes not run this time stay, where measured against the same (Richardson) reference
        kept = pd.read_csv(RUNS)
        if "reference_bound" in kept:
            run = {(float(d), float(e)) for d, e in zip(df.depth, df.epsilon)}
            kept = kept[[(float(d), float(e)) not in run for d, e in zip(kept.depth, kept.epsilon)]]
            df = pd.concat([kept, df], ignore_index=True)
    write_csv(df, RUNS, float_format="%.10g")


if __name__ == "__main__":
    main()
