"""Tuned paddle motions: a theory's stroke times a smooth correction that keeps the stroke's ends fixed.

A tuned drive is named by the theory, the method, the depth, the drive's ε
(``epsilon_drive``, which sets the stroke S = volume/d of the theory's wave at that
ε) and a handful of shape coefficients c_k. With ξ = (X₀ − X_s)/(X_e − X_s) ∈ [0, 1]
the fraction of the stroke the theory's paddle X₀(t) has covered at time t,

    X(t) − X_s = (X₀(t) − X_s) · [1 + (1 − ξ) Σ_k c_k P_k(2ξ − 1)]

(P_k Legendre polynomials, k = 0 … K−1): the correction factor is smooth, X = X_s
at ξ = 0 and X = X_e at ξ = 1 whatever the c_k, and since the theory's paddle is
at rest at both ends, so is the tuned one. Writing X = X_s + (X_e − X_s) F(ξ),
F(ξ) = ξ + ξ(1 − ξ) Σ c_k P_k(2ξ − 1), the velocity is F'(ξ) u₀ and the
acceleration F''(ξ) u₀²/(X_e − X_s) + F'(ξ) a₀ [m/s, m/s²]. The coefficients work
in ξ, not in time, so they act where the paddle moves (the middle fifth of the
stroke phase holds most of its travel). No coefficients: the theory's own drive.
"""

from __future__ import annotations

import numpy as np
from numpy.polynomial import legendre

from labwave.errors import ConfigError
from labwave.theory import get_theory
from labwave.wavemaker import build_programme
from labwave.wavemaker.trajectory import Trajectory, stroke_trajectory


def shape_factor(xi, coefficients):
    """F(ξ), F'(ξ), F''(ξ) of the module docstring for stroke fractions ``xi`` [-]."""
    xi = np.asarray(xi, dtype=float)
    c = np.asarray(coefficients, dtype=float)
    if c.size == 0:
        return xi, np.ones_like(xi), np.zeros_like(xi)
    s = 2.0 * xi - 1.0
    p = legendre.legval(s, c)
    dp = 2.0 * legendre.legval(s, legendre.legder(c))
    ddp = 4.0 * legendre.legval(s, legendre.legder(c, 2)) if c.size > 2 else np.zeros_like(xi)
    w, dw, ddw = xi * (1.0 - xi), 1.0 - 2.0 * xi, -2.0
    return xi + w * p, 1.0 + dw * p + w * dp, ddw * p + 2.0 * dw * dp + w * ddp


def shaped_trajectory(base: Trajectory, coefficients) -> Trajectory:
    """The trajectory ``base`` reshaped by ``coefficients`` (module docstring).

    Parameters
    ----------
    base : Trajectory
        A theory's stroke phase (:func:`labwave.wavemaker.trajectory.stroke_trajectory`).
    coefficients : sequence of float
        The c_k [-]; empty returns ``base`` itself.

    Returns
    -------
    Trajectory
        Same wave, method, clock, τ and stroke ends as ``base``.

    Raises
    ------
    ConfigError
        The shape would make the paddle go backwards during the stroke (F' ≤ 0).
    """
    c = np.asarray(coefficients, dtype=float)
    if c.size == 0 or not np.any(c):
        return base
    travel = base.x_end - base.x_start
    xi = (base.x - base.x_start) / travel
    f, df, ddf = shape_factor(xi, c)
    if np.min(df) <= 0.0:
        raise ConfigError(f"shape coefficients {c.tolist()} make the paddle reverse during the stroke "
                          f"(dX/dX₀ = {np.min(df):.3g} ≤ 0)")
    x = base.x_start + travel * f
    u = df * base.u
    a = ddf * base.u ** 2 / travel + df * base.a
    return Trajectory(wave=base.wave, method=base.method, stroke=base.stroke, tau=base.tau,
                      t=base.t, x=x, u=u, a=a)


def tuned_trajectory(theory: str, method: str, depth: float, epsilon_drive: float, coefficients=()) -> Trajectory:
    """The stroke phase of a tuned drive: ``theory`` by ``method`` at ``epsilon_drive`` [-], reshaped.

    Parameters
    ----------
    theory, method : str
        Registered theory and generation method.
    depth : float
        Still-water depth d [m].
    epsilon_drive : float
        The ε of the theory's wave whose stroke the drive makes [-].
    coefficients : sequence of float
        Shape coefficients c_k [-] (none: the theory's own trajectory).
    """
    if not 0.0 < epsilon_drive:
        raise ConfigError(f"drive ε = {epsilon_drive:g} must be positive")
    wave = get_theory(theory).from_epsilon(depth, epsilon_drive)
    return shaped_trajectory(stroke_trajectory(wave, method), coefficients)


def tuned_programme(flume, theory: str, method: str, depth: float, epsilon_drive: float, coefficients=()):
    """The full programme of a tuned drive on ``flume`` (not yet limit-checked)."""
    traj = tuned_trajectory(theory, method, depth, epsilon_drive, coefficients)
    return build_programme(flume, traj.wave, traj.method, trajectory=traj)


def format_coefficients(coefficients) -> str:
    """The drive-file form of the shape coefficients (comma-separated, full precision)."""
    return ",".join(f"{float(c):.10g}" for c in coefficients)


def parse_coefficients(text: str) -> tuple:
    """The shape coefficients from their drive-file form (empty text: none)."""
    text = (text or "").strip()
    if not text:
        return ()
    try:
        return tuple(float(v) for v in text.split(","))
    except ValueError:
        raise ConfigError(f"shape coefficients {text!r}: expected comma-separated numbers") from None
