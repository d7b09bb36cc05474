"""Gauge files into GaugeDatasets: calibration, still water, quality flags, runs.

:func:`read_gauge_file` reads one file through the reader registry
(:mod:`labwave.gauges.readers`), calibrates each channel linearly
(η_cal = gain · raw_SI + offset, gain and offset from the file's header or the
flume profile), takes the still-water level of each gauge as the mean over a
quiet window before the wave arrives, measures ``eta`` from it, and flags every
doubtful sample in ``quality`` (bits of
:data:`labwave.gauges.schema.QUALITY_FLAGS`). Nothing read is dropped: the
channel values stay in ``raw`` exactly as written.

:func:`ingest_files` reads several files of one condition and stacks them
along a ``run`` dimension (:func:`stack_runs`) with a repeatability figure.
:func:`write_gauge_dataset` / :func:`open_gauge_dataset` are the netCDF4
writer (atomic, never overwrites without ``force``) and reader (round trip
exact in values, dtypes and attributes).
"""

from __future__ import annotations

import math
import os
import threading
import warnings
from pathlib import Path

import numba
import numpy as np
import xarray as xr

from labwave._io import atomic_write
from labwave.errors import ConfigError, IngestError, LabwaveWarning
from labwave.gauges import _kernels
from labwave.flume import Flume, _parse_gain, load_flume, parse_quantity
from labwave.gauges.readers import FILE_UNITS, HEADER_KEYS, READERS, RawRecording, sniff_format
from labwave.gauges.schema import ETA_DTYPE, QUALITY_FLAGS, make_gauge_dataset, validate_gauge_dataset

#: relative disagreement between the time column's median spacing and 1/sample_rate_hz that is refused
RATE_TOLERANCE = 0.01
#: a single step of the time column further than this fraction of 1/rate from it is flagged ``time_gap``
GAP_TOLERANCE = 0.25


def _as_flume(flume) -> Flume | None:
    if flume is None or isinstance(flume, Flume):
        return flume
    return load_flume(flume)


def _calibration(rec: RawRecording, flume: Flume | None, path: Path):
    """Per channel: gain [m per SI raw unit], offset [m], position [m], range [m], resolution [m], sources."""
    n = len(rec.channels)
    header = rec.header
    where = str(path)
    gains = np.empty(n)
    offsets = np.empty(n)
    positions = np.empty(n)
    ranges = np.full(n, np.nan)
    resolutions = np.full(n, np.nan)
    sources = []
    for j, name in enumerate(rec.channels):
        gauge = None
        if flume is not None:
            gauge = next((g for g in flume.gauges if g.name == name), None)
        if "positions_m" in header:
            positions[j] = header["positions_m"][j]
        elif gauge is not None:
            positions[j] = gauge.position
        else:
            raise IngestError(f"channel {name!r} has no position: give header key 'positions_m' or a flume "
                              f"profile with a gauge of that name"
                              + (f" (profile {flume.name} has {', '.join(flume.gauge_names)})" if flume else ""),
                              path=path, line=rec.header_lines.get("channels"))
        if gauge is not None:
            ranges[j], resolutions[j] = gauge.range, gauge.resolution
        if "gain" in header:
            line = rec.header_lines.get("gain")
            try:
                gain, den = _parse_gain(header["gain"][j], where=where, key="gain")
            except ConfigError as exc:
                raise IngestError(str(exc).split(": ", 1)[-1], path=path, line=line) from None
            if den != rec.units and not (den in ("mm", "cm", "m") and rec.units == "mm"):
                raise IngestError(f"header key 'gain' = {header['gain'][j]!r} is per {den}, but 'units' is "
                                  f"{rec.units!r}", path=path, line=line)
            gains[j] = gain
            source = f"{name}: gain {header['gain'][j]} (header)"
        elif gauge is not None:
            if flume.daq_units != rec.units and not (flume.daq_units in ("mm", "cm", "m") and rec.units == "mm"):
                raise IngestError(f"the file is in {rec.units!r} but the profile {flume.name}'s calibration of "
                                  f"{name} is per {flume.daq_units!r}: give header key 'gain'",
                                  path=path, line=rec.header_lines.get("units"))
            gains[j] = gauge.gain
            source = f"{name}: gain {gauge.gain:g} m/{'m' if rec.units == 'mm' else rec.units} (profile {flume.name})"
        elif rec.units == "mm":
            gains[j] = 1.0
            source = f"{name}: gain 1 mm/mm (calibrated logger, no profile gauge)"
        else:
            raise IngestError(f"channel {name!r} is in V but has no calibration gain: give header key 'gain' "
                              f"or a flume profile with that gauge", path=path,
                              line=rec.header_lines.get("channels"))
        if "offset" in header:
            text = header["offset"][j].strip()
            try:
                offsets[j] = parse_quantity(text, "length", where=where, key="offset", allow_negative=True)
            except ConfigError as exc:
                raise IngestError(str(exc).split(": ", 1)[-1], path=path,
                                  line=rec.header_lines.get("offset")) from None
            source += f", offset {text} (header)"
        elif gauge is not None:
            offsets[j] = gauge.offset
            source += f", offset {gauge.offset * 1e3:g} mm (profile)"
        else:
            offsets[j] = 0.0
            source += ", offset 0 mm"
        sources.append(source)
    return gains, offsets, positions, ranges, resolutions, sources


