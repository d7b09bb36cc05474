"""Still water: the head statistics of a record, the quiet window before the wave arrives, and the
still-water level of each channel (the mean of its good calibrated samples in that window)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from labwave.errors import IngestError
from labwave.gauges._backend import kernels
from labwave.gauges.blocks import block_departure
from labwave.gauges.readers.recording import RawRecording

#: samples per block of the block means of |η − still water| used to find the wave's arrival
ARRIVAL_BLOCK = 5


def nanmedian_rows(a: np.ndarray) -> np.ndarray:
    """Lower median of the finite values of each row (NaN for a row with none), by partial sorts:
    one for all the rows when every value is finite (the usual case), else one per row."""
    finite = np.isfinite(a)
    count = finite.sum(axis=1)
    width = a.shape[1]
    if width and (count == width).all():
        return np.partition(a, (width - 1) // 2, axis=1)[:, (width - 1) // 2]
    out = np.full(a.shape[0], np.nan)
    for j in np.flatnonzero(count):  # (a loop over the channels, not the samples)
        row = a[j][finite[j]]
        k = (row.size - 1) // 2
        out[j] = np.partition(row, k)[k]
    return out


def head_statistics(values, gain, offset):
    """A still-water estimate and the noise of each channel, from the first tenth of the raw record.

    Non-finite samples (and the differences that touch them) are left out of the medians.

    Parameters
    ----------
    values : numpy.ndarray, shape (n_channel, n)
        Raw values, in the file's units.
    gain, offset : numpy.ndarray, shape (n_channel,)
        Calibration per file unit [m per file unit] and [m].

    Returns
    -------
    base : numpy.ndarray, shape (n_channel,)
        Calibrated median of the head [m] (0 for a channel with nothing readable).
    noise : numpy.ndarray, shape (n_channel,)
        Standard deviation of the sample noise [m], from the median absolute deviation of
        consecutive differences (0 where none is readable).
    """
    m, n = values.shape
    n0 = max(10, n // 10)
    step = max(1, n0 // 5000)  # the medians need a few thousand samples, not all of them
    head = values[:, :n0]
    base = nanmedian_rows(head[:, ::step])
    if not np.isfinite(base).all():  # a channel with nothing readable in its head: the whole record's
        base = np.where(np.isfinite(base), base, nanmedian_rows(values[:, :: max(1, n // 5000)]))
    with np.errstate(invalid="ignore"):  # inf - inf (two inf cells in a row): NaN, left out
        diffs = np.diff(head[:, :5001], axis=1)  # consecutive differences of the first 5000 samples
        noise = 1.4826 * nanmedian_rows(np.abs(diffs - nanmedian_rows(diffs)[:, None])) / math.sqrt(2.0)
    base = np.where(np.isfinite(base), gain * base + offset, 0.0)
    noise = np.where(np.isfinite(noise), np.abs(gain) * noise, 0.0)
    return base, noise


def windows(time, cal, base, noise, peak, peak_i, sample_rate_hz, resolution, *, numba=True):
    """Still-water windows from the departure peaks of the calibrated values (see :func:`quiet_window`).

    Parameters
    ----------
    time : numpy.ndarray, shape (n,)
        Time [s].
    cal : numpy.ndarray, shape (n_channel, n)
        Calibrated values [m] (NaN where missing).
    base, noise : numpy.ndarray, shape (n_channel,)
        From :func:`head_statistics` [m].
    peak : numpy.ndarray, shape (n_channel,)
        The largest block mean of |cal − base| [m].
    peak_i : numpy.ndarray, shape (n_channel,)
        Its block index.
    sample_rate_hz : float
        Sampling rate [Hz].
    resolution : float
        Smallest departure that counts [m].
    numba : bool
        Find the arrival in the numba kernel (False: its numpy twin).

    Returns
    -------
    start, end : numpy.ndarray, shape (n_channel,)
        Window bounds [s], NaN where none was found.
    """
    m = cal.shape[0]
    block = ARRIVAL_BLOCK
    # the noise of a block mean of |noise| is below the noise itself; 5 σ is well clear of it
    thr = np.maximum(np.maximum(0.2 * peak, 5.0 * noise), resolution)
    peak_i = peak_i.astype(np.int64)
    first, crest = kernels(numba).arrival(cal, base, thr, peak_i, block)
    start = np.full(m, np.nan)
    end = np.full(m, np.nan)
    for j in range(m):
        if peak[j] <= thr[j] or first[j] < 0:
            continue  # nothing arrives: the whole record is quiet
        rise = int(crest[j] - first[j]) * block  # of the first wave (a record may hold several)
        stop = int(first[j]) * block - max(2 * rise, int(0.5 * sample_rate_hz))
        if stop >= 10:
            start[j], end[j] = time[0], time[stop]
    return start, end


def quiet_window(time, values, sample_rate_hz, *, resolution=1e-4):
    """Find, per channel, a quiet window before the wave arrives.

    The wave's arrival is where the departure from the median of the first
    tenth of the record (its means over blocks of 5 samples) first exceeds
    20 % of its largest value (and 5 times the noise); the window runs from the
    first sample to twice the rise time (arrival to the largest departure, or
    to the first wave's own crest when the departure falls back below that
    threshold before the largest one: a record of several waves), and at least
    0.5 s, before that.
    (:func:`read_gauge_file` does the same from the calibrated values its one pass over the raw
    values writes.)

    Parameters
    ----------
    time : numpy.ndarray, shape (n,)
        Time [s].
    values : numpy.ndarray, shape (n_channel, n)
        Calibrated elevations [m] (NaN allowed).
    sample_rate_hz : float
        Sampling rate [Hz].
    resolution : float
        Smallest departure that counts [m].

    Returns
    -------
    start, end : numpy.ndarray, shape (n_channel,)
        Window bounds [s] (on ``time``'s clock), NaN where none was found.
    """
    values = np.ascontiguousarray(values, dtype=float)
    m = values.shape[0]
    base, noise = head_statistics(values, np.ones(m), np.zeros(m))
    smooth = block_departure(values, base, ARRIVAL_BLOCK)
    peak_i = np.argmax(smooth, axis=1)
    peak = smooth[np.arange(m), peak_i]
    return windows(time, values, base, noise, peak, peak_i, sample_rate_hz, resolution)


def still_water(j, time, cal, flags, w0, w1, window_source, dead, channels, notes, *, numba=True) -> float:
    """Still-water level of channel j [m]: the mean of its good calibrated samples in its window.

    Parameters
    ----------
    j : int
        The channel.
    time : numpy.ndarray, shape (n,)
        Time [s].
    cal : numpy.ndarray, shape (n,)
        Channel j's calibrated values [m].
    flags : numpy.ndarray of int16, shape (n,)
        Channel j's quality flags (0: a good sample).
    w0, w1 : numpy.ndarray, shape (n_channel,)
        Window bounds [s] (NaN: none found); ``w0[j]``, ``w1[j]`` are set here when the first tenth
        of the record stands in for a window not found.
    window_source : {'automatic', 'given'}
    dead : bool
        Channel j is dead or constant.
    channels : list of str
        Channel names, for the notes.
    notes : list of str
        Appended to when a fallback is used.
    numba : bool
        Average in the numba kernel (False: numpy's mean; the two differ in the last bits).

    Returns
    -------
    float
        The level [m]: the window's mean of good samples (at least two), else that of the first
        tenth (no window found), else the median of the channel's good (else finite) samples, else 0.
    """
    good_mean = kernels(numba).good_mean
    n = time.size
    if np.isfinite(w0[j]):
        a, b = np.searchsorted(time, w0[j], "left"), np.searchsorted(time, w1[j], "right")
        level, count = good_mean(cal[a:b], flags[a:b])
        if count >= 2:
            return float(level)
    if not np.isfinite(w0[j]) and window_source == "automatic" and not dead:
        k = min(max(10, n // 10), n)
        level, count = good_mean(cal[:k], flags[:k])
        if count:
            w0[j], w1[j] = time[0], time[k - 1]
            notes.append(f"{channels[j]}: no quiet window found before the wave; still water from the "
                         f"first tenth of the record")
            return float(level)
    good = flags == 0
    fallback = cal[good] if good.any() else cal[np.isfinite(cal)]
    notes.append(f"{channels[j]}: still-water window held no good sample; still water from the median "
                 f"of the channel")
    return float(np.median(fallback)) if fallback.size else 0.0


def given_windows(quiet, rec: RawRecording, time: np.ndarray, path: Path):
    """The still-water window asked for (``quiet``, else the header's ``quiet_window_s``), per channel.

    Parameters
    ----------
    quiet : (float, float) or None
        Window [s] from the trigger.
    rec : RawRecording
    time : numpy.ndarray
        Time from the trigger [s].
    path : pathlib.Path
        The file, for the messages.

    Returns
    -------
    w0, w1 : numpy.ndarray, shape (n_channel,)
        The window's bounds [s] for every channel; NaN when none was asked for (found per channel
        by :func:`windows`).
    source : {'given', 'automatic'}

    Raises
    ------
    IngestError
        When the window does not run forwards or misses the record.
    """
    m = len(rec.channels)
    if quiet is None and "quiet_window_s" in rec.header:
        quiet = rec.header["quiet_window_s"]
    if quiet is None:
        return np.full(m, np.nan), np.full(m, np.nan), "automatic"
    q0, q1 = float(quiet[0]), float(quiet[1])
    if not (q0 < q1 and q1 > time[0] and q0 < time[-1]):
        raise IngestError(f"quiet window {q0:g}..{q1:g} s must run forwards and overlap the record "
                          f"({time[0]:g}..{time[-1]:g} s)", path=path,
                          line=rec.header_lines.get("quiet_window_s"))
    return np.full(m, q0), np.full(m, q1), "given"
