"""Throughput of the WCSPH twin, both pair-loop paths side by side in one run.

The two paths (``SPHOptions.pairs``): ``list`` — Verlet lists with a skin, each fluid
pair evaluated once and applied to both particles (the default); ``cells`` — every
fluid particle gathers its neighbours from a cell grid sorted every step. Every
figure below is measured for both, alternating between them in the same process, so
that the machine's load (this machine is shared) falls on both alike; the ratio
list/cells is the speed-up.

1. **Kernel throughput** on the seed's scene at ``--ny`` (default 32), at
   h = 1.5 λ (the seed's) and h = 2 λ (the twin's default): ``--steps`` steps per path
   in blocks of 25, alternating. Prints force evaluations per second (one fluid
   particle's full pair sum), particle-steps per second, pair interactions per second
   (fluid pairs counted from both sides, walls included), neighbours, memory per
   particle, and a profile of one step (each kernel timed alone, best of 3; the rest is
   the step less them).
2. **Simulated seconds per wall hour** on the seed's scene (Rayleigh GM, d = 0.3 m,
   ε = 0.3, gauges to 80 d) at ny = 16 and 32 (``--seed-ny``), as ``run_sph`` runs it:
   one ``advance_to`` per gauge sample (1/80 s, gauges read at each), over the first
   ``--window`` simulated seconds (default 0.5 s: paddle ramp and start of the stroke),
   the two paths alternating every 0.1 s. ``--full`` instead runs the whole scene
   (to the pulse's tail past 80 d) at each ``--seed-ny``, both paths in lockstep, and
   also prints how far their gauges differ.

Wall seconds and CPU seconds are both printed: on a loaded machine the wall ratio
moves with the other jobs; the CPU ratio is steadier. Writes nothing.

Usage: ``python -m benchmarks.sph_throughput [--ny 32] [--steps 100] [--seed-ny 16 32]
[--window 0.5] [--full] [--skip-kernels] [--skip-seed]``.
The last line reads ``speedup_per_simulated_s=… (ny=16) …``.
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
from labwave.twin.sph import pairforces as pf
from labwave.twin.sph import pairlist as pl
from labwave.twin.sph._jit import prepare_runtime
from labwave.twin.sph.solver import SPHOptions, build_flume

PATHS = ("cells", "list")


def _clock():
    return time.perf_counter(), time.process_time()


def _best(fn, repeat=3, inner=5):
    best = np.inf
    for _ in range(repeat):
        t = time.perf_counter()
        for _ in range(inner):
            fn()
        best = min(best, (time.perf_counter() - t) / inner)
    return best


def _pairs_and_neighbours(sim):
    """Fluid pairs within 2h counted from both sides (walls included) and neighbours per fluid particle."""
    S, k = sim.S, sim.kind
    x0, y0, x1, y1 = sim.layout.bounds[0], sim.layout.bounds[2], sim.layout.bounds[1], sim.layout.bounds[3]
    cell = 2.0 * sim.h / 2
    ncx, ncy = int(np.ceil((x1 - x0) / cell)), int(np.ceil((y1 - y0) / cell))
    c = np.zeros(sim.n_particles, dtype=np.int64)
    nb.bin_particles(S[0], S[1], x0, y0, 1.0 / cell, ncx, ncy, c)
    order = np.argsort(c, kind="stable")
    cs = np.zeros(ncx * ncy + 1, dtype=np.int64)
    nb.counting_sort(c, ncx * ncy, cs, np.zeros_like(order))
    counts = np.zeros(sim.n_particles, dtype=np.int64)
    cand = np.zeros(sim.n_particles, dtype=np.int64)
    nb.count_pairs(S[0][order], S[1][order], c[order], cs, ncx, ncy, 2, 2 * sim.h, counts, cand)
    fluid = k[order] == fo.FLUID
    return int(counts[fluid].sum()), float(counts[fluid].mean())


def _profile(sim):
    """Each kernel of one step timed alone [s] (they are called on the current state)."""
    S, k, w, ph = sim.S, sim.kind, sim.work, sim.phys
    Wk = w["Wk"]
    if sim.list_grid is None:
        g = sim.grid
        return {
            "sort (bin, counting sort, reorder)": _best(lambda: (itg.sort_by_cell(
                S, k, w["buf"], w["kbuf"], w["cell"], w["cell_start"], w["order"], g), S.__setitem__(
                slice(None), w["buf"]))),
            "walls (eqs. 29-30)": _best(lambda: fo.wall_and_gradient_pass(
                S[0], S[1], Wk[itg.W_UX], Wk[itg.W_UY], Wk[itg.W_RH], Wk[itg.W_P], Wk[itg.W_PR], Wk[itg.W_V],
                S[itg.MASS], k, w["cell"], w["cell_start"], g, ph, 0.0, 0.0, False, Wk[itg.W_GX], Wk[itg.W_GY])),
            "fluid pair loop (eqs. 23-27 + gradient)": _best(lambda: fo.fluid_pass(
                S[0], S[1], Wk[itg.W_UX], Wk[itg.W_UY], Wk[itg.W_RH], Wk[itg.W_PR], Wk[itg.W_V], k, w["cell"],
                w["cell_start"], g, ph, S[itg.GX], S[itg.GY], Wk[itg.W_AX], Wk[itg.W_AY], Wk[itg.W_DR],
                Wk[itg.W_GNX], Wk[itg.W_GNY], 0.0)),
        }
    g = sim.list_grid
    rc = 2 * sim.h + sim.skin
    build = _best(lambda: pl.build_list(S[0], S[1], k, w["cell"], w["cell_start"], g.ncx, g.ncy, g.reach, rc,
                                        w["start"], w["split"], w["nl"]), inner=2)
    every = sim.steps / max(sim.list_builds, 1)
    parts = {
        "walls (eqs. 29-30)": _best(lambda: pf.wall_pass_list(
            w["P"], Wk[itg.W_P], S[itg.MASS], k, w["start"], w["nl"], ph, 0.0, 0.0)),
        "fluid pair loop (eqs. 23-27 + gradient)": _best(lambda: pf.fluid_pass_list(
            w["P"], k, w["start"], w["split"], w["nl"], w["strips"], ph, w["A"], 0.0)),
    }
    sort = _best(lambda: (pl.bin_columns(S[0], S[1], g.x0, g.y0, g.inv_cell, g.ncx, g.ncy, w["cell"]),
                          pl.sort_in_place(S, k, w["kbuf"], w["row"], w["cell"], w["cell_start"], w["order"],
                                           g.ncx, g.ncy)), inner=2)
    sim.positions_changed()            # the sort reordered the particles: the list is rebuilt next
    return {f"sort + list build, per step (1 build in {every:.0f} steps)": (build + sort) / every, **parts}


def kernels(ny, h_factor, steps, warm=20):
    """Step throughput of both paths at one h, alternating in blocks of 25 steps (after ``warm`` steps)."""
    scene = seed_scene()
    sims = {}
    for p in PATHS:
        sim, _ = build_flume(scene, SPHOptions(ny=ny, h_factor=h_factor, pairs=p))
        sim.advance_to(warm * sim.time_step(1.0))    # compile (or load the cache), build the list
        sims[p] = sim
    dt = sims["cells"].time_step(1.0)
    wall = dict.fromkeys(PATHS, 0.0)
    cpu = dict.fromkeys(PATHS, 0.0)
    done = dict.fromkeys(PATHS, 0)
    for _ in range(max(1, steps // 25)):
        for p, sim in sims.items():
            (t, c) = _clock()
            done[p] += sim.advance_to(sim.t + 25 * dt * (1 - 1e-9))
            wall[p] += time.perf_counter() - t
            cpu[p] += time.process_time() - c
    pairs, neigh = _pairs_and_neighbours(sims["cells"])
    out = {}
    for p, sim in sims.items():
        t_step = wall[p] / done[p]
        prof = _profile(sim)
        out[p] = dict(sim=sim, t_step=t_step, cpu_step=cpu[p] / done[p], steps=done[p], prof=prof,
                      evals=sim.n_fluid / t_step, psteps=sim.n_particles / t_step, pairs=pairs / t_step,
                      mem=sim.memory_per_particle(), neigh=neigh, dt=dt)
    return out


def report_kernels(res, ny, h_factor):
    sim = res["cells"]["sim"]
    print(f"\n== kernels: seed scene at ny = {ny}, h = {h_factor:g} λ: {sim.n_particles} particles "
          f"({sim.n_fluid} fluid), {res['cells']['neigh']:.1f} neighbours per fluid particle, "
          f"Δt = {res['cells']['dt']:.3e} s, {res['cells']['steps']} steps per path")
    print(f"{'':44s} {'cells':>12s} {'list':>12s} {'list/cells':>11s}")
    rows = [("step [ms]", "t_step", 1e3, False), ("CPU per step [ms]", "cpu_step", 1e3, False),
            ("force evaluations / s [M]", "evals", 1e-6, True), ("particle-steps / s [M]", "psteps", 1e-6, True),
            ("pair interactions / s (both sides) [M]", "pairs", 1e-6, True),
            ("memory per particle [B]", "mem", 1.0, None)]
    for label, key, scale, up in rows:
        a, b = res["cells"][key] * scale, res["list"][key] * scale
        ratio = "" if up is None else f"{(b / a if up else a / b):10.2f}x"
        print(f"{label:44s} {a:12.2f} {b:12.2f} {ratio:>11s}")
    for p in PATHS:
        r = res[p]
        print(f"profile, {p} (kernels alone, best of 3; the rest is the step less them):")
        parts = dict(r["prof"])
        parts["rest: drift, predictor + EOS, kick, checks"] = r["t_step"] - sum(parts.values())
        for name, v in parts.items():
            print(f"  {name:<52s} {v * 1e3:8.3f} ms  {100 * v / r['t_step']:5.1f} %")
    print(f"h={h_factor:g} force_evals_per_s cells={res['cells']['evals']:.4g} list={res['list']['evals']:.4g} "
          f"particle_steps_per_s cells={res['cells']['psteps']:.4g} list={res['list']['psteps']:.4g}")


def seed_rate(ny, window, full=False, block=0.1):
    """Simulated seconds per wall hour of both paths on the seed's scene, one advance per gauge sample."""
    scene = seed_scene()
    fs = float(scene.sample_rate)
    t_end = float(scene.run_time) if full else window
    n = int(np.floor(t_end * fs + 1e-9))
    sims = {}
    for p in PATHS:
        sim, _ = build_flume(scene, SPHOptions(ny=ny, pairs=p))
        sim.advance_to(1.0 / fs)                  # compile or load the cache
        sims[p] = sim
    eta = {p: np.full((len(scene.gauge_x), n + 1), np.nan) for p in PATHS}
    wall = dict.fromkeys(PATHS, 0.0)
    cpu = dict.fromkeys(PATHS, 0.0)
    per = max(1, int(round(block * fs)))
    k = 1
    while k < n:
        for p, sim in sims.items():
            (t, c) = _clock()
            for kk in range(k + 1, min(k + per, n) + 1):
                sim.advance_to(kk / fs)
                eta[p][:, kk] = sim.surface(scene.gauge_x) - scene.depth
            wall[p] += time.perf_counter() - t
            cpu[p] += time.process_time() - c
        k += per
    span = (n - 1) / fs
    out = {p: dict(sim=sims[p], wall=wall[p], cpu=cpu[p], rate=3600.0 * span / wall[p],
                   cpu_rate=3600.0 * span / cpu[p], steps=sims[p].steps, builds=sims[p].list_builds)
           for p in PATHS}
    diff = np.nanmax(np.abs(eta["list"] - eta["cells"])) / scene.wave.amplitude
    return out, span, diff, scene


