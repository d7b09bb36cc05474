"""Throughput of the WCSPH twin on a fixed case: the seed's scene at ny = 32, 200 steps.

Prints pair interactions per second (pairs counted from both sides: every
fluid particle's neighbours, walls included), force evaluations per second (one
fluid particle's full pair sum), particle-steps per second, memory per
particle, the candidates checked per neighbour, and a profile of one step: the
sort, the wall pass and the fluid pair loop timed alone, and the rest of the step
(drift, predictor and equation of state, kick, checks) as the step's time less
theirs. The last line reads ``pairs_per_s=… force_evals_per_s=… particles=…``.
Writes nothing.

The case runs at the seed's h = 1.5 λ (~28 neighbours in the bulk); ``--h-factor 2``
measures the twin's default h = 2 λ (~50).

Usage: ``python -m benchmarks.sph_throughput [--ny 32] [--steps 200] [--variants]``.
On a shared machine the numbers vary by tens of percent with the load (the load
average is printed first); the best of the repeats is reported.
"""

from __future__ import annotations

import os
import time

import numba
import numpy as np

from benchmarks._common import parser, seed_scene
from labwave.twin.sph import forces as fo
from labwave.twin.sph import integrate as itg
from labwave.twin.sph import neighbours as nb
from labwave.twin.sph.solver import SPHOptions, build_flume


def _time(fn, repeat, cpu=None):
    """Best wall time of ``repeat`` calls [s]; ``cpu`` (a list) receives the CPU/wall ratio of that call."""
    best = np.inf
    for _ in range(repeat):
        t, c = time.perf_counter(), time.process_time()
        fn()
        wall = time.perf_counter() - t
        if wall < best:
            best = wall
            if cpu is not None:
                cpu[:] = [(time.process_time() - c) / wall]
    return best


def measure(ny, steps, repeat=3, **options):
    scene = seed_scene()
    sim, _ = build_flume(scene, SPHOptions(ny=ny, **options))
    sim.advance_to(sim.time_step(1.0) * 2)      # compile (or load the cache) and sort once
    w, S, k, g, ph = sim.work, sim.S, sim.kind, sim.grid, sim.phys
    fluid = k == fo.FLUID
    counts = np.zeros(sim.n_particles, dtype=np.int64)
    cand = np.zeros(sim.n_particles, dtype=np.int64)
    nb.count_pairs(S[itg.X], S[itg.Y], w["cell"], w["cell_start"], g.ncx, g.ncy, g.reach, 2 * sim.h, counts, cand)
    pairs_per_step = int(counts[fluid].sum())
    dt = sim.time_step(1.0)

    def run():
        sim.advance_to(sim.t + steps * dt * (1 - 1e-9))

    share = [float("nan")]
    t_run = _time(run, repeat, share)
    Wk = w["Wk"]
    prof = {
        "bin + counting sort + reorder": lambda: itg.sort_by_cell(S, k, w["buf"], w["kbuf"], w["cell"],
                                                                  w["cell_start"], w["order"], g),
        "walls (eqs. 29-30)" + ("" if sim.options.lagged_gradient else " + density gradient"):
            lambda: fo.wall_and_gradient_pass(
                S[0], S[1], Wk[itg.W_UX], Wk[itg.W_UY], Wk[itg.W_RH], Wk[itg.W_P], Wk[itg.W_PR], Wk[itg.W_V],
                S[itg.MASS], k, w["cell"], w["cell_start"], g, ph, 0.0, 0.0,
                ph.c1 != 0 and not sim.options.lagged_gradient, Wk[itg.W_GX], Wk[itg.W_GY]),
        "fluid pair loop (eqs. 23-27 + gradient)": lambda: fo.fluid_pass(
            S[0], S[1], Wk[itg.W_UX], Wk[itg.W_UY], Wk[itg.W_RH], Wk[itg.W_PR], Wk[itg.W_V], k, w["cell"],
            w["cell_start"], g, ph, Wk[itg.W_GX], Wk[itg.W_GY], Wk[itg.W_AX], Wk[itg.W_AY], Wk[itg.W_DR],
            Wk[itg.W_GNX], Wk[itg.W_GNY], 0.0),
        "gauge sampling (per sample, 4 gauges)": lambda: sim.surface(scene.gauge_x),
    }
    parts = {}
    for name, fn in prof.items():
        parts[name] = _time(lambda: [fn() for _ in range(10)], repeat) / 10
        if name.startswith("bin"):
            S[:] = w["buf"]
    return dict(sim=sim, steps=steps, t_run=t_run, cpu_share=share[0], pairs_per_step=pairs_per_step,
                cand_per_neigh=cand[fluid].sum() / counts[fluid].sum(),
                neigh=counts[fluid].mean(), parts=parts, dt=dt)


