"""GaugeDatasets in netCDF4 files: an atomic writer that never overwrites without ``force``, and a
reader that gives back the dataset that was written.

Every netCDF file labwave writes goes through :func:`write_netcdf`, which makes the file CF-1.10
clean at the file border and leaves the in-memory dataset as it is:

* ``time`` (seconds from the paddle trigger in memory, units ``s``) is written as a CF time
  coordinate: the same numbers, units ``seconds since <epoch>``, where the epoch is the trigger's
  clock time (:func:`trigger_epoch`: the run's ``start`` + ``trigger_s``; :data:`UNKNOWN_EPOCH`
  where the dataset does not know it, as in a twin run), ``calendar = "standard"``, ``axis = "T"``,
  a ``comment`` saying what the epoch is, and no ``_FillValue``;
* a dimension coordinate of strings (``gauge``, ``run``, ``flag``, ``case``) is written as the
  auxiliary coordinate ``<dim>_name`` over ``<dim>`` (CF coordinate variables are numeric);
* no dimension coordinate carries a ``_FillValue``; ``Conventions = "CF-1.10"``;
* the global ``history`` gains a line ``<UTC time>: labwave <version> <what made it>``.

:func:`open_netcdf` undoes each of these, so that ``time`` is float seconds from the trigger again
(never decoded to datetimes) with the epoch kept in its attribute ``epoch`` (the next write uses it),
``ds.sel(gauge="WG1")`` works, and ``history`` is kept. Files written before these rules (time in
``s`` with a ``_FillValue``, string dimension coordinates, no ``history``) read as they always did.

The reader also reads stacked files of the older layout, whose attributes that differed between
runs were joined with ``" | "`` (or stored as arrays over the runs) and listed the files in a
``files`` attribute: those attributes come back as variables over ``run``, as
:func:`labwave.gauges.stacking.stack_runs` makes them now.
"""

from __future__ import annotations

import re
from datetime import datetime, timedelta, timezone
from pathlib import Path

import numpy as np
import xarray as xr

from labwave import __version__
from labwave._io import atomic_write
from labwave.errors import IngestError, SchemaError
from labwave.gauges.schema import CONVENTIONS, validate_gauge_dataset
from labwave.gauges.stacking import RUN_COORDS, run_variable

#: per-gauge array attributes of an ingested run: an array of this name is per gauge, not per run
PER_GAUGE_ATTRS = ("still_water_window_start_s", "still_water_window_end_s", "range_m")
#: the separator the older stacked layout joined the runs' differing attributes with
JOINED = " | "
#: the epoch of ``time``'s units where the trigger's clock time is not known (a twin run, a record
#: without a start); the time attribute ``comment`` says so
UNKNOWN_EPOCH = "1970-01-01T00:00:00Z"
#: suffix of the auxiliary coordinate a dimension coordinate of strings is written as
NAME_SUFFIX = "_name"
_SINCE = re.compile(r"^\s*(?:seconds?|secs?|s)\s+since\s+(\S.*?)\s*$")


def _first(ds: xr.Dataset, key: str):
    """The dataset's attribute ``key``, or the first run's value of a variable or coordinate ``key``."""
    if key in ds.attrs:
        return ds.attrs[key]
    if key in ds.variables and ds[key].size:
        return np.asarray(ds[key].values).ravel()[0].item()
    return None


def trigger_epoch(ds: xr.Dataset) -> tuple[str, str]:
    """The clock time of ``ds``'s time zero (the paddle trigger), as the epoch of ``time``'s CF units.

    Parameters
    ----------
    ds : xarray.Dataset
        With ``time`` in seconds from the trigger [s].

    Returns
    -------
    epoch : str
        ISO 8601: ``time``'s attribute ``epoch`` when it has one (a dataset read back from a file);
        else the run's ``start`` (the start of logging) + ``trigger_s`` [s] (the first run's, when runs
        are stacked), with the start's zone if it gives one; else :data:`UNKNOWN_EPOCH`.
    comment : str
        What the epoch is, in words (written as ``time``'s ``comment``).
    """
    what = "seconds from the paddle trigger (the start of the stroke phase)"
    stacked = "run" in ds.dims and ds.sizes["run"] > 1
    if stacked:
        what = "seconds from each run's paddle trigger (the start of the stroke phase)"
    epoch = ds["time"].attrs.get("epoch") if "time" in ds.variables else None
    if not epoch:
        start, trigger = _first(ds, "start"), _first(ds, "trigger_s")
        try:
            clock = datetime.fromisoformat(str(start).strip().replace("Z", "+00:00"))
            epoch = (clock + timedelta(seconds=float(trigger or 0.0))).isoformat()
        except (TypeError, ValueError, OverflowError):
            epoch = UNKNOWN_EPOCH
    if epoch == UNKNOWN_EPOCH:
        return epoch, f"{what}; the trigger's clock time is not known, and {UNKNOWN_EPOCH} stands for it"
    whose = "the first run's" if stacked else "the run's"
    try:
        zone = datetime.fromisoformat(epoch.replace("Z", "+00:00")).tzinfo is not None
    except ValueError:
        zone = True
    return epoch, (f"{what}; the epoch of the units is {whose} trigger on the logger's clock "
                   f"(start + trigger_s)" + ("" if zone else ", without a time zone as the recording gave none"))