def report_seed(res, ny, span, diff, full):
    sim = res["cells"]["sim"]
    what = "the whole scene" if full else f"the first {span + 1 / 80:.2f} s"
    print(f"\n== seed scene at ny = {ny}: {sim.n_particles} particles, {what} ({span:.3f} s timed), "
          f"one advance per gauge sample, gauges read")
    for p in PATHS:
        r = res[p]
        extra = f", {r['builds']} list builds" if p == "list" else ""
        print(f"  {p:5s}: {r['wall']:8.1f} s wall, {r['cpu']:8.1f} s CPU, {r['steps']} steps{extra}: "
              f"{r['rate']:8.1f} simulated s per wall hour ({r['cpu_rate']:.1f} per CPU hour)")
    print(f"  speed-up list/cells per simulated second: {res['list']['rate'] / res['cells']['rate']:.2f}x wall, "
          f"{res['list']['cpu_rate'] / res['cells']['cpu_rate']:.2f}x CPU; gauges differ by at most "
          f"{diff:.1e} A")
    return res["list"]["rate"] / res["cells"]["rate"]


def main(argv=None):
    ap = parser(__doc__)
    ap.add_argument("--ny", type=int, default=32, help="particles over the depth for the kernel figures")
    ap.add_argument("--steps", type=int, default=100, help="steps timed per path and h (default 100)")
    ap.add_argument("--seed-ny", type=int, nargs="*", default=[16, 32], help="ny of the seed-scene runs")
    ap.add_argument("--window", type=float, default=0.5, help="simulated seconds timed on the seed scene")
    ap.add_argument("--full", action="store_true", help="run the whole seed scene (80 d) at each --seed-ny")
    ap.add_argument("--skip-kernels", action="store_true")
    ap.add_argument("--skip-seed", action="store_true")
    args = ap.parse_args(argv)
    prepare_runtime()          # before numba.get_num_threads() starts the threads (passive waiting)
    print(f"numba {numba.__version__}, threads {numba.get_num_threads()}, OMP_WAIT_POLICY "
          f"{os.environ.get('OMP_WAIT_POLICY')}, load average "
          f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    if not args.skip_kernels:
        for hf in (1.5, 2.0):
            report_kernels(kernels(args.ny, hf, args.steps), args.ny, hf)
    speed = []
    if not args.skip_seed:
        for ny in args.seed_ny:
            res, span, diff, _ = seed_rate(ny, args.window, full=args.full)
            speed.append((ny, report_seed(res, ny, span, diff, args.full)))
    print(f"load average {os.getloadavg()[0]:.1f} at the end")
    if speed:
        print(" ".join(f"speedup_per_simulated_s={s:.3f} (ny={ny})" for ny, s in speed))


if __name__ == "__main__":
    main()