def report(res, label):
    sim = res["sim"]
    n_f = sim.n_fluid
    t_step = res["t_run"] / res["steps"]
    pairs_s = res["pairs_per_step"] / t_step
    evals_s = n_f / t_step
    print(f"\n== {label}: ny = {sim.dp and round(0.3 / sim.dp)}, particles {sim.n_particles} "
          f"({n_f} fluid), {res['steps']} steps of {res['dt']:.3e} s")
    print(f"neighbours per fluid particle {res['neigh']:.1f} (h = {sim.h / sim.dp:.2f} λ), "
          f"candidates per neighbour {res['cand_per_neigh']:.2f} (cells of 2h/{sim.grid.reach})")
    print(f"step {t_step * 1e3:.2f} ms   particle-steps/s {sim.n_particles / t_step / 1e6:.2f} M   "
          f"pair interactions/s {pairs_s / 1e6:.1f} M   force evaluations/s {evals_s / 1e6:.2f} M")
    print(f"memory per particle {sim.memory_per_particle():.0f} B (state + work arrays)")
    cs = res["cpu_share"]
    print(f"CPU seconds per wall second during the run: {cs:.2f} of {numba.get_num_threads()} threads "
          f"(the rest went to other jobs); per CPU-second: {pairs_s / cs / 1e6:.1f} M pairs/s, "
          f"{evals_s / cs / 1e6:.2f} M force evaluations/s")
    parts = {k: v for k, v in res["parts"].items() if not k.startswith("gauge")}
    parts["rest: drift, predictor + EOS, kick, checks"] = t_step - sum(parts.values())
    print(f"profile of one step of {t_step * 1e3:.3f} ms (kernels timed alone, best of 3; the rest is the "
          f"step less them):")
    for name, v in parts.items():
        print(f"  {name:<42s} {v * 1e3:8.3f} ms  {100 * v / t_step:5.1f} %")
    for name, v in res["parts"].items():
        if name.startswith("gauge"):
            print(f"  {name:<42s} {v * 1e3:8.3f} ms")
    return pairs_s, evals_s


def main(argv=None):
    ap = parser(__doc__)
    ap.add_argument("--ny", type=int, default=32, help="particles over the depth (default 32)")
    ap.add_argument("--steps", type=int, default=200, help="steps timed (default 200)")
    ap.add_argument("--variants", action="store_true", help="also C1 = 0 and one cell per 2h")
    ap.add_argument("--h-factor", type=float, default=1.5, help="h / λ (default: the seed's 1.5)")
    args = ap.parse_args(argv)
    print(f"numba {numba.__version__}, threads {numba.get_num_threads()} "
          f"({numba.threading_layer() if hasattr(numba, 'threading_layer') else ''}), "
          f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    if args.variants:
        for label, opts in (("C1 = 1, gradient in a pass of its own", dict(lagged_gradient=False)),
                            ("one cell per 2h (9 cells)", dict(cells_per_support=1))):
            report(measure(args.ny, args.steps, h_factor=args.h_factor, **opts), label)
    res = measure(args.ny, args.steps, h_factor=args.h_factor)
    pairs_s, evals_s = report(res, f"h = {args.h_factor:g} λ, C1 = 1 lagged gradient, cells of h")
    print(f"pairs_per_s={pairs_s:.4g} force_evals_per_s={evals_s:.4g} particles={res['sim'].n_particles}")


if __name__ == "__main__":
    main()
