"""Plain-numpy twins of the numba kernels of :mod:`labwave.gauges._kernels`: the same names,
arguments and results, written for clarity rather than speed. The tests compare each kernel with
its twin; the ingest runs them when asked for the numpy path (``numba=False`` of its steps).
"""

from __future__ import annotations

import math

import numpy as np

from labwave.gauges.blocks import block_departure


def scan(values, gain, offset, lo, hi, tol, base, floor, block, bits, quality, stats, peak, cal):
    """Twin of :func:`labwave.gauges._kernels.scan`: calibrated values, flags, counts, spread and
    the largest block departure."""
    bad = ~np.isfinite(values)
    quality[bad] |= bits[0]
    raw_cal = np.where(bad, np.nan, values) * gain[:, None] + offset[:, None]
    with np.errstate(invalid="ignore"):
        at_limit = (raw_cal >= (hi - tol)[:, None]) | (raw_cal <= (lo + tol)[:, None])
    quality[at_limit] |= bits[1]
    cal_values = np.minimum(np.maximum(raw_cal, lo[:, None]), hi[:, None])
    cal[...] = cal_values
    finite = np.isfinite(cal_values)
    stats[:, 0] = finite.sum(axis=1)
    stats[:, 1] = bad.sum(axis=1)
    stats[:, 2] = at_limit.sum(axis=1)
    spread = (np.where(finite, cal_values, -np.inf).max(axis=1)
              - np.where(finite, cal_values, np.inf).min(axis=1))
    stats[:, 3] = spread >= floor
    smooth = block_departure(cal_values, base, block)
    index = np.argmax(smooth, axis=1)
    peak[:, 0] = smooth[np.arange(cal_values.shape[0]), index]
    peak[:, 1] = index


def arrival(cal, base, threshold, peak, block):
    """Twin of :func:`labwave.gauges._kernels.arrival`."""
    smooth = block_departure(cal, base, block)
    first = np.full(cal.shape[0], -1, dtype=np.int64)
    crest = np.full(cal.shape[0], -1, dtype=np.int64)
    for j in range(cal.shape[0]):
        above = smooth[j, : peak[j] + 1] > threshold[j]
        if not above.any():
            continue
        first[j] = np.argmax(above)
        below = np.flatnonzero(~above[first[j]:])
        if below.size:  # the first wave passes before the largest departure: its own crest
            crest[j] = first[j] + np.argmax(smooth[j, first[j]: first[j] + below[0]])
        else:
            crest[j] = peak[j]
    return first, crest


def time_steps(t, rate, gap_tol, near_tol):
    """Twin of :func:`labwave.gauges._kernels.time_steps`."""
    dt = np.diff(t)
    back = np.flatnonzero(dt <= 0)
    with np.errstate(over="ignore", invalid="ignore"):  # as the kernel: an inf step is irregular
        off = np.abs(dt * rate - 1.0)
    return (int(back[0]) + 1 if back.size else -1, np.flatnonzero(off > gap_tol) + 1,
            int(np.count_nonzero(off <= near_tol)))


def good_mean(cal, flags):
    """Twin of :func:`labwave.gauges._kernels.good_mean` (numpy's mean sums pairwise where the
    kernel sums in order: the two differ in the last bits)."""
    good = flags == 0
    count = int(np.count_nonzero(good))
    return (float(np.mean(cal[good], dtype=np.float64)) if count else math.nan), count


def subtract_level(cal, level):
    """Twin of :func:`labwave.gauges._kernels.subtract_level`: numpy's float64 subtraction in place."""
    np.subtract(cal, level, out=cal)
