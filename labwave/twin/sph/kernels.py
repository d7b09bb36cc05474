"""Scalar building blocks of the WCSPH scheme: the kernel and the equation of state.

Each function exists twice: a numba version used inside the pair loops and a
numpy version (suffix ``_np``) used by the tests and the plain-Python
reference path (:mod:`labwave.twin.sph.reference`).

Kernel
------
The seed (Francis et al. 2020, §5) uses "the fourth-order Wendland kernel
(Wendland 1995) with radius 2h" and h = 1.5 λ (λ the particle spacing). In two
dimensions the standard choice is the Wendland C2 function (positive definite
in ℝ² and ℝ³, a fourth-degree polynomial — hence "fourth order"):

    W(q) = α_D (1 − q/2)⁴ (2q + 1),  q = r/h ∈ [0, 2],  α_D = 7 / (4π h²),

whose gradient is ∇_a W_aj = F(r) r_aj with F = −5 α_D (1 − q/2)³ / h².
With the seed's h = 1.5 λ a particle in the bulk has about 28 neighbours; with labwave's
default h = 2 λ (``SPHOptions.h_factor``: why) about 50.

Equation of state
-----------------
Tait (seed eq. 22): p = (ρ₀ c_s² / γ) ((ρ/ρ₀)^γ − 1), γ = 7, and its inverse
ρ = ρ₀ (1 + γ p / (ρ₀ c_s²))^(1/γ) used for the wall particles (seed §5).
"""

from __future__ import annotations

import math

import numpy as np

from labwave.twin.sph._jit import ijit

GAMMA = 7.0
"""Tait exponent γ (seed eq. 22) [-]."""


def wendland_alpha(h: float) -> float:
    """2-D Wendland C2 normalisation α_D = 7/(4π h²) [1/m²]."""
    return 7.0 / (4.0 * math.pi * h * h)


@ijit
def w_value(r, h, alpha_d):
    """Wendland C2 W(r, h) [1/m²] (zero beyond r = 2h)."""
    q = r / h
    if q >= 2.0:
        return 0.0
    t = 1.0 - 0.5 * q
    t2 = t * t
    return alpha_d * t2 * t2 * (2.0 * q + 1.0)


@ijit
def w_grad_factor(r, h, alpha_d):
    """F(r) with ∇_a W_aj = F r_aj [1/m⁴] (F ≤ 0; zero beyond 2h)."""
    q = r / h
    if q >= 2.0:
        return 0.0
    t = 1.0 - 0.5 * q
    return -5.0 * alpha_d * t * t * t / (h * h)


@ijit
def w_grad_factor_inside(r, half_inv_h, fc):
    """F(r) of :func:`w_grad_factor` for r < 2h, from ``half_inv_h`` = 1/(2h) and ``fc`` = −5 α_D/h²
    computed once per loop (no division, no range test: the Verlet-list loops) [1/m⁴]."""
    t = 1.0 - r * half_inv_h
    return fc * t * t * t


@ijit
def tait_pressure(rho, rho0, b_coef):
    """Tait pressure p(ρ) [Pa] (seed eq. 22, γ = 7 by multiplications), b_coef = ρ₀ c_s²/γ [Pa]."""
    r = rho / rho0
    r2 = r * r
    return b_coef * (r2 * r2 * r2 * r - 1.0)


@ijit
def tait_density(p, rho0, b_coef):
    """Inverse of eq. 22: ρ(p) [kg/m³]; pressures below −b_coef are clamped."""
    s = 1.0 + p / b_coef
    if s < 1e-6:
        s = 1e-6
    return rho0 * s ** (1.0 / GAMMA)


# ---- numpy versions (tests and reference path) ---------------------------------
def w_value_np(r, h):
    """Wendland C2 W(r, h) [1/m²], numpy, any array shape."""
    q = np.asarray(r, dtype=float) / h
    t = np.clip(1.0 - 0.5 * q, 0.0, None)
    return wendland_alpha(h) * t ** 4 * (2.0 * q + 1.0)


def w_grad_factor_np(r, h):
    """F(r) with ∇_a W = F r_aj [1/m⁴], numpy."""
    q = np.asarray(r, dtype=float) / h
    t = np.clip(1.0 - 0.5 * q, 0.0, None)
    return -5.0 * wendland_alpha(h) * t ** 3 / (h * h)


def tait_pressure_np(rho, rho0, c_s):
    """Tait pressure (seed eq. 22) [Pa], numpy."""
    return rho0 * c_s ** 2 / GAMMA * ((np.asarray(rho, dtype=float) / rho0) ** GAMMA - 1.0)


def tait_density_np(p, rho0, c_s):
    """Inverse Tait equation [kg/m³], numpy."""
    b = rho0 * c_s ** 2 / GAMMA
    return rho0 * np.maximum(1.0 + np.asarray(p, dtype=float) / b, 1e-6) ** (1.0 / GAMMA)


def hydrostatic_density(depth_below_surface, rho0, c_s, g):
    """Density of a still column at the given depth below the surface [kg/m³] (eq. 22 inverted)."""
    return tait_density_np(rho0 * g * np.asarray(depth_below_surface, dtype=float), rho0, c_s)
