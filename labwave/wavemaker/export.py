"""Drive files: the programme written in the form the wavemaker controller reads.

Writers are chosen by the flume profile's ``wavemaker.drive_format``; another
controller's format is one more entry of :data:`WRITERS`.

``hrw_csv`` (the bundled HR Wallingford profile): ``#``-prefixed ``key: value``
header lines, then a CSV header row ``time_s,position_mm,velocity_mm_s,phase``
and one row per controller sample.
"""

from __future__ import annotations

import io
import math
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.interpolate import CubicSpline

from labwave import __version__
from labwave._io import atomic_write_text
from labwave.errors import ConfigError, IngestError
from labwave.wavemaker.limits import max_feasible_epsilon
from labwave.wavemaker.trajectory import StrokeTable


def _header(programme) -> dict:
    s = programme.summary()
    f = programme.flume
    best = max_feasible_epsilon(f, s["theory"], s["method"], s["depth_m"])
    return {
        "labwave_version": __version__, "format": "hrw_csv", "flume": f.name,
        "theory": s["theory"], "method": s["method"], "depth_m": f"{s['depth_m']:.6g}",
        "amplitude_m": f"{s['amplitude_m']:.6g}", "epsilon": f"{s['epsilon']:.6g}",
        "celerity_m_s": f"{s['celerity_m_s']:.6g}", "stroke_m": f"{s['stroke_m']:.6g}",
        "tau_s": f"{s['tau_s']:.6g}", "stroke_duration_s": f"{s['duration_s']:.6g}",
        "trigger_time_s": f"{s['trigger_time_s']:.6g}", "controller_rate_hz": f"{f.controller_rate:.6g}",
        "peak_velocity_m_s": f"{s['peak_velocity_m_s']:.6g}",
        "peak_acceleration_m_s2": f"{s['peak_acceleration_m_s2']:.6g}",
        "limit_half_stroke_m": f"{f.half_stroke:.6g}", "limit_velocity_m_s": f"{f.max_velocity:.6g}",
        "limit_acceleration_m_s2": f"{f.max_acceleration:.6g}",
        "max_feasible_epsilon": f"{best:.4f}",
        "phases": "ramp,hold,stroke,hold,retract",
    }


def write_hrw_csv(programme, path, *, force: bool = False, notes: dict | None = None) -> Path:
    """Write ``programme`` as an ``hrw_csv`` drive file (see the module docstring).

    Parameters
    ----------
    programme : Programme
    path : str or os.PathLike
        The drive file; written through a temporary file renamed into place.
    force : bool
        Replace an existing file.
    notes : dict, optional
        More ``key: value`` header lines after the standard ones (a tuned drive's target and
        history, :mod:`labwave.tuning`); a key may not repeat a standard one.

    Returns
    -------
    pathlib.Path

    Raises
    ------
    ConfigError
        The file exists without ``force``, or cannot be written; a note repeats a standard key.
    """
    header = _header(programme)
    for key, value in (notes or {}).items():
        if key in header or ":" in str(key) or "\n" in f"{key}{value}":
            raise ConfigError(f"drive-file note {key!r}: repeats a standard header key, or has a ':' in "
                              f"the key or a line break")
        header[str(key)] = str(value)
    lines = [f"# {k}: {v}" for k, v in header.items()]
    table = pd.DataFrame({"time_s": programme.t, "position_mm": programme.x * 1e3,
                          "velocity_mm_s": programme.velocity * 1e3, "phase": programme.phase})
    body = table.to_csv(index=False, float_format="%.5f", lineterminator="\n")
    return atomic_write_text(path, "\n".join(lines) + "\n" + body, force=force)


WRITERS = {"hrw_csv": write_hrw_csv}


def write_drive_file(programme, path, *, force: bool = False, notes: dict | None = None) -> Path:
    """Write the drive file in the format the programme's flume names (``wavemaker.drive_format``).

    ``notes``: more ``key: value`` header lines (see :func:`write_hrw_csv`)."""
    fmt = programme.flume.drive_format
    try:
        writer = WRITERS[fmt]
    except KeyError:
        raise ConfigError(f"{programme.flume.source}: wavemaker.drive_format = {fmt!r}; "
                          f"known formats: {', '.join(WRITERS)}") from None
    return writer(programme, path, force=force, notes=notes)


@dataclass(frozen=True, eq=False)
class SampledTrajectory(StrokeTable):
    """The stroke phase of a drive file, with the interface of a Trajectory.

    Positions between controller samples come from a cubic spline through them
    (what a controller interpolating its demand would do); t [s] is from the
    trigger (the first stroke sample).
    """

    t: np.ndarray = field(repr=False)
    x: np.ndarray = field(repr=False)
    tau: float = math.nan
    method: str = ""

    @cached_property
    def _spline(self):
        return CubicSpline(self.t, self.x, bc_type="clamped")

    @property
    def stroke(self) -> float:
        """Distance travelled during the stroke [m]."""
        return self.x_end - self.x_start

    @property
    def crest_time(self) -> float:
        """Time of the peak paddle velocity [s]."""
        return float(self.t[np.argmax(np.gradient(self.x, self.t))])

    @property
    def peak_velocity(self) -> float:
        """Largest paddle speed of the samples [m/s]."""
        return float(np.max(np.abs(np.gradient(self.x, self.t))))

    def position(self, t):
        """Position [m] at t [s] from the trigger."""
        return self._spline(self._clip(t))

    def velocity(self, t):
        """Velocity [m/s] at t [s] (zero outside the stroke)."""
        t = np.asarray(t, dtype=float)
        return np.where((t < 0) | (t > self.duration), 0.0, self._spline(self._clip(t), 1))

    def acceleration(self, t):
        """Acceleration [m/s²] at t [s] (zero outside the stroke)."""
        t = np.asarray(t, dtype=float)
        return np.where((t < 0) | (t > self.duration), 0.0, self._spline(self._clip(t), 2))


