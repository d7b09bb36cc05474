"""Refinement study of the SGN twin, and the seed's scene beside the seed's SPH values.

    nice python -m benchmarks.studies.sgn_refinement            # ≈ 2–3 min on 2 cores

Writes (and prints), in docs/validation/:

* docs/validation/sgn_refinement.csv / .png — Rayleigh's solitary wave (an exact
  solution of SGN) started in a still tank, 80 d of travel, at 2…32 cells per
  depth: relative amplitude and celerity errors and max|η − η_exact|/A, with the
  fitted order;
* docs/validation/sgn_rayleigh_80d.png — the 80 d run: profile at start and end
  against the exact one, and the error;
* docs/validation/sgn_scene_refinement.csv / .png — the seed's scene (GM,
  Rayleigh, d = 0.3 m, ε = 0.3, gauges at 10 d…80 d of the bundled flume
  iitb_hr_wallingford) at 2…24 cells per depth, each against the finest, with
  the fit of the amplitude's error law ε_A = C (βΔx)^p. These runs are what
  ``python -m benchmarks.studies.convergence_laws --write`` stores as the SGN
  law in labwave/twin/data/convergence.json (this study does not write it);
* docs/validation/sgn_seed_scene.csv / .png — SGN's amplitude at 10 d and 80 d,
  celerity, δ, a′/A and A_R beside the seed's SPH values (Tables 1–2, §6.1).

Wall times are those of the machine that runs it (noisy on a shared one).
"""

from __future__ import annotations

import math
import time

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from benchmarks._common import SEED_DEPTH as DEPTH, SEED_EPSILON as EPS, VALIDATION as OUT, fit_law, machine, \
    parser, save_png, seed_scene, today, write_csv
from benchmarks.studies.convergence_laws import SGN_FIT_FINEST, sgn_law
from labwave.analysis.compare import compare_table, gauge_pulses, plot_compare
from labwave.analysis.pulse import tail_ratio
from labwave.theory.rayleigh import Rayleigh
from labwave.twin.fd import FixedWall
from labwave.twin.sgn import ORDER, SGNFlume, run_sgn
from labwave.twin.verification.soliton import rayleigh_soliton_test


def fit_order(n, err):
    """Order p of err = C n^-p (least squares in log-log) [-]."""
    return -fit_law(n, err)[1]


def _plain_ticks(axis, values):
    """Ticks at ``values``, written as plain numbers (no 2×10⁰ clutter)."""
    from matplotlib.ticker import FixedLocator, NullLocator
    axis.set_major_locator(FixedLocator(list(values)))
    axis.set_minor_locator(NullLocator())
    axis.set_major_formatter(lambda v, _pos: f"{v:g}")


def rayleigh_study():
    rows = []
    for n in (2, 3, 4, 6, 8, 12, 16, 24, 32):
        r = rayleigh_soliton_test(EPS, DEPTH, n)
        rows.append(dict(cells_per_depth=n, amplitude_error=r.amplitude_error,
                         celerity_error=r.celerity_error, profile_error=r.profile_error,
                         volume_error=r.volume_error, steps=r.steps, wall_s=r.wall_s))
        print(f"  Rayleigh ε={EPS}, {n:3d} cells/d: ΔA/A = {r.amplitude_error:+.3e}, "
              f"Δc/c = {r.celerity_error:+.3e}, max|Δη|/A = {r.profile_error:.3e}, "
              f"ΔV/V = {r.volume_error:+.1e}, {r.steps} steps, {r.wall_s:.2f} s")
    df = pd.DataFrame(rows)
    write_csv(df, OUT / "sgn_refinement.csv", float_format="%.6e")
    sel = df.cells_per_depth >= 4
    orders = {k: fit_order(df.cells_per_depth[sel], df[k].abs()[sel])
              for k in ("amplitude_error", "celerity_error", "profile_error")}
    print("  fitted orders (4…32 cells/d): " + ", ".join(f"{k} {v:.2f}" for k, v in orders.items()))
    for eps in (0.1, 0.6):
        r = rayleigh_soliton_test(eps, DEPTH, 8)
        print(f"  Rayleigh ε={eps}, 8 cells/d: ΔA/A = {r.amplitude_error:+.2e}, Δc/c = {r.celerity_error:+.2e}")

    fig = Figure(figsize=(6.4, 4.4))
    ax = fig.subplots()
    n = df.cells_per_depth.to_numpy(float)
    for key, lab, mk in (("amplitude_error", "|ΔA|/A", "o"), ("celerity_error", "|Δc|/c", "s"),
                         ("profile_error", "max|η − η_exact|/A", "^")):
        ax.loglog(n, df[key].abs(), mk + "-", label=f"{lab} (order {orders[key]:.2f})")
    ref = df.profile_error.iloc[2] * (n / n[2]) ** (-ORDER)
    ax.loglog(n, ref, "k:", label=f"slope −{ORDER}")
    ax.axhline(1e-3, color="r", lw=0.8, ls="--")
    ax.text(n[0], 1.15e-3, "0.1 %", color="r", fontsize=8)
    _plain_ticks(ax.xaxis, n)
    ax.set_xlabel("cells per depth d/Δx")
    ax.set_ylabel("error after 80 d")
    ax.set_title(f"SGN: Rayleigh solitary wave, ε = {EPS}, over 80 d", fontsize=10)
    ax.legend(fontsize=8)
    save_png(fig, OUT / "sgn_refinement.png")
    return df, orders


