"""Cheapest scene that shows how the SPH twin's crest height depends on resolution: crest kept at 3d and 10d.

Scene: Rayleigh GM, d = 0.3 m (``--depth``), ε = 0.3 on the IIT Bombay flume,
gauges at 3d and 10d (``--gauges``, in depths), the far wall only half a wave
half-length beyond the last gauge (reflections reach the gauge from points
where the incident wave is below 1e-4 A), and the run stops 0.3 s after the
crest has passed the last gauge. Prints one JSON line per run: particles,
steps, wall time, and the crest height kept at each gauge [% of the target A]
by two independent readings — ``ker``: the twin's gauge (highest 0.5 crossing
of the kernel-summed fluid fraction), ``top``: the highest fluid particle within
λ/2 of the gauge line plus λ/2.

Writes nothing. Usage (≈ 20 s at ny = 16, 2 min at ny = 24 on 2 cores):
  python -m benchmarks.studies.sph_crest_probe --ny 16 20 24
  python -m benchmarks.studies.sph_crest_probe --ny 20 --opt wall_slip=false alpha=0.04
  python -m benchmarks.studies.sph_crest_probe --ny 32 --gap 0.005
"""

from __future__ import annotations

import dataclasses
import json
import math
import time

import numpy as np

from benchmarks._common import add_sph_options, parser, seed_scene
from labwave.errors import SimulationError
from labwave.twin.scene import Scene
from labwave.twin.sph import integrate as itg
from labwave.twin.sph.pairforces import FLUID
from labwave.twin.sph.solver import SPHOptions, build_flume


def short_scene(depth, gauges_d, tail, gap=0.0):
    """The seed's scene with gauges at ``gauges_d`` depths and the far wall ``tail`` half-lengths beyond."""
    sc = seed_scene(depth, gap=gap, gauges=[(f"x{g:g}d", g * depth) for g in gauges_d])

    @dataclasses.dataclass(frozen=True)
    class Short(Scene):
        @property
        def tank_length(self):
            return float(np.max(self.gauge_x)) + tail * self.wave.half_length

    return Short(**{f.name: getattr(sc, f.name) for f in dataclasses.fields(Scene)})


def probe(ny, depth=0.3, gauges_d=(3.0, 10.0), tail=0.5, gap=0.0, **options):
    """Crest kept at each gauge by both readings [% of A], with run figures (dict)."""
    sc = short_scene(depth, gauges_d, tail, gap)
    sim, ny = build_flume(sc, SPHOptions(ny=ny, **options))
    A, fs, dp, d = sc.wave.amplitude, sc.sample_rate, sim.dp, sc.depth
    t_end = sc.trajectory.crest_time + max(gauges_d) * d / sc.wave.celerity + 0.3 * math.sqrt(d / 0.3)
    n = int(t_end * fs) + 1
    ker = np.full((len(gauges_d), n), np.nan)
    top = np.full((len(gauges_d), n), np.nan)
    failed = ""
    t0 = time.perf_counter()
    for k in range(1, n):
        try:
            sim.advance_to(k / fs)
        except SimulationError as err:
            failed = str(err)
            break
        ker[:, k] = sim.surface(sc.gauge_x) - d
        m = sim.kind == FLUID
        x, y = sim.S[itg.X, m], sim.S[itg.Y, m]
        for g, xg in enumerate(sc.gauge_x):
            near = np.abs(x - xg) < 0.5 * dp
            if near.any():
                top[g, k] = y[near].max() + 0.5 * dp - d
    out = dict(ny=ny, depth=d, gap=gap, options=options, particles=sim.n_particles, steps=sim.steps,
               wall_s=round(time.perf_counter() - t0, 1), c_s=round(sim.c_s, 3), dt=sim.t / max(sim.steps, 1))
    for g, G in enumerate(gauges_d):
        out[f"ker_{G:g}d"] = round(100 * float(np.nanmax(ker[g])) / A, 2) if np.isfinite(ker[g]).any() else None
        out[f"top_{G:g}d"] = round(100 * float(np.nanmax(top[g])) / A, 2) if np.isfinite(top[g]).any() else None
    if failed:
        out["failed"] = failed
    return out


def main(argv=None):
    ap = parser(__doc__)
    ap.add_argument("--ny", type=int, nargs="+", default=[16, 24], help="particles over the depth")
    ap.add_argument("--depth", type=float, default=0.3, help="still-water depth [m]")
    ap.add_argument("--gauges", type=float, nargs="+", default=[3.0, 10.0], help="gauge positions [depths]")
    ap.add_argument("--gap", type=float, default=0.0, help="gap under the paddle [m]")
    add_sph_options(ap)
    args = ap.parse_args(argv)
    options = dict(args.opt)
    for ny in args.ny:
        print(json.dumps(probe(ny, args.depth, tuple(args.gauges), gap=args.gap, **options)), flush=True)


if __name__ == "__main__":
    main()
