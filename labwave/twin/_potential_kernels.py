"""Compiled kernels of the potential-flow model (:mod:`labwave.twin.potential`): its Laplace
matrix, its linear solves and its whole Runge–Kutta step loop.

* The matrix (:func:`assemble`, :func:`fill`). It has the same sparsity at every stage; only its
  values move with the surface and the tank's length. Its entries are listed once
  (``PotentialFlume._pattern``): per entry a stencil weight, the coefficient that scales it (a kind
  and a row: an index into a table of seven coefficients per unknown, nine over a bed:
  :func:`assemble_bed`, whose still depth :func:`bed_depth` evaluates) and its flat position in
  LAPACK's band storage, where entries on the same position are summed. :func:`assemble` fills the
  table and the band in one pass; it gives the numpy path it replaces (a coefficient table, ``take``
  and ``bincount``, kept in the tests as its reference) to the last bit.
* The solves: :func:`envelope_factor` / :func:`envelope_solve` (LU without row swaps within the
  band's envelope) and, where a pivot falls under the threshold, :func:`band_factor` /
  :func:`band_solve` (LAPACK's dgbtf2/dgbtrs, partial pivoting).
* The step loop: :func:`stage` (one Runge–Kutta stage: fill, LU, solves, the surface's rates with the
  face's flux correction, the layers' losses and the leak, φ_t and the piston's power),
  :func:`rk4_step`, and :func:`advance` (steps, the gauges' sampling, the history and the state's
  checks), which ``PotentialFlume.advance`` calls; the Python path (``compiled=False``) is the
  reference the tests compare it against.

Compiled with ``cache=True`` (once, reused by later processes) and without ``fastmath``.
"""

from __future__ import annotations

import math

import numba
import numpy as np

njit = numba.njit(cache=True, nogil=True)


@njit
def assemble(band, flat, coefficient, weights, table, sigma, a, b, depth, ell):
    """Fill ``band`` (flat, Fortran-ordered LAPACK band storage) with the transformed Laplace matrix.

    Parameters
    ----------
    band : numpy.ndarray
        The band's values, overwritten (zero where no entry falls).
    flat, coefficient, weights : numpy.ndarray
        Per listed entry: its flat position in ``band``, its index ``kind · unknowns + row`` into
        ``table`` and its stencil weight.
    table : numpy.ndarray
        Work space of 7 · unknowns: per row (``node · levels + level``) the coefficients of kind
        0 one, 1 1/ℓ [1/m], 2 σ_x [1/m], 3 1/ℓ² [1/m²], 4 2σ_x/ℓ [1/m²], 5 σ_x² + 1/D² [1/m²],
        6 σ_xx [1/m²], with σ_x = −σ η_x/D and σ_xx = σ (2 (η_x/D)² − η_xx/D).
    sigma : numpy.ndarray
        Chebyshev nodes σ_k [-], shape (levels,).
    a, b, depth : numpy.ndarray
        Per node: η_x / D [1/m], η_xx / D [1/m²] and the local depth D = d + η [m].
    ell : float
        Tank length ℓ [m].
    """
    nz = sigma.size
    n = a.size * nz
    inv_ell = 1.0 / ell
    inv_ell2 = 1.0 / ell ** 2
    for i in range(a.size):
        inv_depth2 = 1.0 / depth[i] ** 2
        for k in range(nz):
            r = i * nz + k
            s_x = -sigma[k] * a[i]
            table[r] = 1.0
            table[n + r] = inv_ell
            table[2 * n + r] = s_x
            table[3 * n + r] = inv_ell2
            table[4 * n + r] = 2.0 * s_x / ell
            table[5 * n + r] = s_x ** 2 + inv_depth2
            table[6 * n + r] = sigma[k] * (2.0 * a[i] ** 2 - b[i])
    band[:] = 0.0
    for e in range(flat.size):
        band[flat[e]] += weights[e] * table[coefficient[e]]


@njit
def csr_product(data, indices, indptr, x, out):
    """``out`` = A ``x`` for the CSR matrix A (``data``, ``indices``, ``indptr``) and ``x`` of shape
    (columns of A, m), summed in the order scipy's CSR product sums (the same values to the last bit)."""
    for r in range(indptr.size - 1):
        for j in range(x.shape[1]):
            out[r, j] = 0.0
        for p in range(indptr[r], indptr[r + 1]):
            v = data[p]
            c = indices[p]
            for j in range(x.shape[1]):
                out[r, j] += v * x[c, j]


@njit
def csr_vector(data, indices, indptr, x, divisor, out):
    """``out`` = (A ``x``) / ``divisor`` for a CSR matrix A and a vector ``x`` (scipy's summation order)."""
    for r in range(indptr.size - 1):
        acc = 0.0
        for p in range(indptr[r], indptr[r + 1]):
            acc += data[p] * x[indices[p]]
        out[r] = acc / divisor


@njit
def fill(band, flat, coefficient, weights, table, sigma, eta, still_depth, ell, d1_data, d1_indices, d1_indptr,
         d2_data, d2_indices, d2_indptr, depth, eta_x, a, b):
    """The surface's geometry and then :func:`assemble`, in one call.

    Writes ``depth`` = d + η [m], ``eta_x`` = η_x [-] (the ξ-derivative d1 η / ℓ), ``a`` = η_x / D
    [1/m] and ``b`` = η_xx / D [1/m²] (d2 η / ℓ² / D) on every node, the same values as the
    CSR products and numpy's divisions they replace, then fills ``band`` as :func:`assemble`.
    """
    n = eta.size
    csr_vector(d1_data, d1_indices, d1_indptr, eta, ell, eta_x)
    csr_vector(d2_data, d2_indices, d2_indptr, eta, ell ** 2, b)
    for i in range(n):
        depth[i] = still_depth + eta[i]
        a[i] = eta_x[i] / depth[i]
        b[i] = b[i] / depth[i]
    assemble(band, flat, coefficient, weights, table, sigma, a, b, depth, ell)


BED_KINDS = 9
"""Coefficient kinds of a scene over a bed: :func:`assemble`'s seven, 7 h_x / ((1 + h_x²) ℓ D) [1/m²] and
8 1/D² [1/m²], the bed row's Φ_ξ and Φ_σ coefficients (:func:`assemble_bed`)."""


