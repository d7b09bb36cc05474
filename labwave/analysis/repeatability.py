"""Repeatability of the runs of one condition (seed §4: "repeated to within 0.5 %")."""

from __future__ import annotations

import warnings

import numpy as np
import xarray as xr

from labwave.analysis.pulse import main_pulse


def repeatability(ds: xr.Dataset) -> dict:
    """Per gauge, how far the runs of a stacked GaugeDataset are from their mean.

    Parameters
    ----------
    ds : xarray.Dataset
        A GaugeDataset with a ``run`` dimension.

    Returns
    -------
    dict
        ``amplitude_pct`` : numpy.ndarray, shape (n_gauge,) — the largest
        |A_run − mean A| / mean A [%];
        ``profile_pct`` : numpy.ndarray, shape (n_gauge,) — the largest RMS of
        (η_run − mean η) over the mean's main pulse (above half its crest),
        relative to the mean amplitude [%], on the common time axis.
    """
    if "run" not in ds["eta"].dims or ds.sizes["run"] < 2:
        n = ds.sizes["gauge"]
        return {"amplitude_pct": np.full(n, np.nan), "profile_pct": np.full(n, np.nan)}
    t = ds.time.values
    eta = ds["eta"].transpose("run", "gauge", "time").values.astype(float)  # float64 sums (eta is float32)
    n_run, n_gauge, _ = eta.shape
    amp = np.full(n_gauge, np.nan)
    prof = np.full(n_gauge, np.nan)
    for g in range(n_gauge):
        amps = np.array([main_pulse(t, eta[r, g]).amplitude for r in range(n_run)])
        mean_a = np.nanmean(amps) if np.isfinite(amps).any() else np.nan
        if not np.isfinite(mean_a) or mean_a <= 0:
            continue
        amp[g] = 100.0 * np.nanmax(np.abs(amps - mean_a)) / mean_a
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # samples no run recorded
            mean_eta = np.nanmean(eta[:, g], axis=0)
        pulse = main_pulse(t, mean_eta)
        if not np.isfinite(pulse.amplitude):
            continue
        sel = np.isfinite(mean_eta) & (mean_eta > 0.5 * pulse.amplitude)
        sel &= np.abs(t - pulse.arrival) < pulse.fwhm
        if not sel.any():  # no sample of the mean main pulse to compare the runs on: NaN
            continue
        rms = [np.sqrt(np.nanmean((eta[r, g, sel] - mean_eta[sel]) ** 2)) for r in range(n_run)]
        prof[g] = 100.0 * np.nanmax(rms) / mean_a
    return {"amplitude_pct": amp, "profile_pct": prof}


def with_repeatability(ds: xr.Dataset) -> xr.Dataset:
    """``ds`` with its repeatability per gauge as two variables (a stacked GaugeDataset).

    Parameters
    ----------
    ds : xarray.Dataset
        A GaugeDataset; without a ``run`` dimension it is returned as it is (one run has nothing
        to repeat).

    Returns
    -------
    xarray.Dataset
        A new dataset with ``repeatability_amplitude_pct`` and ``repeatability_profile_pct`` over
        ``gauge`` [%] (see :func:`repeatability`).
    """
    if "run" not in ds.dims:
        return ds
    rep = repeatability(ds)
    return ds.assign(
        repeatability_amplitude_pct=("gauge", rep["amplitude_pct"], {
            "units": "%", "long_name": "largest departure of a run's main-pulse amplitude from the runs' mean"}),
        repeatability_profile_pct=("gauge", rep["profile_pct"], {
            "units": "%", "long_name": "largest RMS departure of a run's profile from the runs' mean over the "
                                       "main pulse, relative to the mean amplitude"}))
