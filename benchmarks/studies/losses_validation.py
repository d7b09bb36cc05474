"""Boundary-layer damping in the fast twin models beside Keulegan's law (seed eq. 32).

Three measurements, each for SGN and the potential model (``--models``):

* ``scene``: the seed's scene on the bundled flume (Rayleigh by GM, d = 0.3 m,
  B = 1 m, ν from the profile, gauges at 10, 30, 50, 80 d) at ε = 0.1, 0.3, 0.6,
  run with ``losses="none"``, ``"walls"`` and walls of infinite width (the bed
  alone). The loss at a gauge is 1 − A_walls/A_none (the inviscid run takes out
  what generation and propagation do without viscosity); Keulegan's is eq. 32 from
  the target amplitude over the gauge's distance x from mid-stroke;
* ``placed``: a solitary wave placed in a still tank (SGN: Rayleigh's, the
  potential model: the exact wave), its boundary layers holding the history of
  its steady travel, over 80 d (:func:`labwave.twin.verification.keulegan.placed_wave_damping`);
* ``rate``: the same over 320 d, the bed alone (SGN only, ε = 0.05, 0.1, 0.3, 0.6):
  the slope of (A/d)^(-1/4) against x/d over the last half, against Keulegan's
  coefficient k — the law's own form, once the crest has settled to the loss.

Writes docs/validation/losses_validation.csv (one row per measurement). Usage
(2 shared cores: SGN ≈ 10 s a scene run, potential ≈ 1 min):
  nice python -m benchmarks.studies.losses_validation
  nice python -m benchmarks.studies.losses_validation --models sgn --parts scene
"""

from __future__ import annotations

import math
import time

import numpy as np
import pandas as pd

from benchmarks._common import VALIDATION, parser, seed_scene, write_csv
from labwave.theory.damping import keulegan_amplitude, keulegan_rate
from labwave.twin.verification.keulegan import placed_wave_damping

OUT = VALIDATION / "losses_validation.csv"
EPSILONS = (0.1, 0.3, 0.6)
RESOLUTION = {"sgn": 6.0, "potential": 4.0}


def _run(model, scene, **options):
    from labwave.twin.run import run_twin

    return run_twin(scene, model, progress=False, resolution=RESOLUTION[model], **options)


def scene_rows(model: str, eps: float) -> list[dict]:
    """Loss at each gauge of the seed's scene: walls (B of the flume), bed alone, against the inviscid run."""
    sc = seed_scene(epsilon=eps)
    t0 = time.perf_counter()
    none = _run(model, sc, losses="none")
    walls = _run(model, sc, losses="walls")
    bed = _run(model, sc, losses="walls", wall_width=math.inf)
    wall_s = time.perf_counter() - t0
    a_none, a_walls, a_bed = (np.asarray(ds["eta"].max("time")) for ds in (none, walls, bed))
    rows = []
    d, a0, nu, width = sc.depth, sc.wave.amplitude, sc.flume.viscosity, sc.flume.width
    for g, x in enumerate(sc.gauge_x):
        for kind, a, b in (("walls", a_walls[g], width), ("bed", a_bed[g], math.inf)):
            keul = 1.0 - keulegan_amplitude(a0, x, d, b, nu) / a0
            loss = 1.0 - a / a_none[g]
            rows.append(dict(part="scene", model=model, epsilon=eps, walls=kind, x_over_d=round(x / d, 3),
                             inviscid_A_over_target=a_none[g] / a0, loss=loss, keulegan_loss=keul,
                             ratio=loss / keul, wall_s=round(wall_s, 1)))
    return rows


def placed_rows(model: str, eps: float) -> list[dict]:
    """A placed wave over 80 d, walls of the flume's width and the bed alone."""
    sc = seed_scene(epsilon=eps)
    rows = []
    for kind, width in (("walls", sc.flume.width), ("bed", math.inf)):
        r = placed_wave_damping(model, eps, sc.depth, width, nu=sc.flume.viscosity, resolution=RESOLUTION[model],
                                distance_depths=80.0)
        rows.append(dict(part="placed", model=model, epsilon=eps, walls=kind, x_over_d=round(r.distance / sc.depth, 3),
                         inviscid_A_over_target=float("nan"), loss=r.loss, keulegan_loss=r.keulegan_loss,
                         ratio=r.ratio, wall_s=round(r.wall_s, 1)))
    return rows


def rate_rows(eps: float, distance_depths: float = 320.0, stations: int = 9) -> list[dict]:
    """Slope of (A/d)^(-1/4) over the last half of a long run (SGN), against Keulegan's k (bed alone)."""
    sc = seed_scene(epsilon=eps)
    d, nu = sc.depth, sc.flume.viscosity
    r = placed_wave_damping("sgn", eps, d, math.inf, nu=nu, resolution=4.0, distance_depths=distance_depths,
                            stations=2 * stations, margin_depths=30.0)
    xs = np.array([p[0] for p in r.path]) / d
    amps = np.array([p[1] for p in r.path]) / d
    last = xs >= 0.5 * xs[-1]
    slope = float(np.polyfit(xs[last], amps[last] ** -0.25, 1)[0])
    k = keulegan_rate(d, math.inf, nu)
    return [dict(part="rate", model="sgn", epsilon=eps, walls="bed", x_over_d=distance_depths,
                 inviscid_A_over_target=float("nan"), loss=slope, keulegan_loss=k, ratio=slope / k,
                 wall_s=round(r.wall_s, 1))]


def main(argv=None):
    ap = parser(__doc__)
    ap.add_argument("--models", nargs="+", default=["sgn", "potential"], choices=["sgn", "potential"])
    ap.add_argument("--parts", nargs="+", default=["scene", "placed", "rate"], choices=["scene", "placed", "rate"])
    ap.add_argument("--epsilons", type=float, nargs="+", default=list(EPSILONS))
    ap.add_argument("--rate-epsilons", type=float, nargs="+", default=[0.05, 0.1, 0.3, 0.6],
                    help="ε of the long-run rate (SGN)")
    args = ap.parse_args(argv)
    rows = []
    old = pd.read_csv(OUT) if OUT.exists() else None
    for part in args.parts:
        for eps in (args.rate_epsilons if part == "rate" else args.epsilons):
            models = ["sgn"] if part == "rate" else args.models
            for model in models:
                new = (scene_rows(model, eps) if part == "scene" else placed_rows(model, eps) if part == "placed"
                       else rate_rows(eps))
                for r in new:
                    print({k: (round(v, 5) if isinstance(v, float) else v) for k, v in r.items()}, flush=True)
                rows += new
                if old is not None:   # keep what this invocation does not remeasure
                    keep = ~((old.part == part) & (old.model == model) & np.isclose(old.epsilon, eps))
                    old = old[keep]
                frame = pd.DataFrame(rows) if old is None else pd.concat([old, pd.DataFrame(rows)])
                write_csv(frame, OUT)


if __name__ == "__main__":
    main()
