"""A solitary wave placed in a closed SPH tank (no paddle): does the scheme itself keep it?

Separates propagation from generation. The seed's wave (Rayleigh, d = 0.3 m, ε = 0.3) is
put in an 8 m tank with its crest at x = 2 m: fluid particles on the λ lattice below
d + η(x), hydrostatic density under the local surface, and the velocity of the
Serre–Green–Naghdi solitary wave (Rayleigh's profile is its exact one): u = c η/(d + η),
uniform over the depth, v = −y ∂u/∂x. Gauges at 3, 4, 5, 6 m read the surface at 80 Hz.
Prints one JSON line: crest kept at each gauge [% of A], the crest celerity from 3 m to
6 m against the theory's, and the arrival at 3 m against c's.

Measured (second session, free-slip walls, ≈ 20 s at ny = 16, 1 min at ny = 24):
h = 1.5 λ (the seed's): crest 95 % / 91 % by 6 m and celerity +3.8 % / +6.0 % at
ny = 16 / 24; h = 2 λ: crest 99–104 % and celerity +0.7 % / +0.6 %.

Usage: ``python -m benchmarks.studies.sph_propagation --ny 16 24 [--opt h_factor=2.0]``
"""

from __future__ import annotations

import argparse
import json
import math
import time

import numpy as np

from labwave.constants import GRAVITY, WATER_DENSITY
from labwave.theory import get_theory
from labwave.twin.sph import SPHOptions, Simulation
from labwave.twin.sph import integrate as itg
from labwave.twin.sph.forces import FLUID, WALL
from labwave.twin.sph.geometry import _assemble, _block, wall_layers
from labwave.twin.sph.kernels import hydrostatic_density


def run(ny, depth=0.3, epsilon=0.3, length=8.0, x0=2.0, gauges=(3.0, 4.0, 5.0, 6.0), **options):
    """Crest kept at each gauge [% of A] and the crest celerity (dict)."""
    opts = SPHOptions(**options)
    g = GRAVITY
    wave = get_theory("rayleigh").from_epsilon(depth, epsilon)
    c = wave.celerity
    dp = depth / ny
    nx = int(round(length / dp))
    length = nx * dp
    layers = wall_layers(opts.h_factor)
    xs, ys = _block(0.0, nx, 0.0, 2 * ny, dp)
    eta0 = wave.eta(x0 - xs)                     # θ = c t − x, crest at x0 at t = 0
    keep = ys < depth + eta0
    xs, ys, eta0 = xs[keep], ys[keep], eta0[keep]
    nh = int(np.ceil(2 * depth / dp))
    parts = [(xs, ys, FLUID), (*_block(-layers * dp, layers, 0.0, nh, dp), WALL),
             (*_block(length, layers, 0.0, nh, dp), WALL),
             (*_block(-layers * dp, nx + 2 * layers, -layers * dp, layers, dp), WALL)]
    c_s = opts.c_s or opts.cs_floor * math.sqrt(g * depth)
    m = 2 * opts.h_factor * dp
    bounds = (-layers * dp - m, length + layers * dp + m, -layers * dp - m, nh * dp + m)
    lay = _assemble(parts, depth, dp, WATER_DENSITY, c_s, g, bounds, (0.0, length, 0.0))
    S, fl = lay.S, lay.kind == FLUID
    S[itg.RHO, fl] = hydrostatic_density(np.clip(depth + eta0 - ys, 0.0, None), WATER_DENSITY, c_s, g)
    S[itg.MASS, fl] = S[itg.RHO, fl] * dp * dp
    h = depth + eta0
    step = 1e-4
    deta = (wave.eta(x0 - xs - step) - wave.eta(x0 - xs + step)) / (2 * step)
    S[itg.VX, fl] = c * eta0 / h
    S[itg.VY, fl] = -ys * c * depth * deta / h ** 2
    sim = Simulation(lay, opts, c_s)
    G = np.asarray(gauges, dtype=float)
    fs = 80.0
    n = int(((G[-1] - x0) / c + 0.5) * fs) + 1
    eta = np.full((G.size, n), np.nan)
    t0 = time.perf_counter()
    for k in range(n):
        sim.advance_to(k / fs)
        eta[:, k] = sim.surface(G) - depth
    out = dict(ny=ny, options=options, particles=sim.n_particles, steps=sim.steps,
               wall_s=round(time.perf_counter() - t0, 1))
    crest_t = []
    for i in range(G.size):
        k = int(np.nanargmax(eta[i]))
        den = eta[i, k - 1] - 2 * eta[i, k] + eta[i, k + 1]
        crest_t.append((k + 0.5 * (eta[i, k - 1] - eta[i, k + 1]) / den) / fs)
        out[f"A_{G[i]:g}m"] = round(100 * float(eta[i, k]) / wave.amplitude, 2)
    out["celerity"] = round(float((G[-1] - G[0]) / (crest_t[-1] - crest_t[0])), 4)
    out["celerity_theory"] = round(c, 4)
    out["arrival_first_gauge"] = round(float(crest_t[0]), 4)
    out["arrival_first_gauge_theory"] = round((G[0] - x0) / c, 4)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ny", type=int, nargs="+", default=[16])
    ap.add_argument("--opt", nargs="*", default=[], help="SPH options as key=value (JSON values)")
    args = ap.parse_args()
    options = {k: json.loads(v) for k, v in (kv.split("=", 1) for kv in args.opt)}
    for ny in args.ny:
        print(json.dumps(run(ny, **options)), flush=True)


if __name__ == "__main__":
    main()
