"""The potential-flow twin under grid refinement at scenes other than the seed's: its sizing law across ε and depth.

Scenes: Rayleigh by GM on the bundled flume (benchmarks._common.seed_scene) at each --scenes
``depth:epsilon`` [m:-], default 0.3:0.1, 0.3:0.6 and 0.25:0.3 (the seed's own, 0.3:0.3, is
potential_refinement.py's). Each scene runs at each of its ladder's grid intervals per depth
(``--ppd`` for all scenes, else the ladder below), with 8 Chebyshev levels and the model's default
CFL 0.5 (``DEFAULT_CFL``: the time step shrinks with the grid, so the error of a run is its grid and
time error together at that CFL; a longer step's is potential_time_step.py's);
the error of a run is |A_last(run)/A_last(finest) − 1| of the main pulse's amplitude at the last
gauge against the scene's finest run. The ladder's own differences tell whether the finest run is
converged: the printed ``step`` is the change from the previous rung.

Prints one line per run and writes docs/validation/potential_refinement_scenes.csv (one row per run,
with date and machine; the rows of a scene are written as soon as the scene is done), from which
``python -m benchmarks.studies.convergence_laws --write`` fits the potential model's law per ε.
About 25 minutes on 2 shared cores with the defaults (the three scenes were run side by side, in three
processes, and their CSVs joined: the same rows).

    python -m benchmarks.studies.potential_refinement_scenes
    python -m benchmarks.studies.potential_refinement_scenes --scenes 0.3:0.6 --ppd 2.75 4 5.5 8 11
    python -m benchmarks.studies.potential_refinement_scenes --sizes   # the sizes picked, seconds

``--sizes`` prints, per scene (and the seed's) at 1 % and 1e-3, the run the sizing picks with the
law per ε and with the seed's law alone, with its predicted error and its cost.
"""

from __future__ import annotations

import time

import pandas as pd

from benchmarks._common import VALIDATION, machine, parser, seed_scene, today, write_csv
from benchmarks.studies.potential_refinement import amplitudes
from labwave.twin.potential import DEFAULT_CFL, DEFAULT_LEVELS, run_potential

RUNS = VALIDATION / "potential_refinement_scenes.csv"

LADDERS = {(0.3, 0.1): [1.5, 2, 3, 4, 6], (0.3, 0.6): [2.75, 4, 5.5, 5.75, 8, 11, 16], (0.25, 0.3): [2, 3, 4, 6, 8]}
"""Grid intervals per depth run at each (depth [m], ε [-]) by default, the last the scene's reference."""


def refine(depth: float, epsilon: float, ladder) -> pd.DataFrame:
    """One scene's runs over ``ladder`` (grid intervals per depth), errors against its finest run."""
    scene = seed_scene(depth=depth, epsilon=epsilon)
    rows = []
    for ppd in sorted(ladder):
        start = time.perf_counter()
        ds = run_potential(scene, resolution=ppd, levels=DEFAULT_LEVELS, cfl=DEFAULT_CFL, progress=False)
        wall = time.perf_counter() - start
        a_last = amplitudes(ds)[-1] / scene.wave.amplitude
        step = a_last / rows[-1]["A_last_over_target"] - 1.0 if rows else float("nan")
        rows.append({"depth": depth, "epsilon": epsilon, "beta_d": scene.wave.decay * depth,
                     "x_last_over_depth": float(max(scene.gauge_x)) / depth, "points_per_depth": ppd,
                     "nodes": ds.attrs["nodes"], "levels": ds.attrs["levels"], "steps": ds.attrs["steps"],
                     "cfl": ds.attrs["cfl"], "wall_s": wall, "A_last_over_target": a_last, "step": step,
                     "energy_error": ds.attrs["energy_error"]})
        print(f"d {depth:g} eps {epsilon:g} ppd {ppd:g}: {ds.attrs['nodes']} nodes × {ds.attrs['levels']} levels, "
              f"{ds.attrs['steps']} steps, A(last)/A {a_last:.6f}, step {step:+.2e}, {wall:.1f} s", flush=True)
    df = pd.DataFrame(rows)
    df["amplitude_error"] = (df.A_last_over_target / df.A_last_over_target.iloc[-1] - 1.0).abs()
    df["beta_dx"] = df.beta_d / df.points_per_depth
    return df


def sizes(scenes, tolerances=(1e-2, 1e-3)) -> None:
    """Print, per scene and tolerance, the run the sizing picks with the law per ε and with the seed's
    law alone (the ε = 0.3 law, as sized before the per-ε laws): points per depth, levels, the predicted
    error, and the cost as nodes × levels × steps (the grid work, proportional to the wall time)."""
    from labwave.twin.potential import size_potential
    from labwave.twin.sizing import convergence_laws, sized_resolution

    laws = convergence_laws()
    seed_only = {**laws, "potential": {k: v for k, v in laws["potential"].items() if k != "by_epsilon"}}
    for depth, epsilon in scenes:
        for tol in tolerances:
            scene = seed_scene(depth=depth, epsilon=epsilon, tolerance=tol)
            line = f"d {depth:g} eps {epsilon:g} tol {tol:g}:"
            for name, given in (("seed law", seed_only), ("per-eps law", laws)):
                ppd, _, predicted = sized_resolution("potential", tol, scene, laws=given)
                size = size_potential(scene, ppd)
                line += (f"  {name} {ppd:g} ppd × {size.levels} levels, predicted {predicted:.1e}, "
                         f"cost {size.nodes * size.levels * size.steps / 1e6:.2f} M")
            print(line)


def main(argv=None) -> None:
    ap = parser(__doc__)
    ap.add_argument("--scenes", nargs="+", default=[f"{d:g}:{e:g}" for d, e in LADDERS],
                    help="depth:epsilon of each scene [m:-] (default 0.3:0.1 0.3:0.6 0.25:0.3)")
    ap.add_argument("--ppd", type=float, nargs="+", default=None,
                    help="grid intervals per depth for every scene, the last the reference (default per scene)")
    ap.add_argument("--out", default=str(RUNS), help="CSV written (default docs/validation/...scenes.csv)")
    ap.add_argument("--sizes", action="store_true",
                    help="only print the sizes picked at each scene (and the seed's) at 1 %% and 1e-3, no runs")
    args = ap.parse_args(argv)
    scenes = [tuple(float(v) for v in text.split(":")) for text in args.scenes]
    if args.sizes:
        sizes([(0.3, 0.3), *scenes])
        return
    frames = []
    for text in args.scenes:
        depth, epsilon = (float(v) for v in text.split(":"))
        ladder = args.ppd or LADDERS.get((depth, epsilon), [2, 3, 4, 6, 8])
        frames.append(refine(depth, epsilon, ladder))
        df = pd.concat(frames, ignore_index=True)
        df["date"], df["machine"] = today(), machine()
        write_csv(df, args.out, index=False, float_format="%.10g")
    for _, r in df.iterrows():
        print(f"d {r.depth:g} eps {r.epsilon:g} ppd {r.points_per_depth:5g} βΔx {r.beta_dx:.3f} "
              f"A/A {r.A_last_over_target:.6f} error {r.amplitude_error:.2e} {r.wall_s:.1f} s")


if __name__ == "__main__":
    main()
