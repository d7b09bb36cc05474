"""GaugeDatasets in netCDF4 files: an atomic writer that never overwrites without ``force``, and a
reader whose round trip is exact in values, dtypes and attributes."""

from __future__ import annotations

from pathlib import Path

import xarray as xr

from labwave._io import atomic_write
from labwave.errors import IngestError, SchemaError
from labwave.gauges.schema import validate_gauge_dataset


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

    String variables come back as fixed-width unicode (as written), so that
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
    try:
        return validate_gauge_dataset(ds)
    except SchemaError as exc:
        raise IngestError(f"not a GaugeDataset: {exc}", path=path) from None
