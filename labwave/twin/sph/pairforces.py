"""The pair loops of :mod:`labwave.twin.sph.forces` over Verlet lists, each fluid pair once.

Same equations as :mod:`~labwave.twin.sph.forces` (its docstring has them; the pair
terms are its inlined functions, shared with its gather loops), over the lists of
:mod:`labwave.twin.sph.pairlist`:

* :func:`wall_pass_list`: every wall particle gathers its fluid neighbours (eqs. 29–30),
  in parallel over the walls;
* :func:`fluid_pass_list`: every fluid–fluid pair (a, j), j > a, is evaluated once and
  applied to both particles — the kernel gradient is antisymmetric, ∇_j W_ja = −∇_a W_aj,
  and v_aj·r_aj, Π_aj, ψ_ja = −ψ_aj are symmetric or antisymmetric — while a fluid
  particle's wall neighbours act on it alone. The strips of the list are run in two
  colours (even, then odd), in parallel within a colour: a pair reaches at most the next
  strip, so no two threads write the same particle;
* :func:`gradient_pass_list`: the renormalised density gradient alone (the first step of
  a run, or ``lagged_gradient=False``), the same way.

The sums come out in another order than the gather loops': results agree with them to
round-off (tests/twin/test_sph_kernels.py compares both with the numpy reference).

Accumulators (float64[N] each): the outputs ``ax, ay, drho`` themselves, the raw
gradient Σ (ρ_j − ρ_a) ∇_a W V_j in the gradient outputs, and the renormalisation
matrix (xx, xy, yy) in three rows of scratch; :func:`finish_fluid` adds gravity and
turns the gradient sums into the next step's gradient. The strip loops may fuse
multiply–adds (:data:`~labwave.twin.sph._jit.pjit_fma`).
"""

from __future__ import annotations

import math

from labwave.twin.sph._jit import njit, pjit, pjit_fma, prange
from labwave.twin.sph.forces import (FLUID, PISTON, diffusion_psi, momentum_weight, pair_normal_velocity,
                                     renormalised, wall_continuity_velocity, wall_push, wall_state, wall_weights)
from labwave.twin.sph.kernels import w_grad_factor, w_grad_factor_inside


@pjit
def wall_pass_list(x, y, ux, uy, rh, p, pr, vol, mass, kind, start, nl, phys, piston_u, piston_a):
    """Wall pressure, density and velocity (eqs. 29–30), each wall particle from its fluid neighbours.

    Arguments as :func:`labwave.twin.sph.forces.wall_and_gradient_pass` (without the
    gradient), with the list ``start``, ``nl`` of :func:`~labwave.twin.sph.pairlist.build_list`.
    """
    h = phys.h
    ad = phys.alpha_d
    r2max = 4.0 * h * h
    for a in prange(x.size):
        ka = kind[a]
        if ka == FLUID:
            continue
        xa = x[a]
        ya = y[a]
        vbx = piston_u if ka == PISTON else 0.0
        gx_rel = phys.gx - (piston_a if ka == PISTON else 0.0)
        sw = 0.0
        sp = 0.0
        shyd = 0.0
        svx = 0.0
        svy = 0.0
        for q in range(start[a], start[a + 1]):
            j = nl[q]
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


@pjit
def _zero(a, b, c, d, e, f, g, h):
    for i in prange(a.size):
        a[i] = 0.0
        b[i] = 0.0
        c[i] = 0.0
        d[i] = 0.0
        e[i] = 0.0
        f[i] = 0.0
        g[i] = 0.0
        h[i] = 0.0


@pjit
def _zero5(a, b, c, d, e):
    for i in prange(a.size):
        a[i] = 0.0
        b[i] = 0.0
        c[i] = 0.0
        d[i] = 0.0
        e[i] = 0.0


