"""Compiled kernel of the potential-flow model's Laplace matrix (:mod:`labwave.twin.potential`).

The matrix has the same sparsity at every stage; only its values move with the surface and
the tank's length. Its entries are listed once (``PotentialFlume._pattern``): per entry a
stencil weight, the coefficient that scales it (a kind and a row: an index into a table of
seven coefficients per unknown) and its flat position in LAPACK's band storage, where entries on
the same position are summed. :func:`assemble` fills the table and the band in one pass, without
numpy's temporaries; it gives the numpy path it replaces (a coefficient table, ``take`` and
``bincount``, kept in the tests as its reference) to the last bit: the same products, summed in
the same order.

Compiled with ``cache=True`` (once, reused by later processes) and without ``fastmath``.
"""

from __future__ import annotations

import numba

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
