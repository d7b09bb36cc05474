"""Working back from a run's gauges to the gap at its paddle (``labwave analyse RUN.nc --drive drive.csv``).

Two measures of how much water the paddle lost, each set against the twin (a
fast model with the bed's and walls' boundary layers and the leak model of
:mod:`labwave.twin.losses`, driven by the same drive file, run at a few gaps):

* **volume**: the volume carried past each gauge by the main pulse,
  V = c ∫ η dt over the crest ± :data:`WINDOW_FWHM` full widths at half height
  (c = √(g(d + A)) of the pulse's own A), against the volume the piston
  displaced, S · d. Without a leak the ratio is near 1 (the boundary layers keep the
  volume, the pulse's shape sets the rest); a gap lowers it. One estimate per
  gauge; the estimate is their mean, its error their spread;
* **amplitude**: the crest at the first gauge against the twin's at the same gauge; its
  uncertainty holds the leak model's error against SPH and the twin's own model error
  at the run's ε (:func:`labwave.twin.sizing.model_error`: SGN's 4.6 % at ε = 0.3), which
  is larger than a few millimetres of gap do to the crest.

For each measure the twin's value is computed at the gaps of ``gaps`` and the
recording's value is read back through that curve (linear interpolation; beyond the
last gap, linear extrapolation). The uncertainty adds the calibrated discharge
coefficient's relative spread (g C_d is what the gauges see:
:data:`labwave.twin.losses.DISCHARGE_COEFFICIENT_SPREAD`) to the measure's own.
The combined ``leak_gap_m`` is the inverse-variance mean of the two.
"""

from __future__ import annotations

import math

import numpy as np

from labwave.constants import GRAVITY
from labwave.errors import ConfigError

WINDOW_FWHM = 2.5
"""Half-width of the volume window about the crest, in full widths at half height (η/A ≈ 6e-4 at its ends for a sech² pulse) [-]."""

DEFAULT_GAPS = (0.0, 0.004, 0.008, 0.016)
"""Gaps at which the twin is run to read the measures back [m]."""


def pulse_measures(ds) -> dict:
    """Crest A [m] and pulse volume ratio V/(S d) [-] per gauge, needs ``stroke`` [m] in the call.

    Returns
    -------
    dict
        ``amplitude`` [m] and ``volume`` [m²] (c ∫η dt over the pulse window), arrays over gauges.
    """
    from labwave.analysis.measures import masked_eta
    from labwave.analysis.pulse import main_pulse
    from labwave.gauges.stacking import select_run

    run = select_run(ds, 0)     # stacked runs: the first
    t = np.asarray(run["time"], dtype=float)
    eta = np.asarray(masked_eta(run), dtype=float)
    depth = float(run.attrs["depth"])
    amps, vols = [], []
    for g in range(eta.shape[0]):
        p = main_pulse(t, eta[g])
        if not np.isfinite(p.amplitude):
            amps.append(np.nan)
            vols.append(np.nan)
            continue
        inside = np.abs(t - p.arrival) <= WINDOW_FWHM * p.fwhm
        c = math.sqrt(GRAVITY * (depth + p.amplitude))
        amps.append(p.amplitude)
        vols.append(c * float(np.trapezoid(np.nan_to_num(eta[g][inside]), t[inside])))
    return {"amplitude": np.array(amps), "volume": np.array(vols)}


def _read_back(gaps, curve, value):
    """The gap at which the twin's ``curve`` (over ``gaps``) takes ``value``: interpolated, extrapolated linearly."""
    gaps, curve = np.asarray(gaps, float), np.asarray(curve, float)
    order = np.argsort(curve)
    c, g = curve[order], gaps[order]
    if value <= c[0]:
        lo, hi = 0, 1
    elif value >= c[-1]:
        lo, hi = -2, -1
    else:
        return float(np.interp(value, c, g))
    slope = (g[hi] - g[lo]) / (c[hi] - c[lo]) if c[hi] != c[lo] else 0.0
    return float(g[lo] + slope * (value - c[lo]))


