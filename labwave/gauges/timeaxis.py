"""The time axis of a recording: the logging clock (the file's time column, or the sample rate),
its gaps and repairs, and time from the paddle trigger."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from labwave.errors import IngestError
from labwave.gauges._backend import kernels
from labwave.gauges.readers.recording import RawRecording

#: relative disagreement between the time column's median spacing and 1/sample_rate_hz that is refused
RATE_TOLERANCE = 0.01
#: a single step of the time column further than this fraction of 1/rate from it is flagged ``time_gap``
GAP_TOLERANCE = 0.25


@dataclass(frozen=True)
class TimeAxis:
    """The time of each sample of a recording.

    Attributes
    ----------
    time : numpy.ndarray, shape (n_sample,)
        Time from the paddle trigger [s], strictly increasing.
    gaps : numpy.ndarray of int64
        Samples (ascending) to flag ``time_gap``: those whose time was unreadable and repaired,
        and those after an irregular step.
    trigger : float
        The paddle trigger on the logging clock [s] (0 when the file gives none).
    """

    time: np.ndarray
    gaps: np.ndarray
    trigger: float


def regular_axis_ok(rate: float, n: int, trigger: float = 0.0) -> bool:
    """Is ``arange(n) / rate - trigger`` finite and strictly increasing?

    Parameters
    ----------
    rate : float
        Sample rate [Hz].
    n : int
        Number of samples.
    trigger : float
        Subtracted from every time [s].

    Returns
    -------
    bool
        False for a rate whose period 1/rate [s] is not a positive finite number, whose last time
        overflows, or whose steps are lost in the rounding of times that large (``1e308`` Hz: a
        period of 1e-308 s, below the spacing of floats near a trigger of 0.5 s).
    """
    if not (math.isfinite(rate) and rate > 0):
        return False
    if n < 2:
        return math.isfinite(trigger)
    period = 1.0 / rate
    last = (n - 1) / rate
    top = max(abs(trigger), last, abs(last - trigger))
    if not (0.0 < period < math.inf and math.isfinite(top)):
        return False
    # each time is within one float spacing at ``top`` of its exact value (two roundings of half a
    # spacing each): steps of more than four spacings stay positive
    if period > 4.0 * float(np.spacing(top)):
        return True
    with np.errstate(all="ignore"):
        t = np.arange(n) / rate - trigger
    return bool(np.isfinite(t[0]) and np.isfinite(t[-1]) and np.all(t[1:] > t[:-1]))


def _from_rate(rec: RawRecording, path: Path, trigger: float) -> np.ndarray:
    """Times of a recording without a time column [s, logging clock]: sample i at i / rate."""
    n = rec.values.shape[1]
    rate = rec.sample_rate_hz
    if not regular_axis_ok(rate, n, trigger):
        raise IngestError(f"sample_rate_hz = {rate:g} gives no strictly increasing, finite time axis for "
                          f"{n} samples{f' from trigger_s = {trigger:g} s' if trigger else ''}: expected a rate "
                          f"whose sample period 1/rate is a number of seconds that the times can resolve",
                          path=path, line=rec.header_lines.get("sample_rate_hz"))
    return np.arange(n) / rate


def _from_column(rec: RawRecording, path: Path, notes: list, numba: bool) -> tuple[np.ndarray, np.ndarray]:
    """The time column [s, logging clock] with its unreadable cells filled from their neighbours,
    checked against the sample rate, and the samples to flag ``time_gap``."""
    n = rec.values.shape[1]
    rate = rec.sample_rate_hz
    flagged = np.empty(0, dtype=np.int64)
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
        back, gaps, near = kernels(numba).time_steps(t, rate, GAP_TOLERANCE, 0.5 * RATE_TOLERANCE)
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


def time_axis(rec: RawRecording, path: Path, notes: list, *, numba: bool = True) -> TimeAxis:
    """Time from the trigger of each sample of ``rec``, and the samples to flag ``time_gap``.

    Parameters
    ----------
    rec : RawRecording
    path : pathlib.Path
        The file, for the messages.
    notes : list of str
        Appended to: repairs, gaps, a missing trigger.
    numba : bool
        Check the time column's steps in the numba kernel (False: its numpy twin).

    Returns
    -------
    TimeAxis

    Raises
    ------
    IngestError
        For a time column with no readable value, a step backwards, a spacing that disagrees with
        the sample rate, or (no time column) a sample rate that gives no strictly increasing,
        finite axis for the file's samples, naming the line.
    """
    trigger = float(rec.header["trigger_s"]) if "trigger_s" in rec.header else 0.0
    if rec.time is None:
        t_log, gaps = _from_rate(rec, path, trigger), np.empty(0, dtype=np.int64)
    else:
        t_log, gaps = _from_column(rec, path, notes, numba)
    if "trigger_s" not in rec.header and rec.reader != "csv":
        notes.append("no trigger_s in the header: time measured from the logging clock's zero")
    time = t_log - trigger if trigger else t_log  # (no copy of the logging clock when it is the trigger's)
    return TimeAxis(time, gaps, trigger)