def rayleigh_80d_figure():
    wave = Rayleigh.from_epsilon(DEPTH, EPS)
    c = wave.celerity
    fig = Figure(figsize=(9, 5.2))
    ax, ax2 = fig.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": [2, 1]})
    for n, colour in ((4, "tab:orange"), (8, "tab:blue")):
        x0, length = 20 * DEPTH, 120 * DEPTH
        f = SGNFlume(length, DEPTH, int(120 * n), FixedWall(0.0))
        x = f.nodes()
        e0 = wave.eta(-(x - x0))
        f.set_state(e0, c * e0 / (DEPTH + e0))
        t_end = 80 * DEPTH / c
        steps = int(math.ceil(t_end / (0.5 * (length / (120 * n)) / (c * 1.25))))
        f.run(t_end, t_end / steps, every=steps)
        exact = wave.eta(c * t_end - (x - x0))
        if n == 8:
            ax.plot(x / DEPTH, e0 / DEPTH, color="0.5", lw=1, label="start (exact)")
            ax.plot(x / DEPTH, exact / DEPTH, "k--", lw=1.2, label="exact after 80 d")
        ax.plot(x / DEPTH, f.eta / DEPTH, color=colour, lw=1, label=f"SGN {n} cells/d after 80 d")
        ax2.plot(x / DEPTH, (f.eta - exact) / wave.amplitude, color=colour, lw=1, label=f"{n} cells/d")
    ax.set_ylabel("η / d")
    ax.legend(fontsize=8)
    ax.set_title("SGN: Rayleigh solitary wave (ε = 0.3, d = 0.3 m) over 80 d", fontsize=10)
    ax2.set_ylabel("(η − η_exact)/A")
    ax2.set_xlabel("x / d")
    ax2.legend(fontsize=8)
    save_png(fig, OUT / "sgn_rayleigh_80d.png")


def scene_study():
    scene = seed_scene()
    rows, runs = [], {}
    for n in (2, 3, 4, 6, 8, 12, 16, 24):
        ds = run_sgn(scene, resolution=n, progress=False)
        runs[n] = ds
        pulses = gauge_pulses(ds)
        tab = compare_table([ds]).iloc[0]
        row = dict(cells_per_depth=n, beta_dx=scene.wave.decay * DEPTH / n, cells=ds.attrs["cells"],
                   steps=ds.attrs["steps"], wall_s=ds.attrs["wall_s"],
                   celerity=tab.celerity_m_s, trailing_ratio=tab.trailing_ratio)
        for (p, _), name in zip(pulses, ds.gauge.values):
            row[f"A_{name}"] = p.amplitude
            row[f"t_{name}"] = p.arrival
        rows.append(row)
        print(f"  seed scene {n:3d} cells/d: {ds.attrs['cells']} cells, {ds.attrs['steps']} steps, "
              f"{ds.attrs['wall_s']:.2f} s; A(80d)/A = {pulses[-1][0].amplitude / (EPS * DEPTH):.6f}, "
              f"c = {tab.celerity_m_s:.5f} m/s")
    df = pd.DataFrame(rows)
    last = f"A_{scene.gauge_names[-1]}"
    best = df.iloc[-1]
    df["amplitude_error"] = (df[last] - best[last]).abs() / best[last]
    df["celerity_error"] = (df.celerity - best.celerity).abs() / best.celerity
    df["date"], df["machine"] = today(), machine()
    write_csv(df, OUT / "sgn_scene_refinement.csv", float_format="%.8e")
    beta_d = scene.wave.decay * DEPTH
    law = sgn_law(df, beta_d)
    c_beta, p, pc = law["C"], law["p"], law["celerity_order"]
    print(f"  amplitude at the last gauge (fit over 2 … {SGN_FIT_FINEST} cells/d): error ≈ {c_beta:.3g} "
          f"(βΔx)^{p:.2f}; celerity order {pc:.2f} (stored by python -m benchmarks.studies.convergence_laws --write)")

    fig = Figure(figsize=(6.4, 4.4))
    ax = fig.subplots()
    sub = df.iloc[:-1]
    ax.loglog(sub.beta_dx, sub.amplitude_error, "o-", label=f"A at 80 d (fit: {c_beta:.3g}(βΔx)^{p:.2f})")
    ax.loglog(sub.beta_dx, sub.celerity_error, "s-", label=f"celerity 10 d → 80 d (order {pc:.2f})")
    bb = np.array(sub.beta_dx)
    ax.loglog(bb, c_beta * bb**p, "k:", lw=1)
    ax.set_xlabel("β Δx (grid spacing over the wave's decay length)")
    ax.set_ylabel("relative error against 24 cells/d")
    top = ax.secondary_xaxis("top", functions=(lambda b: beta_d / np.maximum(b, 1e-9),
                                               lambda n: beta_d / np.maximum(n, 1e-9)))
    top.set_xlabel("cells per depth")
    _plain_ticks(top.xaxis, sub.cells_per_depth.to_numpy(float))
    _plain_ticks(ax.xaxis, [0.05, 0.1, 0.2, 0.4])
    ax.set_title("SGN on the seed's scene (Rayleigh GM, ε = 0.3)", fontsize=10)
    ax.legend(fontsize=8)
    save_png(fig, OUT / "sgn_scene_refinement.png")
    return scene, runs, df