def _time_axis(rec: RawRecording, path: Path, notes: list) -> tuple[np.ndarray, np.ndarray]:
    """Logging-clock time of each sample [s], and the samples (indices, ascending) to flag
    ``time_gap``: those whose time was unreadable and repaired, and those after an irregular step."""
    n = rec.values.shape[1]
    rate = rec.sample_rate_hz
    flagged = np.empty(0, dtype=np.int64)
    if rec.time is None:
        return np.arange(n) / rate, flagged
    t = rec.time
    bad = rec.time_unreadable  # the reader's mask, when it gives one
    if bad is None:  # a finite sum means every time is finite (no mask needed); else look at each
        bad = np.zeros(n, dtype=bool) if math.isfinite(float(np.sum(t))) else ~np.isfinite(t)
    if bad.all():
        raise IngestError("the time column has no readable value: expected seconds on the logging clock",
                          path=path, line=rec.first_line)
    if bad.any():
        t = t.copy()  # the reader's array is left as read
        idx = np.arange(n)
        good = np.flatnonzero(~bad)
        t[bad] = np.interp(idx[bad], good, t[good])
        head, tail = idx < good[0], idx > good[-1]
        t[head] = t[good[0]] - (good[0] - idx[head]) / rate
        t[tail] = t[good[-1]] + (idx[tail] - good[-1]) / rate
        flagged = np.flatnonzero(bad)
        notes.append(f"{int(bad.sum())} unreadable time cells filled from their neighbours (flagged time_gap)")
    if n > 1:
        steps = _kernels.time_steps if USE_NUMBA else _time_steps_numpy
        back, gaps, near = steps(t, rate, GAP_TOLERANCE, 0.5 * RATE_TOLERANCE)
        if back >= 0:
            i = int(back)
            raise IngestError(f"time {t[i]:.6g} s does not increase after {t[i - 1]:.6g} s on the line before "
                              f"(expected a strictly increasing time column)", path=path,
                              line=rec.first_line + i)
        # more than half the steps within RATE_TOLERANCE / 2 of 1 / rate put the median step well
        # inside RATE_TOLERANCE; only otherwise is the median needed (the usual file: not at all)
        if not 2 * near > n - 1:
            median = float(np.median(np.diff(t)))
            if abs(median * rate - 1.0) > RATE_TOLERANCE:
                raise IngestError(f"the time column's spacing is {median:.6g} s ({1.0 / median:.6g} Hz), which "
                                  f"disagrees with sample_rate_hz = {rate:g} (expected {1.0 / rate:.6g} s)",
                                  path=path, line=rec.first_line + 1)
        if gaps.size:
            flagged = np.union1d(flagged, gaps)
            lines = ", ".join(str(rec.first_line + int(i)) for i in gaps[:10])
            notes.append(f"{gaps.size} time steps disagree with sample_rate_hz (flagged time_gap; lines {lines}"
                         f"{', ...' if gaps.size > 10 else ''})")
    return t, flagged


def _time_steps_numpy(t, rate, gap_tol, near_tol):
    """numpy twin of :func:`labwave.gauges._kernels.time_steps`."""
    dt = np.diff(t)
    back = np.flatnonzero(dt <= 0)
    with np.errstate(over="ignore", invalid="ignore"):  # as the kernel: an inf step is irregular
        off = np.abs(dt * rate - 1.0)
    return (int(back[0]) + 1 if back.size else -1, np.flatnonzero(off > gap_tol) + 1,
            int(np.count_nonzero(off <= near_tol)))


