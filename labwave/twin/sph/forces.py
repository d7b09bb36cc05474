"""The pair loops of the WCSPH scheme (numba, gather form under ``prange``).

Two passes per time step, both over the cell-sorted particles
(:mod:`labwave.twin.sph.neighbours`), PySPH naming: ``d_`` the particle
updated (a), ``s_`` its neighbour (j):

1. :func:`wall_and_gradient_pass`
   - wall particles b (fixed walls and the piston): pressure, seed eq. 29,
     p_b = Σ_a p_a W_ba / Σ_a W_ba, plus (option ``wall_hydrostatic``) the
     hydrostatic term of Adami, Hu & Adams (2012, eq. 27),
     + (g − a_b)·Σ_a ρ_a r_ba W_ba / Σ_a W_ba, that makes the three layers carry
     the pressure the fluid would have there; p_b is clamped at ≥ 0 (no wall
     suction); density from the inverted eq. 22; velocity, seed eq. 30,
     v_w = 2 v_b − Σ_a v_a W_ba / Σ_a W_ba, where v_b is the wall's own
     velocity (0 for the fixed walls, the piston's for the paddle); with
     ``wall_slip`` (free slip) only the normal component is mirrored and the
     tangential one copied (bed: the wall particles below y = 0, normal y;
     side walls and piston: normal x).
   - fluid particles (only when C1 = 1): the renormalised density gradient
     of Randles & Libersky (1996) used by eq. 24,
     ⟨∇ρ⟩ᴸ_a = L_a Σ_j (ρ_j − ρ_a) ∇_a W_aj V_j,
     L_a = [Σ_j (r_j − r_a) ⊗ ∇_a W_aj V_j]⁻¹ (fluid neighbours only).
2. :func:`fluid_pass` for every fluid particle a, over all neighbours j:
   - continuity with δ-SPH density diffusion, seed eqs. 23–24 in the form of
     Antuono et al. (2012) (eq. 23 as printed lacks ψ):
     dρ_a/dt = ρ_a Σ_j V_j v_aj·∇_a W_aj + ζ Σ_j ψ_ja (r_ja·∇_a W_aj)/|r_ja|² V_j,
     ψ_ja = (ρ_j − ρ_a) − ½ C1 (⟨∇ρ⟩ᴸ_j + ⟨∇ρ⟩ᴸ_a)·r_ja, ζ = 2δ h c_s
     (δ = 0.1 gives the seed's ζ = 0.2 c_s h). The diffusion sum runs over
     fluid neighbours only (a wall's density is an extrapolation, not a state).
   - momentum, seed eq. 25 with the viscous term of eq. 26,
     dv_a/dt = −Σ_j m_j (p_a/ρ_a² + p_j/ρ_j² + Π_aj) ∇_a W_aj + g,
     Π_aj = −α (c̄/ρ̄_aj) (v_aj·r_aj)/√(|r_aj|² + η²), η² = 0.01 h²,
     c̄ = c_s (the reference sound speed; the Tait c(ρ) differs from it by
     < 1 % at the densities allowed), α from ν = α h c̄ / 8 (eq. 27).
     In a fluid–wall pair p_a is replaced by max(p_a, 0): a wall pushes but
     never pulls, so slightly tensile free-surface particles are not sucked
     into the wall layers (p_b ≥ 0 already).

``V_j = m_j / ρ_j``; v of a wall particle is its v_w in the viscous term, and (option
``wall_own_velocity``, the default) its own velocity — 0, or the piston's — in the continuity
equation: with v_w there the water column's quarter-wave acoustic mode grows at h = 2 λ.
All in float64.
"""

from __future__ import annotations

import math
from collections import namedtuple

from labwave.twin.sph._jit import ijit, pjit, prange
from labwave.twin.sph.kernels import tait_density, w_grad_factor, w_value

FLUID, WALL, PISTON = 0, 1, 2

