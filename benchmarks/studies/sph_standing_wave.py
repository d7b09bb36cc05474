"""The seed's standing-wave benchmark (§5, Figs. 7–9) on the WCSPH twin.

Tank L_s = 2 m, still depth d_s = 1 m (k = π 1/m, one wavelength across the
tank, antinode at the centre), A_s = 0.1 m (tests/data/reference/README.md).
Start: flat surface, hydrostatic pressure, the velocity of the linear
potential φ = (A g/ω) cosh(k y_b)/cosh(kd) cos(kx) cos(ωt) at t = 0 (y_b from
the bed), so that η = A sin(ωt) cos(kx) to first order and the centre reads
η_c = −A sin ωt. Second order (forced part; with kd = π the deep-water form,
tanh kd = 0.996): η₂ = (A²k/2) cos 2kx sin² ωt, so the centre swings between
−A + A²k/2 = −0.084 m and +0.116 m (the README's numbers).

Prints the period from the zero up-crossings against T = 2π/√(gk tanh kd)
(1.133917 s), the elevation extremes against second order, the RMS difference
from the second-order curve over the first two periods, and the decay per
period (fit of the successive crest heights). Writes
docs/validation/sph_standing_wave.{csv,png} (a suffix names options off their defaults).

Usage: ``python -m benchmarks.studies.sph_standing_wave [--ny 40] [--periods 10] [--alpha 0.02]``.
"""

from __future__ import annotations

import time

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from benchmarks._common import VALIDATION as OUT, add_sph_options, options_suffix, parser, save_png, write_csv
from labwave.constants import GRAVITY
from labwave.twin.sph import SPHOptions, Simulation
from labwave.twin.sph import integrate as itg
from labwave.twin.sph.geometry import tank_layout, wall_layers
from labwave.twin.sph.pairforces import FLUID


def second_order_centre(t, A, k, omega):
    """η at the centre (antinode, cos kx = −1, cos 2kx = 1) to second order [m]."""
    return -A * np.sin(omega * t) + 0.5 * A * A * k * np.sin(omega * t) ** 2


def main(argv=None):
    ap = parser(__doc__)
    ap.add_argument("--ny", type=int, default=40, help="particles over the depth (default 40)")
    ap.add_argument("--periods", type=float, default=10.0, help="simulated periods (default 10)")
    ap.add_argument("--alpha", type=float, default=SPHOptions.alpha, help="α of eq. 26")
    ap.add_argument("--p-floor", type=float, default=None, help="lowest fluid pressure in the pair loops [Pa]")
    add_sph_options(ap, "more SPH options")
    args = ap.parse_args(argv)
    extra = dict(args.opt)
    L, d, A, g = 2.0, 1.0, 0.1, GRAVITY
    k = 2 * np.pi / L
    omega = np.sqrt(g * k * np.tanh(k * d))
    T = 2 * np.pi / omega
    c_s = 10 * np.sqrt(g * d)
    options = SPHOptions(alpha=args.alpha, p_floor=args.p_floor, **extra)
    sim = Simulation(tank_layout(L, d, args.ny, wall_height=1.5 * d, c_s=c_s, layers=wall_layers(options.h_factor)),
                     options, c_s)
    fl = sim.kind == FLUID
    x, yb = sim.S[itg.X, fl], sim.S[itg.Y, fl]
    amp = A * g * k / omega / np.cosh(k * d)
    sim.S[itg.VX, fl] = -amp * np.cosh(k * yb) * np.sin(k * x)
    sim.S[itg.VY, fl] = amp * np.sinh(k * yb) * np.cos(k * x)
    ts = np.arange(0.0, args.periods * T + 1e-9, T / 80)
    eta = np.empty(ts.size)
    t0 = time.perf_counter()
    for i, t in enumerate(ts):
        sim.advance_to(t)
        eta[i] = sim.surface([L / 2])[0] - d
    wall = time.perf_counter() - t0
    # period: zero up-crossings of the (mean-removed) centre signal, linear interpolation
    s = eta - np.mean(eta)
    up = np.nonzero((s[:-1] < 0) & (s[1:] >= 0))[0]
    tc = ts[up] - s[up] * (ts[up + 1] - ts[up]) / (s[up + 1] - s[up])
    T_sph = float(np.mean(np.diff(tc))) if tc.size > 1 else float("nan")
    # crests (maxima) per period and decay
    crests, troughs = [], []
    for n in range(int(args.periods)):
        m = (ts >= n * T) & (ts < (n + 1) * T)
        crests.append(eta[m].max())
        troughs.append(eta[m].min())
    crests, troughs = np.array(crests), np.array(troughs)
    heights = crests - troughs
    decay = 1 - np.exp(np.polyfit(np.arange(heights.size), np.log(heights), 1)[0])
    ref = second_order_centre(ts, A, k, omega)
    m2 = ts <= 2 * T
    rms2 = float(np.sqrt(np.mean((eta[m2] - ref[m2]) ** 2)))
    suffix = ("" if args.alpha == SPHOptions.alpha else f"_alpha{args.alpha:g}") + (
        "" if args.p_floor is None else f"_pfloor{args.p_floor:g}") + options_suffix(extra)
    table = pd.DataFrame({"t_s": np.round(ts, 6), "eta_centre_sph_m": np.round(eta, 6),
                          "eta_centre_second_order_m": np.round(ref, 6)})
    write_csv(table, OUT / f"sph_standing_wave{suffix}.csv")
    fig = Figure(figsize=(8, 3.5))
    ax = fig.subplots()
    ax.plot(ts / T, eta / A, label=f"WCSPH ny = {args.ny}, α = {args.alpha:g}")
    ax.plot(ts / T, ref / A, "k--", lw=0.8, label="second order")
    ax.set_xlabel("t / T")
    ax.set_ylabel("η_centre / A")
    ax.legend(loc="upper right")
    ax.set_title(f"Standing wave L = {L} m, d = {d} m, A = {A} m: T_sph/T = {T_sph / T:.4f}, "
                 f"decay {100 * decay:.2f} %/period")
    fig.tight_layout()
    save_png(fig, OUT / f"sph_standing_wave{suffix}.png", dpi=100)
    print(f"standing wave L = {L} m, d = {d} m, A = {A} m, ny = {args.ny}, α = {args.alpha} {extra or ''} "
          f"(ν = α h c_s/8 = {sim.nu:.2e} m²/s, viscous decay exp(−2νk²T) = "
          f"{100 * (1 - np.exp(-2 * sim.nu * k * k * T)):.2f} %/period): {sim.n_particles} particles, "
          f"{sim.steps} steps, {wall:.1f} s wall")
    print(f"period: SPH {T_sph:.5f} s, linear theory {T:.5f} s, error {100 * (T_sph / T - 1):+.2f} % (limit 1 %)")
    print(f"first period: crest {crests[0]:+.4f} m, trough {troughs[0]:+.4f} m; second order "
          f"{A * A * k / 2 + A:+.4f} / {-A + A * A * k / 2:+.4f} m")
    print(f"RMS difference from second order over the first 2 periods: {rms2:.4f} m ({100 * rms2 / A:.1f} % of A)")
    print(f"decay of the crest-to-trough height: {100 * decay:.2f} % per period "
          f"(heights {', '.join(f'{h:.4f}' for h in heights[:3])} … {heights[-1]:.4f} m)")


if __name__ == "__main__":
    main()