#: use the numba kernels of :mod:`labwave.gauges._kernels` (False: their numpy twins below)
USE_NUMBA = True
#: samples per block of the block means of |η − still water| used to find the wave's arrival
ARRIVAL_BLOCK = 5


def _scan_numpy(values, gain, offset, lo, hi, tol, base, floor, block, quality, stats, peak, cal_out):
    """numpy twin of :func:`labwave.gauges._kernels.scan`: calibrated values, flags, counts, spread
    and arrival."""
    bad = ~np.isfinite(values)
    quality[bad] |= QUALITY_FLAGS["missing"]
    raw_cal = np.where(bad, np.nan, values) * gain[:, None] + offset[:, None]
    with np.errstate(invalid="ignore"):
        at_limit = (raw_cal >= (hi - tol)[:, None]) | (raw_cal <= (lo + tol)[:, None])
    quality[at_limit] |= QUALITY_FLAGS["clipped"]
    cal = np.minimum(np.maximum(raw_cal, lo[:, None]), hi[:, None])
    cal_out[...] = cal
    finite = np.isfinite(cal)
    stats[:, 0] = finite.sum(axis=1)
    stats[:, 1] = bad.sum(axis=1)
    stats[:, 2] = at_limit.sum(axis=1)
    spread = np.where(finite, cal, -np.inf).max(axis=1) - np.where(finite, cal, np.inf).min(axis=1)
    stats[:, 3] = spread >= floor
    smooth = _block_departure_numpy(cal, base, block)
    index = np.argmax(smooth, axis=1)
    peak[:, 0] = smooth[np.arange(cal.shape[0]), index]
    peak[:, 1] = index


def _flag_counts_numpy(quality, bits):
    """Samples of each channel carrying each flag bit, int64[channel, flag] (a plain recount)."""
    return ((quality[:, :, None] & np.asarray(bits)[None, None, :]) != 0).sum(axis=1)