@dataclass(frozen=True, eq=False)
class DriveFile:
    """A drive file as read: header, samples and the stroke phase as a trajectory.

    Attributes
    ----------
    path : str
    header : dict
        The ``# key: value`` header lines, values as written (text).
    t, x : numpy.ndarray
        Sample times [s] and paddle positions [m].
    phase : numpy.ndarray
        Each sample's phase name (``""`` where the file has no ``phase`` column).
    trajectory : SampledTrajectory
        The stroke phase.
    header_lines : dict
        The 1-based line of each header key.
    """

    path: str
    header: dict
    t: np.ndarray = field(repr=False)
    x: np.ndarray = field(repr=False)
    phase: np.ndarray = field(repr=False)
    trajectory: SampledTrajectory
    header_lines: dict = field(default_factory=dict, repr=False)

    def number(self, key: str, default: float | None = None) -> float:
        """The header's ``key`` as a number (in the units its name gives: ``depth_m`` [m], ...).

        Parameters
        ----------
        key : str
        default : float, optional
            What a header without ``key`` gives.

        Raises
        ------
        IngestError
            The header has no ``key`` and there is no default, or its value is not a number
            (naming the file, the line and the key).
        """
        return _header_number(self.header, self.header_lines, key, self.path, default)


def _header_number(header: dict, lines: dict, key: str, path, default: float | None) -> float:
    """:meth:`DriveFile.number` of a header and its keys' lines."""
    if key not in header:
        if default is not None:
            return default
        raise IngestError(f"drive file header has no {key!r}", path=path)
    try:
        return float(header[key])
    except ValueError:
        raise IngestError(f"drive file header {key}: expected a number, got {header[key]!r}",
                          path=path, line=lines.get(key)) from None


def read_drive_file(path) -> DriveFile:
    """Read an ``hrw_csv`` drive file (positions in mm → m).

    Raises
    ------
    IngestError
        Naming the file and line of anything unexpected.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError:
        raise IngestError("not a text drive file (it is not UTF-8)", path=path) from None
    except OSError as exc:
        raise IngestError(f"cannot read drive file: {exc.strerror}", path=path) from None
    lines = text.splitlines()
    header, header_lines, n_header = {}, {}, 0
    for n_header, line in enumerate(lines):
        if not line.startswith("#"):
            break
        key, sep, value = line[1:].partition(":")
        if not sep:
            raise IngestError("expected a '# key: value' header line", path=path, line=n_header + 1)
        header[key.strip()] = value.strip()
        header_lines[key.strip()] = n_header + 1
    columns = [c.strip() for c in lines[n_header].split(",")] if n_header < len(lines) else []
    for needed in ("time_s", "position_mm"):
        if needed not in columns:
            raise IngestError(f"expected a CSV header row with column {needed!r}, got {columns}",
                              path=path, line=n_header + 1)
    body = "\n".join(lines[n_header:])
    try:
        table = pd.read_csv(io.StringIO(body), skip_blank_lines=False, dtype=str)
    except pd.errors.ParserError as exc:
        raise IngestError(f"not a CSV table: {exc}", path=path, line=n_header + 1) from None
    if table.empty:
        raise IngestError("no samples", path=path, line=n_header + 2)
    numbers = {c: pd.to_numeric(table[c], errors="coerce").to_numpy(float) for c in ("time_s", "position_mm")}
    bad = ~(np.isfinite(numbers["time_s"]) & np.isfinite(numbers["position_mm"]))
    if bad.any():
        row = int(np.argmax(bad))
        raise IngestError(f"expected numbers in time_s and position_mm, got "
                          f"{table['time_s'].iloc[row]!r}, {table['position_mm'].iloc[row]!r}",
                          path=path, line=n_header + 2 + row)
    t = numbers["time_s"]
    if np.any(np.diff(t) <= 0):
        raise IngestError("time_s must increase", path=path,
                          line=n_header + 3 + int(np.argmax(np.diff(t) <= 0)))
    x = numbers["position_mm"] * 1e-3
    phase = table["phase"].astype(str).to_numpy() if "phase" in table else np.full(t.size, "")
    stroke = phase == "stroke"
    if not stroke.any():
        raise IngestError("no 'stroke' phase samples", path=path)
    first, last = int(np.argmax(stroke)), int(len(stroke) - 1 - np.argmax(stroke[::-1]))
    ts, xs = t[first:last + 1], x[first:last + 1]
    traj = SampledTrajectory(t=ts - ts[0], x=xs, tau=_header_number(header, header_lines, "tau_s", path, math.nan),
                             method=header.get("method", ""))
    return DriveFile(path=str(path), header=header, t=t, x=x, phase=phase, trajectory=traj,
                     header_lines=header_lines)
