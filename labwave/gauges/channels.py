"""The passes over each channel of a recording: calibrated values, flags, still water, η.

Each channel gets one pass over its raw values (the kernel ``scan``: the calibrated values written
into the array that becomes ``eta``, the missing and clipped samples flagged and counted, whether
the channel varies, the wave's arrival), then its quiet window and still-water level from those
values, and the level is taken off in place while the row is still in cache. The kernels release
the GIL, so a long record's channels are done side by side in Python threads
(:func:`threads_for`, :func:`each_channel`); the result is the same, bit for bit, in any number
of threads.
"""

from __future__ import annotations

import os
import threading
from dataclasses import dataclass

import numpy as np

from labwave.gauges._backend import kernels
from labwave.gauges.calibration import Calibration
from labwave.gauges.readers.recording import FILE_UNITS, RawRecording
from labwave.gauges.schema import ETA_DTYPE, QUALITY_FLAGS
from labwave.gauges.stillwater import ARRIVAL_BLOCK, head_statistics, still_water, windows
from labwave.gauges.timeaxis import TimeAxis

#: a record of at least this many samples (all channels) has its channels done in several threads
THREADED_SAMPLES = 1_000_000


def threads_for(m: int, n: int, threads: int | None = None) -> int:
    """Threads for the passes over a record of m channels and n samples.

    Parameters
    ----------
    m, n : int
        Channels and samples.
    threads : int, optional
        Asked for: used, at most one per channel and at least 1.

    Returns
    -------
    int
        ``threads`` when given; else, for a record of at least :data:`THREADED_SAMPLES` samples, one
        per CPU this process may use, at most numba's configured thread count
        (``NUMBA_NUM_THREADS``, which :mod:`labwave.sweep` sets per worker process) and one per
        channel; else 1.
    """
    if threads is not None:
        return max(1, min(int(threads), m))
    if m * n < THREADED_SAMPLES:
        return 1
    from numba import config  # the kernels that the threads run import numba anyway

    try:
        cpus = len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        cpus = os.cpu_count() or 1
    return max(1, min(cpus, config.NUMBA_NUM_THREADS, m))


def each_channel(fn, m: int, threads: int) -> None:
    """``fn(j)`` for every channel j < m, the channels split into ``threads`` runs of consecutive
    channels done side by side, the first in this thread.

    ``fn`` writes only channel j's rows and items (and releases the GIL for its long passes). A run
    stops at its first error; the error of the lowest channel is raised here (the same one
    whatever the threads' timing).

    Parameters
    ----------
    fn : callable
        ``fn(j) -> None``.
    m : int
        Number of channels.
    threads : int
        Number of runs (1: all in this thread).
    """
    bounds = np.linspace(0, m, max(threads, 1) + 1).round().astype(int)
    errors = []

    def run(a, b):
        for j in range(a, b):
            try:
                fn(j)
            except BaseException as exc:  # raised again below, in the caller's thread
                errors.append((j, exc))
                return

    others = [threading.Thread(target=run, args=(int(a), int(b)), daemon=True)
              for a, b in zip(bounds[1:-1], bounds[2:])]
    for thread in others:
        thread.start()
    run(int(bounds[0]), int(bounds[1]))
    for thread in others:
        thread.join()
    if errors:
        raise min(errors, key=lambda item: item[0])[1]


@dataclass(frozen=True)
class ChannelPasses:
    """What the passes over the channels give (arrays over channels, or (channel, sample)).

    Attributes
    ----------
    eta : numpy.ndarray of :data:`~labwave.gauges.schema.ETA_DTYPE`, shape (n_channel, n_sample)
        Calibrated values less the still-water level [m].
    quality : numpy.ndarray of int16, shape (n_channel, n_sample)
        Bits of :data:`~labwave.gauges.schema.QUALITY_FLAGS`.
    still_water_level : numpy.ndarray
        Per channel [m].
    window_start, window_end : numpy.ndarray
        The still-water window of each channel [s] (NaN: none).
    window_source : {'automatic', 'given'}
    missing, clipped : numpy.ndarray of float
        Samples flagged missing, clipped, per channel.
    dead : numpy.ndarray of bool
        Dead or constant channels.
    notes : list of str
        The channels' notes, in the channels' order.
    """

    eta: np.ndarray
    quality: np.ndarray
    still_water_level: np.ndarray
    window_start: np.ndarray
    window_end: np.ndarray
    window_source: str
    missing: np.ndarray
    clipped: np.ndarray
    dead: np.ndarray
    notes: list


