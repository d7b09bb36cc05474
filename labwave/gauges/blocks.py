"""Block means of a record's departure from still water: the smoothed signal the arrival search reads.

Shared by the still-water step (:mod:`labwave.gauges.stillwater`) and the numpy twins of the
kernels (:mod:`labwave.gauges._reference`).
"""

from __future__ import annotations

import numpy as np


def block_departure(cal, base, block):
    """Block means of |cal − base| (NaN as 0) over blocks of ``block`` samples, the last one shorter.

    Parameters
    ----------
    cal : numpy.ndarray, shape (n_channel, n)
        Calibrated values [m] (NaN where missing).
    base : numpy.ndarray, shape (n_channel,)
        Still-water estimate [m].
    block : int
        Samples per block.

    Returns
    -------
    numpy.ndarray, shape (n_channel, ceil(n / block))
        The block means [m].
    """
    dev = np.abs(cal - base[:, None])
    dev[np.isnan(dev)] = 0.0
    m, n = dev.shape
    k = -(-n // block)
    padded = np.zeros((m, k * block))
    padded[:, :n] = dev
    sizes = np.full(k, block)
    sizes[-1] = n - (k - 1) * block
    return padded.reshape(m, k, block).sum(axis=2) / sizes
