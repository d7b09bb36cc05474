"""The main pulse and the trailing wave at one gauge (seed §6.1, §6.2, Table 1).

Both work on one gauge's time series ``(time, eta)`` with NaN for samples to
ignore; :func:`labwave.analysis.analyse` calls them for every gauge of a
GaugeDataset.

* :func:`main_pulse` — the amplitude A (sub-sample: a least-squares
  polynomial of degree 8 through the samples above 40 % of the crest, maximised) and the crest's
  arrival time.
* :func:`trailing_wave` — the trailing wave a′ closest behind the main pulse
  (behind where it has fallen below half its crest), peak or trough (seed
  Table 1: a′/A), refined by a least-squares quartic through the samples near
  that extremum.
* :func:`tail_ratio` — the largest |η| behind the main pulse over its crest: an
  upper bound of a′/A where no trailing wave stands out.
* :func:`crest` — the crest of a sampled pulse, in time or in space, by a local
  quartic through the seven samples around the highest (the twin's crest, the
  benchmarks' crest at a gauge).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.signal import find_peaks, savgol_coeffs, savgol_filter

#: the trailing extremum's fit takes the samples standing at least this fraction of its height from still water
TRAILING_FIT_LEVEL = 0.5
#: the main pulse ends (and the trailing wave's search begins) where it first falls below this fraction of A
PULSE_END_LEVEL = 0.5
#: a trailing extremum stands out from its surroundings (scipy's prominence) by at least this many
#: smoothed-noise standard deviations (on the SPH-like record of tests/analysis/test_pulse.py, 1 %
#: noise, a ripple on the shelf behind the pulse passes 4 in 5 records of 200, 6 in none)
TRAILING_PROMINENCE_SIGMAS = 6.0
#: fraction of the record's highest crest that the main pulse reaches (the first such pulse is taken)
FIRST_PULSE_LEVEL = 0.8
#: fraction of the crest above which samples enter the crest fit
CREST_FIT_LEVEL = 0.4
#: degree of the least-squares polynomial through them (noise-free bias: 6e-5 A for a sech² crest,
#: 6e-4 A for Fenton's sharper ε = 0.5 crest)
CREST_FIT_DEGREE = 8


@dataclass(frozen=True)
class MainPulse:
    """The main pulse at one gauge.

    Attributes
    ----------
    amplitude : float
        Crest height above still water A [m].
    arrival : float
        Time of the crest [s].
    index : int
        Sample nearest the crest.
    fwhm : float
        Full width at half the crest [s].
    noise : float
        Standard deviation of the sample-to-sample noise [m] (robust estimate).
    n_fit : int
        Samples used in the crest fit.
    """

    amplitude: float
    arrival: float
    index: int
    fwhm: float
    noise: float
    n_fit: int


@dataclass(frozen=True)
class TrailingWave:
    """The trailing wave closest behind the main pulse.

    Attributes
    ----------
    elevation : float
        Its extreme elevation [m] (negative for a trough).
    time : float
        Its time [s].
    kind : str
        ``"trough"`` or ``"peak"``.
    ratio : float
        a′/A = |elevation| / amplitude of the main pulse [-].
    """

    elevation: float
    time: float
    kind: str
    ratio: float


NAN_PULSE = MainPulse(math.nan, math.nan, -1, math.nan, math.nan, 0)
NAN_TRAILING = TrailingWave(math.nan, math.nan, "", math.nan)


def _filled(eta: np.ndarray) -> np.ndarray:
    """NaNs replaced by linear interpolation (for smoothing only; fits use the real samples)."""
    good = np.isfinite(eta)
    if good.all():
        return eta
    idx = np.arange(eta.size)
    return np.interp(idx, idx[good], eta[good])


def noise_level(eta: np.ndarray) -> float:
    """Robust sample-to-sample noise σ [m]: 1.4826 · MAD of the first differences / √2."""
    d = np.diff(eta)
    d = d[np.isfinite(d)]
    if d.size < 3:
        return 0.0
    return float(1.4826 * np.median(np.abs(d - np.median(d))) / math.sqrt(2.0))


def _moving_average(y: np.ndarray, width: int) -> np.ndarray:
    width = max(1, int(width))
    if width == 1:
        return y
    kernel = np.ones(width) / width
    return np.convolve(np.pad(y, width // 2, mode="edge"), kernel, mode="valid")[: y.size]


def main_pulse(time, eta, *, window=None) -> MainPulse:
    """Amplitude and crest arrival of the main pulse: the first that reaches 80 % of the highest crest.

    The first such pulse, not the highest, so that a reflection from the tank's far end, which
    arrives later and at about the incident height (a little above it, after its run-up), is
    not taken for the incident wave; in a record without one the two are the same pulse.

    Parameters
    ----------
    time : array_like, shape (n,)
        Time [s].
    eta : array_like, shape (n,)
        Elevation above still water [m]; NaN samples are ignored.
    window : (float, float), optional
        Only look for the crest between these times [s].

    Returns
    -------
    MainPulse
        All NaN when the series has too few finite samples.
    """
    t = np.asarray(time, dtype=float)
    y = np.asarray(eta, dtype=float)
    good = np.isfinite(y)
    if good.sum() < 7:
        return NAN_PULSE
    dt = float(np.median(np.diff(t)))
    filled = _filled(y)
    smooth = _moving_average(filled, 5)
    search = np.ones_like(good) if window is None else (t >= window[0]) & (t <= window[1])
    if not search.any():
        return NAN_PULSE
    searched = np.where(search, smooth, -np.inf)
    highest = float(np.max(searched))
    if not highest > 0:
        return NAN_PULSE
    # the first pulse that reaches FIRST_PULSE_LEVEL of the highest crest: a later one of about the
    # same height (the reflection from the tank's far end) is not the incident wave
    first = int(np.argmax(searched >= FIRST_PULSE_LEVEL * highest))
    ends = np.flatnonzero(searched[first:] < 0.5 * highest)
    end = first + int(ends[0]) if ends.size else y.size
    i0 = first + int(np.argmax(searched[first:end]))
    peak = smooth[i0]
    # full width at half maximum, and the contiguous region above CREST_FIT_LEVEL of the crest
    below = np.flatnonzero(smooth[:i0] < 0.5 * peak)
    above = np.flatnonzero(smooth[i0:] < 0.5 * peak)
    fwhm = ((i0 + int(above[0]) if above.size else y.size) - (int(below[-1]) + 1 if below.size else 0)) * dt
    level = CREST_FIT_LEVEL * peak
    below = np.flatnonzero(smooth[:i0] < level)
    lo = int(below[-1]) + 1 if below.size else 0
    below = np.flatnonzero(smooth[i0:] < level)
    hi = i0 + int(below[0]) if below.size else y.size
    sel = np.arange(lo, hi)
    sel = sel[good[sel]]
    # as many terms as the samples bear (degree 8 from 11 samples, fewer below, even degrees), and
    # degree 6 where noise above 0.2 % of the crest makes the variance, not the bias, the larger error
    noise = noise_level(y)
    top = CREST_FIT_DEGREE if noise < 0.002 * peak else CREST_FIT_DEGREE - 2
    degree = int(min(top, max(2, (sel.size - 3) // 2 * 2)))
    if sel.size >= 7:
        tc = t[i0]
        scale = max(abs(t[sel[0]] - tc), abs(t[sel[-1]] - tc), dt)
        u = (t[sel] - tc) / scale
        coef = np.polynomial.polynomial.polyfit(u, y[sel], degree)
        grid = np.linspace(u.min(), u.max(), 2001)
        val = np.polynomial.polynomial.polyval(grid, coef)
        k = int(np.argmax(val))
        # refine on the derivative's root near the dense maximum
        droots = np.polynomial.polynomial.polyroots(np.polynomial.polynomial.polyder(coef))
        real = droots[np.abs(droots.imag) < 1e-9].real
        real = real[(real >= u.min()) & (real <= u.max())]
        best = grid[k]
        if real.size:
            cand = real[np.argmin(np.abs(real - grid[k]))]
            if np.polynomial.polynomial.polyval(cand, coef) >= val[k]:
                best = cand
        amplitude = float(np.polynomial.polynomial.polyval(best, coef))
        arrival = float(tc + best * scale)
        n_fit = int(sel.size)
    else:
        # too few samples above half the crest: parabola through the three highest neighbours
        j = int(np.clip(i0, 1, y.size - 2))
        a, b, c = filled[j - 1: j + 2]
        den = a - 2 * b + c
        shift = 0.5 * (a - c) / den if den < 0 else 0.0
        amplitude = float(b - 0.25 * (a - c) * shift)
        arrival = float(t[j] + shift * dt)
        n_fit = 3
    index = int(np.clip(np.searchsorted(t, arrival), 0, t.size - 1))
    return MainPulse(amplitude, arrival, index, float(fwhm), noise, n_fit)


def trailing_wave(time, eta, pulse: MainPulse, *, horizon=None) -> TrailingWave:
    """The trailing wave, peak or trough, closest behind the main pulse (seed Table 1).

    After the crest the series is smoothed (quadratic Savitzky–Golay over half
    the pulse's full width at half maximum). The search starts behind the main
    pulse's own extent, where the smoothed series first falls below
    ``PULSE_END_LEVEL`` (half) of A, so the crest and the noise on it are never
    taken. The first extremum there that stands out from its surroundings
    (scipy's prominence) by 6 smoothed-noise standard deviations and 0.2 % of
    A, stands further from still water than 4 smoothed-noise standard
    deviations and 0.2 % of A, and is not a positive minimum (a shelf, not a
    trough), is the trailing wave; a least-squares quartic through the raw
    samples around it that stand at least half its (smoothed) height from
    still water, within the neighbouring extrema and behind the pulse's
    extent, gives its elevation.

    Parameters
    ----------
    time, eta : array_like, shape (n,)
        Time [s] and elevation [m] (NaN ignored).
    pulse : MainPulse
        The main pulse of the same series.
    horizon : float, optional
        Look at most this long after the crest [s] (default 12 pulse widths); an extremum
        there stands out (its prominence) against the record up to twice as far.

    Returns
    -------
    TrailingWave
        NaN fields when there is none (flat tail, or the record ends).
    """
    t = np.asarray(time, dtype=float)
    y = np.asarray(eta, dtype=float)
    if not math.isfinite(pulse.amplitude) or pulse.amplitude <= 0:
        return NAN_TRAILING
    dt = float(np.median(np.diff(t)))
    horizon = 12.0 * pulse.fwhm if horizon is None else horizon
    start = pulse.index
    stop = int(min(t.size, np.searchsorted(t, pulse.arrival + horizon)))
    if stop - start < 9:
        return NAN_TRAILING
    # an extremum's prominence is judged over twice the horizon, so that one near the horizon's
    # end is not flattened by the segment's edge; only those within the horizon are taken
    reach = int(min(t.size, np.searchsorted(t, pulse.arrival + 2.0 * horizon)))
    inside = stop - start
    seg_t = t[start:reach]
    seg = _filled(y[start:reach])
    width = max(5, int(round(0.5 * pulse.fwhm / dt)) | 1)  # odd
    if width > seg.size:
        width = seg.size if seg.size % 2 else seg.size - 1
    if width < 5:
        return NAN_TRAILING
    smooth = savgol_filter(seg, width, 2)
    noise = pulse.noise if math.isfinite(pulse.noise) else 0.0
    sigma_s = noise * float(np.sqrt(np.sum(savgol_coeffs(width, 2) ** 2)))
    threshold = max(4.0 * sigma_s, 0.002 * pulse.amplitude)
    troughs, t_props = find_peaks(-smooth, prominence=2.0 * sigma_s)
    peaks, p_props = find_peaks(smooth, prominence=2.0 * sigma_s)
    prominence = dict(zip(troughs.tolist(), t_props["prominences"]))
    prominence.update(zip(peaks.tolist(), p_props["prominences"]))
    # the main pulse's own extent: it ends where the smoothed series first falls below
    # PULSE_END_LEVEL of A behind the crest; nothing before that (the crest, the noise on it, the
    # edge of the smoothing) is a trailing wave
    fallen = np.flatnonzero(smooth < PULSE_END_LEVEL * pulse.amplitude)
    if not fallen.size:
        return NAN_TRAILING
    end = int(fallen[0])
    # extrema that stand out from their surroundings: a ripple on a shelf does not
    bar = max(TRAILING_PROMINENCE_SIGMAS * sigma_s, 0.002 * pulse.amplitude)
    candidates = sorted([(int(i), "trough") for i in troughs if i >= end and prominence[int(i)] >= bar]
                        + [(int(i), "peak") for i in peaks if i > end and prominence[int(i)] >= bar])
    for n, (i, kind) in enumerate(candidates):
        if i >= inside:
            break  # beyond the horizon
        if abs(smooth[i]) < threshold:
            continue  # within the noise of still water
        if kind == "trough" and smooth[i] > 0:
            continue  # a positive minimum: the pulse settles on a shelf; the next extremum counts
        # the samples around it that stand at least TRAILING_FIT_LEVEL of its height from still water
        outside = np.flatnonzero(np.abs(smooth) < TRAILING_FIT_LEVEL * abs(smooth[i]))
        lo = int(outside[outside < i].max()) + 1 if (outside < i).any() else 0
        hi = int(outside[outside > i].min()) if (outside > i).any() else seg.size
        # and never beyond the neighbouring extrema, nor back into the main pulse
        lo = max(lo, end, candidates[n - 1][0] if n > 0 else 0)
        hi = min(hi, candidates[n + 1][0] + 1 if n + 1 < len(candidates) else seg.size)
        if hi - lo < 5:
            lo, hi = max(end, i - 2), min(seg.size, i + 3)
        raw = y[start + lo: start + hi]
        tt = seg_t[lo:hi]
        ok = np.isfinite(raw)
        if ok.sum() >= 3:
            u = (tt[ok] - seg_t[i]) / dt
            deg = 4 if ok.sum() >= 9 else 2
            coef = np.polynomial.polynomial.polyfit(u, raw[ok], deg)
            grid = np.linspace(u.min(), u.max(), 801)
            vals = np.polynomial.polynomial.polyval(grid, coef)
            k = int(np.argmin(vals)) if kind == "trough" else int(np.argmax(vals))
            elevation = float(vals[k])
            when = float(seg_t[i] + grid[k] * dt)
        else:
            elevation, when = float(smooth[i]), float(seg_t[i])
        return TrailingWave(elevation, when, kind, abs(elevation) / pulse.amplitude)
    return NAN_TRAILING


def tail_ratio(time, eta, wave) -> float:
    """max |η| behind the main pulse over its crest [-].

    From one half-length of ``wave`` behind the crest (where its own profile is below
    1e-4 A) to the end of the record: an upper bound of a′/A where :func:`trailing_wave`
    finds none.

    Parameters
    ----------
    time, eta : array_like, shape (n,)
        Time [s] and elevation [m] of one gauge (NaN ignored).
    wave : SolitaryWave
        The target wave (its ``half_length`` [m] and ``celerity`` [m/s]).

    Returns
    -------
    float
        NaN when the record ends first, or has no pulse.
    """
    pulse = main_pulse(time, eta)
    behind = np.asarray(time) >= pulse.arrival + wave.half_length / wave.celerity
    if not behind.any() or not math.isfinite(pulse.amplitude):
        return math.nan
    return float(np.nanmax(np.abs(np.asarray(eta)[behind])) / pulse.amplitude)


def crest(coord, eta) -> tuple[float, float]:
    """Crest of a sampled pulse by a local quartic fit through the 7 samples around the highest.

    Parameters
    ----------
    coord : array_like, shape (n,)
        Where the samples are: positions [m] along a profile, or times [s] of a gauge record.
    eta : array_like, shape (n,)
        Elevation [m]. NaN samples (dropouts) are never the highest and stay out of the fit.

    Returns
    -------
    (float, float)
        The crest's coordinate (as ``coord``) and height [m]. Within 3 samples of either end
        the fit is through the 7 end samples. Where fewer than 5 of the 7 are finite, the
        highest sample itself; NaN, NaN where no sample is finite.
    """
    x = np.asarray(coord, dtype=float)
    eta = np.asarray(eta, dtype=float)
    if not np.any(np.isfinite(eta)):
        return math.nan, math.nan
    top = int(np.nanargmax(eta))
    i = int(np.clip(top, 3, eta.size - 4))
    xs, ys = x[i - 3:i + 4], eta[i - 3:i + 4]
    finite = np.isfinite(ys)
    if np.count_nonzero(finite) < 5:
        return float(x[top]), float(eta[top])
    xs, ys = xs[finite], ys[finite]
    scale = xs[-1] - xs[0]
    p = np.polynomial.Polynomial.fit((xs - x[i]) / scale, ys, 4)
    dp = p.deriv()
    roots = [r.real for r in dp.roots() if abs(r.imag) < 1e-12 and abs(r.real) <= 0.5]
    s = min(roots, key=abs) if roots else 0.0
    return float(x[i] + s * scale), float(p(s))
