"""A gap scene through a fast model (the leak model) against SPH at ny = 16: wall time, one run each.

Scene: the seed's (Rayleigh by GM, d = 0.3 m, ε = 0.3, bundled flume) with a 5 mm
gap, gauges at 3 d and 10 d, the short tank and record of
``benchmarks.studies.leak_sph_runs`` (``--scene long``: gauges to 80 d). Runs,
one after the other in this process, through :func:`labwave.twin.run.run_twin`:
SGN with the leak model and the boundary layers, the potential model likewise, each
at the resolution the twin sizes it to for the scene's 1 % tolerance
(:func:`labwave.twin.run.plan_twin`; ``--sgn-resolution`` / ``--potential-resolution``
override), and SPH at ``--ny`` (16). Prints each wall time and the ratios, and the crest kept at 10 d.

Usage:
  nice python -m benchmarks.leak_speed
  nice python -m benchmarks.leak_speed --scene long --ny 16
"""

from __future__ import annotations

import time

import numpy as np

from benchmarks._common import parser
from benchmarks.studies.leak_sph_runs import SCENES, short_tail_scene
from labwave.twin.run import run_twin


def main(argv=None):
    ap = parser(__doc__)
    ap.add_argument("--ny", type=int, default=16)
    ap.add_argument("--gap", type=float, default=0.005)
    ap.add_argument("--scene", choices=sorted(SCENES), default="short")
    ap.add_argument("--sgn-resolution", type=float, default=None)
    ap.add_argument("--potential-resolution", type=float, default=None)
    args = ap.parse_args(argv)
    sc = short_tail_scene(args.gap, SCENES[args.scene])
    from labwave.twin.run import plan_twin

    sized = {m: plan_twin(sc, m, leak=True).resolution for m in ("sgn", "potential")}
    args.sgn_resolution = args.sgn_resolution or sized["sgn"]
    args.potential_resolution = args.potential_resolution or sized["potential"]
    times = {}
    for model, res, opts in (("sgn", args.sgn_resolution, dict(leak=True)),
                             ("potential", args.potential_resolution, dict(leak=True)),
                             ("sph", args.ny, {})):
        t0 = time.perf_counter()
        ds = run_twin(sc, model, progress=False, resolution=res, **opts)
        times[model] = time.perf_counter() - t0
        kept = np.asarray(ds["eta"].max("time")) / sc.wave.amplitude
        print(f"{model:>9} at {res:g}: {times[model]:7.1f} s wall, crest kept "
              + ", ".join(f"{k:.4f}" for k in kept) + f" of A at {', '.join(sc.gauge_names)}"
              + f" (losses {ds.attrs.get('losses')})", flush=True)
    for model in ("sgn", "potential"):
        print(f"{model} / sph(ny = {args.ny}): {times[model] / times['sph']:.3f} (target < 0.1)")


if __name__ == "__main__":
    main()