@njit
def bed_depth(bed_x, bed_jump, bed_sigma, still_depth, xp, ell, xi, h, h_x, h_xx):
    """Still depth h = d − b [m], h_x [-] and h_xx [1/m] on the nodes x = X_p + ξ ℓ of the bed b(x) =
    Σ_k Δs_k R_σk(x − x_k), the profile's kinks x_k (``bed_x``) with slope jumps Δs_k (``bed_jump``)
    rounded by Gaussians of width σ_k (``bed_sigma``) [m]: :class:`labwave.twin.sgn.SmoothBed`'s bed,
    R_σ(y) = y Φ(y/σ) + σ φ(y/σ), R' = Φ(y/σ), R'' = φ(y/σ)/σ (Φ by erfc)."""
    for i in range(xi.size):
        x = xp + xi[i] * ell
        b = 0.0
        bx = 0.0
        bxx = 0.0
        for k in range(bed_x.size):
            sig = bed_sigma[k]
            y = (x - bed_x[k]) / sig
            cdf = 0.5 * math.erfc(-y / math.sqrt(2.0))
            pdf = math.exp(-0.5 * y * y) / math.sqrt(2.0 * math.pi)
            b += bed_jump[k] * sig * (y * cdf + pdf)
            bx += bed_jump[k] * cdf
            bxx += bed_jump[k] * pdf / sig
        h[i] = still_depth - b
        h_x[i] = -bx
        h_xx[i] = -bxx


@njit
def assemble_bed(band, flat, coefficient, weights, table, sigma, depth, depth_x, depth_xx, h_x, h_xx, ell):
    """:func:`assemble` over a bed, σ = (z + h)/D with D = h + η: the same seven kinds with
    σ_x = (h_x − σ D_x)/D and σ_xx = (h_xx − σ D_xx)/D − 2 σ_x D_x/D, and the bed row's coefficients,
    its condition Φ_σ (1 + h_x²)/D + h_x Φ_ξ/ℓ = 0 over D (1 + h_x²): kind 7 h_x / ((1 + h_x²) ℓ D) of Φ_ξ and
    kind 8 1/D² of Φ_σ (scaled as the Laplace rows of its column, whose Φ_σσ/D² reach the bed's level:
    the LU without row swaps then keeps its pivots above the threshold).

    Parameters
    ----------
    depth, depth_x, depth_xx : numpy.ndarray
        Per node D [m], D_x [-] and D_xx [1/m].
    h_x, h_xx : numpy.ndarray
        Per node the still depth's slope [-] and curvature [1/m].
    ell : float
        Tank length ℓ [m].
    """
    nz = sigma.size
    n = depth.size * nz
    inv_ell = 1.0 / ell
    inv_ell2 = 1.0 / ell ** 2
    for i in range(depth.size):
        inv_depth = 1.0 / depth[i]
        bed_row = h_x[i] * inv_depth / ((1.0 + h_x[i] ** 2) * ell)
        for k in range(nz):
            r = i * nz + k
            s_x = (h_x[i] - sigma[k] * depth_x[i]) * inv_depth
            table[r] = 1.0
            table[n + r] = inv_ell
            table[2 * n + r] = s_x
            table[3 * n + r] = inv_ell2
            table[4 * n + r] = 2.0 * s_x / ell
            table[5 * n + r] = s_x ** 2 + inv_depth ** 2
            table[6 * n + r] = (h_xx[i] - sigma[k] * depth_xx[i]) * inv_depth - 2.0 * s_x * depth_x[i] * inv_depth
            table[7 * n + r] = bed_row
            table[8 * n + r] = inv_depth ** 2
    band[:] = 0.0
    for e in range(flat.size):
        band[flat[e]] += weights[e] * table[coefficient[e]]


@njit
def fill_bed(band, flat, coefficient, weights, table, sigma, eta, h, h_x, h_xx, ell, d1_data, d1_indices,
             d1_indptr, d2_data, d2_indices, d2_indptr, depth, eta_x, a, b):
    """:func:`fill` over a bed of still depth ``h`` [m] (slope ``h_x``, curvature ``h_xx`` on the nodes):
    writes ``depth`` = h + η [m], ``eta_x`` = η_x [-], ``a`` = D_x [-] and ``b`` = D_xx [1/m], then
    :func:`assemble_bed`."""
    n = eta.size
    csr_vector(d1_data, d1_indices, d1_indptr, eta, ell, eta_x)
    csr_vector(d2_data, d2_indices, d2_indptr, eta, ell ** 2, b)
    for i in range(n):
        depth[i] = h[i] + eta[i]
        a[i] = eta_x[i] + h_x[i]
        b[i] = b[i] + h_xx[i]
    assemble_bed(band, flat, coefficient, weights, table, sigma, depth, a, b, h_x, h_xx, ell)


@njit
def surface_rhs(rhs, column, coupling, indices, indptr, surface, wall_paddle, wall_far, inner):
    """Column ``column`` of the inner levels' right-hand side ``rhs`` (reduced, columns): the walls'
    x-derivatives [m/s] on the first and last ``inner`` rows (``wall_paddle`` one value per inner
    level), minus the surface coupling S times the surface's Φ ``surface`` [m²/s]."""
    m = rhs.shape[0]
    for r in range(m):
        value = 0.0
        if r < inner:
            value = wall_paddle[r]
        elif r >= m - inner:
            value = wall_far
        acc = 0.0
        for p in range(indptr[r], indptr[r + 1]):
            acc += coupling[p] * surface[indices[p]]
        rhs[r, column] = value - acc


