"""The potential model's time error: the gauges at a longer time step against CFL 0.5, on a fixed grid.

Scenes (``depth:epsilon:ppd,ppd,...``, default :data:`SCENES`): Rayleigh by GM on the bundled flume at
d = 0.3 m, ε = 0.1, 0.3 and 0.6, and d = 0.25 m, ε = 0.3 (the scenes the grid law was measured on), each
on two grids (points per depth; 6 levels over the depth), without losses, run at each of --cfl Courant
numbers against √(g(d + A)) (the first, 0.5, is the reference: the grid law was measured at it). The
time error of a run is the relative change of the main pulse's amplitude at the last gauge against
the reference run on the same grid and levels; a run that diverges is marked so.

RK4 is fourth order in Δt, and at a fixed CFL Δt ∝ Δx, so the change is a law in τ = CFL · βΔx
(β √(g(d + A)) Δt: the step made dimensionless with the wave's decay β),
ΔA/A = C_t (τ^q − τ_ref^q), which ``python -m benchmarks.studies.convergence_laws --write`` fits per ε
(the potential law's ``time_step`` entry, read by :func:`labwave.twin.sizing.potential_settings`).

Prints one line per run and writes docs/validation/potential_time_step.csv. About 5 minutes on 2
shared cores. With ``--losses walls`` (the walls' boundary layers, as a default twin run has them: their
memory modes in the same RK4) it writes docs/validation/potential_time_step_walls.csv instead, the
check of the law's ``max_cfl`` with losses (not fitted); ``--levels`` sets the levels (the sized runs
on the coarsest grids take 5).

    python -m benchmarks.studies.potential_time_step [--cfl 0.5 0.75 1 1.25 1.5]
    python -m benchmarks.studies.potential_time_step --scenes 0.3:0.3:2,4
    python -m benchmarks.studies.potential_time_step --losses walls --levels 5 --scenes 0.3:0.1:1.5,2 0.3:0.3:2 \
        --cfl 0.5 0.75 1 1.1 1.25
"""

from __future__ import annotations

import time

import pandas as pd

from benchmarks._common import VALIDATION, machine, parser, seed_scene, today, write_csv
from benchmarks.studies.potential_refinement import amplitudes
from labwave.errors import SimulationError
from labwave.twin.potential import run_potential

RUNS = VALIDATION / "potential_time_step.csv"
RUNS_WALLS = VALIDATION / "potential_time_step_walls.csv"

SCENES = ("0.3:0.1:1.5,3", "0.3:0.3:2,4", "0.25:0.3:4", "0.3:0.6:2.75,5.5")
"""depth [m] : ε [-] : grid intervals per depth run at each CFL."""
LEVELS = 6
"""Chebyshev levels over the depth of every run (the time error is a change on one grid and levels)."""


def main(argv=None) -> None:
    ap = parser(__doc__)
    ap.add_argument("--cfl", type=float, nargs="+", default=[0.5, 0.75, 1.0, 1.25, 1.5],
                    help="Courant numbers, the first is the reference (default 0.5 0.75 1 1.25 1.5)")
    ap.add_argument("--scenes", nargs="+", default=list(SCENES), help="depth:epsilon:ppd,ppd,... (default %(default)s)")
    ap.add_argument("--losses", choices=("none", "walls"), default="none",
                    help="boundary layers (default none: the fitted law's runs; walls writes %s)" % RUNS_WALLS.name)
    ap.add_argument("--levels", type=int, default=LEVELS, help=f"levels over the depth (default {LEVELS})")
    args = ap.parse_args(argv)
    rows = []
    for spec in args.scenes:
        depth, eps, ladder = spec.split(":")
        depth, eps = float(depth), float(eps)
        scene = seed_scene(depth=depth, epsilon=eps)
        beta_d = scene.wave.decay * depth
        for ppd in map(float, ladder.split(",")):
            reference = None
            for cfl in args.cfl:
                start = time.perf_counter()
                base = {"depth": depth, "epsilon": eps, "beta_d": beta_d, "points_per_depth": ppd,
                        "beta_dx": beta_d / ppd, "levels": args.levels, "cfl": cfl, "tau": cfl * beta_d / ppd,
                        "losses": args.losses}
                try:
                    ds = run_potential(scene, resolution=ppd, levels=args.levels, cfl=cfl, losses=args.losses,
                                       progress=False)
                except SimulationError as exc:
                    rows.append({**base, "diverged": True, "failure": str(exc)[:200],
                                 "wall_s": time.perf_counter() - start})
                    print(f"d {depth:g} eps {eps:g} ppd {ppd:g} CFL {cfl:g}: diverged: {str(exc)[:120]}", flush=True)
                    continue
                a_last = amplitudes(ds)[-1] / scene.wave.amplitude
                reference = a_last if reference is None else reference
                rows.append({**base, "steps": ds.attrs["steps"], "diverged": False, "A_last_over_target": a_last,
                             "time_error": a_last / reference - 1.0, "energy_error": ds.attrs["energy_error"],
                             "wall_s": time.perf_counter() - start})
                print(f"d {depth:g} eps {eps:g} ppd {ppd:g} CFL {cfl:g}: {ds.attrs['steps']} steps, A(last)/A "
                      f"{a_last:.6f}, change {a_last / reference - 1.0:+.2e}, energy error "
                      f"{ds.attrs['energy_error']:+.1e}, {rows[-1]['wall_s']:.1f} s", flush=True)
    df = pd.DataFrame(rows)
    df["date"], df["machine"] = today(), machine()
    write_csv(df, RUNS if args.losses == "none" else RUNS_WALLS, float_format="%.10g")


if __name__ == "__main__":
    main()
