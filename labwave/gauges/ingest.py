"""Gauge files into GaugeDatasets: the ingest pipeline, one step per module.

:func:`read_gauge_file` reads one file through the reader registry
(:mod:`labwave.gauges.readers`), calibrates each channel linearly
(:mod:`~labwave.gauges.calibration`: η_cal = gain · raw_SI + offset, gain and
offset from the file's header or the flume profile), puts its samples on a
time axis from the paddle trigger (:mod:`~labwave.gauges.timeaxis`), takes the
still-water level of each gauge as the mean over a quiet window before the wave
arrives (:mod:`~labwave.gauges.stillwater`, in the passes over each channel of
:mod:`~labwave.gauges.channels`), measures ``eta`` from it, and flags every
doubtful sample in ``quality`` (bits of
:data:`labwave.gauges.schema.QUALITY_FLAGS`). Nothing read is dropped: the
channel values stay in ``raw`` exactly as written.

:func:`ingest_files` reads several files of one condition and stacks them
along a ``run`` dimension (:func:`~labwave.gauges.stacking.stack_runs`).
:func:`~labwave.gauges.netcdf.write_gauge_dataset` /
:func:`~labwave.gauges.netcdf.open_gauge_dataset` are the netCDF4 writer and
reader. Importing this module does not import numba: the kernels are imported by
the steps that run them.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import xarray as xr

from labwave.errors import ConfigError, IngestError, LabwaveWarning, SchemaError
from labwave.flume import Flume, load_flume
from labwave.gauges.calibration import Calibration, calibrate
from labwave.gauges.channels import THREADED_SAMPLES, ChannelPasses, channel_passes
from labwave.gauges.netcdf import open_gauge_dataset, write_gauge_dataset
from labwave.gauges.readers import HEADER_KEYS, READERS, RawRecording, sniff_format
from labwave.gauges.schema import QUALITY_FLAGS, make_gauge_dataset
from labwave.gauges.stacking import stack_runs
from labwave.gauges.stillwater import ARRIVAL_BLOCK, given_windows, quiet_window
from labwave.gauges.timeaxis import GAP_TOLERANCE, RATE_TOLERANCE, TimeAxis, time_axis

__all__ = [
    "ARRIVAL_BLOCK",
    "GAP_TOLERANCE",
    "RATE_TOLERANCE",
    "THREADED_SAMPLES",
    "ingest_files",
    "open_gauge_dataset",
    "quiet_window",
    "read_gauge_file",
    "stack_runs",
    "write_gauge_dataset",
]


def _as_flume(flume) -> Flume | None:
    if flume is None or isinstance(flume, Flume):
        return flume
    return load_flume(flume)


def _reader(path: Path, format: str | None):
    name = format or sniff_format(path)
    if name not in READERS:
        raise ConfigError(f"unknown gauge file format {name!r}; readers: {', '.join(READERS)}")
    return READERS[name]


def _read_recording(path: Path, flume: Flume | None, format: str | None, strict: bool,
                    run: str | None = None) -> RawRecording:
    """The file (its run ``run``, for a file of several) parsed by its reader (sniffed when ``format``
    is None); with ``strict``, refused at its first unreadable cell."""
    reader = _reader(path, format)
    if run is not None and reader.runs is None:
        raise ConfigError(f"{path}: run={run!r}, but a {reader.name} file holds one run")
    rec = reader.read(path, flume) if run is None else reader.read(path, flume, run=run)
    if strict and rec.unreadable is not None and rec.unreadable.any():
        i = int(np.flatnonzero(rec.unreadable.any(axis=0))[0])
        j = int(np.flatnonzero(rec.unreadable[:, i])[0])
        raise IngestError(f"column {rec.channels[j]}: not a number (expected a value in {rec.units})",
                          path=path, line=rec.first_line + i)
    return rec


def _flag_counts(rec: RawRecording, passes: ChannelPasses, axis: TimeAxis):
    """Samples carrying each flag, int64[channel, flag], and its summary line per flagged channel.

    No pass of its own: missing and clipped are counted in the channel passes, the other flags
    mark whole samples (time) or whole channels (dead); a test recounts them from ``quality``.
    """
    m, n = rec.values.shape
    counts = np.zeros((m, len(QUALITY_FLAGS)), dtype=np.int64)
    names = list(QUALITY_FLAGS)
    counts[:, names.index("missing")] = passes.missing
    counts[:, names.index("clipped")] = passes.clipped
    counts[:, names.index("dead_channel")] = np.where(passes.dead, n, 0)
    counts[:, names.index("time_gap")] = axis.gaps.size
    counts[:, names.index("truncated")] = 1 if rec.truncated_row is not None else 0
    summary = []
    for j, ch in enumerate(rec.channels):
        parts = [f"{int(counts[j, k])} {flag}" for k, flag in enumerate(QUALITY_FLAGS) if counts[j, k]]
        if parts:
            summary.append(f"{ch}: " + ", ".join(parts))
    return counts, summary


def _depth(depth, rec: RawRecording, flume: Flume | None, path: Path, notes: list) -> float:
    """Still-water depth d [m]: as given, else the header's ``depth_m``, else the profile's default."""
    if depth is None:
        depth = rec.header.get("depth_m")
    if depth is None and flume is not None:
        depth = flume.default_depth
        notes.append(f"depth {depth:g} m: the profile's default depth")
    if depth is None:
        raise IngestError("no still-water depth: give header key 'depth_m', a flume profile or depth=",
                          path=path, line=rec.first_line - 1 if rec.first_line > 1 else None)  # binary: no line
    return float(depth)


def _gauge_dataset(rec: RawRecording, flume: Flume | None, path: Path, cal: Calibration, axis: TimeAxis,
                   passes: ChannelPasses, counts, summary, notes, *, depth, theory, method,
                   epsilon) -> xr.Dataset:
    """The GaugeDataset of the steps' results, validated (a SchemaError becomes an IngestError
    naming the file)."""
    header = rec.header
    eps = epsilon if epsilon is not None else header.get("epsilon", np.nan)
    # a file written by labwave's synthetic generator says so in its header; anything else is lab data
    source = "synthetic" if str(header.get("generator", "")).startswith("labwave.gauges.synthetic") else "lab"
    per_unit = f"m/{'m' if rec.units == 'mm' else rec.units}"
    try:
        return make_gauge_dataset(
            passes.eta, axis.time, rec.channels, cal.position, depth=depth, sample_rate_hz=rec.sample_rate_hz,
            source=source, theory=theory or header.get("theory", ""), method=method or header.get("method", ""),
            epsilon=float(eps), flume=flume.name if flume is not None else "",
            raw=rec.values, raw_units=rec.units, quality=passes.quality,
            file=str(path), reader=rec.reader, run=str(header.get("run", path.stem)),
            start=str(header.get("start", "")), trigger_s=float(axis.trigger),
            file_first_data_line=int(rec.first_line), calibration="; ".join(cal.sources),
            still_water_window=passes.window_source, still_water_window_start_s=passes.window_start,
            still_water_window_end_s=passes.window_end,
            range_m=cal.range, flume_width=float(flume.width) if flume is not None else np.nan,
            header_extra="; ".join(f"{k}: {v}" for k, v in header.items() if k not in HEADER_KEYS),
            unreadable_cells="\n".join(rec.unreadable_cells), quality_summary="; ".join(summary) or "all good",
            notes="\n".join(notes), data_vars={
                "still_water_level": ("gauge", passes.still_water_level, {
                    "units": "m",
                    "long_name": "still-water level of the calibrated channel (mean over the quiet window)"}),
                "calibration_gain": ("gauge", cal.gain, {
                    "units": per_unit, "long_name": "linear calibration gain per SI unit of the raw channel"}),
                "calibration_offset": ("gauge", cal.offset, {"units": "m", "long_name": "linear calibration offset"}),
                "quality_count": (("gauge", "flag"), counts.astype(np.int32),
                                  {"long_name": "number of samples carrying each quality flag"}),
                "flag": ("flag", np.array(list(QUALITY_FLAGS), dtype=str))})  # a dimension coordinate
    except SchemaError as exc:
        raise IngestError(f"the recording does not make a valid GaugeDataset: {exc}", path=path) from None


def read_gauge_file(path, flume=None, *, format=None, run=None, quiet=None, strict=False, depth=None,
                    theory=None, method=None, epsilon=None, threads=None) -> xr.Dataset:
    """Read one gauge file into a GaugeDataset.

    Parameters
    ----------
    path : str or os.PathLike
        The file (lab text format, plain CSV with a flume profile, LabVIEW TDMS or MATLAB .mat).
    flume : Flume or str, optional
        The flume profile (or its name): channel positions, calibration, range,
        and for a plain CSV the channel map, sample rate and units.
    format : str, optional
        A reader of :data:`~labwave.gauges.readers.READERS`; sniffed when omitted.
    run : str, optional
        For a file that holds several runs (a TDMS file's groups), the one to read.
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
    threads : int, optional
        Threads for the passes over the channels (default: one per CPU for a record of at least
        :data:`~labwave.gauges.channels.THREADED_SAMPLES` samples, else 1; see
        :func:`~labwave.gauges.channels.threads_for`). The dataset is the same in any number.

    Returns
    -------
    xarray.Dataset
        The GaugeDataset: ``eta`` [m], ``raw`` (as written), ``quality`` flags,
        ``still_water_level`` / ``calibration_gain`` / ``calibration_offset`` per
        gauge, ``quality_count`` per gauge and flag, and provenance attributes.
        It passes :func:`~labwave.gauges.schema.validate_gauge_dataset`.

    Raises
    ------
    IngestError
        Naming the file, the line and what was expected.
    """
    path = Path(path)
    flume = _as_flume(flume)
    rec = _read_recording(path, flume, format, strict, run)
    notes = list(rec.notes)
    cal = calibrate(rec, flume, path)
    axis = time_axis(rec, path, notes)
    window = given_windows(quiet, rec, axis.time, path)
    if rec.truncated_row is not None:
        notes.append(f"the last line ({rec.first_line + rec.truncated_row}) is truncated: its sample is "
                     f"flagged truncated")
    passes = channel_passes(rec, cal, axis, window, threads=threads)
    notes.extend(passes.notes)
    counts, summary = _flag_counts(rec, passes, axis)
    # the reader lists the first unreadable cells of the channels: none listed, none there (and the
    # mask, never written, need not be read)
    unreadable_n = (int(np.count_nonzero(rec.unreadable))
                    if rec.unreadable is not None and rec.unreadable_cells else 0)
    if unreadable_n:
        notes.append(f"{unreadable_n} cells are not numbers (kept as NaN, flagged missing)")
    if summary:
        warnings.warn(f"{path}: flagged samples: " + "; ".join(summary), LabwaveWarning, stacklevel=2)
    return _gauge_dataset(rec, flume, path, cal, axis, passes, counts, summary, notes,
                          depth=_depth(depth, rec, flume, path, notes), theory=theory, method=method,
                          epsilon=epsilon)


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
        One run's GaugeDataset, or the runs stacked by :func:`~labwave.gauges.stacking.stack_runs`;
        a file that holds several runs (a TDMS file of several groups) gives each of them.
        Figures over the runs are the analysis': the repeatability is added by
        :func:`labwave.analysis.repeatability.with_repeatability`.
    """
    paths = list(paths)
    if not paths:
        raise ConfigError("no gauge files given")
    flume = _as_flume(flume)
    datasets = []
    for p in paths:
        reader = _reader(Path(p), kwargs.get("format"))
        runs = reader.runs(Path(p), flume) if reader.runs is not None and "run" not in kwargs else None
        if runs is None:
            datasets.append(read_gauge_file(p, flume, **kwargs))
        else:
            datasets.extend(read_gauge_file(p, flume, run=r, **kwargs) for r in runs)
    return datasets[0] if len(datasets) == 1 else stack_runs(datasets)