#: the physical constants of a run (all float; passed as one value to the kernels)
Physics = namedtuple("Physics", [
    "h",                 # smoothing length h [m]
    "alpha_d",           # Wendland C2 normalisation 7/(4π h²) [1/m²]
    "rho0",              # reference density ρ₀ [kg/m³]
    "b_coef",            # ρ₀ c_s²/γ [Pa]
    "c_s",               # reference sound speed [m/s]
    "zeta",              # δ-SPH diffusion coefficient ζ = 2 δ h c_s [m²/s]
    "c1",                # C1 of eq. 24 (0 or 1) [-]
    "alpha",             # viscosity constant α of eq. 26 [-]
    "eta2",              # regularisation η² = 0.01 h² [m²]
    "gx", "gy",          # gravity [m/s²]
    "wall_hydrostatic",  # 1.0: Adami's hydrostatic term in eq. 29; 0.0: eq. 29 as printed
    "p_floor",           # lowest fluid pressure used in the pair loops [Pa] (−inf: none)
    "piston_y0",         # height of the piston's lower edge (the gap) [m]
    "piston_thickness",  # thickness of the piston's particle layers [m] (NaN: no piston)
    "wall_slip",         # 1.0: free-slip walls (v_w keeps the fluid's tangential velocity); 0.0: no-slip, eq. 30
    "wall_own_velocity",  # 1.0: continuity sees a wall particle's own velocity; 0.0: its v_w of eq. 30
    "face_x_lo", "face_x_hi", "face_y_lo",  # faces of the fixed walls that the guard keeps fluid out of
                                            # [m] (±inf: no such wall, or option wall_guard off)
])

#: the cell grid (see :mod:`labwave.twin.sph.neighbours`)
Grid = namedtuple("Grid", ["x0", "y0", "inv_cell", "ncx", "ncy", "reach"])


# ---- the pair physics, one place for both pair-loop paths ------------------------
# Inlined scalar functions (numba inlines them into each loop, which keeps its own
# compilation flags). The gather loops below and the Verlet-list loops of
# :mod:`~labwave.twin.sph.pairforces` call them; what stays in each loop is only
# which particle a term is added to, and the kernel factor F(r) (kernels.py).

@ijit
def wall_weights(dx, dy, r2, h, alpha_d, pj, rhj, uxj, uyj, gx_rel, gy):
    """One fluid neighbour j's terms in the wall interpolation of eqs. 29–30 (Adami et al. 2012, eq. 27).

    Returns W_bj, p_j W, ρ_j ((g − a_b)·r_bj) W, u_j W, v_j W; ``gx_rel`` = g_x − a_b [m/s²].
    """
    w = w_value(math.sqrt(r2), h, alpha_d)
    return w, pj * w, rhj * (gx_rel * dx + gy * dy) * w, uxj * w, uyj * w


@ijit
def wall_state(sw, sp, shyd, svx, svy, yb, vbx, mass_b, phys):
    """A wall particle's pressure, density, velocity (eqs. 29–30) and p/ρ², V from the sums of
    :func:`wall_weights` over its fluid neighbours; ``yb`` its height [m], ``vbx`` its own velocity
    [m/s], ``mass_b`` its mass [kg/m]. Returns (p, ρ, u, v, p/ρ², V)."""
    if sw > 0.0:
        pb = (sp + phys.wall_hydrostatic * shyd) / sw
        if pb < 0.0:
            pb = 0.0
        rb = tait_density(pb, phys.rho0, phys.b_coef)
        if phys.wall_slip != 0.0:
            # free slip: only the normal component is mirrored (bed: y < 0, normal y;
            # side walls and piston: normal x)
            if yb < 0.0:
                ub = svx / sw
                vb = -svy / sw
            else:
                ub = 2.0 * vbx - svx / sw
                vb = svy / sw
        else:
            ub = 2.0 * vbx - svx / sw
            vb = -svy / sw
    else:
        pb = 0.0
        rb = phys.rho0
        ub = vbx
        vb = 0.0
    return pb, rb, ub, vb, pb / (rb * rb), mass_b / rb


