"""Plain-numpy reference of the pair loops (all pairs, O(N²)): the tests compare the numba kernels with it.

It implements the same equations as :mod:`labwave.twin.sph.forces`, written
independently with dense pair matrices, for a few hundred particles.
"""

from __future__ import annotations

import numpy as np

from labwave.twin.sph.forces import FLUID, PISTON
from labwave.twin.sph.kernels import tait_density_np, w_grad_factor_np, w_value_np


def _pairs(x, y, h):
    dx = x[:, None] - x[None, :]          # r_a − r_j, rows a, columns j
    dy = y[:, None] - y[None, :]
    r = np.hypot(dx, dy)
    inside = (r < 2.0 * h) & ~np.eye(x.size, dtype=bool)
    return dx, dy, r, inside


def wall_and_gradient_np(x, y, ux, uy, rh, p, mass, kind, phys, piston_u, piston_a):
    """(ux, uy, rh, p, gradx, grady) after the wall interpolation (eqs. 29–30) and the gradient."""
    ux, uy, rh, p = (np.array(a, dtype=float) for a in (ux, uy, rh, p))
    h = phys.h
    dx, dy, r, inside = _pairs(x, y, h)
    fluid = kind == FLUID
    W = np.where(inside & fluid[None, :], w_value_np(r, h), 0.0)
    wall = ~fluid
    sw = W.sum(axis=1)
    vbx = np.where(kind == PISTON, piston_u, 0.0)
    abx = np.where(kind == PISTON, piston_a, 0.0)
    hyd = ((phys.gx - abx)[:, None] * dx + phys.gy * dy) * rh[None, :]
    with np.errstate(invalid="ignore", divide="ignore"):
        pb = (W @ p + phys.wall_hydrostatic * (W * hyd).sum(axis=1)) / sw
        wx = 2.0 * vbx - (W @ ux) / sw
        wy = -(W @ uy) / sw
        if phys.wall_slip:
            bed = y < 0.0                                   # bed: normal y; walls, piston: normal x
            wx = np.where(bed, (W @ ux) / sw, wx)
            wy = np.where(bed, wy, (W @ uy) / sw)
    has = sw > 0
    pb = np.where(has, np.maximum(pb, 0.0), 0.0)
    p_new = np.where(wall, pb, p)
    rh_new = np.where(wall, np.where(has, tait_density_np(pb, phys.rho0, phys.c_s), phys.rho0), rh)
    ux_new = np.where(wall, np.where(has, wx, vbx), ux)
    uy_new = np.where(wall, np.where(has, wy, 0.0), uy)
    gradx = np.zeros_like(x)
    grady = np.zeros_like(x)
    if phys.c1 != 0.0:
        F = np.where(inside & fluid[None, :], w_grad_factor_np(r, h), 0.0)
        V = mass / rh
        gWx, gWy = F * dx, F * dy                      # ∇_a W_aj
        rjx, rjy = -dx, -dy                            # r_j − r_a
        m11 = (rjx * gWx * V).sum(1)
        m12 = (rjx * gWy * V).sum(1)
        m21 = (rjy * gWx * V).sum(1)
        m22 = (rjy * gWy * V).sum(1)
        drho = rh[None, :] - rh[:, None]
        bx = (drho * gWx * V).sum(1)
        by = (drho * gWy * V).sum(1)
        for a in np.nonzero(fluid)[0]:
            M = np.array([[m11[a], m12[a]], [m21[a], m22[a]]])
            if np.linalg.det(M) > 0.25:
                # Σ (ρ_j − ρ_a) ∇W V = Mᵀ ∇ρ for a linear field
                gradx[a], grady[a] = np.linalg.solve(M.T, [bx[a], by[a]])
    return ux_new, uy_new, rh_new, p_new, gradx, grady


def fluid_derivatives_np(x, y, ux, uy, rh, p, mass, kind, phys, gradx, grady, piston_u=0.0):
    """(ax, ay, drho) of eqs. 23–27 for the fluid particles (zero elsewhere); ``piston_u`` [m/s]
    is the own velocity of the piston's particles (continuity, with ``phys.wall_own_velocity``)."""
    h = phys.h
    dx, dy, r, inside = _pairs(x, y, h)
    fluid = kind == FLUID
    F = np.where(inside & fluid[:, None], w_grad_factor_np(r, h), 0.0)
    gWx, gWy = F * dx, F * dy
    V = (mass / rh)[None, :]
    vx = ux[:, None] - ux[None, :]
    vy = uy[:, None] - uy[None, :]
    if phys.wall_own_velocity:
        # against a wall particle the continuity sees the wall's own velocity (0 or the piston's)
        own_x = np.where(kind == FLUID, ux, np.where(kind == PISTON, piston_u, 0.0))
        own_y = np.where(kind == FLUID, uy, 0.0)
        cvx = ux[:, None] - own_x[None, :]
        cvy = uy[:, None] - own_y[None, :]
    else:
        cvx, cvy = vx, vy
    div = rh * (V * (cvx * gWx + cvy * gWy)).sum(1)
    # ψ_ja with r_ja = r_j − r_a = −(dx, dy)
    psi = (rh[None, :] - rh[:, None]) - 0.5 * phys.c1 * (
        (gradx[None, :] + gradx[:, None]) * (-dx) + (grady[None, :] + grady[:, None]) * (-dy))
    with np.errstate(invalid="ignore", divide="ignore"):
        rdotg = np.where(inside, (-dx * gWx - dy * gWy) / r ** 2, 0.0)
    dif = phys.zeta * (np.where(fluid[None, :], psi, 0.0) * rdotg * V).sum(1)
    rbar = 0.5 * (rh[:, None] + rh[None, :])
    vr = vx * dx + vy * dy
    Pi = -phys.alpha * phys.c_s / rbar * vr / np.sqrt(r ** 2 + phys.eta2)
    pa = np.where(fluid[None, :], p[:, None], np.maximum(p[:, None], 0.0))   # walls only push
    coef = mass[None, :] * (pa / rh[:, None] ** 2 + p[None, :] / rh[None, :] ** 2 + Pi)
    ax = -(coef * gWx).sum(1) + phys.gx
    ay = -(coef * gWy).sum(1) + phys.gy
    drho = div + dif
    return (np.where(fluid, ax, 0.0), np.where(fluid, ay, 0.0), np.where(fluid, drho, 0.0))
