"""The potential model's compiled assembly against the numpy path it replaced: the same band, bit for bit."""

import numpy as np
import pytest

from labwave.twin import _potential_kernels as kernels
from labwave.twin.fd import FixedWall
from labwave.twin.potential import PotentialFlume


def numpy_band(flume, eta, ell):
    """The Laplace matrix's band by a coefficient table, ``take`` and ``bincount`` (the numpy reference)."""
    depth = flume.depth + eta
    eta_x = flume.d1 @ eta / ell
    eta_xx = flume.d2 @ eta / ell ** 2
    a = (eta_x / depth)[:, None]
    sig = flume.sigma[None, :]
    s_x = -sig * a
    coeff = np.empty((7, flume.unknowns))
    coeff[0] = 1.0
    coeff[1] = 1.0 / ell
    coeff[2] = s_x.ravel()
    coeff[3] = 1.0 / ell ** 2
    coeff[4] = (2.0 * s_x / ell).ravel()
    coeff[5] = (s_x ** 2 + 1.0 / depth[:, None] ** 2).ravel()
    coeff[6] = (sig * (2.0 * a ** 2 - (eta_xx / depth)[:, None])).ravel()
    values = flume._weights * coeff.ravel().take(flume._coefficient)
    return np.bincount(flume._flat, weights=values, minlength=flume._band_size)


@pytest.mark.parametrize("nodes, levels", [(41, 6), (97, 8)])
def test_compiled_band_equals_the_numpy_band(nodes, levels):
    flume = PotentialFlume(6.0, 0.3, nodes, levels, FixedWall(0.0))
    x = flume.xi * 6.0
    eta = 0.09 * np.exp(-((x - 2.1) / 0.5) ** 2) - 0.01 * np.sin(3.0 * x)
    ell = 5.7
    band = np.full(flume._band_size, np.nan)                          # every value must be written
    table = np.empty(7 * flume.unknowns)
    depth = flume.depth + eta
    a = flume.d1 @ eta / ell / depth
    kernels.assemble(band, flume._flat, flume._coefficient, flume._weights, table, flume.sigma,
                     a, flume.d2 @ eta / ell ** 2 / depth, depth, ell)
    reference = numpy_band(flume, eta, ell)
    assert np.count_nonzero(reference) > 10 * flume.unknowns
    np.testing.assert_array_equal(band, reference)


def test_factorisation_solves_the_assembled_matrix():
    """The LU and the solve against a dense solve of the numpy path's matrix (unpacked from the band)."""
    flume = PotentialFlume(3.0, 0.3, 25, 6, FixedWall(0.0))
    eta = 0.05 * np.cos(2.0 * np.pi * flume.xi)
    ell = 3.0
    band = numpy_band(flume, eta, ell).reshape(flume._band_shape, order="F")
    n, kl, ku = flume.unknowns, flume.kl, flume.ku
    dense = np.zeros((n, n))
    for j in range(n):
        for i in range(max(0, j - ku), min(n, j + kl + 1)):
            dense[i, j] = band[kl + ku + i - j, j]
    rhs = flume._rhs(np.sin(3.0 * flume.xi), 0.2, -0.1)
    lu, piv, _ = flume._factorise(eta, ell)
    phi = flume._solve(lu, piv, rhs[:, None])[0]
    np.testing.assert_allclose(phi.ravel(), np.linalg.solve(dense, rhs), rtol=0, atol=1e-11)


def test_compiled_derivatives_equal_scipys_products():
    flume = PotentialFlume(6.0, 0.3, 41, 6, FixedWall(0.0))
    rng = np.random.default_rng(3)
    for values in (rng.normal(size=41), rng.normal(size=(41, 6)), rng.normal(size=(41, 2))):
        for matrix in (flume.d1, flume.d2):
            np.testing.assert_array_equal(flume._derivative(matrix, values), matrix @ values)