def estimate_leak(ds, drive, flume=None, *, model: str = "sgn", gaps=DEFAULT_GAPS, resolution: float = 4.0,
                  losses: str = "walls", theory: str | None = None, method: str | None = None,
                  progress: bool = False) -> dict:
    """Estimate the effective gap at the paddle of a recorded run, and the loss it made.

    Parameters
    ----------
    ds : xarray.Dataset
        The run's GaugeDataset (``depth``, ``epsilon``, ``theory``, ``method``, ``flume`` attributes
        where known).
    drive : str or path
        The drive file the run was driven by.
    flume : Flume, optional
        Default: the dataset's ``flume`` attribute's profile.
    model : str
        The fast model the twin runs (``sgn`` or ``potential``).
    gaps : sequence of float
        Gaps the twin is run at [m] (the first should be 0).
    resolution : float
        The twin's resolution.
    losses : str
        The twin's boundary layers.
    theory, method : str, optional
        The run's target (for the twin's sizing only); default the dataset's, else Rayleigh / GM.

    Returns
    -------
    dict
        ``leak_gap_m``, ``leak_gap_err_m`` (combined), ``leak_gap_volume_m``, ``leak_gap_volume_err_m``,
        ``leak_gap_amplitude_m``, ``leak_gap_amplitude_err_m``, ``leak_volume_ratio`` (per gauge, V/(S d)),
        ``leak_twin_volume_ratio`` (per gauge, twin without a gap), ``leak_amplitude_loss`` (1 − A/A_twin at
        the first gauge, the twin without a gap), ``leak_stroke_m``, ``leak_model``, ``leak_gaps_m``,
        ``leak_discharge_coefficient``.
    """
    from labwave.flume import load_flume
    from labwave.twin.losses import DISCHARGE_COEFFICIENT, DISCHARGE_COEFFICIENT_SPREAD
    from labwave.twin.run import run_twin
    from labwave.twin.scene import make_scene
    from labwave.wavemaker import read_drive_file

    attrs = ds.attrs
    if flume is None:
        if not attrs.get("flume"):
            raise ConfigError("the dataset names no flume: give the flume profile for the leak estimate")
        flume = load_flume(attrs["flume"])
    depth = float(attrs["depth"])
    dr = read_drive_file(drive)
    stroke = float(dr.trajectory.x_end - dr.trajectory.x_start)
    if not stroke > 0:
        raise ConfigError(f"{drive}: the drive's stroke is {stroke} m; a leak estimate needs a forward stroke")
    rec = pulse_measures(ds)
    eps = attrs.get("epsilon")
    eps = float(eps) if eps is not None and np.isfinite(float(eps)) else float(np.nanmax(rec["amplitude"])) / depth
    theory = theory or str(attrs.get("theory") or "rayleigh")
    method = method or str(attrs.get("method") or "gm")
    names = [str(v) for v in np.asarray(ds["gauge"])]
    xs = np.asarray(ds["x"], dtype=float)
    twin_amp, twin_vol = [], []
    model_err = None
    for gap in gaps:
        scene = make_scene(flume, theory, method, depth, eps, gap=float(gap), drive=drive,
                           gauges=list(zip(names, xs)), tolerance=1.0)
        if model_err is None:
            from labwave.twin.sizing import model_error

            model_err = model_error(model, scene) or 0.0
        tw = run_twin(scene, model, progress=progress, resolution=resolution, losses=losses, leak=True)
        m = pulse_measures(tw)
        twin_amp.append(m["amplitude"])
        twin_vol.append(m["volume"])
    twin_amp, twin_vol = np.array(twin_amp), np.array(twin_vol)
    sd = stroke * depth
    live = np.isfinite(rec["volume"])
    if not live.any():
        raise ConfigError("no gauge of the dataset recorded a pulse: no leak estimate")
    per_gauge = np.array([_read_back(gaps, twin_vol[:, g], rec["volume"][g]) for g in np.flatnonzero(live)])
    vol_gap = float(np.mean(per_gauge))
    cd_rel = DISCHARGE_COEFFICIENT_SPREAD / DISCHARGE_COEFFICIENT
    vol_spread = float(np.std(per_gauge, ddof=1) / math.sqrt(per_gauge.size)) if per_gauge.size > 1 else abs(vol_gap)
    vol_err = math.hypot(vol_spread, cd_rel * vol_gap)
    first = int(np.argmin(np.where(live, xs, np.inf)))
    amp_gap = _read_back(gaps, twin_amp[:, first], rec["amplitude"][first])
    # the amplitude's own uncertainty: the leak model's error against SPH and the twin's model error at
    # this ε (against potential flow), turned into gap by the twin's crest lost per metre of gap
    slope = abs((twin_amp[-1, first] - twin_amp[0, first]) / (gaps[-1] - gaps[0])) if gaps[-1] != gaps[0] else np.inf
    from labwave.twin.losses import LEAK_AMPLITUDE_ERROR

    amp_rel = math.hypot(LEAK_AMPLITUDE_ERROR, model_err)
    amp_err = math.hypot(amp_rel * rec["amplitude"][first] / slope if slope > 0 else np.inf, cd_rel * amp_gap)
    weights = np.array([1.0 / vol_err ** 2 if vol_err > 0 else 0.0, 1.0 / amp_err ** 2 if amp_err > 0 else 0.0])
    if weights.sum() > 0:
        gap = float((weights[0] * vol_gap + weights[1] * amp_gap) / weights.sum())
        err = float(1.0 / math.sqrt(weights.sum()))
    else:
        gap, err = vol_gap, vol_err
    return dict(leak_gap_m=max(gap, 0.0), leak_gap_err_m=err,
                leak_gap_volume_m=vol_gap, leak_gap_volume_err_m=vol_err,
                leak_gap_amplitude_m=amp_gap, leak_gap_amplitude_err_m=amp_err,
                leak_volume_ratio=(rec["volume"] / sd).tolist(),
                leak_twin_volume_ratio=(twin_vol[0] / sd).tolist(),
                leak_amplitude_loss=float(1.0 - rec["amplitude"][first] / twin_amp[0, first]),
                leak_stroke_m=stroke, leak_model=model, leak_gaps_m=[float(g) for g in gaps],
                leak_discharge_coefficient=DISCHARGE_COEFFICIENT)
