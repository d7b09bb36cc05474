"""Several runs of one condition on one ``run`` dimension.

Stacking is reshaping: the runs are put on one time grid and along ``run``;
what differs from run to run in their attributes becomes a variable of
dimension ``run`` (``file`` and ``start`` are coordinates of it), and what is
the same for all runs stays an attribute. Figures over the runs (the
repeatability) are the analysis' (:func:`labwave.analysis.repeatability.with_repeatability`).
"""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from labwave.errors import ConfigError, IngestError
from labwave.gauges.schema import QUALITY_FLAGS, REQUIRED_ATTRS, validate_gauge_dataset

#: attributes of the runs that become coordinates along ``run``
RUN_COORDS = ("file", "start")
#: attributes that must agree between the runs to within a relative 1e-9 (the first run's is kept)
SHARED_NUMBERS = ("sample_rate_hz", "depth")


def _isnan(a: np.ndarray) -> np.ndarray:
    try:
        return np.isnan(a.astype(float))
    except (TypeError, ValueError):
        return np.zeros(a.shape, dtype=bool)


def _attr_equal(a, b) -> bool:
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        return a.shape == b.shape and bool(np.all((a == b) | (_isnan(a) & _isnan(b))))
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return a == b


def _is_number(v) -> bool:
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool)


def run_variable(key: str, values: list, n_gauge: int):
    """One attribute's values in each run as a variable over ``run``.

    Parameters
    ----------
    key : str
        The attribute's name.
    values : list
        Its value in each run (None where a run lacks it).
    n_gauge : int
        Number of gauges: a 1-D array value of that length is per gauge.

    Returns
    -------
    tuple
        ``(dims, values, attrs)`` for :meth:`xarray.Dataset.assign`: numbers over ``("run",)``
        (int when all are, else float, NaN where missing); 1-D arrays over ``("run", "gauge")``
        when n_gauge long, else over ``("run", key + "_index")`` (NaN-padded); anything else as
        text over ``("run",)``.
    """
    attrs = {"long_name": f"{key} of each run"}
    present = [v for v in values if v is not None]
    if present and all(_is_number(v) for v in present):
        if len(present) == len(values) and all(isinstance(v, (int, np.integer)) for v in values):
            return ("run",), np.array(values, dtype=np.int64), attrs
        return ("run",), np.array([np.nan if v is None else float(v) for v in values]), attrs
    if present and all(isinstance(v, np.ndarray) and v.ndim == 1 and v.dtype.kind in "iuf" for v in present):
        width = max(v.size for v in present)
        table = np.full((len(values), width), np.nan)
        for r, v in enumerate(values):
            if v is not None:
                table[r, : v.size] = v
        dims = ("run", "gauge") if width == n_gauge else ("run", f"{key}_index")
        return dims, table, attrs
    text = ["" if v is None else (",".join(f"{x:g}" for x in v) if isinstance(v, np.ndarray) else str(v))
            for v in values]
    return ("run",), np.array(text, dtype=str), attrs


def run_attribute(ds: xr.Dataset, key: str, run: int = 0, default=None):
    """The value of provenance ``key`` for one run of ``ds``.

    Parameters
    ----------
    ds : xarray.Dataset
        A GaugeDataset, stacked along ``run`` or not.
    key : str
        An attribute name (e.g. ``flume``, ``epsilon``, ``trigger_s``).
    run : int
        Index along ``run`` (ignored without that dimension).
    default
        When neither a variable over ``run`` nor an attribute has that name.

    Returns
    -------
    object
        The run's value of the variable ``key`` over ``run`` (an attribute that differed between
        the runs), else the attribute ``key`` (the same for all runs), else ``default``.
    """
    if key in ds.variables and ds[key].dims[:1] == ("run",):
        value = ds[key].values[run]
        return value.item() if isinstance(value, np.generic) else value
    return ds.attrs.get(key, default)


def run_names(ds: xr.Dataset) -> list[str]:
    """The names of the runs of a GaugeDataset: its ``run`` coordinate when stacked, else one name (its
    ``run`` attribute, or 'run')."""
    if "run" in ds["eta"].dims:
        return [str(r) for r in ds["run"].values]
    return [str(ds.attrs.get("run", "run"))]


