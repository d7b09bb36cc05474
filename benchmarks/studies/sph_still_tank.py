"""Still tank: hydrostatic pressure and surface drift of the WCSPH twin over 10 s.

A 1 m × 0.3 m tank of still water (d = 0.3 m, the seed's depth) at ny particles
over the depth: prints the interior pressure against ρ g (d − y) (max and RMS
relative error, particles 0.2 d above the bed to 0.2 d below the surface, and
15 pressure probes there: `Simulation.pressure_at`, a linear moving-least-squares fit),
the surface read by the gauge method at three stations against d (at t = 0:
the method's own error on the lattice; later: drift), and the largest speed.
Writes docs/validation/sph_still_tank.{csv,png} (with ``--opt``, a suffix naming the options).

Usage: ``python -m benchmarks.studies.sph_still_tank [--ny 24] [--time 10] [--opt h_factor=2.0 wall_hydrostatic=false]``.
"""

from __future__ import annotations

import time

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from benchmarks._common import VALIDATION as OUT, add_sph_options, options_suffix, parser, save_png, write_csv
from labwave.constants import GRAVITY, WATER_DENSITY
from labwave.twin.sph import SPHOptions, Simulation
from labwave.twin.sph.geometry import tank_layout, wall_layers


def main(argv=None):
    ap = parser(__doc__)
    ap.add_argument("--ny", type=int, default=24, help="particles over the depth (default 24)")
    ap.add_argument("--time", type=float, default=10.0, help="simulated time [s] (default 10)")
    add_sph_options(ap)
    args = ap.parse_args(argv)
    extra = dict(args.opt)
    options = SPHOptions(**extra)
    name = "sph_still_tank" + options_suffix(extra)
    d, L = 0.3, 1.0
    c_s = 10 * np.sqrt(GRAVITY * d)
    sim = Simulation(tank_layout(L, d, args.ny, c_s=c_s, layers=wall_layers(options.h_factor)), options, c_s)
    gx = np.array([0.25, 0.5, 0.75]) * L
    px, py = (a.ravel() for a in np.meshgrid(gx, np.linspace(0.2 * d, 0.8 * d, 5)))
    lam = sim.dp
    rows = []
    t0 = time.perf_counter()
    for t in np.arange(0.0, args.time + 1e-9, 0.25):
        sim.advance_to(t)
        f = sim.fluid()
        m = (f["y"] > 0.2 * d) & (f["y"] < 0.8 * d) & (f["x"] > 0.1 * L) & (f["x"] < 0.9 * L)
        rel = f["p"][m] / (WATER_DENSITY * GRAVITY * (d - f["y"][m])) - 1
        eta = sim.surface(gx) - d
        pp = sim.pressure_at(px, py) / (WATER_DENSITY * GRAVITY * (d - py)) - 1
        rows.append(dict(t=t, probe_err_max=np.max(np.abs(pp)),
                         p_err_max=np.max(np.abs(rel)), p_err_rms=np.sqrt(np.mean(rel ** 2)),
                         eta_max_over_lambda=np.max(np.abs(eta)) / lam, vmax=sim.vmax))
    wall = time.perf_counter() - t0
    write_csv(pd.DataFrame(rows), OUT / f"{name}.csv")
    t = [r["t"] for r in rows]
    fig = Figure(figsize=(7, 5))
    ax = fig.subplots(2, 1, sharex=True)
    ax[0].plot(t, [100 * r["probe_err_max"] for r in rows], label="probes, max")
    ax[0].plot(t, [100 * r["p_err_max"] for r in rows], label="particles, max")
    ax[0].plot(t, [100 * r["p_err_rms"] for r in rows], label="particles, RMS")
    ax[0].axhline(2, color="k", ls=":", label="2 % limit")
    ax[0].set_ylabel("|p/(ρg(d−y)) − 1| [%]")
    ax[0].legend()
    ax[1].plot(t, [r["eta_max_over_lambda"] for r in rows])
    ax[1].axhline(0.1, color="k", ls=":", label="λ/10 limit")
    ax[1].set_ylabel("max |η| / λ")
    ax[1].set_xlabel("t [s]")
    ax[1].legend()
    fig.suptitle(f"WCSPH still tank, d = {d} m, ny = {args.ny} ({sim.n_particles} particles)")
    save_png(fig, OUT / f"{name}.png", dpi=100)
    late = [r for r in rows if r["t"] >= 1.0]
    print(f"still tank d = {d} m, L = {L} m, ny = {args.ny}: {sim.n_particles} particles, "
          f"{sim.steps} steps, {wall:.1f} s wall")
    print(f"surface reading at t = 0 (method error on the lattice): {rows[0]['eta_max_over_lambda']:.4f} λ")
    print(f"interior pressure (0.2d-0.8d) after 1 s: 15 MLS probes max error "
          f"{100 * max(r['probe_err_max'] for r in late):.2f} % (limit 2 %); single particles max "
          f"{100 * max(r['p_err_max'] for r in late):.2f} %, RMS {100 * max(r['p_err_rms'] for r in late):.2f} %")
    print(f"surface drift over {args.time:g} s: max {max(r['eta_max_over_lambda'] for r in rows):.4f} λ "
          f"(limit 0.1 λ); final {rows[-1]['eta_max_over_lambda']:.4f} λ; max speed {max(r['vmax'] for r in late):.4f} m/s")


if __name__ == "__main__":
    main()
