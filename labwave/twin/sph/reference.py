"""Plain-numpy reference of the pair loops (all pairs, O(N²)) and of a time step: the tests compare the
numba kernels with it.

It implements the same equations as :mod:`labwave.twin.sph.pairforces`, written
independently with dense pair matrices, for a few hundred particles.
"""

from __future__ import annotations

import numpy as np

from labwave.twin.sph.kernels import tait_density_np, tait_pressure_np, w_grad_factor_np, w_value_np
from labwave.twin.sph.pairforces import FLUID, PISTON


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


def step_np(S, kind, phys, dt, piston_half, piston_end, gradient=None):
    """One time step of :mod:`labwave.twin.sph.integrate` (its steps 1 and 3–6) on a copy of ``S``.

    Parameters
    ----------
    S : float64[NVAR, N]
        Particle state (rows of :mod:`~labwave.twin.sph.integrate`); not changed.
    kind : int8[N]
    phys : Physics
    dt : float
        Time step [s].
    piston_half : tuple of float
        Piston position [m], velocity [m/s] and acceleration [m/s²] at the half step.
    piston_end : tuple of float
        Piston position [m] and velocity [m/s] at the end of the step.
    gradient : tuple of float64[N], optional
        The density gradient used by eq. 24 [kg/m⁴] (the lagged one: rows GX, GY); None: this
        step's own.

    Returns
    -------
    float64[NVAR, N]
        The state after the step; rows GX, GY hold this step's gradient (the next step's lagged one;
        zero for C1 = 0, where eq. 24 does not use it).
    """
    from labwave.twin.sph.integrate import AX, AY, DRHO, GX, GY, MASS, RHO, VX, VY, XREF, X, Y

    S = np.array(S, dtype=float)
    fluid, piston = kind == FLUID, kind == PISTON
    half = 0.5 * dt
    xh, uh, ah = piston_half
    xe, ue = piston_end
    # 1. drift; the piston placed
    S[X] = np.where(fluid, S[X] + half * S[VX], np.where(piston, S[XREF] + xh, S[X]))
    S[Y] = np.where(fluid, S[Y] + half * S[VY], S[Y])
    # 3. predictor (the wall entries are the wall pass's)
    rh = np.where(fluid, S[RHO] + half * S[DRHO], S[RHO])
    ux = np.where(fluid, S[VX] + half * S[AX], 0.0)
    uy = np.where(fluid, S[VY] + half * S[AY], 0.0)
    p = np.maximum(tait_pressure_np(rh, phys.rho0, phys.c_s), phys.p_floor)
    # 4.-5.
    ux, uy, rh, p, gnx, gny = wall_and_gradient_np(S[X], S[Y], ux, uy, rh, p, S[MASS], kind, phys, uh, ah)
    gx, gy = (gnx, gny) if gradient is None else gradient
    ax, ay, drho = fluid_derivatives_np(S[X], S[Y], ux, uy, rh, p, S[MASS], kind, phys, gx, gy, uh)
    # 6. kick and drift, the guards of the piston and the fixed walls
    vx = S[VX] + dt * ax
    vy = S[VY] + dt * ay
    xn = S[X] + half * vx
    yn = S[Y] + half * vy
    inside = xe - xn
    if phys.piston_thickness > 0.0:
        hit = (yn > phys.piston_y0) & (inside > 0.0) & (inside < phys.piston_thickness)
        front = hit & (inside < 0.5 * phys.piston_thickness)
        back = hit & ~front
        xn = np.where(front, xe, np.where(back, xe - phys.piston_thickness, xn))
        vx = np.where(front, np.maximum(vx, ue), np.where(back, np.minimum(vx, ue), vx))
    below = yn < phys.face_y_lo
    yn = np.where(below, 2.0 * phys.face_y_lo - yn, yn)
    vy = np.where(below, np.abs(vy), vy)
    right, left = xn > phys.face_x_hi, xn < phys.face_x_lo
    xn = np.where(right, 2.0 * phys.face_x_hi - xn, np.where(left, 2.0 * phys.face_x_lo - xn, xn))
    vx = np.where(right, -np.abs(vx), np.where(left, np.abs(vx), vx))
    for row, value in ((VX, vx), (VY, vy), (RHO, S[RHO] + dt * drho), (X, xn), (Y, yn), (AX, ax), (AY, ay),
                       (DRHO, drho), (GX, gnx), (GY, gny)):
        S[row] = np.where(fluid, value, S[row])
    S[X] = np.where(piston, S[XREF] + xe, S[X])
    S[VX] = np.where(piston, ue, S[VX])
    return S