def select_run(ds: xr.Dataset, run: int = 0) -> xr.Dataset:
    """Run ``run`` of a stacked GaugeDataset as a GaugeDataset of one run.

    What differed between the runs (variables and coordinates over ``run``
    alone: ``file``, ``start``, a per-run ``epsilon`` ...) becomes attributes
    again, and the ``run`` attribute is the run's name. A dataset without a
    ``run`` dimension is one run already: it is returned as it is.

    Parameters
    ----------
    ds : xarray.Dataset
        A GaugeDataset, stacked along ``run`` or not.
    run : int
        Index along ``run``.

    Returns
    -------
    xarray.Dataset
    """
    if "run" not in ds["eta"].dims:
        return ds
    name = str(ds["run"].values[run])
    out = ds.isel(run=run)
    attrs = dict(ds.attrs)
    for var in list(out.variables):
        if var != "run" and ds[var].dims == ("run",):
            value = out[var].values
            attrs[var] = value.item() if value.ndim == 0 else value
            out = out.drop_vars(var)
    out = out.drop_vars("run", errors="ignore")
    attrs["run"] = name
    out.attrs = attrs
    return out


def _check_one_condition(datasets) -> None:
    first = datasets[0]
    for ds in datasets[1:]:
        where = ds.attrs.get("file", "a run")
        if list(ds.gauge.values) != list(first.gauge.values) or not np.allclose(ds.x.values, first.x.values):
            raise IngestError(f"gauges {list(ds.gauge.values)} at {list(ds.x.values)} m differ from the first "
                              f"run's {list(first.gauge.values)} at {list(first.x.values)} m "
                              f"(expected runs of one condition)", path=where)
        for key in SHARED_NUMBERS:
            if not math.isclose(float(ds.attrs[key]), float(first.attrs[key]), rel_tol=1e-9):
                raise IngestError(f"{key} = {ds.attrs[key]} differs from the first run's {first.attrs[key]}",
                                  path=where)


def _common_grid(datasets) -> np.ndarray:
    """One time axis [s] for all runs: the first run's samples, extended to cover every run."""
    first = datasets[0]
    rate = float(first.attrs["sample_rate_hz"])
    dt = 1.0 / rate
    t_ref = float(first.time.values[0])
    k_lo = min(int(np.floor((float(ds.time.values[0]) - t_ref) * rate + 1e-6)) for ds in datasets)
    k_hi = max(int(np.ceil((float(ds.time.values[-1]) - t_ref) * rate - 1e-6)) for ds in datasets)
    grid = t_ref + np.arange(k_lo, k_hi + 1) * dt
    if first.time.size > 1 and not np.allclose(first.time.values, t_ref + np.arange(first.time.size) * dt,
                                               rtol=0, atol=1e-6 * dt + 1e-12):
        grid = np.union1d(first.time.values, grid)  # keep the first run's own (irregular) times
    return grid


def _on_grid(ds: xr.Dataset, grid: np.ndarray, dt: float, time_attrs: dict):
    """``ds`` on ``grid`` (sample period ``dt`` [s]): exactly (padded with NaN flagged
    ``not_recorded``) when its samples fall on it, else interpolated linearly; returns (dataset,
    is it exact)."""
    t = ds.time.values
    idx = np.clip(np.searchsorted(grid, t), 0, grid.size - 1)
    below = np.maximum(idx - 1, 0)  # the nearer of the grid's neighbours (t may sit a rounding above one)
    idx = np.where(np.abs(grid[below] - t) < np.abs(grid[idx] - t), below, idx)
    exact = np.all(np.abs(grid[idx] - t) <= 1e-6 * dt + 1e-12) and np.unique(idx).size == t.size
    new = {}
    for var in ("eta", "raw", "quality"):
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
    pieces = {var: (ds[var].dims, new[var], ds[var].attrs) for var in new}
    others = {var: ds[var] for var in ds.data_vars if var not in new and "time" not in ds[var].dims}
    one = xr.Dataset({**pieces, **others},
                     coords={"gauge": ds.gauge, "time": ("time", grid, time_attrs), "x": ds.x,
                             **({"flag": ds.flag} if "flag" in ds.coords else {})})
    return one, bool(exact)


def _run_names(datasets, names) -> list:
    run_names = list(names) if names is not None else [str(ds.attrs.get("run", f"run{i}"))
                                                      for i, ds in enumerate(datasets)]
    seen: dict = {}
    for i, name in enumerate(run_names):
        if name in seen:
            run_names[i] = f"{name}#{i}"
        seen[name] = i
    return run_names


