"""Which implementation of the ingest's passes runs: the numba kernels or their numpy twins."""

from __future__ import annotations


def kernels(numba: bool = True):
    """The module of the ingest's passes (``scan``, ``arrival``, ``time_steps``, ``good_mean``,
    ``subtract_level``, one signature each in both).

    Parameters
    ----------
    numba : bool
        True: :mod:`labwave.gauges._kernels` (imported here, on first use, with numba); False: the
        plain-numpy twins of :mod:`labwave.gauges._reference`, which the tests compare them with.

    Returns
    -------
    module
    """
    if numba:
        from labwave.gauges import _kernels

        return _kernels
    from labwave.gauges import _reference

    return _reference