def seed_table(scene, ds):
    tab = compare_table([ds]).iloc[0]
    print(f"  SGN trailing wave at 80 d: a'/A (labwave.analysis) = {tab.trailing_ratio:.3g} "
          f"(NaN: none above its 0.2 % detection level); max |η| behind the pulse = "
          f"{tail_ratio(ds.time.values, ds.eta.values[-1], scene.wave):.2e} A")
    a_target = EPS * DEPTH
    # seed values: Table 1 (a'/A, SPH, R GM ε=0.3), Table 2 (δ %, SPH), §6.1 (SPH amplitude at 80 d
    # "only 4 % lower" than the target); the peer DualSPHysics run of tests/data/reference/README.md
    rows = [
        dict(source="labwave SGN (16 cells/d)", A_10d_over_target=tab.A_first_m / a_target,
             A_80d_over_target=tab.A_last_m / a_target, celerity_m_s=tab.celerity_m_s,
             delta_percent=tab.delta_percent, trailing_ratio=tab.trailing_ratio,
             A_R_percent=tab.A_R_percent, wall_s=ds.attrs["wall_s"]),
        dict(source="seed SPH (Francis et al. 2020)", A_10d_over_target=math.nan,
             A_80d_over_target=0.96, celerity_m_s=math.nan, delta_percent=0.15, trailing_ratio=0.0243,
             A_R_percent=math.nan, wall_s=math.nan),
        dict(source="seed experiment", A_10d_over_target=math.nan, A_80d_over_target=math.nan,
             celerity_m_s=math.nan, delta_percent=1.39, trailing_ratio=0.0863, A_R_percent=math.nan,
             wall_s=math.nan),
        dict(source="peer DualSPHysics dp = d/16", A_10d_over_target=0.0834 / a_target,
             A_80d_over_target=math.nan, celerity_m_s=1.893, delta_percent=math.nan,
             trailing_ratio=math.nan, A_R_percent=math.nan, wall_s=213.0),
        dict(source="peer DualSPHysics dp = d/32", A_10d_over_target=0.0923 / a_target,
             A_80d_over_target=math.nan, celerity_m_s=1.911, delta_percent=math.nan,
             trailing_ratio=math.nan, A_R_percent=math.nan, wall_s=1709.0),
    ]
    out = pd.DataFrame(rows)
    write_csv(out, OUT / "sgn_seed_scene.csv", float_format="%.5g")
    with pd.option_context("display.width", 200, "display.max_columns", 20):
        print(out.to_string(index=False, float_format=lambda v: f"{v:.4g}"))
    save_png(plot_compare([ds], theory="rayleigh"), OUT / "sgn_seed_scene.png")


def main(argv=None):
    parser(__doc__).parse_args(argv)
    t0 = time.perf_counter()
    print("1. Rayleigh solitary wave over 80 d (exact solution):")
    rayleigh_study()
    rayleigh_80d_figure()
    print("2. the seed's scene (GM, Rayleigh, d = 0.3 m, ε = 0.3):")
    scene, runs, _ = scene_study()
    print("3. SGN beside the seed's SPH values:")
    seed_table(scene, runs[16])
    print(f"done in {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