@pjit_fma
def _fluid_strips(colour, x, y, ux, uy, rh, pr, vol, kind, start, split, nl, strips, phys,
                  gradx, grady, acc_ax, acc_ay, acc_dr, acc_mxx, acc_mxy, acc_myy, acc_bx, acc_by, piston_u):
    h = phys.h
    r2max = 4.0 * h * h
    half_inv_h = 0.5 / h
    fc = -5.0 * phys.alpha_d / (h * h)     # F(r) = fc (1 − r/2h)³ (kernels.w_grad_factor_inside)
    zeta = phys.zeta
    c1h = 0.5 * phys.c1
    visc = phys.alpha * phys.c_s
    eta2 = phys.eta2
    own = phys.wall_own_velocity != 0.0
    n_strips = strips.size - 1
    for si in prange((n_strips - colour + 1) // 2):
        s = colour + 2 * si
        for a in range(strips[s], strips[s + 1]):
            if kind[a] != FLUID:
                continue
            xa = x[a]
            ya = y[a]
            uxa = ux[a]
            uya = uy[a]
            rha = rh[a]
            pra = pr[a]
            va = vol[a]
            ma = va * rha
            gxa = gradx[a]
            gya = grady[a]
            dr = 0.0
            fx = 0.0
            fy = 0.0
            mxx = 0.0
            mxy = 0.0
            myy = 0.0
            bx = 0.0
            by = 0.0
            # fluid neighbours j > a: each pair once, applied to both
            for q in range(start[a], split[a]):
                j = nl[q]
                dx = xa - x[j]
                dy = ya - y[j]
                r2 = dx * dx + dy * dy
                if r2 >= r2max:
                    continue
                f = w_grad_factor_inside(math.sqrt(r2), half_inv_h, fc)
                rhj = rh[j]
                vj = vol[j]
                mj = vj * rhj
                vr = pair_normal_velocity(uxa, uya, ux[j], uy[j], dx, dy)
                drj, psi = diffusion_psi(rha, rhj, gxa, gya, gradx[j], grady[j], dx, dy, c1h)
                # continuity with diffusion (eqs. 23-24); ψ_aj = −ψ_ja
                dr += vj * f * (rha * vr - zeta * psi)
                acc_dr[j] += va * f * (rhj * vr + zeta * psi)
                # renormalisation matrix and raw gradient
                fvj = f * vj
                fva = f * va
                dxx = dx * dx
                dxy = dx * dy
                dyy = dy * dy
                mxx -= fvj * dxx
                mxy -= fvj * dxy
                myy -= fvj * dyy
                bx += drj * fvj * dx
                by += drj * fvj * dy
                acc_mxx[j] -= fva * dxx
                acc_mxy[j] -= fva * dxy
                acc_myy[j] -= fva * dyy
                acc_bx[j] += drj * fva * dx
                acc_by[j] += drj * fva * dy
                # momentum (eqs. 25-26)
                coef = momentum_weight(pra, pr[j], rha, rhj, vr, r2, visc, eta2) * f
                fx -= mj * coef * dx
                fy -= mj * coef * dy
                acc_ax[j] += ma * coef * dx
                acc_ay[j] += ma * coef * dy
            # wall neighbours: they act on a only
            for q in range(split[a], start[a + 1]):
                j = nl[q]
                dx = xa - x[j]
                dy = ya - y[j]
                r2 = dx * dx + dy * dy
                if r2 >= r2max:
                    continue
                f = w_grad_factor_inside(math.sqrt(r2), half_inv_h, fc)
                rhj = rh[j]
                vj = vol[j]
                mj = vj * rhj
                vr = pair_normal_velocity(uxa, uya, ux[j], uy[j], dx, dy)
                ubx = piston_u if kind[j] == PISTON else 0.0
                dr += rha * vj * wall_continuity_velocity(uxa, uya, ux[j], uy[j], dx, dy, own, ubx) * f
                coef = mj * momentum_weight(wall_push(pra), pr[j], rha, rhj, vr, r2, visc, eta2) * f
                fx -= coef * dx
                fy -= coef * dy
            acc_ax[a] += fx
            acc_ay[a] += fy
            acc_dr[a] += dr
            acc_mxx[a] += mxx
            acc_mxy[a] += mxy
            acc_myy[a] += myy
            acc_bx[a] += bx
            acc_by[a] += by


@pjit
def finish_fluid(kind, gx, gy, ax, ay, m, gnx, gny):
    """Gravity added to the accelerations ``ax``, ``ay``; the renormalised gradient from the
    matrix ``m`` (rows xx, xy, yy) and the raw gradient held in ``gnx``, ``gny`` (in place)."""
    for a in prange(kind.size):
        if kind[a] != FLUID:
            continue
        ax[a] += gx
        ay[a] += gy
        gnx[a], gny[a] = renormalised(m[0, a], m[1, a], m[2, a], gnx[a], gny[a])


@njit
def fluid_pass_list(x, y, ux, uy, rh, pr, vol, kind, start, split, nl, strips, phys,
                    gradx, grady, m, ax, ay, drho, gnx, gny, piston_u):
    """Continuity with diffusion (eqs. 23–24) and momentum (eqs. 25–27), each fluid pair once.

    Arguments as :func:`labwave.twin.sph.forces.fluid_pass`, with the list (``start``,
    ``split``, ``nl``, ``strips``: :mod:`~labwave.twin.sph.pairlist`) in place of the
    cells, and ``m`` float64[3, N] of scratch (the renormalisation matrix; the outputs
    ``ax, ay, drho, gnx, gny`` are accumulated in place).
    """
    _zero(ax, ay, drho, m[0], m[1], m[2], gnx, gny)
    fluid_pairs_list(x, y, ux, uy, rh, pr, vol, kind, start, split, nl, strips, phys,
                     gradx, grady, m, ax, ay, drho, gnx, gny, piston_u)
    finish_fluid(kind, phys.gx, phys.gy, ax, ay, m, gnx, gny)


@njit
def fluid_pairs_list(x, y, ux, uy, rh, pr, vol, kind, start, split, nl, strips, phys,
                     gradx, grady, m, ax, ay, drho, gnx, gny, piston_u):
    """The pair sums of :func:`fluid_pass_list` added to its (zeroed) outputs, unfinished
    (the time loop finishes them with the kick: one parallel region fewer per step)."""
    for colour in range(2):
        _fluid_strips(colour, x, y, ux, uy, rh, pr, vol, kind, start, split, nl, strips, phys,
                      gradx, grady, ax, ay, drho, m[0], m[1], m[2], gnx, gny, piston_u)


@pjit_fma
def _gradient_strips(colour, x, y, rh, vol, kind, start, split, nl, strips, phys,
                     acc_mxx, acc_mxy, acc_myy, acc_bx, acc_by):
    h = phys.h
    ad = phys.alpha_d
    r2max = 4.0 * h * h
    n_strips = strips.size - 1
    for si in prange((n_strips - colour + 1) // 2):
        s = colour + 2 * si
        for a in range(strips[s], strips[s + 1]):
            if kind[a] != FLUID:
                continue
            xa = x[a]
            ya = y[a]
            rha = rh[a]
            va = vol[a]
            mxx = 0.0
            mxy = 0.0
            myy = 0.0
            bx = 0.0
            by = 0.0
            for q in range(start[a], split[a]):
                j = nl[q]
                dx = xa - x[j]
                dy = ya - y[j]
                r2 = dx * dx + dy * dy
                if r2 >= r2max:
                    continue
                f = w_grad_factor(math.sqrt(r2), h, ad)
                vj = vol[j]
                drj = rh[j] - rha
                fvj = f * vj
                fva = f * va
                mxx -= fvj * dx * dx
                mxy -= fvj * dx * dy
                myy -= fvj * dy * dy
                bx += drj * fvj * dx
                by += drj * fvj * dy
                acc_mxx[j] -= fva * dx * dx
                acc_mxy[j] -= fva * dx * dy
                acc_myy[j] -= fva * dy * dy
                acc_bx[j] += drj * fva * dx
                acc_by[j] += drj * fva * dy
            acc_mxx[a] += mxx
            acc_mxy[a] += mxy
            acc_myy[a] += myy
            acc_bx[a] += bx
            acc_by[a] += by


@pjit
def _finish_gradient(kind, m, gradx, grady):
    for a in prange(kind.size):
        if kind[a] != FLUID:
            gradx[a] = 0.0
            grady[a] = 0.0
        else:
            gradx[a], grady[a] = renormalised(m[0, a], m[1, a], m[2, a], gradx[a], grady[a])


@njit
def gradient_pass_list(x, y, rh, vol, kind, start, split, nl, strips, phys, m, gradx, grady):
    """The renormalised density gradient of eq. 24 (Randles & Libersky 1996) alone, each fluid pair once.

    ``m`` float64[3, N] is scratch; ``gradx``, ``grady`` [kg/m⁴] are accumulated in place.
    """
    _zero5(m[0], m[1], m[2], gradx, grady)
    for colour in range(2):
        _gradient_strips(colour, x, y, rh, vol, kind, start, split, nl, strips, phys,
                         m[0], m[1], m[2], gradx, grady)
    _finish_gradient(kind, m, gradx, grady)