@ijit
def pair_normal_velocity(uxa, uya, uxj, uyj, dx, dy):
    """v_aj·r_aj [m²/s]."""
    return (uxa - uxj) * dx + (uya - uyj) * dy


@ijit
def diffusion_psi(rha, rhj, gxa, gya, gxj, gyj, dx, dy, c1h):
    """ρ_j − ρ_a and ψ_ja = (ρ_j − ρ_a) + ½ C1 (⟨∇ρ⟩_j + ⟨∇ρ⟩_a)·r_aj of eq. 24 (``c1h`` = ½ C1)."""
    drj = rhj - rha
    return drj, drj + c1h * ((gxj + gxa) * dx + (gyj + gya) * dy)


@ijit
def momentum_weight(pra, prj, rha, rhj, vr, r2, visc, eta2):
    """p_a/ρ_a² + p_j/ρ_j² + Π_aj of eqs. 25–26 (``visc`` = α c̄, ``vr`` = v_aj·r_aj)."""
    pi_aj = -visc * vr / (0.5 * (rha + rhj) * math.sqrt(r2 + eta2))
    return pra + prj + pi_aj


@ijit
def wall_push(pra):
    """p_a/ρ_a² in a fluid–wall pair: max(p_a, 0)/ρ_a² (a wall pushes, never pulls)."""
    return pra if pra > 0.0 else 0.0


@ijit
def wall_continuity_velocity(uxa, uya, uxj, uyj, dx, dy, own, ubx):
    """The velocity term (·r_aj) of eq. 23 against a wall particle: v_aj·r_aj, or with
    ``wall_own_velocity`` (``own``) the wall's own velocity (ubx, 0) instead of its v_w."""
    if own:
        return (uxa - ubx) * dx + uya * dy
    return pair_normal_velocity(uxa, uya, uxj, uyj, dx, dy)


@ijit
def renormalised(mxx, mxy, myy, bx, by):
    """M⁻¹-corrected gradient from the matrix (xx, xy, yy) and the raw sum (bx, by); (0, 0) where
    det M ≤ 0.25 (free surface, a lone particle: ill-conditioned, no correction)."""
    det = mxx * myy - mxy * mxy
    if det > 0.25:
        return (myy * bx - mxy * by) / det, (mxx * by - mxy * bx) / det
    return 0.0, 0.0


