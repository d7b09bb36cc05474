"""A solitary wave placed in a closed SPH tank (no paddle): does the scheme itself keep it?

Separates propagation from generation. The seed's wave (Rayleigh, d = 0.3 m, ε = 0.3) is
put in an 8 m tank with its crest at x = 2 m (labwave.twin.sph.geometry.tank_layout with
the wave's surface): fluid particles on the λ lattice below d + η(x), hydrostatic density
under the local surface, and the velocity of the Serre–Green–Naghdi solitary wave
(Rayleigh's profile is its exact one): u = c η/(d + η), uniform over the depth,
v = −y ∂u/∂x. Gauges at 3, 4, 5, 6 m read the surface at 80 Hz.
Prints one JSON line per ny: crest kept at each gauge [% of A], the crest celerity from
3 m to 6 m against the theory's, and the arrival at 3 m against c's. Writes nothing.
≈ 20 s at ny = 16, 1 min at ny = 24 on 2 cores (docs/validation/sph_validation.md has
the figures).

Usage: ``python -m benchmarks.studies.sph_propagation --ny 16 24 [--opt h_factor=1.5]``
"""

from __future__ import annotations

import json
import math
import time

import numpy as np

from benchmarks._common import add_sph_options, parser
from labwave.analysis.pulse import crest
from labwave.constants import GRAVITY, WATER_DENSITY
from labwave.theory import get_theory
from labwave.twin.sph import SPHOptions, Simulation
from labwave.twin.sph import integrate as itg
from labwave.twin.sph.geometry import tank_layout, wall_layers
from labwave.twin.sph.pairforces import FLUID


def run(ny, depth=0.3, epsilon=0.3, length=8.0, x0=2.0, gauges=(3.0, 4.0, 5.0, 6.0), **options):
    """Crest kept at each gauge [% of A] and the crest celerity (dict)."""
    opts = SPHOptions(**options)
    wave = get_theory("rayleigh").from_epsilon(depth, epsilon)
    c = wave.celerity

    def surface(x):
        return wave.eta(x0 - x)                  # θ = c t − x, crest at x0 at t = 0

    c_s = opts.c_s or opts.cs_floor * math.sqrt(GRAVITY * depth)
    lay = tank_layout(length, depth, ny, surface=surface, rho0=WATER_DENSITY, c_s=c_s, g=GRAVITY,
                      layers=wall_layers(opts.h_factor))
    S, fl = lay.S, lay.kind == FLUID
    xs, ys = S[itg.X, fl], S[itg.Y, fl]
    eta0 = surface(xs)
    h = depth + eta0
    step = 1e-4
    deta = (wave.eta(x0 - xs - step) - wave.eta(x0 - xs + step)) / (2 * step)
    S[itg.VX, fl] = c * eta0 / h
    S[itg.VY, fl] = -ys * c * depth * deta / h ** 2
    sim = Simulation(lay, opts, c_s)
    G = np.asarray(gauges, dtype=float)
    fs = 80.0
    n = int(((G[-1] - x0) / c + 0.5) * fs) + 1
    ts = np.arange(n) / fs
    eta = np.full((G.size, n), np.nan)
    t0 = time.perf_counter()
    for k in range(n):
        sim.advance_to(ts[k])
        eta[:, k] = sim.surface(G) - depth
    out = dict(ny=ny, options=options, particles=sim.n_particles, steps=sim.steps,
               wall_s=round(time.perf_counter() - t0, 1))
    crest_t = []
    for i in range(G.size):
        when, height = crest(ts, eta[i])
        crest_t.append(when)
        out[f"A_{G[i]:g}m"] = round(100 * height / wave.amplitude, 2)
    out["celerity"] = round(float((G[-1] - G[0]) / (crest_t[-1] - crest_t[0])), 4)
    out["celerity_theory"] = round(c, 4)
    out["arrival_first_gauge"] = round(float(crest_t[0]), 4)
    out["arrival_first_gauge_theory"] = round((G[0] - x0) / c, 4)
    return out


def main(argv=None):
    ap = parser(__doc__)
    ap.add_argument("--ny", type=int, nargs="+", default=[16], help="particles over the depth (default 16)")
    add_sph_options(ap)
    args = ap.parse_args(argv)
    options = dict(args.opt)
    for ny in args.ny:
        print(json.dumps(run(ny, **options)), flush=True)


if __name__ == "__main__":
    main()
