"""GaugeDatasets in netCDF4 files: an atomic writer that never overwrites without ``force``, and a
reader whose round trip is exact in values, dtypes and attributes.

The reader also reads stacked files of the older layout, whose attributes that differed between
runs were joined with ``" | "`` (or stored as arrays over the runs) and listed the files in a
``files`` attribute: those attributes come back as variables over ``run``, as
:func:`labwave.gauges.stacking.stack_runs` makes them now.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr

from labwave._io import atomic_write
from labwave.errors import IngestError, SchemaError
from labwave.gauges.schema import validate_gauge_dataset
from labwave.gauges.stacking import RUN_COORDS, run_variable

#: per-gauge array attributes of an ingested run: an array of this name is per gauge, not per run
PER_GAUGE_ATTRS = ("still_water_window_start_s", "still_water_window_end_s", "range_m")
#: the separator the older stacked layout joined the runs' differing attributes with
JOINED = " | "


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
        The file written.

    Raises
    ------
    ConfigError
        When ``path`` exists and ``force`` is False.
    """
    validate_gauge_dataset(ds)
    encoding = {name: {"zlib": True, "complevel": 4} for name in ("eta", "raw", "quality") if name in ds}
    return atomic_write(path, lambda tmp: ds.to_netcdf(tmp, format="NETCDF4", engine="netcdf4",
                                                       encoding=encoding), force=force)


def _numbers(text: str):
    """The comma-separated numbers of ``text`` as a float array, or None when it is not that."""
    try:
        return np.array([float(part) for part in text.split(",")])
    except ValueError:
        return None


def _split_joined(value: str):
    """The runs' values of an attribute joined with :data:`JOINED`: numbers, arrays or text."""
    parts = value.split(JOINED)
    arrays = [_numbers(part) for part in parts]
    if all(a is not None for a in arrays):
        return [float(a[0]) for a in arrays] if all(a.size == 1 for a in arrays) else arrays
    return parts


def runs_from_joined_attributes(ds: xr.Dataset) -> xr.Dataset:
    """A stacked dataset of the older layout with its per-run attributes as variables over ``run``.

    Parameters
    ----------
    ds : xarray.Dataset
        Recognised by a ``run`` dimension and a ``files`` attribute (the runs' files joined with
        :data:`JOINED`); any other dataset is returned as it is.

    Returns
    -------
    xarray.Dataset
        Without ``files`` (the ``file`` coordinate lists them); each attribute joined with
        :data:`JOINED` into one part per run, and each numeric array attribute of one value per run
        (not one of :data:`PER_GAUGE_ATTRS`), as a variable over ``run``
        (:func:`~labwave.gauges.stacking.run_variable`).
    """
    if "run" not in ds.dims or "files" not in ds.attrs:
        return ds
    n_run, n_gauge = ds.sizes["run"], ds.sizes["gauge"]
    attrs = {}
    per_run = {}
    for key, value in ds.attrs.items():
        if key == "files":
            continue
        if n_run > 1 and isinstance(value, str) and value.count(JOINED) == n_run - 1:
            values = _split_joined(value)
        elif (isinstance(value, np.ndarray) and value.ndim == 1 and value.size == n_run and n_run > 1
              and key not in PER_GAUGE_ATTRS):
            values = value.tolist()
        else:
            attrs[key] = value
            continue
        if key != "run" and key not in RUN_COORDS:  # those are coordinates already
            per_run[key if key not in ds.variables else f"{key}_attr"] = run_variable(key, values, n_gauge)
    out = ds.assign(per_run)
    out.attrs = attrs
    return out


def open_gauge_dataset(path) -> xr.Dataset:
    """Read a GaugeDataset written by :func:`write_gauge_dataset` (loaded into memory).

    String variables come back as fixed-width unicode (as written), so that
    the round trip is exact in values, dtypes and attributes. A stacked file of
    the older layout is converted (:func:`runs_from_joined_attributes`).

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
    ds = runs_from_joined_attributes(ds)
    try:
        return validate_gauge_dataset(ds)
    except SchemaError as exc:
        raise IngestError(f"not a GaugeDataset: {exc}", path=path) from None