@pjit
def wall_and_gradient_pass(x, y, ux, uy, rh, p, pr, vol, mass, kind, cell, cell_start, grid, phys,
                           piston_u, piston_a, do_gradient, gradx, grady):
    """Wall pressure/density/velocity (eqs. 29–30) and, for C1 = 1, the fluid density gradient.

    Parameters
    ----------
    x, y : float64[N]
        Positions [m] (sorted by cell).
    ux, uy : float64[N]
        Velocities used in the interactions [m/s]: fluid entries are read,
        wall entries are written (v_w, eq. 30).
    rh : float64[N]
        Densities [kg/m³]: fluid read, wall written (inverse eq. 22).
    p : float64[N]
        Pressures [Pa]: fluid read, wall written (eq. 29).
    pr, vol : float64[N]
        p/ρ² [m⁵/(kg s²)] and V = m/ρ [m²]: wall entries written.
    mass : float64[N]
        Particle masses [kg/m].
    kind : int8[N]
        0 fluid, 1 fixed wall, 2 piston.
    cell, cell_start : int64
        Cell of each particle and the cell starts of the counting sort.
    grid : Grid
    phys : Physics
    piston_u, piston_a : float
        The piston's velocity [m/s] and acceleration [m/s²] (along x).
    do_gradient : bool
        Compute the fluid density gradient here (else the fluid entries are not touched).
    gradx, grady : float64[N]
        Output, fluid only: renormalised density gradient [kg/m⁴].
    """
    h = phys.h
    ad = phys.alpha_d
    r2max = 4.0 * h * h
    ncx = grid.ncx
    ncy = grid.ncy
    reach = grid.reach
    n = x.size
    for a in prange(n):
        ka = kind[a]
        if ka == FLUID and not do_gradient:
            continue
        xa = x[a]
        ya = y[a]
        cx = cell[a] % ncx
        cy = cell[a] // ncx
        lo_x = max(cx - reach, 0)
        hi_x = min(cx + reach, ncx - 1)
        if ka != FLUID:
            vbx = piston_u if ka == PISTON else 0.0
            gx_rel = phys.gx - (piston_a if ka == PISTON else 0.0)
            sw = 0.0
            sp = 0.0
            shyd = 0.0
            svx = 0.0
            svy = 0.0
            for row in range(max(cy - reach, 0), min(cy + reach, ncy - 1) + 1):
                s = cell_start[row * ncx + lo_x]
                e = cell_start[row * ncx + hi_x + 1]
                for j in range(s, e):
                    if kind[j] != FLUID:
                        continue
                    dx = xa - x[j]
                    dy = ya - y[j]
                    r2 = dx * dx + dy * dy
                    if r2 >= r2max:
                        continue
                    w, pw, hw, uw, vw = wall_weights(dx, dy, r2, h, ad, p[j], rh[j], ux[j], uy[j], gx_rel, phys.gy)
                    sw += w
                    sp += pw
                    shyd += hw
                    svx += uw
                    svy += vw
            p[a], rh[a], ux[a], uy[a], pr[a], vol[a] = wall_state(sw, sp, shyd, svx, svy, ya, vbx, mass[a], phys)
        else:
            # renormalised gradient (Randles & Libersky 1996), fluid neighbours only
            rha = rh[a]
            mxx = 0.0
            mxy = 0.0
            myy = 0.0
            gx = 0.0
            gy = 0.0
            for row in range(max(cy - reach, 0), min(cy + reach, ncy - 1) + 1):
                s = cell_start[row * ncx + lo_x]
                e = cell_start[row * ncx + hi_x + 1]
                for j in range(s, e):
                    if kind[j] != FLUID or j == a:
                        continue
                    dx = xa - x[j]
                    dy = ya - y[j]
                    r2 = dx * dx + dy * dy
                    if r2 >= r2max:
                        continue
                    f = w_grad_factor(math.sqrt(r2), h, ad)
                    vj = vol[j]
                    # (r_j − r_a) ⊗ ∇_a W V_j = −(dx, dy) ⊗ f (dx, dy) V_j
                    mxx -= f * dx * dx * vj
                    mxy -= f * dx * dy * vj
                    myy -= f * dy * dy * vj
                    drj = (rh[j] - rha) * f * vj
                    gx += drj * dx
                    gy += drj * dy
            # M ≈ identity in the bulk; where it is far from it no correction
            gradx[a], grady[a] = renormalised(mxx, mxy, myy, gx, gy)


