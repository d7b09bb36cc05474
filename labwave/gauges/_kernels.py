"""numba kernels of the ingest: passes over channel-major arrays.

Each kernel has a plain-numpy twin of the same name and signature in
:mod:`labwave.gauges._reference`, which the tests compare it with. This module
is imported only by the functions that run a kernel (through
:func:`labwave.gauges._backend.kernels`), so that importing :mod:`labwave.gauges`
does not import numba.

The ingest makes one pass over each channel's raw values: :func:`scan` writes
the calibrated values η_cal = clip(gain · raw + offset, lo, hi) into the array
that the dataset keeps as ``eta``, and finds on the way the flags, the counts,
whether the channel varies at all, and the wave's arrival, from which the
still-water window follows. :func:`arrival` and :func:`good_mean` then
read η_cal (the window's end and the still-water level), and :func:`subtract_level`
takes that level off in place while the row is still in cache. The kernels release the GIL
(``nogil=True``): :func:`labwave.gauges.channels.channel_passes` does a long
record's channels in one Python thread per CPU (:func:`labwave.gauges.channels.threads_for`
says how many; numba's own ``prange`` saves no wall time on the one-hour benchmark file).
Arrays and scalars only; ``cache=True``. The quality bits the kernels write are arguments
(from :data:`labwave.gauges.schema.QUALITY_FLAGS`), never constants of this module: numba
freezes a global into the cached machine code.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True, nogil=True)
def arrival(cal, base, threshold, peak, block):
    """Per channel, where the first wave arrives and where it crests, in blocks of ``block`` samples.

    Parameters
    ----------
    cal : float32[:, :] or float64[:, :]  (channel, sample)
        Calibrated values [m] (NaN where missing).
    base, threshold : float64[:]
        A first still-water estimate [m], and the block mean of |cal − base| (NaN as 0) that
        counts as a wave [m].
    peak : int64[:]
        The block of the record's largest departure.
    block : int

    Returns
    -------
    first, crest : int64[:]
        ``first``: the first block ≤ peak[j] whose mean exceeds threshold[j] (−1: none).
        ``crest``: peak[j] when every block from ``first`` to it exceeds the threshold (the
        largest departure belongs to the first wave); else the block of the largest mean between
        ``first`` and the first block that does not (a record of several waves, the first not
        the largest). −1 where ``first`` is.
    """
    m, n = cal.shape
    first = np.full(m, -1, dtype=np.int64)
    crest = np.full(m, -1, dtype=np.int64)
    for j in range(m):
        b = base[j]
        best = -1.0
        k = 0
        for s0 in range(0, min((peak[j] + 1) * block, n), block):
            acc = 0.0
            end = min(s0 + block, n)
            for i in range(s0, end):
                v = cal[j, i]
                if not math.isnan(v):  # NaN where the raw value was not finite
                    acc += abs(v - b)
            mean = acc / (end - s0)
            if first[j] < 0:
                if mean > threshold[j]:
                    first[j] = k
                    best = mean
                    crest[j] = k
            elif mean > threshold[j]:
                if mean > best:
                    best = mean
                    crest[j] = k
            else:  # the first wave has passed before the largest departure
                break
            k += 1
        else:
            if first[j] >= 0:
                crest[j] = peak[j]
    return first, crest


@njit(cache=True, nogil=True)
def scan(values, gain, offset, lo, hi, tol, base, floor, block, bits, quality, stats, peak, cal):
    """One pass over the raw values: calibrate, flag, count, and find the largest departure.

    Parameters
    ----------
    values : float64[:, :]  (channel, sample)
        Raw values (read only; NaN or ±inf cells are flagged missing).
    gain, offset : float64[:]
        η_cal = gain · raw + offset, per channel (gain already includes the unit factor).
    lo, hi, tol : float64[:]
        Range limits [m] (±inf when unknown) and the tolerance at the limit [m]: a value
        within ``tol`` of a limit is flagged clipped.
    base : float64[:]
        A first still-water estimate per channel [m] (for the departure).
    floor : float64[:]
        Smallest spread [m] of the calibrated (clipped) values for the channel to count as varying.
    block : int
        Samples per block of the departure's block means.
    bits : int16[2]
        The quality bits of a missing and of a clipped sample (``QUALITY_FLAGS["missing"]``,
        ``QUALITY_FLAGS["clipped"]``).
    quality : int16[:, :]
        Flags, OR-ed with ``bits[0]`` where raw is not finite and ``bits[1]`` at a range limit
        (other samples are not written).
    stats : float64[:, 4]
        Per channel: finite samples, samples flagged missing here, samples flagged clipped, and
        1.0 when the largest minus the smallest calibrated value reaches ``floor`` (else 0.0).
    peak : float64[:, 2]
        Per channel: the largest block mean of |η_cal − base| (missing samples count as 0;
        blocks of ``block`` samples from the first, the last one shorter) and its block index.
    cal : float32[:, :] or float64[:, :]  (channel, sample)
        Written once: η_cal = clip(gain · raw + offset, lo, hi) [m] (computed in float64, stored in
        ``cal``'s dtype: the ingest's is float32, the dataset's ``eta``), NaN where raw is not finite.

    Each channel is done in stretches of whole blocks that stay in cache: a branch-free loop
    (one the compiler vectorises) for |η_cal − base| and the counts; the flags only in a
    stretch that has something to flag; the spread only until it reaches ``floor`` (the
    first stretch, for a live channel); then the block sums, each in file order.
    """
    m, n = values.shape
    missing_bit = bits[0]
    clipped_bit = bits[1]
    per = block * max(1, 4096 // block)  # samples per stretch: whole blocks, small enough for cache
    dev = np.empty(per)
    sums = np.empty(per // block)
    for j in range(m):
        g = gain[j]
        o = offset[j]
        upper = hi[j]
        lower = lo[j]
        top = upper - tol[j]
        bottom = lower + tol[j]
        b = base[j]
        missing = 0
        clipped = 0
        best = -1.0
        best_k = 0
        cut = -math.inf  # a block sum below this cannot give a mean above ``best``
        low = math.inf
        high = -math.inf
        varies = False
        for s0 in range(0, n, per):
            raw = values[j, s0: s0 + per]
            out = cal[j, s0: s0 + per]
            size = raw.size
            miss = 0
            clip = 0
            for i in range(size):
                v = raw[i]
                fin = abs(v) < math.inf
                c = g * v + o
                x = c if c >= lower else lower
                x = x if x <= upper else upper
                out[i] = x if fin else math.nan
                dev[i] = abs(x - b) if fin else 0.0
                miss += not fin
                clip += fin & ((c >= top) | (c <= bottom))
            if miss or clip:
                flags = quality[j, s0: s0 + per]
                for i in range(size):
                    v = raw[i]
                    if not abs(v) < math.inf:
                        flags[i] |= missing_bit
                    else:
                        c = g * v + o
                        if c >= top or c <= bottom:
                            flags[i] |= clipped_bit
                missing += miss
                clipped += clip
            if not varies:
                for i in range(size):
                    v = raw[i]
                    if abs(v) < math.inf:
                        c = g * v + o
                        x = c if c >= lower else lower
                        x = x if x <= upper else upper
                        low = min(low, x)
                        high = max(high, x)
                varies = high - low >= floor[j]
            # block sums of |cal - base| (missing as 0), each block summed in file order, in a
            # branch-free loop (for the ingest's block of 5 without an inner loop, which the
            # compiler vectorises: 3.4 ms for the hour's 16 channels in cache, 4.3 ms with the inner
            # loop); then the mean, only for a sum that can beat the best mean so far
            n_full = size // block
            if block == 5:
                for k in range(n_full):
                    i = 5 * k
                    sums[k] = (((dev[i] + dev[i + 1]) + dev[i + 2]) + dev[i + 3]) + dev[i + 4]
            else:
                for k in range(n_full):
                    a = 0.0
                    for i in range(k * block, (k + 1) * block):
                        a += dev[i]
                    sums[k] = a
            for k in range(n_full):
                a = sums[k]
                if a >= cut:
                    mean = a / block
                    if mean > best:
                        best = mean
                        best_k = s0 // block + k
                        cut = best * block * (1.0 - 1e-12)
            if n_full * block < size:  # a shorter last block
                a = 0.0
                for e in range(n_full * block, size):
                    a += dev[e]
                mean = a / (size - n_full * block)
                if mean > best:
                    best = mean
                    best_k = s0 // block + n_full
                    cut = best * block * (1.0 - 1e-12)
        stats[j, 0] = n - missing
        stats[j, 1] = missing
        stats[j, 2] = clipped
        stats[j, 3] = 1.0 if varies else 0.0
        peak[j, 0] = best
        peak[j, 1] = best_k


@njit(cache=True, nogil=True)
def subtract_level(cal, level):
    """``cal`` −= ``level`` in place (one channel, 1-D), in float64, stored in ``cal``'s dtype: numpy's
    ``np.subtract(cal, level, out=cal)`` with a float64 level, without its buffered casts (float32
    ``eta``: a quarter of the time)."""
    for i in range(cal.size):
        cal[i] = cal[i] - level


@njit(cache=True, nogil=True)
def good_mean(cal, flags):
    """Mean of ``cal`` [m] over the samples whose ``flags`` are 0, and their number (NaN and 0 when
    there are none); one channel: ``cal`` (float32 or float64, summed in float64) and ``flags`` 1-D."""
    total = 0.0
    count = 0
    for i in range(cal.size):
        if flags[i] == 0:
            total += cal[i]
            count += 1
    return (total / count if count else math.nan), count


@njit(cache=True, nogil=True)
def time_steps(t, rate, gap_tol, near_tol):
    """One pass over a time column: the first backward step, the irregular steps, the regular ones.

    Parameters
    ----------
    t : float64[:]
        Time [s] (finite).
    rate : float
        Sample rate [Hz].
    gap_tol, near_tol : float
        A step with |dt · rate − 1| above ``gap_tol`` is irregular; one at or below ``near_tol``
        counts as regular.

    Returns
    -------
    back : int
        Index i of the first sample with t[i] − t[i − 1] ≤ 0 (−1: none).
    gaps : int64[:]
        Indices i (ascending) of the samples after an irregular step.
    near : int
        Number of regular steps.
    """
    n = t.size
    # counts first, in a branch-free loop the compiler vectorises; the indices only where there are any
    irregular = 0
    near = 0
    backward = 0
    for i in range(1, n):
        d = t[i] - t[i - 1]
        off = abs(d * rate - 1.0)
        irregular += off > gap_tol
        near += off <= near_tol
        backward += d <= 0
    back = -1
    if backward:
        for i in range(1, n):
            if t[i] - t[i - 1] <= 0:
                back = i
                break
    gaps = np.empty(irregular, dtype=np.int64)
    if irregular:
        count = 0
        for i in range(1, n):
            if abs((t[i] - t[i - 1]) * rate - 1.0) > gap_tol and count < irregular:
                gaps[count] = i
                count += 1
    return back, gaps, near