def split_attributes(datasets, n_gauge: int, taken=()):
    """The runs' attributes: those equal in every run, and the others as variables over ``run``.

    Parameters
    ----------
    datasets : sequence of xarray.Dataset
    n_gauge : int
    taken : collection of str
        Variable names already used (an attribute of that name becomes ``<name>_attr``).

    Returns
    -------
    attrs : dict
        The attributes equal in every run (NaN equal to NaN), and the first run's
        :data:`SHARED_NUMBERS` (checked to agree by :func:`stack_runs`).
    per_run : dict
        Name -> ``(dims, values, attrs)`` (:func:`run_variable`) for the others, but ``run`` (the
        coordinate's names) and :data:`RUN_COORDS`.

    Raises
    ------
    IngestError
        When a required attribute of the schema (``source``, ``labwave_version``, ...) differs.
    """
    keys = list(dict.fromkeys(key for ds in datasets for key in ds.attrs))
    attrs = {}
    per_run = {}
    for key in keys:
        values = [ds.attrs.get(key) for ds in datasets]
        if key in SHARED_NUMBERS or all(_attr_equal(v, values[0]) for v in values[1:]):
            attrs[key] = values[0]
            continue
        if key in REQUIRED_ATTRS:
            r = next(r for r, v in enumerate(values) if not _attr_equal(v, values[0]))
            raise IngestError(f"{key} = {values[r]!r} differs from the first run's {values[0]!r} "
                              f"(expected runs of one condition)", path=datasets[r].attrs.get("file", "a run"))
        if key == "run" or key in RUN_COORDS:
            continue
        per_run[key if key not in taken else f"{key}_attr"] = run_variable(key, values, n_gauge)
    return attrs, per_run


def stack_runs(datasets, *, names=None) -> xr.Dataset:
    """Stack GaugeDatasets of one condition along a new leading ``run`` dimension.

    The runs must share gauges, positions, sample rate and depth. Their time
    axes are put on one grid (the first run's samples, extended): a run on the
    same sample grid keeps its values exactly, padded with NaN flagged
    ``not_recorded``; a run off the grid (sub-sample trigger offset, time gaps)
    is interpolated linearly onto it, and ``stack_notes`` says so.

    Parameters
    ----------
    datasets : sequence of xarray.Dataset
    names : sequence of str, optional
        Run names (default: each dataset's ``run`` attribute, made unique).

    Returns
    -------
    xarray.Dataset
        With coordinates ``run`` (names), ``file`` and ``start`` over ``run``;
        the per-gauge variables over ``(run, gauge)``; each attribute that
        differs between the runs as a variable over ``run`` (``(run, gauge)``
        for a per-gauge array; see :func:`run_attribute`), the others as
        attributes. Repeatability figures are not computed here: the analysis
        adds them (:func:`labwave.analysis.repeatability.with_repeatability`).

    Raises
    ------
    IngestError
        When the runs differ in gauges, positions, sample rate, depth or source.
    """
    datasets = [validate_gauge_dataset(ds) for ds in datasets]
    if not datasets:
        raise ConfigError("stack_runs needs at least one dataset")
    _check_one_condition(datasets)
    first = datasets[0]
    grid = _common_grid(datasets)
    out = []
    notes = []
    for r, ds in enumerate(datasets):
        one, exact = _on_grid(ds, grid, 1.0 / float(first.attrs["sample_rate_hz"]), first.time.attrs)
        if not exact:
            notes.append(f"run {r} ({ds.attrs.get('file', '')}) is off the common sample grid: "
                         f"interpolated linearly onto it")
        out.append(one)
    stacked = xr.concat(out, dim="run", data_vars="all", coords="minimal", compat="override",
                        join="override", combine_attrs="override")
    stacked = stacked.assign_coords(
        run=("run", np.array(_run_names(datasets, names), dtype=str), {"long_name": "run name"}),
        **{key: ("run", np.array([str(ds.attrs.get(key, "")) for ds in datasets], dtype=str))
           for key in RUN_COORDS})
    attrs, per_run = split_attributes(datasets, stacked.sizes["gauge"], taken=set(stacked.variables))
    stacked = stacked.assign(per_run)
    attrs["stack_notes"] = "\n".join(notes)
    stacked.attrs = attrs
    stacked.time.attrs.update(first.time.attrs)
    return validate_gauge_dataset(stacked)
