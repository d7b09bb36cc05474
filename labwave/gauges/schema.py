"""The GaugeDataset: one xarray schema for lab, twin and synthetic recordings.

dims ``(gauge, time)``; variable ``eta`` [m] (free surface above still water,
float32: :data:`ETA_DTYPE`);
coords ``time`` [s] from the paddle trigger, ``gauge`` (names), ``x`` [m]
(distance from the paddle's mid-stroke, per gauge); optional ``paddle_x`` [m]
over time, ``raw`` (channel values as read), ``quality`` (per-sample flags);
attributes ``depth`` [m], ``sample_rate_hz``, ``source``, ``theory``, ``method``,
``epsilon``, ``flume``, ``labwave_version``, ``Conventions = "CF-1.10"`` and
provenance. Every producer builds it with :func:`make_gauge_dataset`, and every
producer's tests call :func:`validate_gauge_dataset`.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from labwave import __version__
from labwave.errors import SchemaError

SOURCES = ("lab", "sgn", "potential", "sph", "synthetic")

#: dtype of ``eta`` as every labwave producer stores it. float32 spaces values at most 3e-8 m apart
#: below 0.5 m, thousands of times finer than a resistance gauge resolves (0.1 mm) or a twin's
#: accuracy; it halves the memory of the largest array beside the float64 ``raw``. The analysis
#: computes in float64. The validator accepts any float dtype (a dataset built elsewhere).
ETA_DTYPE = np.float32

#: bit flags of the per-sample ``quality`` variable (0 = good)
QUALITY_FLAGS = {
    "missing": 1,        # blank / NaN / unreadable cell, kept as NaN
    "clipped": 2,        # at the gauge's range limit
    "dead_channel": 4,   # constant or dead channel
    "time_gap": 8,       # time column disagrees with the sample rate here
    "truncated": 16,     # from a truncated last line
    "not_recorded": 32,  # outside this run's recording (padding when runs are stacked)
}

REQUIRED_ATTRS = ("depth", "sample_rate_hz", "source", "labwave_version", "Conventions")
#: the CF conventions every GaugeDataset and every netCDF file labwave writes claim (the compliance
#: checker's ``cf:1.10`` verifies the files: labwave.gauges.netcdf)
CONVENTIONS = "CF-1.10"


def make_gauge_dataset(eta, time, gauge, x, *, depth, sample_rate_hz, source,
                       theory="", method="", epsilon=np.nan, flume="",
                       paddle_x=None, raw=None, raw_units="", quality=None, data_vars=None,
                       **provenance) -> xr.Dataset:
    """Build a GaugeDataset.

    Parameters
    ----------
    eta : array_like, shape (n_gauge, n_time)
        Free-surface elevation above still water [m]; stored as :data:`ETA_DTYPE` (no copy when it
        already is).
    time : array_like, shape (n_time,)
        Time from the paddle trigger [s].
    gauge : sequence of str
        Gauge names.
    x : array_like, shape (n_gauge,)
        Gauge distance from the paddle's mid-stroke [m].
    depth : float
        Still-water depth d [m].
    sample_rate_hz : float
        Sampling rate [Hz].
    source : {'lab', 'sgn', 'potential', 'sph', 'synthetic'}
    theory, method : str
        Target theory and generation method ('' when unknown).
    epsilon : float
        Target ε = A/d [-] (NaN when unknown).
    flume : str
        Flume profile name.
    paddle_x : array_like, shape (n_time,), optional
        Paddle position from mid-stroke [m].
    raw : array_like, shape (n_gauge, n_time), optional
        Channel values as read, in ``raw_units``.
    quality : array_like of int, shape (n_gauge, n_time), optional
        Bit flags of :data:`QUALITY_FLAGS` (0 = good).
    data_vars : dict, optional
        Further variables, name -> (dims, values, attrs), placed after the ones above (e.g. per
        gauge calibration); built in the same construction rather than merged in afterwards.
    **provenance
        Further attributes (file names, calibration, solver settings...). Values
        must be netCDF-storable (str, number, or 1-D numeric array).

    Returns
    -------
    xarray.Dataset
    """
    eta = np.asarray(eta, dtype=ETA_DTYPE)
    time = np.asarray(time, dtype=float)
    gauge = [str(g) for g in gauge]
    # one construction (a merge per variable added afterwards would align the indexes each time);
    # the dimension coordinates become coordinates by their names, x is made one below
    variables = {
        "eta": (("gauge", "time"), eta, {
            "units": "m", "long_name": "free-surface elevation above still water",
            "standard_name": "sea_surface_height_above_mean_sea_level"}),
        "gauge": ("gauge", np.array(gauge, dtype=str), {"long_name": "gauge name"}),
        "time": ("time", time, {"units": "s", "long_name": "time from the paddle trigger",
                                "standard_name": "time"}),
        "x": ("gauge", np.asarray(x, dtype=float),
              {"units": "m", "long_name": "distance from the paddle's mid-stroke"}),
    }
    if paddle_x is not None:
        variables["paddle_x"] = ("time", np.asarray(paddle_x, dtype=float),
                                 {"units": "m", "long_name": "paddle position from mid-stroke"})
    if raw is not None:
        variables["raw"] = (("gauge", "time"), np.asarray(raw, dtype=float),
                            {"units": raw_units, "long_name": "channel value as read"})
    if quality is not None:
        variables["quality"] = (("gauge", "time"), np.asarray(quality, dtype=np.int16), {
            "long_name": "sample quality flags",
            "flag_masks": np.array(list(QUALITY_FLAGS.values()), dtype=np.int16),
            "flag_meanings": " ".join(QUALITY_FLAGS)})
    for name, value in (data_vars or {}).items():
        if name in variables:
            raise SchemaError(f"data_vars names {name!r}, which make_gauge_dataset builds itself")
        variables[name] = value
    ds = xr.Dataset(variables).set_coords("x")
    ds.attrs.update({
        "Conventions": CONVENTIONS,
        "title": f"labwave gauge recording ({source})",
        "depth": float(depth), "sample_rate_hz": float(sample_rate_hz), "source": str(source),
        "theory": str(theory or ""), "method": str(method or ""), "epsilon": float(epsilon),
        "flume": str(flume or ""), "labwave_version": __version__,
    })
    for key, value in provenance.items():
        ds.attrs[key] = value
    return validate_gauge_dataset(ds)


def validate_gauge_dataset(ds: xr.Dataset) -> xr.Dataset:
    """Check that ``ds`` follows the GaugeDataset schema; return it unchanged.

    Extra leading dimensions (e.g. ``run`` for stacked repeats) are allowed
    before ``(gauge, time)``.

    Raises
    ------
    SchemaError
        Naming the first thing that is wrong.
    """
    if not isinstance(ds, xr.Dataset):
        raise SchemaError(f"expected an xarray.Dataset, got {type(ds).__name__}")
    if "eta" not in ds:
        raise SchemaError("no variable 'eta'")
    dims = ds["eta"].dims
    if dims[-2:] != ("gauge", "time"):
        raise SchemaError(f"'eta' must have dims (..., 'gauge', 'time'), has {dims}")
    if not np.issubdtype(ds["eta"].dtype, np.floating):
        raise SchemaError(f"'eta' must be floating point (labwave stores float32), is {ds['eta'].dtype}")
    for coord in ("gauge", "time", "x"):
        if coord not in ds.coords:
            raise SchemaError(f"missing coordinate {coord!r}")
    if ds["x"].dims != ("gauge",):
        raise SchemaError(f"coordinate 'x' must be over 'gauge', is over {ds['x'].dims}")
    for name, unit in (("eta", "m"), ("time", "s"), ("x", "m")):
        if ds[name].attrs.get("units") != unit:
            raise SchemaError(f"{name!r} must carry units = {unit!r}, has {ds[name].attrs.get('units')!r}")
    t = np.asarray(ds["time"].values, dtype=float)
    if t.size > 1 and not np.all(t[1:] > t[:-1]):
        raise SchemaError("'time' must increase strictly")
    if t.size and not (np.isfinite(t[0]) and np.isfinite(t[-1])):  # (increasing: the ends suffice)
        raise SchemaError("'time' must be finite")
    for key in REQUIRED_ATTRS:
        if key not in ds.attrs:
            raise SchemaError(f"missing attribute {key!r}")
    if ds.attrs["source"] not in SOURCES:
        raise SchemaError(f"attribute source = {ds.attrs['source']!r}, expected one of {SOURCES}")
    if not (float(ds.attrs["depth"]) > 0 and float(ds.attrs["sample_rate_hz"]) > 0):
        raise SchemaError("attributes depth and sample_rate_hz must be positive")
    if "paddle_x" in ds and ds["paddle_x"].dims[-1:] != ("time",):
        raise SchemaError("'paddle_x' must be over 'time'")
    for name in ("raw", "quality"):
        if name in ds and ds[name].dims[-2:] != ("gauge", "time"):
            raise SchemaError(f"{name!r} must have dims (..., 'gauge', 'time')")
    return ds