def _block_departure_numpy(cal, base, block):
    """Block means of |cal − base| (NaN as 0) over blocks of ``block`` samples, the last one shorter."""
    dev = np.abs(cal - base[:, None])
    dev[np.isnan(dev)] = 0.0
    m, n = dev.shape
    k = -(-n // block)
    padded = np.zeros((m, k * block))
    padded[:, :n] = dev
    sizes = np.full(k, block)
    sizes[-1] = n - (k - 1) * block
    return padded.reshape(m, k, block).sum(axis=2) / sizes


def _arrival_numpy(cal, base, threshold, peak, block):
    """numpy twin of :func:`labwave.gauges._kernels.arrival`."""
    smooth = _block_departure_numpy(cal, base, block)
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


def _head_statistics(values, gain, offset):
    """From the first tenth of the raw record: a still-water estimate (median) and the noise [m].
    Non-finite samples (and the differences that touch them) are left out of the medians."""
    m, n = values.shape
    n0 = max(10, n // 10)
    step = max(1, n0 // 5000)  # the medians need a few thousand samples, not all of them
    head = values[:, :n0]
    base = _nanmedian_rows(head[:, ::step])
    if not np.isfinite(base).all():  # a channel with nothing readable in its head: the whole record's
        base = np.where(np.isfinite(base), base, _nanmedian_rows(values[:, :: max(1, n // 5000)]))
    with np.errstate(invalid="ignore"):  # inf - inf (two inf cells in a row): NaN, left out
        diffs = np.diff(head[:, :5001], axis=1)  # consecutive differences of the first 5000 samples
        noise = 1.4826 * _nanmedian_rows(np.abs(diffs - _nanmedian_rows(diffs)[:, None])) / math.sqrt(2.0)
    base = np.where(np.isfinite(base), gain * base + offset, 0.0)
    noise = np.where(np.isfinite(noise), np.abs(gain) * noise, 0.0)
    return base, noise


def _windows(time, cal, base, noise, peak, peak_i, sample_rate_hz, resolution):
    """Still-water windows from the departure peaks of the calibrated values ``cal`` [m] (see
    :func:`quiet_window`)."""
    m = cal.shape[0]
    block = ARRIVAL_BLOCK
    # the noise of a block mean of |noise| is below the noise itself; 5 σ is well clear of it
    thr = np.maximum(np.maximum(0.2 * peak, 5.0 * noise), resolution)
    peak_i = peak_i.astype(np.int64)
    first, crest = (_kernels.arrival if USE_NUMBA else _arrival_numpy)(cal, base, thr, peak_i, block)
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
    base, noise = _head_statistics(values, np.ones(m), np.zeros(m))
    smooth = _block_departure_numpy(values, base, ARRIVAL_BLOCK)
    peak_i = np.argmax(smooth, axis=1)
    peak = smooth[np.arange(m), peak_i]
    return _windows(time, values, base, noise, peak, peak_i, sample_rate_hz, resolution)


def _nanmedian_rows(a: np.ndarray) -> np.ndarray:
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


def _good_mean(cal, flags):
    """Mean of the calibrated values ``cal`` [m] whose ``flags`` are 0, and their number (NaN, 0: none),
    summed in float64. (The kernel sums in order where numpy's mean sums pairwise: the two differ in
    the last bits.)"""
    if USE_NUMBA:
        level, count = _kernels.good_mean(cal, flags)
        return float(level), int(count)
    good = flags == 0
    count = int(np.count_nonzero(good))
    return (float(np.mean(cal[good], dtype=np.float64)) if count else math.nan), count


def _still_water(j, time, cal, flags, w0, w1, window_source, dead, channels, notes) -> float:
    """Still-water level of channel j [m]: the mean of its good calibrated samples ``cal`` (flags
    0) in the window [w0[j], w1[j]] (the window is set here when a fallback is used; ``notes`` says so)."""
    n = time.size
    if np.isfinite(w0[j]):
        a, b = np.searchsorted(time, w0[j], "left"), np.searchsorted(time, w1[j], "right")
        level, count = _good_mean(cal[a:b], flags[a:b])
        if count >= 2:
            return level
    if not np.isfinite(w0[j]) and window_source == "automatic" and not dead:
        k = min(max(10, n // 10), n)
        level, count = _good_mean(cal[:k], flags[:k])
        if count:
            w0[j], w1[j] = time[0], time[k - 1]
            notes.append(f"{channels[j]}: no quiet window found before the wave; still water from the "
                         f"first tenth of the record")
            return level
    good = flags == 0
    fallback = cal[good] if good.any() else cal[np.isfinite(cal)]
    notes.append(f"{channels[j]}: still-water window held no good sample; still water from the median "
                 f"of the channel")
    return float(np.median(fallback)) if fallback.size else 0.0


#: a record of at least this many samples (all channels) has its channels done in several threads
THREADED_SAMPLES = 1_000_000
#: the most threads for those channels (None: one per CPU this process may use)
MAX_THREADS: int | None = None


def _threads_for(m: int, n: int) -> int:
    """Threads for the passes over a record of m channels and n samples: one per CPU this process
    may use, at most numba's configured thread count (``NUMBA_NUM_THREADS``, which
    :mod:`labwave.sweep` sets per worker process), :data:`MAX_THREADS` and one per channel, for a
    record of at least :data:`THREADED_SAMPLES` samples; else 1."""
    if m * n < THREADED_SAMPLES:
        return 1
    try:
        cpus = len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        cpus = os.cpu_count() or 1
    cap = cpus if MAX_THREADS is None else MAX_THREADS
    return max(1, min(cpus, numba.config.NUMBA_NUM_THREADS, m, cap))


def _each_channel(fn, m: int, threads: int) -> None:
    """``fn(j)`` for every channel j < m, the channels split into ``threads`` runs of consecutive
    channels done side by side, the first in this thread (the kernels release the GIL); ``fn``
    writes only channel j's rows and items. A run stops at its first error; the error of the
    lowest channel is raised here (the same one whatever the threads' timing)."""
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


def read_gauge_file(path, flume=None, *, format=None, quiet=None, strict=False, depth=None,
                    theory=None, method=None, epsilon=None) -> xr.Dataset:
    """Read one gauge file into a GaugeDataset.

    Parameters
    ----------
    path : str or os.PathLike
        The file (lab text format, or plain CSV with a flume profile).
    flume : Flume or str, optional
        The flume profile (or its name): channel positions, calibration, range,
        and for a plain CSV the channel map, sample rate and units.
    format : str, optional
        A reader of :data:`~labwave.gauges.readers.READERS`; sniffed when omitted.
    quiet : (float, float), optional
        Still-water window [s] from the trigger (overrides the header's
        ``quiet_window_s`` and the automatic window).
    strict : bool
        Refuse a file with unreadable (non-numeric) cells instead of keeping them as flagged NaN.
    depth : float, optional
        Still-water depth d [m] (else the header's ``depth_m``, else the profile's default).
    theory, method : str, optional
        Target theory and generation method (else the header's, else '').
    epsilon : float, optional
        Target ε = A/d [-] (else the header's, else NaN).

    Returns
    -------
    xarray.Dataset
        The GaugeDataset: ``eta`` [m], ``raw`` (as written), ``quality`` flags,
        ``still_water_level`` / ``calibration_gain`` / ``calibration_offset`` per
        gauge, ``quality_count`` per gauge and flag, and provenance attributes.

    Raises
    ------
    IngestError
        Naming the file, the line and what was expected.
    """
    path = Path(path)
    flume = _as_flume(flume)
    name = format or sniff_format(path)
    if name not in READERS:
        raise ConfigError(f"unknown gauge file format {name!r}; readers: {', '.join(READERS)}")
    rec = READERS[name].read(path, flume)
    if strict and rec.unreadable is not None and rec.unreadable.any():
        rows = np.flatnonzero(rec.unreadable.any(axis=0))
        i = int(rows[0])
        j = int(np.flatnonzero(rec.unreadable[:, i])[0])
        raise IngestError(f"column {rec.channels[j]}: not a number (expected a value in {rec.units})",
                          path=path, line=rec.first_line + i)
    header = rec.header
    notes = list(rec.notes)
    values = rec.values  # (channel, sample)
    m, n = values.shape
    quality = np.zeros((m, n), dtype=np.int16)

    gains, offsets, positions, ranges, resolutions, sources = _calibration(rec, flume, path)
    t_log, time_gaps = _time_axis(rec, path, notes)
    if "trigger_s" in header:
        trigger = float(header["trigger_s"])
    else:
        trigger = 0.0
        if rec.reader != "csv":
            notes.append("no trigger_s in the header: time measured from the logging clock's zero")
    time = t_log - trigger if trigger else t_log  # (no copy of the logging clock when it is the trigger's)

    lo = np.where(np.isfinite(ranges), -0.5 * ranges, -np.inf)
    hi = np.where(np.isfinite(ranges), 0.5 * ranges, np.inf)
    tol = 0.5 * np.where(np.isfinite(resolutions), resolutions, 0.0)
    floor = np.where(np.isfinite(resolutions), resolutions, 1e-6)
    stats = np.empty((m, 4))
    peak = np.empty((m, 2))
    eff_gain = FILE_UNITS[rec.units] * gains
    base, noise = _head_statistics(values, eff_gain, offsets)
    if rec.truncated_row is not None:
        notes.append(f"the last line ({rec.first_line + rec.truncated_row}) is truncated: its sample is "
                     f"flagged truncated")
    if quiet is None and "quiet_window_s" in header:
        quiet = header["quiet_window_s"]
    if quiet is not None:
        q0, q1 = float(quiet[0]), float(quiet[1])
        if not (q0 < q1 and q1 > time[0] and q0 < time[-1]):
            raise IngestError(f"quiet window {q0:g}..{q1:g} s must run forwards and overlap the record "
                              f"({time[0]:g}..{time[-1]:g} s)", path=path,
                              line=rec.header_lines.get("quiet_window_s"))
        w0 = np.full(m, q0)
        w1 = np.full(m, q1)
        window_source = "given"
    else:
        w0 = np.full(m, np.nan)
        w1 = np.full(m, np.nan)
        window_source = "automatic"
    resolution = float(np.min(floor))
    dead = np.zeros(m, dtype=bool)
    swl = np.full(m, np.nan)
    eta = np.empty(values.shape, dtype=ETA_DTYPE)  # the calibrated values, then eta
    if USE_NUMBA:
        scan, subtract = _kernels.scan, _kernels.subtract_level
    else:
        scan = _scan_numpy

        def subtract(row, level):
            np.subtract(row, level, out=row)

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
        scan(values[k], eff_gain[k], offsets[k], lo[k], hi[k], tol[k], base[k], floor[k], ARRIVAL_BLOCK,
             quality[k], stats[k], peak[k], eta[k])
        # dead or constant: fewer than two samples, or all within one resolution step
        dead[j] = stats[j, 0] < 2 or stats[j, 3] == 0
        if dead[j]:
            flags |= QUALITY_FLAGS["dead_channel"]
        if window_source == "automatic":
            w0[k], w1[k] = _windows(time, eta[k], base[k], noise[k], peak[k, 0], peak[k, 1], rec.sample_rate_hz,
                                    resolution)
        swl[j] = _still_water(j, time, eta[j], flags, w0, w1, window_source, dead[j], rec.channels,
                              channel_notes[j])
        subtract(eta[j], swl[j])  # in float64 (swl), rounded once to eta's float32

    _each_channel(one_channel, m, _threads_for(m, n))
    notes.extend(note for channel in channel_notes for note in channel)

    # flag counts without another pass: missing and clipped counted in the scan, the
    # others flag whole samples (time) or whole channels (dead); a test recounts them from ``quality``
    gap_samples = time_gaps.size
    counts = np.zeros((m, len(QUALITY_FLAGS)), dtype=np.int64)
    names = list(QUALITY_FLAGS)
    counts[:, names.index("missing")] = stats[:, 1]
    counts[:, names.index("clipped")] = stats[:, 2]
    counts[:, names.index("dead_channel")] = np.where(dead, n, 0)
    counts[:, names.index("time_gap")] = gap_samples
    counts[:, names.index("truncated")] = 1 if rec.truncated_row is not None else 0
    summary = []
    for j, ch in enumerate(rec.channels):
        parts = [f"{int(counts[j, k])} {flag}" for k, flag in enumerate(QUALITY_FLAGS) if counts[j, k]]
        if parts:
            summary.append(f"{ch}: " + ", ".join(parts))
    # the reader lists the first unreadable cells of the channels: none listed, none there (and the
    # mask, never written, need not be read)
    unreadable_n = (int(np.count_nonzero(rec.unreadable))
                    if rec.unreadable is not None and rec.unreadable_cells else 0)
    if unreadable_n:
        notes.append(f"{unreadable_n} cells are not numbers (kept as NaN, flagged missing)")
    if summary:
        warnings.warn(f"{path}: flagged samples: " + "; ".join(summary), LabwaveWarning, stacklevel=2)

    if depth is None:
        depth = header.get("depth_m")
    if depth is None and flume is not None:
        depth = flume.default_depth
        notes.append(f"depth {depth:g} m: the profile's default depth")
    if depth is None:
        raise IngestError("no still-water depth: give header key 'depth_m', a flume profile or depth=",
                          path=path, line=rec.first_line - 1)
    eps = epsilon if epsilon is not None else header.get("epsilon", np.nan)
    # a file written by labwave's synthetic generator says so in its header; anything else is lab data
    source = "synthetic" if str(header.get("generator", "")).startswith("labwave.gauges.synthetic") else "lab"
    ds = make_gauge_dataset(
        eta, time, rec.channels, positions, depth=float(depth), sample_rate_hz=rec.sample_rate_hz,
        source=source, theory=theory or header.get("theory", ""), method=method or header.get("method", ""),
        epsilon=float(eps), flume=flume.name if flume is not None else "",
        raw=values, raw_units=rec.units, quality=quality,
        file=str(path), reader=rec.reader, run=str(header.get("run", path.stem)),
        start=str(header.get("start", "")), trigger_s=float(trigger), file_first_data_line=int(rec.first_line),
        calibration="; ".join(sources), still_water_window=window_source,
        still_water_window_start_s=w0, still_water_window_end_s=w1,
        range_m=ranges, flume_width=float(flume.width) if flume is not None else np.nan,
        header_extra="; ".join(f"{k}: {v}" for k, v in header.items() if k not in HEADER_KEYS),
        unreadable_cells="\n".join(rec.unreadable_cells), quality_summary="; ".join(summary) or "all good",
        notes="\n".join(notes), data_vars={
            "still_water_level": ("gauge", swl, {
                "units": "m",
                "long_name": "still-water level of the calibrated channel (mean over the quiet window)"}),
            "calibration_gain": ("gauge", gains, {
                "units": f"m/{'m' if rec.units == 'mm' else rec.units}",
                "long_name": "linear calibration gain per SI unit of the raw channel"}),
            "calibration_offset": ("gauge", offsets, {"units": "m", "long_name": "linear calibration offset"}),
            "quality_count": (("gauge", "flag"), counts.astype(np.int32),
                              {"long_name": "number of samples carrying each quality flag"}),
            "flag": ("flag", np.array(list(QUALITY_FLAGS), dtype=str))})  # a dimension coordinate
    return ds  # validated by make_gauge_dataset


# ---- several runs of one condition ----------------------------------------
def stack_runs(datasets, *, names=None) -> xr.Dataset:
    """Stack GaugeDatasets of one condition along a new leading ``run`` dimension.

    The runs must share gauges, positions, sample rate and depth. Their time
    axes are put on one grid (the first run's samples, extended): a run on the
    same sample grid keeps its values exactly, padded with NaN flagged
    ``not_recorded``; a run off the grid (sub-sample trigger offset, time gaps)
    is interpolated linearly onto it, and the attributes say so.

    Parameters
    ----------
    datasets : sequence of xarray.Dataset
    names : sequence of str, optional
        Run names (default: each dataset's ``run`` attribute, made unique).

    Returns
    -------
    xarray.Dataset
        With ``run`` coordinates, ``file`` and ``start`` per run, the
        per-run provenance attributes joined with `` | ``, and the
        repeatability figures of :func:`labwave.analysis.repeatability`.
    """
    datasets = [validate_gauge_dataset(ds) for ds in datasets]
    if not datasets:
        raise ConfigError("stack_runs needs at least one dataset")
    first = datasets[0]
    for ds in datasets[1:]:
        where = ds.attrs.get("file", "a run")
        if list(ds.gauge.values) != list(first.gauge.values) or not np.allclose(ds.x.values, first.x.values):
            raise IngestError(f"gauges {list(ds.gauge.values)} at {list(ds.x.values)} m differ from the first "
                              f"run's {list(first.gauge.values)} at {list(first.x.values)} m "
                              f"(expected runs of one condition)", path=where)
        for key in ("sample_rate_hz", "depth"):
            if not math.isclose(float(ds.attrs[key]), float(first.attrs[key]), rel_tol=1e-9):
                raise IngestError(f"{key} = {ds.attrs[key]} differs from the first run's {first.attrs[key]}",
                                  path=where)
    rate = float(first.attrs["sample_rate_hz"])
    dt = 1.0 / rate
    t_ref = float(first.time.values[0])
    k_lo = min(int(np.floor((float(ds.time.values[0]) - t_ref) * rate + 1e-6)) for ds in datasets)
    k_hi = max(int(np.ceil((float(ds.time.values[-1]) - t_ref) * rate - 1e-6)) for ds in datasets)
    grid = t_ref + np.arange(k_lo, k_hi + 1) * dt
    if first.time.size > 1 and not np.allclose(first.time.values, t_ref + np.arange(first.time.size) * dt,
                                               rtol=0, atol=1e-6 * dt + 1e-12):
        grid = np.union1d(first.time.values, grid)  # keep the first run's own (irregular) times
    per_gauge = ("eta", "raw", "quality")
    out = []
    notes = []
    for r, ds in enumerate(datasets):
        t = ds.time.values
        idx = np.searchsorted(grid, t)
        idx = np.clip(idx, 0, grid.size - 1)
        exact = np.all(np.abs(grid[idx] - t) <= 1e-6 * dt + 1e-12) and np.unique(idx).size == t.size
        new = {}
        for var in per_gauge:
            if var not in ds:
                continue
            shape = ds[var].shape[:-1] + (grid.size,)
            if var == "quality":
                arr = np.full(shape, QUALITY_FLAGS["not_recorded"], dtype=np.int16)
            else:  # in the run's own dtype (eta float32, raw float64)
                arr = np.full(shape, np.nan, dtype=ds[var].dtype)
            if exact:
                arr[..., idx] = ds[var].values
            else:
                inside = (grid >= t[0]) & (grid <= t[-1])
                src = ds[var].values
                if var == "quality":
                    nearest = np.clip(np.searchsorted(t, grid[inside]), 0, t.size - 1)
                    arr[..., inside] = src[..., nearest]
                else:
                    arr[..., inside] = np.stack([np.interp(grid[inside], t, row) for row in src])
            new[var] = arr
        if not exact:
            notes.append(f"run {r} ({ds.attrs.get('file', '')}) is off the common sample grid: "
                         f"interpolated linearly onto it")
        pieces = {var: (ds[var].dims, new[var], ds[var].attrs) for var in new}
        others = {var: ds[var] for var in ds.data_vars if var not in new and "time" not in ds[var].dims}
        one = xr.Dataset({**pieces, **others},
                         coords={"gauge": ds.gauge, "time": ("time", grid, first.time.attrs), "x": ds.x,
                                 **({"flag": ds.flag} if "flag" in ds.coords else {})})
        out.append(one)
    run_names = list(names) if names is not None else [str(ds.attrs.get("run", f"run{i}"))
                                                      for i, ds in enumerate(datasets)]
    seen: dict = {}
    for i, name in enumerate(run_names):
        if name in seen:
            run_names[i] = f"{name}#{i}"
        seen[name] = i
    stacked = xr.concat(out, dim="run", data_vars="all", coords="minimal", compat="override",
                        join="override", combine_attrs="override")
    stacked = stacked.assign_coords(
        run=("run", np.array(run_names, dtype=str), {"long_name": "run name"}),
        file=("run", np.array([str(ds.attrs.get("file", "")) for ds in datasets], dtype=str)),
        start=("run", np.array([str(ds.attrs.get("start", "")) for ds in datasets], dtype=str)))
    attrs = {}
    for key, value in first.attrs.items():
        values = [ds.attrs.get(key) for ds in datasets]
        same = all(_attr_equal(v, value) for v in values)
        if same:
            attrs[key] = value
        elif all(isinstance(v, (int, float, np.integer, np.floating)) for v in values):
            attrs[key] = np.array(values, dtype=float)
        else:
            attrs[key] = " | ".join(str(v) if not isinstance(v, np.ndarray) else
                                    ",".join(f"{x:g}" for x in v) for v in values)
    attrs["files"] = " | ".join(str(ds.attrs.get("file", "")) for ds in datasets)
    attrs["stack_notes"] = "\n".join(notes)
    stacked.attrs = attrs
    stacked.time.attrs.update(first.time.attrs)
    from labwave.analysis.repeatability import repeatability  # late: analysis builds on gauges

    rep = repeatability(stacked)
    stacked["repeatability_amplitude_pct"] = ("gauge", rep["amplitude_pct"], {
        "units": "%", "long_name": "largest departure of a run's main-pulse amplitude from the runs' mean"})
    stacked["repeatability_profile_pct"] = ("gauge", rep["profile_pct"], {
        "units": "%", "long_name": "largest RMS departure of a run's profile from the runs' mean over the "
                                   "main pulse, relative to the mean amplitude"})
    return validate_gauge_dataset(stacked)


def _attr_equal(a, b) -> bool:
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        return a.shape == b.shape and bool(np.all((a == b) | (pd_isnan(a) & pd_isnan(b))))
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return a == b


def pd_isnan(a):
    try:
        return np.isnan(a.astype(float))
    except (TypeError, ValueError):
        return np.zeros(a.shape, dtype=bool)


def ingest_files(paths, flume=None, **kwargs) -> xr.Dataset:
    """Read one or several files of one condition; several are stacked along ``run``.

    Parameters
    ----------
    paths : sequence of path
    flume : Flume or str, optional
    **kwargs
        Passed to :func:`read_gauge_file`.

    Returns
    -------
    xarray.Dataset
    """
    paths = list(paths)
    if not paths:
        raise ConfigError("no gauge files given")
    flume = _as_flume(flume)
    datasets = [read_gauge_file(p, flume, **kwargs) for p in paths]
    return datasets[0] if len(datasets) == 1 else stack_runs(datasets)


# ---- netCDF4 ---------------------------------------------------------------
def write_gauge_dataset(ds: xr.Dataset, path, *, force: bool = False) -> Path:
    """Write a GaugeDataset to netCDF4, atomically (temporary file, then rename).

    Parameters
    ----------
    ds : xarray.Dataset
    path : str or os.PathLike
    force : bool
        Replace an existing file (otherwise refuse).

    Returns
    -------
    pathlib.Path

    Raises
    ------
    ConfigError
        When ``path`` exists and ``force`` is False.
    """
    validate_gauge_dataset(ds)
    encoding = {name: {"zlib": True, "complevel": 4} for name in ("eta", "raw", "quality") if name in ds}
    return atomic_write(path, lambda tmp: ds.to_netcdf(tmp, format="NETCDF4", engine="netcdf4",
                                                       encoding=encoding), force=force)


def open_gauge_dataset(path) -> xr.Dataset:
    """Read a GaugeDataset written by :func:`write_gauge_dataset` (loaded into memory).

    String coordinates come back as fixed-width unicode (as written), so that
    the round trip is exact in values, dtypes and attributes.

    Raises
    ------
    IngestError
        When the file cannot be read or is not a GaugeDataset.
    """
    path = Path(path)
    try:
        with xr.open_dataset(path, engine="netcdf4", decode_times=False, decode_timedelta=False) as src:
            ds = src.load()
    except (OSError, ValueError) as exc:
        raise IngestError(f"cannot read as netCDF: {exc}", path=path) from None
    for name in list(ds.variables):
        if ds[name].dtype == object:
            ds[name] = ds[name].astype(str)
    for name in ds.variables:
        ds[name].encoding = {}
    from labwave.errors import SchemaError

    try:
        return validate_gauge_dataset(ds)
    except SchemaError as exc:
        raise IngestError(f"not a GaugeDataset: {exc}", path=path) from None