def channel_passes(rec: RawRecording, cal: Calibration, axis: TimeAxis, window, *,
                   threads: int | None = None, numba: bool = True) -> ChannelPasses:
    """Calibrate, flag and level every channel of ``rec``, in threads for a long record.

    Parameters
    ----------
    rec : RawRecording
    cal : Calibration
    axis : TimeAxis
    window : (numpy.ndarray, numpy.ndarray, str)
        ``(w0, w1, source)`` from :func:`~labwave.gauges.stillwater.given_windows`: the windows'
        bounds [s] (NaN where they are to be found here) and where they came from.
    threads : int, optional
        See :func:`threads_for`.
    numba : bool
        Run the numba kernels (False: their plain-numpy twins; the same flags and windows, and η
        within one unit in its last place).

    Returns
    -------
    ChannelPasses
    """
    values = rec.values  # (channel, sample)
    m, n = values.shape
    time = axis.time
    w0, w1, window_source = window
    w0, w1 = w0.copy(), w1.copy()
    lo, hi, tol, floor = cal.limits()
    eff_gain = FILE_UNITS[rec.units] * cal.gain
    offsets = cal.offset
    base, noise = head_statistics(values, eff_gain, offsets)
    bits = np.array([QUALITY_FLAGS["missing"], QUALITY_FLAGS["clipped"]], dtype=np.int16)
    resolution = float(np.min(floor))
    quality = np.zeros((m, n), dtype=np.int16)
    stats = np.empty((m, 4))
    peak = np.empty((m, 2))
    dead = np.zeros(m, dtype=bool)
    swl = np.full(m, np.nan)
    eta = np.empty(values.shape, dtype=ETA_DTYPE)  # the calibrated values, then eta
    passes = kernels(numba)
    scan, subtract = passes.scan, passes.subtract_level
    time_gaps = axis.gaps
    channel_notes = [[] for _ in range(m)]  # per channel, so that the threads keep the channels' order

    def one_channel(j):
        """Channel j: one pass over its raw values (calibrated values written into eta, flags,
        counts, spread, the wave's arrival), the quiet window and the still-water level, then that
        level taken off eta in place, the row still in cache. The passes release the GIL, so that
        channels in other threads go on meanwhile."""
        k = slice(j, j + 1)
        flags = quality[j]
        flags[time_gaps] |= QUALITY_FLAGS["time_gap"]
        if rec.truncated_row is not None:
            flags[rec.truncated_row] |= QUALITY_FLAGS["truncated"]
        scan(values[k], eff_gain[k], offsets[k], lo[k], hi[k], tol[k], base[k], floor[k], ARRIVAL_BLOCK, bits,
             quality[k], stats[k], peak[k], eta[k])
        # dead or constant: fewer than two samples, or all within one resolution step
        dead[j] = stats[j, 0] < 2 or stats[j, 3] == 0
        if dead[j]:
            flags |= QUALITY_FLAGS["dead_channel"]
        if window_source == "automatic":
            w0[k], w1[k] = windows(time, eta[k], base[k], noise[k], peak[k, 0], peak[k, 1], rec.sample_rate_hz,
                                   resolution, numba=numba)
        swl[j] = still_water(j, time, eta[j], flags, w0, w1, window_source, dead[j], rec.channels,
                             channel_notes[j], numba=numba)
        subtract(eta[j], swl[j])  # in float64 (swl), rounded once to eta's float32

    each_channel(one_channel, m, threads_for(m, n, threads))
    return ChannelPasses(eta=eta, quality=quality, still_water_level=swl, window_start=w0, window_end=w1,
                         window_source=window_source, missing=stats[:, 1], clipped=stats[:, 2], dead=dead,
                         notes=[note for channel in channel_notes for note in channel])