def history_line(what: str) -> str:
    """One line of the global ``history``: ``<UTC ISO time>: labwave <version> <what>``."""
    stamp = datetime.now(timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")
    return f"{stamp}: labwave {__version__} {what}"


def to_cf(ds: xr.Dataset, history: str) -> tuple[xr.Dataset, dict]:
    """The dataset as :func:`write_netcdf` puts it on disk, and the encoding it writes it with.

    Parameters
    ----------
    ds : xarray.Dataset
        Left unchanged (a shallow copy is changed).
    history : str
        What made the file (the ``history`` line's end).

    Returns
    -------
    (xarray.Dataset, dict)
        The CF form (see the module's docstring) and the per-variable encoding
        (no ``_FillValue`` on dimension coordinates).

    Raises
    ------
    SchemaError
        When a string dimension coordinate's ``<dim>_name`` is taken by another variable.
    """
    out = ds.copy()
    encoding = {}
    if "time" in out.variables and out["time"].attrs.get("units") == "s":
        epoch, comment = trigger_epoch(ds)
        attrs = {k: v for k, v in out["time"].attrs.items() if k != "epoch"}
        attrs.update(units=f"seconds since {epoch}", calendar="standard", axis="T",
                     standard_name="time", comment=comment)
        out["time"].attrs = attrs
    for dim in list(out.dims):
        if dim in out.variables and out[dim].dtype.kind in "OSU":
            name = f"{dim}{NAME_SUFFIX}"
            if name in out.variables:
                raise SchemaError(f"the string coordinate {dim!r} is written as {name!r}, "
                                  f"but the dataset already has a variable {name!r}")
            out = out.rename_vars({dim: name})
        elif dim in out.variables:
            encoding[dim] = {"_FillValue": None}
    out.attrs = dict(out.attrs)
    out.attrs["Conventions"] = CONVENTIONS
    out.attrs.pop("history", None)
    old = str(ds.attrs.get("history", "")).rstrip("\n")
    out.attrs["history"] = (old + "\n" if old else "") + history_line(history)
    return out, encoding


def write_netcdf(ds: xr.Dataset, path, *, force: bool = False, history: str = "",
                 encoding: dict | None = None) -> Path:
    """Write any dataset to netCDF4, CF-clean (:func:`to_cf`) and atomically (temporary file, then rename).

    Parameters
    ----------
    ds : xarray.Dataset
    path : str or os.PathLike
    force : bool
        Replace an existing file (otherwise refuse).
    history : str
        What made the file, for the ``history`` line (default: the dataset's ``title``).
    encoding : dict, optional
        Further per-variable encoding (compression).

    Returns
    -------
    pathlib.Path
        The file written.

    Raises
    ------
    ConfigError
        When ``path`` exists and ``force`` is False.
    """
    out, enc = to_cf(ds, history or f"wrote {ds.attrs.get('title', 'a dataset')}")
    for name, extra in (encoding or {}).items():
        enc.setdefault(name, {}).update(extra)
    return atomic_write(path, lambda tmp: out.to_netcdf(tmp, format="NETCDF4", engine="netcdf4",
                                                        encoding=enc), force=force)


def write_gauge_dataset(ds: xr.Dataset, path, *, force: bool = False, history: str = "") -> Path:
    """Check a GaugeDataset against the schema and write it with :func:`write_netcdf` (same parameters,
    result and errors), ``eta``, ``raw`` and ``quality`` compressed."""
    validate_gauge_dataset(ds)
    encoding = {name: {"zlib": True, "complevel": 4} for name in ("eta", "raw", "quality") if name in ds}
    return write_netcdf(ds, path, force=force, history=history, encoding=encoding)


def from_cf(ds: xr.Dataset, path=None) -> xr.Dataset:
    """Undo :func:`to_cf` on a dataset read from a file (a file of the older layout passes unchanged).

    Raises
    ------
    IngestError
        When ``time`` has CF units in another unit than seconds.
    """
    if "time" in ds.variables:
        attrs = dict(ds["time"].attrs)
        units = str(attrs.get("units", ""))
        match = _SINCE.match(units)
        if match:
            for key, value in (("calendar", "standard"), ("axis", "T")):
                if attrs.get(key) == value:
                    del attrs[key]
            attrs.pop("comment", None)
            attrs.update(units="s", epoch=match.group(1))
            ds["time"].attrs = attrs
        elif " since " in units:
            raise IngestError(f"time has units {units!r}; labwave reads 'seconds since <epoch>' or 's'",
                              path=path)
    for name in list(ds.variables):
        dim = name[: -len(NAME_SUFFIX)]
        if (name.endswith(NAME_SUFFIX) and ds[name].dims == (dim,) and dim not in ds.variables
                and ds[name].dtype.kind in "OSU"):
            ds = ds.rename_vars({name: dim}).set_coords(dim)
            if dim not in ds.indexes:
                ds = ds.set_xindex(dim)
    return ds


def open_netcdf(path) -> xr.Dataset:
    """Read a netCDF file labwave wrote (loaded into memory), undoing the CF form (:func:`from_cf`).

    ``time`` stays float seconds (never decoded to datetimes); string variables come back as
    fixed-width unicode; no variable keeps its file encoding.

    Raises
    ------
    IngestError
        When the file cannot be read.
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
    ds.encoding = {}
    return from_cf(ds, path)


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

    The dataset comes back as it was written (:func:`open_netcdf`): the same values, dtypes and
    attributes, string variables as fixed-width unicode, plus ``time``'s ``epoch`` and the file's
    ``history``. A stacked file of the older layout is converted
    (:func:`runs_from_joined_attributes`).

    Raises
    ------
    IngestError
        When the file cannot be read or is not a GaugeDataset.
    """
    path = Path(path)
    ds = runs_from_joined_attributes(open_netcdf(path))
    try:
        return validate_gauge_dataset(ds)
    except SchemaError as exc:
        raise IngestError(f"not a GaugeDataset: {exc}", path=path) from None