@njit
def surface_rates(x, phis, phis_x, eta, eta_x, depth, grid_speed, quad_x, dsig, bed, face_u, inflow, ell, g,
                  phi, phi_s, w, eta_t, phis_t, phi_t_surface):
    """The surface's rates from the inner levels' solution ``x`` (reduced, 2): the potential (column 0)
    and the response to a unit face velocity (column 1), with the face's flux correction.

    Writes Φ and Φ_σ on the grid (``phi``, ``phi_s``: nodes × levels, corrected), w = Φ_σ/D on the
    surface [m/s], η_t at fixed x [m/s], φ̃_t at fixed x [m²/s²] (``phis_x`` [m/s] gets the walls'
    conditions at the contact points) and φ_t on the surface [m²/s²] (Bernoulli). Returns the
    correction c [m/s] (the face's velocity is ``face_u`` + c), as ``PotentialFlume.rates`` states it.
    """
    nx, nz = phi.shape
    inner = x.shape[0] // nx                     # unknowns per column: levels 1 … nz − 2, or 0 … nz − 2 over a bed
    first = nz - 1 - inner
    top = nz - 1
    unit = np.empty((nx, nz))
    w_unit = np.empty(nx)
    for i in range(nx):
        for k in range(inner):
            phi[i, k + first] = x[i * inner + k, 0]
            unit[i, k + first] = x[i * inner + k, 1]
        phi[i, top] = phis[i]
        unit[i, top] = 0.0
        if first == 1:                           # a flat bed: Φ_0 from the bed row Σ_k D_0k Φ_k = 0
            acc = 0.0
            acc_u = 0.0
            for k in range(1, nz):
                acc += phi[i, k] * bed[k - 1]
                acc_u += unit[i, k] * bed[k - 1]
            phi[i, 0] = acc
            unit[i, 0] = acc_u
        acc = 0.0
        acc_u = 0.0
        for k in range(nz):
            acc += phi[i, k] * dsig[top, k]
            acc_u += unit[i, k] * dsig[top, k]
        w[i] = acc / depth[i]
        w_unit[i] = acc_u / depth[i]
    # η_t at fixed x from the potential and from the unit response, the walls' conditions at the ends
    taken = 0.0
    taken_unit = 0.0
    for i in range(nx):
        px = phis_x[i]
        pu = 0.0
        if i == 0:
            px = face_u + w[0] * eta_x[0]
            pu = 1.0 + w_unit[0] * eta_x[0]
        elif i == nx - 1:
            px = w[i] * eta_x[i]
            pu = w_unit[i] * eta_x[i]
        slope2 = 1.0 + eta_x[i] ** 2
        eta_t[i] = -eta_x[i] * px + w[i] * slope2
        unit_t = -eta_x[i] * pu + w_unit[i] * slope2
        taken += quad_x[i] * (eta_t[i] + grid_speed[i] * eta_x[i])
        taken_unit += quad_x[i] * unit_t
        w_unit[i] = unit_t                                            # kept: the unit's uptake
    correction = (inflow - ell * taken) / (ell * taken_unit)
    for i in range(nx):
        eta_t[i] += correction * w_unit[i]
        for k in range(nz):
            phi[i, k] += correction * unit[i, k]
        for k in range(nz):
            acc = 0.0
            for j in range(nz):
                acc += phi[i, j] * dsig[k, j]
            phi_s[i, k] = acc
        w[i] = phi_s[i, top] / depth[i]
    phis_x[0] = face_u + correction + w[0] * eta_x[0]
    phis_x[nx - 1] = w[nx - 1] * eta_x[nx - 1]
    for i in range(nx):
        slope2 = 1.0 + eta_x[i] ** 2
        phis_t[i] = -g * eta[i] - 0.5 * phis_x[i] ** 2 + 0.5 * w[i] ** 2 * slope2
        u_s = phis_x[i] - w[i] * eta_x[i]
        phi_t_surface[i] = -g * eta[i] - 0.5 * (u_s ** 2 + w[i] ** 2)
    return correction


