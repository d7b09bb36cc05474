"""Cell-linked lists by counting sort, and the reordering of particles for locality.

The domain is covered by a fixed grid of square cells of side 2h/n
(``n = cells_per_support``, 1 or 2). Each step the particles are binned, a
counting sort by cell index (row-major: ``cell = cx + ncx·cy``) gives a
permutation, and every per-particle array is reordered with it, so that the
particles of one cell — and of a whole row of neighbouring cells — are
contiguous in memory. A particle's candidates are then 2n+1 contiguous ranges
(one per row of cells), ``cell_start[row·ncx + cx − n] … cell_start[row·ncx + cx + n + 1]``.

With n = 1 the candidates cover 9 cells of (2h)² = 36 h² against the 4π h² =
12.6 h² of the support (2.9 candidates per neighbour); with n = 2 they cover
25 cells of h², i.e. 2.0 candidates per neighbour.
"""

from __future__ import annotations

import numpy as np

from labwave.twin.sph._jit import njit, pjit, prange

OUTSIDE = -1


@njit
def bin_cells(x, y, x0, y0, inv_cell, ncx, ncy, stride_x, stride_y, cell):
    """Cell index ``stride_x·cx + stride_y·cy`` of every particle; returns the first particle outside the
    grid or −1.

    Parameters
    ----------
    x, y : float64[N]
        Positions [m].
    x0, y0 : float
        Lower-left corner of the grid [m].
    inv_cell : float
        1 / cell size [1/m].
    ncx, ncy : int
        Cells along x and y.
    stride_x, stride_y : int
        Index strides of a column and of a row: (1, ncx) row-major, (ncy, 1) column-major.
    cell : int64[N]
        Output: cell index (0 for a particle outside the grid).
    """
    bad = -1
    for i in range(x.size):
        fx = (x[i] - x0) * inv_cell
        fy = (y[i] - y0) * inv_cell
        if not (fx >= 0.0 and fy >= 0.0 and fx < ncx and fy < ncy):  # also catches NaN
            if bad < 0:
                bad = i
            cell[i] = 0
        else:
            cell[i] = stride_x * int(fx) + stride_y * int(fy)
    return bad


@njit
def bin_particles(x, y, x0, y0, inv_cell, ncx, ncy, cell):
    """Row-major cell (``cx + ncx·cy``) of every particle: :func:`bin_cells` (same parameters)."""
    return bin_cells(x, y, x0, y0, inv_cell, ncx, ncy, 1, ncx, cell)


@njit
def counting_sort(cell, ncell, cell_start, order):
    """Stable counting sort by cell.

    Parameters
    ----------
    cell : int64[N]
        Cell of each particle.
    ncell : int
    cell_start : int64[ncell + 1]
        Output: particles of cell k are ``order[cell_start[k]:cell_start[k+1]]``.
    order : int64[N]
        Output: the permutation (new position i holds old particle ``order[i]``).
    """
    cell_start[:] = 0
    for i in range(cell.size):
        cell_start[cell[i] + 1] += 1
    for k in range(ncell):
        cell_start[k + 1] += cell_start[k]
    # cursor: reuse a running copy of the starts
    cursor = cell_start[:-1].copy()
    for i in range(cell.size):
        c = cell[i]
        order[cursor[c]] = i
        cursor[c] += 1


@pjit
def permute_rows(a, order, buf):
    """buf[r, i] = a[r, order[i]] for every row r of a 2-D array (parallel gather)."""
    nrow = a.shape[0]
    n = a.shape[1]
    for i in prange(n):
        o = order[i]
        for r in range(nrow):
            buf[r, i] = a[r, o]


@njit
def permute_int(a, order, buf):
    """buf[i] = a[order[i]] for a 1-D integer array."""
    for i in range(a.size):
        buf[i] = a[order[i]]


def neighbour_pairs_np(x, y, radius):
    """All ordered pairs (a, j), a ≠ j, closer than ``radius``: brute force, numpy (tests only)."""
    dx = x[:, None] - x[None, :]
    dy = y[:, None] - y[None, :]
    r2 = dx * dx + dy * dy
    a, j = np.nonzero(r2 < radius * radius)
    keep = a != j
    return a[keep], j[keep]


@pjit
def count_pairs(x, y, cell, cell_start, ncx, ncy, reach, radius, counts, candidates):
    """Neighbours (r < radius, excluding self) and candidates checked per particle, via the cell list.

    Used by the tests (against :func:`neighbour_pairs_np`) and the benchmark.
    """
    r2max = radius * radius
    for a in prange(x.size):
        cx = cell[a] % ncx
        cy = cell[a] // ncx
        lo_x = max(cx - reach, 0)
        hi_x = min(cx + reach, ncx - 1)
        n = 0
        m = 0
        for row in range(max(cy - reach, 0), min(cy + reach, ncy - 1) + 1):
            s = cell_start[row * ncx + lo_x]
            e = cell_start[row * ncx + hi_x + 1]
            m += e - s
            for j in range(s, e):
                dx = x[a] - x[j]
                dy = y[a] - y[j]
                if dx * dx + dy * dy < r2max and j != a:
                    n += 1
        counts[a] = n
        candidates[a] = m