@pjit
def fluid_pass(x, y, ux, uy, rh, pr, vol, kind, cell, cell_start, grid, phys,
               gradx, grady, ax, ay, drho, gnx, gny, piston_u):
    """Continuity with δ-SPH diffusion (eqs. 23–24) and momentum (eqs. 25–27) for every fluid particle.

    Parameters
    ----------
    x, y, ux, uy, rh : float64[N]
        Positions [m], velocities [m/s] (v_w for walls), densities [kg/m³]
        of all particles (sorted by cell).
    pr, vol : float64[N]
        p/ρ² [m⁵/(kg s²)] and V = m/ρ [m²] (m the mass per unit width [kg/m]).
    kind : int8[N]
    cell, cell_start : int64
    grid : Grid
    phys : Physics
    gradx, grady : float64[N]
        Renormalised density gradient used by eq. 24 (when C1 = 1) [kg/m⁴].
    ax, ay : float64[N]
        Output: acceleration dv/dt including gravity [m/s²] (fluid only).
    drho : float64[N]
        Output: dρ/dt [kg/m³/s] (fluid only).
    gnx, gny : float64[N]
        Output: the renormalised density gradient of this state, from the same
        pairs (the formula of :func:`wall_and_gradient_pass`), for the *next*
        step's diffusion term when the gradient is lagged (saves a pair loop).
    piston_u : float
        The piston's velocity [m/s] (along x): the own velocity of its particles.
    """
    h = phys.h
    ad = phys.alpha_d
    r2max = 4.0 * h * h
    ncx = grid.ncx
    ncy = grid.ncy
    reach = grid.reach
    zeta = phys.zeta
    c1h = 0.5 * phys.c1
    visc = phys.alpha * phys.c_s
    eta2 = phys.eta2
    own = phys.wall_own_velocity != 0.0
    n = x.size
    for a in prange(n):
        if kind[a] != FLUID:
            continue
        xa = x[a]
        ya = y[a]
        uxa = ux[a]
        uya = uy[a]
        rha = rh[a]
        pra = pr[a]
        gxa = gradx[a]
        gya = grady[a]
        cx = cell[a] % ncx
        cy = cell[a] // ncx
        lo_x = max(cx - reach, 0)
        hi_x = min(cx + reach, ncx - 1)
        div = 0.0
        dif = 0.0
        fx = 0.0
        fy = 0.0
        mxx = 0.0
        mxy = 0.0
        myy = 0.0
        bx = 0.0
        by = 0.0
        for row in range(max(cy - reach, 0), min(cy + reach, ncy - 1) + 1):
            s = cell_start[row * ncx + lo_x]
            e = cell_start[row * ncx + hi_x + 1]
            for j in range(s, e):
                dx = xa - x[j]
                dy = ya - y[j]
                r2 = dx * dx + dy * dy
                if r2 >= r2max or j == a:
                    continue
                f = w_grad_factor(math.sqrt(r2), h, ad)
                rhj = rh[j]
                vj = vol[j]
                mj = vj * rhj
                vr = pair_normal_velocity(uxa, uya, ux[j], uy[j], dx, dy)
                if kind[j] == FLUID:
                    # eq. 23, first term: ρ_a V_j v_aj·∇_a W
                    div += vj * vr * f
                    # eqs. 23-24: ζ ψ_ja (r_ja·∇_aW)/|r|² V_j, with (r_ja·∇_aW)/|r|² = −f
                    drj, psi = diffusion_psi(rha, rhj, gxa, gya, gradx[j], grady[j], dx, dy, c1h)
                    dif -= psi * f * vj
                    # renormalisation matrix and raw gradient (Randles & Libersky 1996)
                    fv = f * vj
                    mxx -= fv * dx * dx
                    mxy -= fv * dx * dy
                    myy -= fv * dy * dy
                    bx += drj * fv * dx
                    by += drj * fv * dy
                    pa_term = pra
                else:
                    # against a wall particle, with ``wall_own_velocity``, the wall's own
                    # velocity (0, or the piston's) instead of v_w
                    ubx = piston_u if kind[j] == PISTON else 0.0
                    div += vj * wall_continuity_velocity(uxa, uya, ux[j], uy[j], dx, dy, own, ubx) * f
                    # only a wall's push counts (p_a⁺: no suction of free-surface particles into it)
                    pa_term = wall_push(pra)
                # eqs. 25-26
                coef = mj * momentum_weight(pa_term, pr[j], rha, rhj, vr, r2, visc, eta2) * f
                fx -= coef * dx
                fy -= coef * dy
        drho[a] = rha * div + zeta * dif
        ax[a] = fx + phys.gx
        ay[a] = fy + phys.gy
        gnx[a], gny[a] = renormalised(mxx, mxy, myy, bx, by)