@njit
def lagrange_start(pos, n, points):
    """First node of the ``points``-point Lagrange stencil at fractional node index ``pos`` among ``n``
    nodes (centred, clipped to the nodes), as :func:`labwave.twin.fd.lagrange_sample` places it."""
    start = int(np.floor(pos)) - (points // 2 - 1)
    return min(max(start, 0), n - points)


@njit
def lagrange_weight(pos, start, j, points):
    """Weight of node ``start + j`` in the ``points``-point Lagrange interpolation at ``pos`` (the
    products in :func:`labwave.twin.fd.lagrange_sample`'s order)."""
    weight = 1.0
    for k in range(points):
        if k != j:
            weight *= (pos - (start + k)) / (j - k)
    return weight


@njit
def sample(values, position, points, out):
    """``out[m, g]``: the nodal ``values[m]`` (unit spacing) at fractional node index ``position[m, g]``,
    by ``points``-point Lagrange interpolation, as :func:`labwave.twin.fd.lagrange_sample` (the same
    stencil, start clipped to the nodes, and the same products) for m sets of values at once."""
    n = values.shape[1]
    for m in range(position.shape[0]):
        for g in range(position.shape[1]):
            pos = position[m, g]
            start = lagrange_start(pos, n, points)
            acc = 0.0
            for j in range(points):
                acc += lagrange_weight(pos, start, j, points) * values[m, start + j]
            out[m, g] = acc


# ---- the banded LU (LAPACK's dgbtf2 and dgbtrs, in numba) ----------------------------------------
@njit
def band_factor(ab, kl, ku, pivots):
    """LU with partial pivoting of a band matrix in place, as LAPACK's unblocked dgbtf2 (which dgbtrf
    runs for bands narrower than its block, 32): the same steps in the same order.

    Parameters
    ----------
    ab : numpy.ndarray
        Shape (n, 2 kl + ku + 1): LAPACK's band storage, Fortran-ordered (``ab[j, kl + ku + i − j]`` is
        A[i, j]); overwritten by the factors.
    kl, ku : int
        Sub- and super-diagonals of A.
    pivots : numpy.ndarray
        Shape (n,), int: row j was swapped with ``pivots[j]`` (0-based).

    Returns
    -------
    int
        0, or 1 + the first column whose pivot is zero (singular), as LAPACK's info.
    """
    n = ab.shape[0]
    kv = kl + ku
    info = 0
    for j in range(ku + 1, min(kv, n)):                       # fill-in of the first columns
        for i in range(kv - j, kl):
            ab[j, i] = 0.0
    ju = 0
    for j in range(n):
        if j + kv < n:
            for i in range(kl):
                ab[j + kv, i] = 0.0
        km = min(kl, n - 1 - j)
        jp = 0
        biggest = abs(ab[j, kv])
        for i in range(1, km + 1):
            if abs(ab[j, kv + i]) > biggest:
                biggest = abs(ab[j, kv + i])
                jp = i
        pivots[j] = j + jp
        if ab[j, kv + jp] == 0.0:
            if info == 0:
                info = j + 1
            continue
        ju = max(ju, min(j + ku + jp, n - 1))
        if jp != 0:
            for c in range(ju - j + 1):
                swap = ab[j + c, kv + jp - c]
                ab[j + c, kv + jp - c] = ab[j + c, kv - c]
                ab[j + c, kv - c] = swap
        if km > 0:
            recip = 1.0 / ab[j, kv]
            for i in range(1, km + 1):
                ab[j, kv + i] *= recip
            for c in range(ju - j):
                col = j + 1 + c
                y = ab[col, kv - 1 - c]
                if y != 0.0:
                    temp = -y
                    for i in range(km):
                        ab[col, kv - c + i] += ab[j, kv + 1 + i] * temp
    return info


@njit
def band_solve(ab, kl, ku, pivots, b):
    """Solve A x = b in place with the factors of :func:`band_factor`, as LAPACK's dgbtrs ('N').

    ``b`` has shape (m, n): m right-hand sides, each contiguous, overwritten by the solutions.
    """
    n = ab.shape[0]
    kv = kl + ku
    for c in range(b.shape[0]):
        x = b[c]
        if kl > 0:
            for j in range(n - 1):
                lm = min(kl, n - 1 - j)
                p = pivots[j]
                if p != j:
                    swap = x[p]
                    x[p] = x[j]
                    x[j] = swap
                temp = -x[j]
                if temp != 0.0:
                    for i in range(lm):
                        x[j + 1 + i] += ab[j, kv + 1 + i] * temp
        for j in range(n - 1, -1, -1):
            if x[j] != 0.0:
                x[j] /= ab[j, kv]
                temp = x[j]
                for i in range(j - 1, max(0, j - kv) - 1, -1):
                    x[i] -= temp * ab[j, kv + i - j]


# ---- the envelope LU without pivoting (the model's solver; band_factor is its fallback) -------------
PIVOT_THRESHOLD = 0.01
"""Smallest ratio of a pivot to the largest entry below it in its column that the LU without row swaps
accepts (threshold pivoting's test); below it :func:`envelope_factor` stops and the partial-pivoting
:func:`band_factor` is used instead [-]."""


@njit
def envelope_factor(ab, kl, ku, last_row, last_column, threshold, multipliers):
    """LU without row swaps of a band matrix in place, within its envelope.

    Without swaps the factors keep the matrix's envelope: L's column j reaches row ``last_row[j]``
    (the last row whose first entry lies at or before column j) and U's row j ends at column
    ``last_column[j]`` (the last column whose first entry lies at or before row j), so each column
    costs only its own reach (the Laplace matrix's columns reach 2 nodes' levels, its band 4 at the
    walls), and the band needs no room for row swaps.

    Parameters
    ----------
    ab : numpy.ndarray
        Shape (n, kl + ku + 1): the band without LAPACK's kl rows for swaps (``ab[j, ku + i − j]`` is
        A[i, j]); overwritten by L (unit diagonal, below) and U.
    kl, ku : int
        Sub- and super-diagonals.
    last_row, last_column : numpy.ndarray
        Per column (row) j, int (0-based).
    threshold : float
        Smallest accepted |pivot| / max |entry below it| [-] (:data:`PIVOT_THRESHOLD`).
    multipliers : numpy.ndarray
        Scratch, at least kl values.

    Returns
    -------
    int
        0, or 1 + the column whose pivot failed the threshold (``ab`` is then spoilt: refill it).
    """
    n = ab.shape[0]
    for j in range(n):
        reach = last_row[j] - j
        pivot = ab[j, ku]
        biggest = 0.0
        for i in range(1, reach + 1):
            biggest = max(biggest, abs(ab[j, ku + i]))
        if not abs(pivot) >= threshold * biggest or pivot == 0.0:
            return j + 1
        recip = 1.0 / pivot
        for i in range(reach):
            v = ab[j, ku + 1 + i] * recip
            ab[j, ku + 1 + i] = v
            multipliers[i] = v
        # unsigned indices: numba then drops its negative-index wrap, and LLVM vectorises the loop
        length = np.uint64(reach)
        for c in range(j + 1, last_column[j] + 1):
            temp = -ab[c, ku + j - c]
            if temp != 0.0:
                column = np.uint64(c)
                start = np.uint64(ku + j + 1 - c)
                for i in range(length):
                    ab[column, start + i] += multipliers[i] * temp
    return 0


@njit
def envelope_solve(ab, kl, ku, last_row, first_row, b):
    """Solve A x = b in place with the factors of :func:`envelope_factor`; ``b`` shape (m, n), m = 1 or
    2 (two right-hand sides in one pass over the factors). ``first_row[j]`` is column j's first entry
    (0-based)."""
    n = ab.shape[0]
    # unsigned indices, as in envelope_factor: the loops vectorise
    if b.shape[0] == 1:
        x = b[0]
        for j in range(n):
            temp = -x[j]
            if temp != 0.0:
                row = np.uint64(j)
                below = np.uint64(j + 1)
                first = np.uint64(ku + 1)
                for i in range(np.uint64(last_row[j] - j)):
                    x[below + i] += ab[row, first + i] * temp
        for j in range(n - 1, -1, -1):
            if x[j] != 0.0:
                x[j] /= ab[j, ku]
                temp = x[j]
                row = np.uint64(j)
                top = np.uint64(first_row[j])
                first = np.uint64(ku + first_row[j] - j)
                for i in range(np.uint64(j - first_row[j])):
                    x[top + i] -= temp * ab[row, first + i]
        return
    x, y = b[0], b[1]
    for j in range(n):
        tx = -x[j]
        ty = -y[j]
        row = np.uint64(j)
        below = np.uint64(j + 1)
        first = np.uint64(ku + 1)
        for i in range(np.uint64(last_row[j] - j)):
            v = ab[row, first + i]
            x[below + i] += v * tx
            y[below + i] += v * ty
    for j in range(n - 1, -1, -1):
        pivot = ab[j, ku]
        x[j] /= pivot
        y[j] /= pivot
        tx = x[j]
        ty = y[j]
        row = np.uint64(j)
        top = np.uint64(first_row[j])
        first = np.uint64(ku + first_row[j] - j)
        for i in range(np.uint64(j - first_row[j])):
            v = ab[row, first + i]
            x[top + i] -= tx * v
            y[top + i] -= ty * v


# ---- one Runge-Kutta stage and one step, compiled -------------------------------------------------
# The arguments are grouped in tuples that PotentialFlume builds once (``_compiled_setup``):
#   grid   (flat, compact flat, coefficient, weights, table, sigma, d1 data/indices/indptr, d2 data/indices/
#           indptr, coupling indices/indptr, quad_x, quad_z, dsig, dsig2, bed, xi, last_row, last_column,
#           first_row): flat the entries' positions in LAPACK's band storage (for band_factor), compact flat
#           in the band without the rows for swaps (for envelope_factor), each followed by the coupling
#   sizes  int64 (kl, ku, LAPACK's band size, reduced unknowns, the compact band's size)
#   consts float64 (still depth d [m], g [m/s²], ρ [kg/m³], Δξ [-], far wall L [m], the LU's pivot threshold [-])
#   layer  (on, √ν · stress factor [m/s^½], Σ w_k [s^½], width [m], w_k s_k [s^-½], s_k [1/s])
#   leak   (on, gap [m], side gap [m], width [m], depth [m], back length [m], x at the stroke's start [m],
#           C_d [-], g [m/s²])
#   work   scratch arrays (see PotentialFlume._compiled_setup)
#   rec    per slot s (0 the rates of the present state, 1-3 the later stages of a step): dη/dt|ξ,
#          dφ̃/dt|ξ, d z_bed/dt, d z_mean/dt, scalars (power [W/m], dissipation [W/m], q [m²/s],
#          dη_back/dt [m/s], flux correction c [m/s], face velocity [m/s], ℓ [m], factor info), and the
#          fields w, η_x, η_t at fixed x, D, Φ on the face, u_bed, u_mean.
SCALARS = 8
"""Scalars a stage records (see the comment above)."""


@njit
def leak_discharge(leak, eta_paddle, eta_back):
    """q [m²/s] through the paddle's gaps towards the wave side, as :meth:`labwave.twin.losses.Leak.discharge`."""
    head = eta_back - eta_paddle
    wetted = leak[4] + min(eta_paddle, eta_back)
    area = leak[1]
    if np.isfinite(leak[3]):
        area = leak[1] + 2.0 * leak[2] * max(wetted, 0.0) / leak[3]
    root = np.sqrt(2.0 * leak[8] * abs(head))
    return leak[7] * area * (root if head >= 0.0 else -root)


@njit
def stage(slot, xp, u_p, a_p, eta, phis, z_bed, z_mean, eta_back, grid, sizes, consts, layer, leak, work, rec):
    """The rates of one state into ``rec``'s ``slot``: what :meth:`PotentialFlume.rates` computes
    (the same steps; the banded LU by :func:`envelope_factor`, :func:`band_factor` where a pivot
    fails its threshold)."""
    (flat, flat_compact, coefficient, weights, table, sigma, d1_data, d1_indices, d1_indptr, d2_data, d2_indices,
     d2_indptr, coupling_indices, coupling_indptr, quad_x, quad_z, dsig, dsig2, bed, xi, last_row, last_column,
     first_row, bed_x, bed_jump, bed_sigma) = grid
    (buffer, buffer_full, pivots, multipliers, rhs, rhs_t, depth, eta_x, a, b, phis_x, grid_speed, phi, phi_s, w,
     eta_t, phis_t, phi_t_surface, u_field, force, phi_t, h, h_x, h_xx) = work
    (rate_eta, rate_phis, rate_z_bed, rate_z_mean, scalars, f_w, f_eta_x, f_eta_t, f_depth, f_phi_paddle,
     f_u_bed, f_u_mean) = rec
    kl, ku, band_size, reduced, compact_size = sizes[0], sizes[1], sizes[2], sizes[3], sizes[4]
    first = sizes[5]                             # the lowest level solved for: 1 on a flat bed, 0 over a bed
    d, g, rho, dxi, length = consts[0], consts[1], consts[2], consts[3], consts[4]
    nx, nz = phi.shape
    inner = nz - 1 - first
    ell = length - xp
    if first == 0:
        bed_depth(bed_x, bed_jump, bed_sigma, d, xp, ell, xi, h, h_x, h_xx)
        fill_bed(buffer, flat_compact, coefficient, weights, table, sigma, eta, h, h_x, h_xx, ell, d1_data,
                 d1_indices, d1_indptr, d2_data, d2_indices, d2_indptr, depth, eta_x, a, b)
    else:
        fill(buffer, flat_compact, coefficient, weights, table, sigma, eta, d, ell, d1_data, d1_indices, d1_indptr,
             d2_data, d2_indices, d2_indptr, depth, eta_x, a, b)
    ab = buffer[:compact_size].reshape((reduced, compact_size // reduced))
    coupling = buffer[compact_size:]
    info = envelope_factor(ab, kl, ku, last_row, last_column, consts[5], multipliers)
    pivoted = info != 0
    if pivoted and first == 0:
        fill_bed(buffer_full, flat, coefficient, weights, table, sigma, eta, h, h_x, h_xx, ell, d1_data,
                 d1_indices, d1_indptr, d2_data, d2_indices, d2_indptr, depth, eta_x, a, b)
    elif pivoted:
        fill(buffer_full, flat, coefficient, weights, table, sigma, eta, d, ell, d1_data, d1_indices, d1_indptr,
             d2_data, d2_indices, d2_indptr, depth, eta_x, a, b)
    if pivoted:
        ab = buffer_full[:band_size].reshape((reduced, band_size // reduced))
        coupling = buffer_full[band_size:]
        info = band_factor(ab, kl, ku, pivots)
        scalars[slot, 7] = -1.0 if info == 0 else float(info)
    else:
        scalars[slot, 7] = 0.0
    if pivoted and info != 0:
        return
    face_u, q = u_p, 0.0
    if leak[0] != 0.0:
        q = leak_discharge(leak, eta[0], eta_back)
        face_u = u_p + q / depth[0]
    for i in range(nx):
        grid_speed[i] = (1.0 - xi[i]) * u_p
    csr_vector(d1_data, d1_indices, d1_indptr, phis, ell, phis_x)
    # the potential (row 0) and the response to a unit face velocity (row 1)
    rhs_cols = rhs.T
    for r in range(reduced):                     # the face's rows (its bed row, level 0, is no face row)
        rhs_cols[r, 1] = 1.0 if r < inner and r + first > 0 else 0.0
    wall = np.empty(inner)
    for k in range(inner):
        wall[k] = face_u if k + first > 0 else 0.0
    surface_rhs(rhs_cols, 0, coupling, coupling_indices, coupling_indptr, phis, wall, 0.0, inner)
    if pivoted:
        band_solve(ab, kl, ku, pivots, rhs)
    else:
        envelope_solve(ab, kl, ku, last_row, first_row, rhs)
    inflow = 0.0
    for i in range(nx):
        inflow += quad_x[i] * depth[i]
    inflow = u_p * inflow + q
    if first == 0:                               # over a bed the moving grid carries the still depth too
        acc = 0.0
        for i in range(nx):
            acc += quad_x[i] * h_x[i] * grid_speed[i]
        inflow -= ell * acc
    correction = surface_rates(rhs_cols, phis, phis_x, eta, eta_x, depth, grid_speed, quad_x, dsig, bed, face_u,
                               inflow, ell, g, phi, phi_s, w, eta_t, phis_t, phi_t_surface)
    face_u = face_u + correction
    dissipation = 0.0
    deb = 0.0
    modes = z_bed.shape[1]
    if layer[0] != 0.0 and modes > 0:
        c_stress, weight_sum, width = layer[1], layer[2], layer[3]
        rate_weights, rates = layer[4], layer[5]
        csr_product(d1_data, d1_indices, d1_indptr, phi, u_field)        # Φ_ξ on every node and level
        unknowns = nx * nz
        for i in range(nx):
            if first == 0:                       # σ_x over a bed: assemble_bed's table
                u_bed = u_field[i, 0] / ell + table[2 * unknowns + i * nz] * phi_s[i, 0]
                u_mean = 0.0
                for k in range(nz):
                    u_mean += (u_field[i, k] / ell + table[2 * unknowns + i * nz + k] * phi_s[i, k]) * quad_z[k]
            else:
                u_bed = u_field[i, 0] / ell + (-sigma[0] * a[i]) * phi_s[i, 0]
                u_mean = 0.0
                for k in range(nz):
                    u_mean += (u_field[i, k] / ell + (-sigma[k] * a[i]) * phi_s[i, k]) * quad_z[k]
            memory_bed = 0.0
            memory_mean = 0.0
            for m in range(modes):
                memory_bed += z_bed[i, m] * rate_weights[m]
                memory_mean += z_mean[i, m] * rate_weights[m]
            stress_bed = c_stress * (weight_sum * u_bed - memory_bed)
            stress_mean = c_stress * (weight_sum * u_mean - memory_mean)
            force[i] = (stress_bed + 2.0 * depth[i] / width * stress_mean) / depth[i]
            f_u_bed[slot, i] = u_bed
            f_u_mean[slot, i] = u_mean
            node = np.uint64(i)
            for m in range(np.uint64(modes)):                         # unsigned: vectorised
                rate_z_bed[slot, node, m] = u_bed - z_bed[node, m] * rates[m]
                rate_z_mean[slot, node, m] = u_mean - z_mean[node, m] * rates[m]
        acc = 0.0
        spacing = ell * dxi
        for i in range(nx):                                            # Ψ: the trapezoid rule from the face
            if i:
                acc += 0.5 * (force[i] + force[i - 1])
            psi = acc * spacing
            phis_t[i] -= psi
            phi_t_surface[i] -= psi
        if u_p != 0.0:                                                 # the memory carried by the grid
            z_x = np.empty(modes)
            for which in range(2):
                z = z_bed if which == 0 else z_mean
                target = rate_z_bed if which == 0 else rate_z_mean
                for r in range(nx):
                    for m in range(modes):
                        z_x[m] = 0.0
                    for p in range(d1_indptr[r], d1_indptr[r + 1]):
                        v = d1_data[p]
                        c = np.uint64(d1_indices[p])
                        for m in range(np.uint64(modes)):              # unsigned: vectorised
                            z_x[m] += v * z[c, m]
                    node = np.uint64(r)
                    for m in range(np.uint64(modes)):
                        target[slot, node, m] += grid_speed[r] * z_x[m] / ell
        acc = 0.0
        for i in range(nx):
            acc += quad_x[i] * (force[i] * depth[i] * f_u_mean[slot, i])
        dissipation = rho * ell * acc
    if leak[0] != 0.0:
        deb = -(q + (leak[4] + eta_back) * u_p) / (leak[5] + (xp - leak[6]))
    # φ_t for the piston's power: its own solve with the same factors
    depth0 = depth[0]
    wall_t = np.empty(inner)
    for k in range(inner):
        level = k + first
        acc = 0.0
        for j in range(nz):
            acc += phi[0, j] * dsig2[level, j]
        wall_t[k] = a_p + u_p * (acc / depth0 ** 2) if level > 0 else 0.0
    rhs_t_cols = rhs_t.T
    surface_rhs(rhs_t_cols, 0, coupling, coupling_indices, coupling_indptr, phi_t_surface, wall_t, 0.0, inner)
    if pivoted:
        band_solve(ab, kl, ku, pivots, rhs_t)
    else:
        envelope_solve(ab, kl, ku, last_row, first_row, rhs_t)
    for k in range(inner):
        phi_t[k + first] = rhs_t[0, k]
    phi_t[nz - 1] = phi_t_surface[0]
    if first == 1:
        acc = 0.0
        for k in range(1, nz):
            acc += phi_t[k] * bed[k - 1]
        phi_t[0] = acc
    pressure_sum = 0.0
    for k in range(nz):
        w_p = phi_s[0, k] / depth0
        z_k = -d + sigma[k] * depth0
        pressure = -rho * (phi_t[k] + 0.5 * (u_p ** 2 + w_p ** 2) + g * z_k)
        pressure_sum += quad_z[k] * pressure
    power = (u_p + correction) * depth0 * pressure_sum
    for i in range(nx):
        rate_eta[slot, i] = eta_t[i] + grid_speed[i] * eta_x[i]
        rate_phis[slot, i] = phis_t[i] + grid_speed[i] * phis_x[i]
        f_w[slot, i] = w[i]
        f_eta_x[slot, i] = eta_x[i]
        f_eta_t[slot, i] = eta_t[i]
        f_depth[slot, i] = depth[i]
    for k in range(nz):
        f_phi_paddle[slot, k] = phi[0, k]
    scalars[slot, 0] = power
    scalars[slot, 1] = dissipation
    scalars[slot, 2] = q
    scalars[slot, 3] = deb
    scalars[slot, 4] = correction
    scalars[slot, 5] = face_u
    scalars[slot, 6] = ell


@njit
def rk4_step(dt, motion, eta, phis, z_bed, z_mean, totals, grid, sizes, consts, layer, leak, work, rec, stages):
    """One classical RK4 step of the state (η, φ̃, the layers' memory and η_back, the work, the
    dissipated energy and the leaked volume; ``totals`` = (η_back, work, dissipated, leaked)), all in
    place, as :meth:`PotentialFlume.step`: slot 0 of ``rec`` holds the present rates on entry and the
    new state's rates on return. ``motion`` (3, 3): the piston's x, u, a at t, t + dt/2 and t + dt.

    Returns 0, or the failed factorisation's info in stage 1–3 (the state then is the step's start);
    a failure in the new state's rates (the last call of :func:`stage`) returns 0 with the step taken
    and the info in ``rec``'s ``scalars[0, 7]``.
    """
    (e, p, zb, zm, column, column_rates, eta_new, h, h_x, h_xx) = stages
    d, length = consts[0], consts[4]
    rate_eta, rate_phis, rate_z_bed, rate_z_mean, scalars = rec[0], rec[1], rec[2], rec[3], rec[4]
    nx = eta.size
    modes = z_bed.shape[1]
    with_aux = layer[0] != 0.0 or leak[0] != 0.0
    over_bed = sizes[5] == 0
    xi, bed_x, bed_jump, bed_sigma = grid[19], grid[23], grid[24], grid[25]
    ell0 = length - motion[0, 0]
    if over_bed:
        # the water column ℓ (h + η) at fixed ξ, whose rate gains ℓ h_x ẋ (the grid moves over the bed)
        bed_depth(bed_x, bed_jump, bed_sigma, d, motion[0, 0], ell0, xi, h, h_x, h_xx)
        for i in range(nx):
            column[i] = ell0 * (h[i] + eta[i])
            column_rates[0, i] = (ell0 * rate_eta[0, i] - motion[0, 1] * (h[i] + eta[i])
                                  + ell0 * h_x[i] * (1.0 - xi[i]) * motion[0, 1])
    else:
        for i in range(nx):
            column[i] = ell0 * (d + eta[i])
            column_rates[0, i] = ell0 * rate_eta[0, i] - motion[0, 1] * (d + eta[i])
    eb = totals[0]
    for s in range(1, 4):
        f = dt if s == 3 else 0.5 * dt
        row = 2 if s == 3 else 1
        ell = length - motion[row, 0]
        if over_bed:
            bed_depth(bed_x, bed_jump, bed_sigma, d, motion[row, 0], ell, xi, h, h_x, h_xx)
        for i in range(nx):
            e[i] = (column[i] + f * column_rates[s - 1, i]) / ell - (h[i] if over_bed else d)
            p[i] = phis[i] + f * rate_phis[s - 1, i]
            for m in range(modes):
                zb[i, m] = z_bed[i, m] + f * rate_z_bed[s - 1, i, m]
                zm[i, m] = z_mean[i, m] + f * rate_z_mean[s - 1, i, m]
        eb_s = eb + f * scalars[s - 1, 3] if with_aux else eb
        stage(s, motion[row, 0], motion[row, 1], motion[row, 2], e, p, zb, zm, eb_s, grid, sizes, consts, layer,
              leak, work, rec)
        if scalars[s, 7] > 0.0:
            return int(scalars[s, 7])
        if over_bed:
            for i in range(nx):
                column_rates[s, i] = (ell * rate_eta[s, i] - motion[row, 1] * (h[i] + e[i])
                                      + ell * h_x[i] * (1.0 - xi[i]) * motion[row, 1])
        else:
            for i in range(nx):
                column_rates[s, i] = ell * rate_eta[s, i] - motion[row, 1] * (d + e[i])
    sixth = dt / 6.0
    ell_end = length - motion[2, 0]
    if over_bed:
        bed_depth(bed_x, bed_jump, bed_sigma, d, motion[2, 0], ell_end, xi, h, h_x, h_xx)
    for i in range(nx):
        eta_new[i] = (column[i] + sixth * (column_rates[0, i] + 2.0 * column_rates[1, i]
                                           + 2.0 * column_rates[2, i] + column_rates[3, i])) / ell_end \
            - (h[i] if over_bed else d)
        phis[i] = phis[i] + sixth * (rate_phis[0, i] + 2.0 * rate_phis[1, i] + 2.0 * rate_phis[2, i]
                                     + rate_phis[3, i])
        eta[i] = eta_new[i]
    totals[1] = totals[1] + sixth * (scalars[0, 0] + 2.0 * scalars[1, 0] + 2.0 * scalars[2, 0] + scalars[3, 0])
    if with_aux:
        for i in range(nx):
            for m in range(modes):
                z_bed[i, m] = z_bed[i, m] + sixth * (rate_z_bed[0, i, m] + 2.0 * rate_z_bed[1, i, m]
                                                     + 2.0 * rate_z_bed[2, i, m] + rate_z_bed[3, i, m])
                z_mean[i, m] = z_mean[i, m] + sixth * (rate_z_mean[0, i, m] + 2.0 * rate_z_mean[1, i, m]
                                                       + 2.0 * rate_z_mean[2, i, m] + rate_z_mean[3, i, m])
        totals[0] = eb + sixth * (scalars[0, 3] + 2.0 * scalars[1, 3] + 2.0 * scalars[2, 3] + scalars[3, 3])
        totals[2] = totals[2] + sixth * (scalars[0, 1] + 2.0 * scalars[1, 1] + 2.0 * scalars[2, 1] + scalars[3, 1])
        totals[3] = totals[3] + sixth * (scalars[0, 2] + 2.0 * scalars[1, 2] + 2.0 * scalars[2, 2] + scalars[3, 2])
    stage(0, motion[2, 0], motion[2, 1], motion[2, 2], eta, phis, z_bed, z_mean, totals[0], grid, sizes, consts,
          layer, leak, work, rec)
    return 0


@njit
def check_values(eta, w, depth, eta_x, ell, xi, still_depth, runup_depths, local, over_bed, out):
    """What :meth:`PotentialFlume._check` judges, into ``out``: (1 if η and w are finite else 0, the
    lowest depth D/d, its node, the largest |η_x| in the open tank (0 if none), its node, the highest
    η/d in the open tank (−inf if none), its node); the open tank is farther than ``runup_depths`` depths
    from either wall. ``over_bed``: the highest crest is η/h with ``local`` the still depth h on the
    nodes [m] (unread on a flat bed)."""
    n = eta.size
    finite = 1.0
    lowest = np.inf
    i_low = 0
    slope = 0.0
    i_slope = 0
    highest = -np.inf
    i_high = 0
    half = 0.5 * ell
    for i in range(n):
        if not (np.isfinite(eta[i]) and np.isfinite(w[i])):
            finite = 0.0
        if depth[i] < lowest:
            lowest = depth[i]
            i_low = i
        if abs(ell * (xi[i] - 0.5)) < half - runup_depths * still_depth:
            if abs(eta_x[i]) > slope:
                slope = abs(eta_x[i])
                i_slope = i
            if over_bed:
                if eta[i] / local[i] > highest:
                    highest = eta[i] / local[i]
                    i_high = i
            elif eta[i] > highest:
                highest = eta[i]
                i_high = i
    out[0] = finite
    out[1] = lowest / still_depth
    out[2] = i_low
    out[3] = slope
    out[4] = i_slope
    out[5] = highest if over_bed else highest / still_depth
    out[6] = i_high


@njit
def energy_volume(rec, slot, eta, phis, quad_x, quad_z, consts, moved):
    """∫η dx [m²] and the energy [J/m] of the state whose rates are in ``rec``'s ``slot``, as
    :meth:`PotentialFlume.volume` and :meth:`PotentialFlume.energy`; ``moved`` = X_p − X_p(0) [m]."""
    scalars, f_eta_t, f_depth, f_phi_paddle = rec[4], rec[7], rec[8], rec[9]
    d, g, rho = consts[0], consts[1], consts[2]
    ell = scalars[slot, 6]
    surface = 0.0
    square = 0.0
    volume = 0.0
    for i in range(eta.size):
        surface += quad_x[i] * (phis[i] * f_eta_t[slot, i])
        square += quad_x[i] * eta[i] ** 2
        volume += quad_x[i] * eta[i]
    face = 0.0
    for k in range(quad_z.size):
        face += quad_z[k] * f_phi_paddle[slot, k]
    kinetic = 0.5 * rho * (ell * surface - scalars[slot, 5] * f_depth[slot, 0] * face)
    potential = 0.5 * rho * g * (ell * square + d ** 2 * moved)
    return ell * volume, kinetic + potential


@njit
def record_samples(eta0, eta1, rate0, rate1, t0, t1, times, positions, k_first, k_stop, eta_rec):
    """The gauges at samples ``k_first`` … ``k_stop`` − 1 within a step from ``t0`` to ``t1`` [s]:
    cubic Hermite interpolation in time of the nodes' η (values and rates at the step's ends) and
    6-point Lagrange interpolation in space at the fractional node ``positions[k, gauge]``, as
    :func:`labwave.twin.potential.hermite` and :func:`sample` do; into ``eta_rec[gauge, k]``."""
    n = eta0.size
    step = t1 - t0
    for k in range(k_first, k_stop):
        theta = min(1.0, (times[k] - t0) / step)
        h00 = (1.0 + 2.0 * theta) * (1.0 - theta) ** 2
        h10 = theta * (1.0 - theta) ** 2
        h01 = theta ** 2 * (3.0 - 2.0 * theta)
        h11 = theta ** 2 * (theta - 1.0)
        for gauge in range(positions.shape[1]):
            pos = positions[k, gauge]
            start = lagrange_start(pos, n, 6)
            acc = 0.0
            for j in range(6):
                node = start + j
                value = h00 * eta0[node] + h10 * step * rate0[node] + h01 * eta1[node] + h11 * step * rate1[node]
                acc += lagrange_weight(pos, start, j, 6) * value
            eta_rec[gauge, k] = acc


@njit
def advance(steps, dt, t, motion, x_paddle0, eta, phis, z_bed, z_mean, totals, grid, sizes, consts, layer, leak,
            work, rec, stages, limits, times, positions, progress, eta_rec, history, checks, previous):
    """Up to ``steps`` RK4 steps (:func:`rk4_step`) from time ``t`` [s], recording after each the gauges
    at the DAQ samples it passed (:func:`record_samples`) and a row of ``history`` (t, ∫η dx, energy,
    work, |flux correction|), and stopping at the first state that :func:`check_values` flags
    (``limits``: the smallest D/d, the largest open-tank slope, the highest open-tank η/d, η/h over a bed).

    ``motion`` (steps, 3, 3): the piston's x, u, a at each step's start, middle and end. ``progress``
    int64 (steps done, next sample, the failed factorisation's info: > 0 in a stage of the step, which
    leaves the state at the step's start, < 0 in the rates of the new state, after the step was taken;
    1 if the last step was flagged).
    ``previous`` (2, nodes) scratch: η and its rate at the step's start.
    """
    xi = grid[19]
    quad_x, quad_z = grid[14], grid[15]
    f_w, f_eta_x, f_depth = rec[5], rec[6], rec[8]
    rate_eta, scalars = rec[0], rec[4]
    n_samples = times.size
    d = consts[0]
    for s in range(steps):
        for i in range(eta.size):
            previous[0, i] = eta[i]
            previous[1, i] = rate_eta[0, i]
        info = rk4_step(dt, motion[s], eta, phis, z_bed, z_mean, totals, grid, sizes, consts, layer, leak, work,
                        rec, stages)
        if info == 0 and scalars[0, 7] > 0.0:            # the new state's rates failed: the step is taken
            info = -int(scalars[0, 7])
        t1 = t + dt
        progress[0] += 1
        if info != 0:
            progress[2] = info
            return
        check_values(eta, f_w[0], f_depth[0], f_eta_x[0], scalars[0, 6], xi, d, limits[3], work[21],
                     sizes[5] == 0, checks)                # work[21]: the new state's still depth h (stage 0)
        if checks[0] == 0.0 or checks[1] < limits[0] or checks[3] > limits[1] or checks[5] > limits[2]:
            progress[3] = 1
            return
        k_first = progress[1]
        k_stop = k_first
        while k_stop < n_samples and times[k_stop] <= t1 + 1e-9 * dt:
            k_stop += 1
        if k_stop > k_first:
            record_samples(previous[0], eta, previous[1], rate_eta[0], t, t1, times, positions, k_first, k_stop,
                           eta_rec)
            progress[1] = k_stop
        volume, energy = energy_volume(rec, 0, eta, phis, quad_x, quad_z, consts, motion[s, 2, 0] - x_paddle0)
        row = progress[0]
        history[row, 0] = t1
        history[row, 1] = volume
        history[row, 2] = energy
        history[row, 3] = totals[1]
        history[row, 4] = abs(scalars[0, 4])
        t = t1
