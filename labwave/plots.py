"""matplotlib figures. Each function builds its own Figure (no pyplot state is kept) and returns it;
``save_figure`` writes it atomically."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from labwave._io import atomic_write
from labwave.errors import ConfigError


def save_figure(fig: Figure, path, *, dpi: int = 130, force: bool = True) -> Path:
    """Save ``fig`` to ``path`` atomically; the format follows the suffix (PNG when there is none).

    Raises
    ------
    ConfigError
        An unknown image format, or a path that cannot be written.
    """
    path = Path(path)
    fmt = path.suffix[1:].lower() or "png"
    supported = fig.canvas.get_supported_filetypes()
    if fmt not in supported:
        raise ConfigError(f"{path}: cannot draw a {fmt!r} image; use one of {', '.join(sorted(supported))}")
    return atomic_write(path, lambda tmp: fig.savefig(tmp, format=fmt, dpi=dpi, bbox_inches="tight"),
                        force=force)


# ---- drive job ------------------------------------------------------------
_PHASE_COLOURS = {"ramp": "#8da0cb", "hold": "#cccccc", "stroke": "#fc8d62", "retract": "#66c2a5"}


def plot_programme(programme) -> Figure:
    """The whole programme (position against time, phases shaded) and, beside it, the stroke
    phase with position and velocity (as the seed's Fig. 1)."""
    fig = Figure(figsize=(11, 4.2))
    ax_all, ax_st = fig.subplots(1, 2, gridspec_kw={"width_ratios": [1.6, 1]})
    t, x, ph = programme.t, programme.x, programme.phase
    edges = np.flatnonzero(ph[1:] != ph[:-1]) + 1
    starts, ends = np.r_[0, edges], np.r_[edges, len(t) - 1]
    for a, b in zip(starts, ends):
        ax_all.axvspan(t[a], t[b], color=_PHASE_COLOURS.get(ph[a], "#eeeeee"), alpha=0.35, lw=0)
        if t[b] - t[a] > 0.06 * t[-1]:  # label the phases wide enough to read
            ax_all.text(0.5 * (t[a] + t[b]), 0.98, ph[a], transform=ax_all.get_xaxis_transform(),
                        ha="center", va="top", fontsize=8)
    flume = programme.flume
    ax_all.plot(t, x * 1e3, color="k", lw=1.2)
    for sign in (-1, 1):
        ax_all.axhline(sign * flume.half_stroke * 1e3, color="r", ls="--", lw=0.8)
    ax_all.set_xlabel("programme time t [s]")
    ax_all.set_ylabel("paddle position from mid-stroke [mm]")
    w = programme.wave
    ax_all.set_title(f"{flume.name}: {w.label} {programme.method.upper()}, d = {w.depth:g} m, "
                     f"ε = {w.epsilon:g} (stroke limit dashed)", fontsize=9)
    sel = ph == "stroke"
    ts = t[sel] - programme.trigger_time
    ax_st.plot(ts, x[sel] * 1e3, color="k", label="position")
    ax_st.set_xlabel("time from trigger [s]")
    ax_st.set_ylabel("position [mm]")
    ax_v = ax_st.twinx()
    ax_v.plot(ts, programme.velocity[sel], color="tab:red", label="velocity")
    ax_v.set_ylabel("velocity [m/s]", color="tab:red")
    ax_v.axhline(flume.max_velocity, color="tab:red", ls=":", lw=0.8)
    s = programme.trajectory
    ax_st.set_title(f"stroke S = {s.stroke * 1e3:.1f} mm, τ = {s.tau:.2f} s, "
                    f"peak {np.abs(programme.velocity).max():.3f} m/s", fontsize=9)
    fig.tight_layout()
    return fig


def plot_envelope(envelope) -> Figure:
    """Largest feasible ε against depth, one line per theory and method."""
    fig = Figure(figsize=(6.5, 4.2))
    ax = fig.subplots()
    styles = {"gm": "-", "mmtm": "--"}
    for i, theory in enumerate(envelope["theory"].values):
        for method in envelope["method"].values:
            ax.plot(envelope["depth"], envelope.sel({"theory": theory, "method": method}), styles.get(method, ":"),
                    color=f"C{i}", label=f"{theory} {method.upper()}")
    ax.set_xlabel("still-water depth d [m]")
    ax.set_ylabel("largest feasible ε = A/d")
    ax.set_title(f"feasibility envelope on {envelope.attrs.get('flume', '')}", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    return fig


def _dimensionless_stroke(trajectory):
    w = trajectory.wave
    scale = np.sqrt(w.g / w.depth)
    tc = trajectory.t - trajectory.crest_time
    return tc * scale, trajectory.x / w.depth, trajectory.u / np.sqrt(w.g * w.depth)


def plot_fig1_methods(depth: float = 0.3, epsilon: float = 0.3, theory: str = "rayleigh") -> Figure:
    """Seed Fig. 1: GM and MMTM paddle trajectory and velocity for one wave."""
    from labwave.theory import get_theory
    from labwave.wavemaker import stroke_trajectory

    wave = get_theory(theory).from_epsilon(depth, epsilon)
    fig = Figure(figsize=(10, 3.8))
    ax_x, ax_u = fig.subplots(1, 2)
    for method, style in (("gm", "-"), ("mmtm", "--")):
        tr = stroke_trajectory(wave, method)
        t, x, u = _dimensionless_stroke(tr)
        ax_x.plot(t, x, style, color="k" if method == "gm" else "tab:red", label=method.upper())
        ax_u.plot(t, u, style, color="k" if method == "gm" else "tab:red",
                  label=f"{method.upper()} (peak {tr.peak_velocity:.3f} m/s)")
    ax_x.set(xlabel="t √(g/d) (0 at the crest phase)", ylabel="X/d", title=f"(a) trajectory, {wave.label} ε = {epsilon:g}")
    ax_u.set(xlabel="t √(g/d)", ylabel="(dX/dt)/√(gd)", title="(b) velocity")
    for ax in (ax_x, ax_u):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def plot_fig2_strokes(epsilons=None, depth: float = 0.3) -> Figure:
    """Seed Fig. 2: theoretical stroke S/d against ε for every registered theory."""
    from labwave.theory import THEORIES

    epsilons = np.linspace(0.05, 0.65, 25) if epsilons is None else np.asarray(epsilons)
    fig = Figure(figsize=(5.5, 4))
    ax = fig.subplots()
    for i, (name, cls) in enumerate(THEORIES.items()):
        s = [cls.from_epsilon(depth, e).volume / depth**2 for e in epsilons]
        ax.plot(epsilons, s, color=f"C{i}", label=cls.label or name)
    ax.set(xlabel="ε = A/d", ylabel="S/d", title="paddle stroke (GM: S = volume/d)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def plot_fig3_velocities(depth: float = 0.3, epsilon: float = 0.3) -> Figure:
    """Seed Fig. 3: dimensionless GM paddle velocity of every registered theory at one ε."""
    from labwave.theory import THEORIES
    from labwave.wavemaker import stroke_trajectory

    fig = Figure(figsize=(5.5, 4))
    ax = fig.subplots()
    for i, (name, cls) in enumerate(THEORIES.items()):
        t, _, u = _dimensionless_stroke(stroke_trajectory(cls.from_epsilon(depth, epsilon), "gm"))
        ax.plot(t, u, color=f"C{i}", label=cls.label or name)
    ax.set(xlabel="t √(g/d) (0 at the crest phase)", ylabel="(dX/dt)/√(gd)",
           title=f"GM paddle velocity, ε = {epsilon:g}")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def plot_fig4_celerities(epsilons=None, reference=None, depth: float = 0.3) -> Figure:
    """Seed Fig. 4: c/√(gd) against ε for every registered theory, with exact reference points.

    Parameters
    ----------
    reference : tuple of arrays (epsilon, froude), optional
        Independent exact-solution points to mark (e.g. labwave/theory/data/exact_solitary_wave.csv).
    """
    from labwave.theory import THEORIES

    epsilons = np.linspace(0.02, 0.8, 40) if epsilons is None else np.asarray(epsilons)
    fig = Figure(figsize=(5.5, 4))
    ax = fig.subplots()
    for i, (name, cls) in enumerate(THEORIES.items()):
        f = [cls.from_epsilon(depth, e).froude for e in epsilons]
        style = dict(color="k", lw=2.2) if name == "exact" else dict(color=f"C{i}")
        if name == "boussinesq":  # same celerity as Rayleigh: draw it dashed on top
            style.update(ls="--", zorder=3)
        ax.plot(epsilons, f, label=cls.label or name, **style)
    if reference is not None:
        ax.plot(reference[0], reference[1], "o", mfc="none", color="k", label="exact (reference table)")
    ax.set(xlabel="ε = A/d", ylabel="c/√(gd)", title="phase speed")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


# ---- ingest and analysis: profiles at the gauges (seed Figs. 12-14) ---------
def plot_profiles(ds, *, theory=None, run=0, result=None) -> Figure:
    """Measured η/d at each gauge against the target theory's profile (as the seed's Figs. 12–14).

    One panel per gauge, time from the measured crest; the theory's profile at
    the target ε (or, when the dataset has none, at the gauge's measured
    amplitude) is dashed, the target ε a dotted line, and the trailing wave
    found by the analysis is marked.

    Parameters
    ----------
    ds : xarray.Dataset
        A GaugeDataset.
    theory : str, optional
        Theory to draw (default: the dataset's ``theory`` attribute, else Rayleigh).
    run : int
        Which run of a stacked dataset.
    result : labwave.analysis.AnalysisResult, optional
        The analysis of ``ds`` (computed when omitted).
    """
    import math

    from labwave.analysis import analyse
    from labwave.analysis.measures import masked_eta
    from labwave.analysis.profile import theory_at_gauge
    from labwave.gauges.stacking import run_attribute, select_run

    theory = theory or str(ds.attrs.get("theory", "")) or "rayleigh"
    result = result if result is not None else analyse(ds, theory=theory)
    depth = float(run_attribute(ds, "depth"))
    eps_t = float(run_attribute(ds, "epsilon", default=np.nan))
    eta = masked_eta(select_run(ds, run))
    run_name = result.runs[run]["run"]
    rows = result.gauges[result.gauges["run"] == run_name]
    n = len(rows)
    fig = Figure(figsize=(7.5, 1.9 * n + 0.8))
    axes = np.atleast_1d(fig.subplots(n, 1, sharex=True))
    t = ds["time"].values
    for ax, (_, row), g in zip(axes, rows.iterrows(), range(n)):
        y = eta.isel(gauge=g).values
        if not math.isfinite(row["amplitude_m"]):
            ax.text(0.5, 0.5, f"{row['gauge']}: no pulse (dead or empty channel)", transform=ax.transAxes,
                    ha="center")
            continue
        tc, w = row["arrival_s"], row["fwhm_s"]
        sel = (t > tc - 3 * w) & (t < tc + 9 * w)
        ax.plot(t[sel] - tc, y[sel] / depth, color="k", lw=1.0, label="measured")
        a_th = eps_t * depth if math.isfinite(eps_t) else row["amplitude_m"]
        model = theory_at_gauge(theory, depth, a_th, tc, t[sel])
        ax.plot(t[sel] - tc, model / depth, color="tab:red", ls="--", lw=1.2,
                label=f"{theory} at ε = {a_th / depth:.3g}")
        if math.isfinite(eps_t):
            ax.axhline(eps_t, color="tab:blue", ls=":", lw=1.0, label="target ε")
        ax.axhline(0.0, color="0.6", lw=0.6)
        if math.isfinite(row["trailing_time_s"]):
            ax.plot(row["trailing_time_s"] - tc, row["trailing_elevation_m"] / depth, "o", color="tab:green",
                    ms=5, label=f"trailing a'/A = {row['trailing_ratio']:.3f}")
        ax.set_ylabel("η/d")
        ax.set_title(f"{row['gauge']}, x = {row['x_over_d']:.0f}d: A/d = {row['epsilon_measured']:.4f}, "
                     f"A_R = {row['stability_pct']:+.2f} %", fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper right")
    axes[-1].set_xlabel("time from the crest [s]")
    src = ds.attrs.get("source", "")
    fig.suptitle(f"{src} run {run_name}: profiles at the gauges, d = {depth:g} m", fontsize=10)
    fig.tight_layout()
    return fig


# ---- tuning ---------------------------------------------------------------
def plot_optimisation(result) -> Figure:
    """An optimised drive against the theory drives (:func:`labwave.tuning.optimise.optimise_drive`).

    Left: the stroke phase, X/S against time, of the optimised drive and of each theory/method
    drive at the target ε. Middle: the 80 d record of the optimised drive, the best theory
    drive and R GM (time from the crest) against the exact solitary wave of the target
    amplitude. Right: the same records magnified about still water (the trailing waves).
    """
    from labwave.theory import get_theory
    from labwave.tuning.shape import tuned_trajectory

    fig = Figure(figsize=(14, 4.2))
    ax_tr, ax_pr, ax_tail = fig.subplots(1, 3)
    depth, amp = result.depth, result.target_amplitude
    opt = result.optimised
    for c in result.theories:
        tr = tuned_trajectory(c.theory, c.method, depth, c.epsilon_drive, c.coefficients)
        ax_tr.plot(tr.t - tr.crest_time, (tr.x - tr.x_start) / (tr.x_end - tr.x_start), lw=0.9,
                   ls="-" if c.method == "gm" else "--", label=c.label)
    tr = tuned_trajectory(opt.theory, opt.method, depth, opt.epsilon_drive, opt.coefficients)
    ax_tr.plot(tr.t - tr.crest_time, (tr.x - tr.x_start) / (tr.x_end - tr.x_start), color="k", lw=1.8,
               label="optimised")
    ax_tr.set_xlim(-2.5, 2.5)
    ax_tr.set_xlabel("time from the peak paddle speed [s]")
    ax_tr.set_ylabel("(X − X_start)/stroke")
    ax_tr.legend(fontsize=7, ncol=2)
    exact = get_theory("exact").from_epsilon(depth, amp / depth)
    best = result.best_theory
    shown = [(opt, "k", 1.6), (best, "tab:blue", 1.0)]
    rgm = next((c for c in result.theories if c.label == "R GM"), None)
    if rgm is not None and rgm is not best:
        shown.append((rgm, "tab:red", 1.0))
    for ax in (ax_pr, ax_tail):
        for c, colour, lw in shown:
            i = int(np.nanargmax(c.eta_80d))
            t = c.time - c.time[i]
            ax.plot(t, c.eta_80d / amp, color=colour, lw=lw,
                    label=f"{c.label}: tail {c.tail_ratio:.1e}, A(10d) {c.amplitude_error:+.2%}")
        t = np.linspace(-4, 12, 2000)
        ax.plot(t, exact.eta(exact.celerity * t) / amp, color="0.5", ls=":", lw=1.4, label="exact wave")
        ax.axhline(0.0, color="0.7", lw=0.6)
        ax.set_xlabel("time from the crest at 80 d [s]")
        ax.grid(alpha=0.3)
    ax_pr.set_xlim(-3, 3)
    ax_pr.set_ylabel("η/A_target")
    ax_pr.legend(fontsize=7)
    lim = 3.0 * max(best.tail_ratio, opt.tail_ratio, 1e-4)
    ax_tail.set_ylim(-lim, lim)
    ax_tail.set_xlim(0, float(np.max(opt.time - opt.time[int(np.nanargmax(opt.eta_80d))])))
    ax_tail.set_title("behind the crest, magnified", fontsize=9)
    fig.suptitle(f"optimised drive: {opt.theory} {opt.method.upper()} shape, d = {depth:g} m, "
                 f"ε = {amp / depth:g}, potential twin at {opt.resolution:g} points per depth", fontsize=10)
    fig.tight_layout()
    return fig
