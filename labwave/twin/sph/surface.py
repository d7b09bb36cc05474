"""Free-surface elevation at the gauges: the 0.5 level of a kernel-summed fluid fraction.

Method
------
Along the vertical line x = x_g of a gauge the fluid fraction (Shepard colour
function) c(y) = Σ_j V_j W(|(x_g, y) − r_j|, h) is summed over the fluid
particles on a grid of spacing Δy = λ/8 (λ the particle spacing). In the
bulk c ≈ 1, above the water c = 0, and for a flat surface the 0.5 level lies
on the surface (it is exact for a continuous half-space). The gauge reads the
*highest* y where c crosses 0.5 (linear interpolation between grid points),
η = y − d. This is what a resistance gauge sees: the top of the water
column, detached drops included.

Its error on a still tank (``python -m benchmarks.studies.sph_still_tank``, d = 0.3 m, ny = 24, h = 2 λ):
0.001 λ on the initial lattice, and the reading stays within 0.04 λ of d over
10 s (0.003 λ and 0.05 λ at h = 1.5 λ; ``tests/twin/test_sph_solver.py`` checks < 0.05 λ
and < 0.1 λ).
"""

from __future__ import annotations

import math

import numpy as np

from labwave.twin.sph._jit import njit
from labwave.twin.sph.kernels import w_value


@njit
def surface_heights(x, y, mass, rho, kind, gauge_x, h, alpha_d, y_lo, dy, ngrid, level, out):
    """Highest y where the fluid fraction crosses ``level`` on each gauge line [m] (NaN: dry).

    Parameters
    ----------
    x, y, mass, rho : float64[N]
        Particle positions [m], masses [kg/m], densities [kg/m³].
    kind : int8[N]
        Only kind 0 (fluid) counts.
    gauge_x : float64[G]
        Gauge positions [m].
    h, alpha_d : float
        Smoothing length [m] and kernel normalisation [1/m²].
    y_lo, dy : float
        Bottom and spacing of the sampling grid [m].
    ngrid : int
        Grid points.
    level : float
        Threshold of the fluid fraction (0.5).
    out : float64[G]
        Output heights [m].
    """
    col = np.zeros(ngrid)
    r2 = 2.0 * h
    for g in range(gauge_x.size):
        xg = gauge_x[g]
        col[:] = 0.0
        for i in range(x.size):
            if kind[i] != 0:
                continue
            ddx = xg - x[i]
            if abs(ddx) >= r2:
                continue
            vol = mass[i] / rho[i]
            k0 = max(int(math.floor((y[i] - r2 - y_lo) / dy)), 0)
            k1 = min(int(math.ceil((y[i] + r2 - y_lo) / dy)), ngrid - 1)
            for k in range(k0, k1 + 1):
                ddy = y_lo + k * dy - y[i]
                col[k] += vol * w_value(math.sqrt(ddx * ddx + ddy * ddy), h, alpha_d)
        out[g] = np.nan
        for k in range(ngrid - 2, -1, -1):
            if col[k] >= level:
                # crossing between k (≥ level) and k + 1 (< level)
                frac = (col[k] - level) / (col[k] - col[k + 1])
                out[g] = y_lo + (k + frac) * dy
                break


def surface_heights_np(x, y, vol, gauge_x, h, y_grid, level=0.5):
    """Numpy reference of :func:`surface_heights` (fluid particles only are passed) [m]."""
    from labwave.twin.sph.kernels import w_value_np

    out = np.full(len(gauge_x), np.nan)
    for g, xg in enumerate(gauge_x):
        r = np.hypot(xg - x[None, :], y_grid[:, None] - y[None, :])
        c = (vol[None, :] * w_value_np(r, h)).sum(axis=1)
        above = np.nonzero(c >= level)[0]
        if above.size:
            k = above[-1]
            if k + 1 < y_grid.size:
                frac = (c[k] - level) / (c[k] - c[k + 1])
                out[g] = y_grid[k] + frac * (y_grid[k + 1] - y_grid[k])
    return out
