"""Flume profiles: a TOML file per flume and wavemaker, loaded into a frozen :class:`Flume`.

Every physical value in a profile carries its unit as a string (``"800 mm"``,
``"80 Hz"``, ``"1.2 m/s"``); :func:`load_flume` converts to SI and refuses a
missing, unknown (misspelt), unit-less or negative value with a
:class:`~labwave.errors.ConfigError` that names the file and the key.

Profiles live in the project's ``hardware_profiles/`` folder (shipped inside
the wheel as ``labwave/hardware_profiles``); a lab adds its own by path.
"""

from __future__ import annotations

import difflib
import math
import re
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from labwave.errors import ConfigError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

# unit -> (factor to SI, dimension)
_UNITS = {
    "m": (1.0, "length"), "cm": (1e-2, "length"), "mm": (1e-3, "length"),
    "s": (1.0, "time"), "ms": (1e-3, "time"), "min": (60.0, "time"),
    "Hz": (1.0, "frequency"), "kHz": (1e3, "frequency"),
    "m/s": (1.0, "velocity"), "cm/s": (1e-2, "velocity"), "mm/s": (1e-3, "velocity"),
    "m/s2": (1.0, "acceleration"), "m/s^2": (1.0, "acceleration"), "m/s²": (1.0, "acceleration"),
    "mm/s2": (1e-3, "acceleration"), "mm/s²": (1e-3, "acceleration"),
    "m2/s": (1.0, "diffusivity"), "mm2/s": (1e-6, "diffusivity"), "V": (1.0, "voltage"),
    "mV": (1e-3, "voltage"),
}
#: temperature units (an offset, not a factor: handled by :func:`parse_temperature`) -> offset to degrees Celsius
_TEMPERATURE_UNITS = {"degC": 0.0, "C": 0.0, "K": -273.15}
#: units a DAQ may log in, and their SI factor (the gauge readers use this table too)
DAQ_UNITS = {"mm": 1e-3, "V": 1.0}
_LENGTH_GAIN_UNITS = {"m": 1.0, "cm": 1e-2, "mm": 1e-3}
_QUANTITY = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*([A-Za-z][A-Za-z0-9/^²]*)\s*$")


def parse_quantity(text, dimension: str, *, where: str, key: str, allow_zero: bool = False,
                   allow_negative: bool = False) -> float:
    """Convert ``"800 mm"`` to 0.8 (SI) after checking its dimension and sign.

    Parameters
    ----------
    text : str
        Number and unit separated by a space.
    dimension : str
        Expected dimension (``length``, ``time``, ``frequency``, ``velocity``,
        ``acceleration``, ``diffusivity``, ``voltage``).
    where, key : str
        File and key, for the error message.
    allow_zero : bool
        Accept 0 (otherwise the value must be strictly positive).
    allow_negative : bool
        Accept any finite value (a calibration offset).

    Returns
    -------
    float
        The value in SI units.
    """
    if not isinstance(text, str):
        raise ConfigError(f"{where}: key {key!r} = {text!r} has no unit; write it as "
                          f"\"<number> <unit>\" with a {dimension} unit "
                          f"({', '.join(u for u, (_, d) in _UNITS.items() if d == dimension)})")
    m = _QUANTITY.match(text)
    if not m or m.group(2) not in _UNITS:
        raise ConfigError(f"{where}: key {key!r} = {text!r} is not \"<number> <unit>\" with a known "
                          f"{dimension} unit ({', '.join(u for u, (_, d) in _UNITS.items() if d == dimension)})")
    value, unit = float(m.group(1)), m.group(2)
    factor, dim = _UNITS[unit]
    if dim != dimension:
        raise ConfigError(f"{where}: key {key!r} = {text!r} is a {dim}, expected a {dimension}")
    if not math.isfinite(value):
        raise ConfigError(f"{where}: key {key!r} = {text!r} must be finite")
    if allow_negative:
        return value * factor
    if value < 0 or (value == 0 and not allow_zero):
        raise ConfigError(f"{where}: key {key!r} = {text!r} must be "
                          f"{'non-negative' if allow_zero else 'positive'}")
    return value * factor


def parse_gain(text, *, where: str, key: str) -> tuple[float, str]:
    """``"50 mm/V"`` -> (0.05 m per V, "V"): metres of η per SI unit of the raw channel."""
    m = _QUANTITY.match(text) if isinstance(text, str) else None
    if not m or "/" not in m.group(2):
        raise ConfigError(f"{where}: key {key!r} = {text!r} is not a calibration gain "
                          f"\"<number> <length unit>/<raw unit>\" such as \"50 mm/V\" or \"1 mm/mm\"")
    num, den = m.group(2).split("/", 1)
    if num not in _LENGTH_GAIN_UNITS or den not in DAQ_UNITS:
        raise ConfigError(f"{where}: key {key!r} = {text!r}: numerator must be m, cm or mm and the "
                          f"denominator one of {', '.join(DAQ_UNITS)}")
    value = float(m.group(1))
    if not math.isfinite(value) or value == 0:
        raise ConfigError(f"{where}: key {key!r} = {text!r} must be a non-zero number")
    return value * _LENGTH_GAIN_UNITS[num] / DAQ_UNITS[den], den


@dataclass(frozen=True)
class Gauge:
    """One resistance wave gauge.

    Attributes
    ----------
    name : str
        Channel name as it appears in the DAQ file.
    position : float
        Distance from the paddle's mid-stroke x [m].
    range : float
        Working range of the probe (peak to peak) [m].
    resolution : float
        Smallest step the probe resolves [m].
    gain : float
        Linear calibration: metres of η per SI unit of the raw channel [m/raw].
    offset : float
        Calibration offset [m]: η_raw = gain · raw + offset.
    """

    name: str
    position: float
    range: float
    resolution: float
    gain: float
    offset: float


@dataclass(frozen=True)
class Flume:
    """A wave flume with its piston wavemaker, DAQ and gauges (all SI).

    Attributes
    ----------
    name, description : str
    source : str
        The profile file it was read from.
    length, width, height, default_depth : float
        Tank dimensions and the usual still-water depth [m].
    total_stroke : float
        Full travel of the piston [m]; it may move ±total_stroke/2 about mid-stroke.
    max_velocity : float
        Largest paddle speed the drive accepts [m/s].
    max_acceleration : float
        Largest paddle acceleration the drive accepts [m/s²].
    controller_rate : float
        Demand-signal rate of the wavemaker controller [Hz].
    drive_format : str
        Name of the drive-file writer (:mod:`labwave.wavemaker.export`).
    ramp, hold_before, hold_after, retract, ramp_blend : float
        Programme phase durations [s] (seed §4, Fig. 6); ``ramp_blend`` is the
        constant-acceleration start and end of each linear move.
    sample_rate : float
        Gauge logging rate [Hz].
    daq_units : str
        Unit of the logged channel values (``mm`` or ``V``).
    gauges : tuple of Gauge
    water_temperature : float or None
        Water temperature [°C] (optional ``tank.water_temperature``).
    kinematic_viscosity : float or None
        Water's kinematic viscosity [m²/s] (optional ``tank.kinematic_viscosity``); see :attr:`viscosity`.
    side_gap : float
        Gap between each side of the piston and the side wall [m] (optional ``wavemaker.side_gap``; 0: none).
    back_length : float or None
        Length of the water behind the piston at the stroke's start [m] (optional
        ``wavemaker.back_length``; None: the twin's default reservoir, :mod:`labwave.twin.losses`).
    bed : tuple of (float, float)
        The optional ``tank.bed``: points (x [m] from mid-stroke, bed height above the bed at the
        paddle [m]), x increasing from 0, linear between them and flat beyond the last; empty for a
        flat bed. See :meth:`bed_height`.
    readers : tuple
        The profile's optional ``[readers.tdms]`` / ``[readers.mat]`` tables (:data:`READER_MAP_KEYS`),
        frozen as ``((reader, ((key, value), ...)), ...)`` with a table value as its own tuple of
        pairs; read them with :meth:`reader_map`. Empty when the profile has none.
    """

    name: str
    description: str
    source: str
    length: float
    width: float
    height: float
    default_depth: float
    total_stroke: float
    max_velocity: float
    max_acceleration: float
    controller_rate: float
    drive_format: str
    ramp: float
    hold_before: float
    hold_after: float
    retract: float
    ramp_blend: float
    sample_rate: float
    daq_units: str
    gauges: tuple[Gauge, ...]
    readers: tuple = ()
    water_temperature: float | None = None
    kinematic_viscosity: float | None = None
    side_gap: float = 0.0
    back_length: float | None = None
    bed: tuple = ()

    @property
    def flat_bed(self) -> bool:
        """Whether the bed is flat: no ``tank.bed``, or one whose every point is at height 0."""
        return all(z == 0.0 for _, z in self.bed)

    def bed_height(self, x) -> np.ndarray:
        """Bed height above the bed at the paddle [m] at distances ``x`` from mid-stroke [m]: linear between
        the ``tank.bed`` points, their first height before the first point, flat beyond the last (0 for a
        flat bed)."""
        x = np.asarray(x, dtype=float)
        if not self.bed:
            return np.zeros_like(x)
        xs, zs = zip(*self.bed)
        return np.interp(x, xs, zs)

    def check_bed(self, depth: float) -> None:
        """Refuse a gauge over dry bed, and a bed that rises to or above still water of ``depth`` [m] at the
        paddle; the message names the profile, the gauge or the point's x, the bed's height and the depth.

        Raises
        ------
        ConfigError
        """
        for g in self.gauges:
            z = float(self.bed_height(g.position))
            if z >= depth:
                raise ConfigError(f"{self.source}: gauge {g.name} at x = {g.position:g} m stands on dry bed (the bed "
                                  f"is {z:g} m high there, the still water {depth:g} m deep at the paddle)")
        for x, z in self.bed:
            if z >= depth:
                raise ConfigError(f"{self.source}: key 'tank.bed': the bed at x = {x:g} m is {z:g} m high, at or "
                                  f"above the still water ({depth:g} m deep at the paddle)")

    @property
    def viscosity(self) -> float:
        """The water's kinematic viscosity ν [m²/s]: ``tank.kinematic_viscosity``, else from
        ``tank.water_temperature`` (:func:`water_kinematic_viscosity`), else 1.0e-6 m²/s (20 °C)."""
        if self.kinematic_viscosity is not None:
            return self.kinematic_viscosity
        if self.water_temperature is not None:
            return water_kinematic_viscosity(self.water_temperature)
        from labwave.constants import WATER_KINEMATIC_VISCOSITY

        return WATER_KINEMATIC_VISCOSITY

    def reader_map(self, reader: str) -> dict:
        """The profile's ``[readers.<reader>]`` table (see :data:`READER_MAP_KEYS`) as a dict (a table
        key's value a dict too), ``{}`` when absent."""
        for name, items in self.readers:
            if name == reader:
                return {k: dict(v) if isinstance(v, tuple) else v for k, v in items}
        return {}

    @property
    def half_stroke(self) -> float:
        """Largest excursion from mid-stroke [m]."""
        return 0.5 * self.total_stroke

    @property
    def gauge_names(self) -> list[str]:
        """Channel names, in profile order."""
        return [g.name for g in self.gauges]

    @property
    def gauge_positions(self) -> np.ndarray:
        """Gauge distances from mid-stroke [m]."""
        return np.array([g.position for g in self.gauges])

    def gauge(self, name: str) -> Gauge:
        """The gauge called ``name``; ConfigError listing the valid names otherwise."""
        for g in self.gauges:
            if g.name == name:
                return g
        raise ConfigError(f"{self.source}: no gauge {name!r}; gauges are {', '.join(self.gauge_names)}")


# the profile's schema: section -> key -> dimension (None = plain string)
_SCHEMA = {
    "": {"name": None, "description": None},
    "tank": {"length": "length", "width": "length", "height": "length", "default_depth": "length"},
    "wavemaker": {"kind": None, "manufacturer": None, "total_stroke": "length",
                  "max_velocity": "velocity", "max_acceleration": "acceleration",
                  "controller_rate": "frequency", "drive_format": None},
    "programme": {"ramp": "time", "hold_before": "time", "hold_after": "time",
                  "retract": "time", "ramp_blend": "time"},
    "daq": {"sample_rate": "frequency", "units": None},
}
# optional keys: section -> key -> dimension ("temperature": degC or K)
_OPTIONAL = {
    "tank": {"water_temperature": "temperature", "kinematic_viscosity": "diffusivity", "bed": "bed"},
    "wavemaker": {"side_gap": "length", "back_length": "length"},
}
# keys that may be zero (a programme with no hold, a linear move with sharp corners)
_MAY_BE_ZERO = {"programme.hold_before", "programme.hold_after", "programme.ramp_blend", "wavemaker.side_gap"}
#: the top level's tables besides :data:`_SCHEMA`'s sections
_OTHER_SECTIONS = ("gauges", "readers")
_GAUGE_KEYS = {"name": None, "position": "length", "range": "length", "resolution": "length",
               "gain": "gain", "offset": "offset"}

#: the optional ``[readers.<name>]`` tables of a profile (docs/flume_profiles.md): reader -> key -> what
#: it holds. ``channels`` maps a channel (TDMS) or variable (MAT) name of the file to a gauge of the
#: profile; ``properties`` (TDMS) and ``variables`` (MAT) map the names labwave reads
#: (:data:`READER_NAMES`) to the names the lab's files use.
READER_MAP_KEYS = {
    "tdms": {"group": "the group (run) to read when a file holds several",
             "time_channel": "the channel of times [s] (default 'time')",
             "trigger_channel": "the digital trigger channel (default 'trigger')",
             "channels": "table: file channel -> profile gauge",
             "properties": "table: labwave property name -> the file's property name"},
    "mat": {"struct": "the struct variable holding the run (default: the file's only struct, else the top level)",
            "channels": "table: file variable (or 'NAME(:,K)', column K of a matrix) -> profile gauge",
            "variables": "table: labwave variable name -> the file's variable (a dotted path into structs)"},
}
#: the names each reader reads by default (what ``properties`` / ``variables`` may map)
READER_NAMES = {
    "tdms": ("wf_increment", "wf_start_time", "unit_string", "gain", "offset", "position_m", "trigger_s",
             "depth_m", "theory", "method", "epsilon", "quiet_window_s", "run"),
    "mat": ("time", "sample_rate_hz", "units", "channels", "start", "run", "trigger_s", "depth_m",
            "positions_m", "gain", "offset", "quiet_window_s", "theory", "method", "epsilon"),
}
_READER_TABLES = {"tdms": ("channels", "properties"), "mat": ("channels", "variables")}


def _did_you_mean(name: str, known, shown: str = "'{}'") -> str:
    """`` (did you mean 'closest'?)`` for the known name closest to ``name`` (``shown`` formats it), or ''."""
    close = difflib.get_close_matches(name, list(known), n=1)
    return f" (did you mean {shown.format(close[0])}?)" if close else ""


def _reader_maps(data, where: str, gauge_names=()) -> tuple:
    """The ``[readers]`` section checked (known readers and keys, string values, ``channels`` mapping to
    the profile's ``gauge_names``; ConfigError otherwise), frozen as :attr:`Flume.readers` holds it."""
    if data is None:
        return ()
    if not isinstance(data, dict):
        raise ConfigError(f"{where}: [readers] must be a table of [readers.tdms] / [readers.mat]")
    out = []
    for reader, table in data.items():
        if reader not in READER_MAP_KEYS:
            hint = _did_you_mean(reader, READER_MAP_KEYS, "[readers.{}]")
            raise ConfigError(f"{where}: unknown section [readers.{reader}]{hint}; readers: "
                              f"{', '.join(READER_MAP_KEYS)}")
        if not isinstance(table, dict):
            raise ConfigError(f"{where}: [readers.{reader}] must be a table")
        checked = []
        for key, value in table.items():
            full = f"readers.{reader}.{key}"
            if key not in READER_MAP_KEYS[reader]:
                hint = _did_you_mean(key, READER_MAP_KEYS[reader])
                raise ConfigError(f"{where}: unknown key '{full}'{hint}")
            if key in _READER_TABLES[reader]:
                if not isinstance(value, dict) or not all(isinstance(v, str) and v.strip() for v in value.values()):
                    raise ConfigError(f"{where}: key '{full}' must be a table of names (\"name\" = \"name\")")
                if key != "channels":
                    unknown = [k for k in value if k not in READER_NAMES[reader]]
                    if unknown:
                        hint = _did_you_mean(unknown[0], READER_NAMES[reader], f"'{full}.{{}}'")
                        raise ConfigError(f"{where}: key '{full}' maps {', '.join(map(repr, unknown))}{hint}; it "
                                          f"maps the names labwave reads: {', '.join(READER_NAMES[reader])}")
                elif len(set(value.values())) != len(value):
                    raise ConfigError(f"{where}: key '{full}' maps two file channels to one gauge")
                else:
                    for channel, gauge in value.items():
                        if gauge not in gauge_names:
                            close = difflib.get_close_matches(gauge, list(gauge_names), n=1)
                            hint = f"did you mean {close[0]!r}? " if close else ""
                            raise ConfigError(f"{where}: key '{full}.{channel}' = {gauge!r} is not a gauge of "
                                              f"the profile ({hint}gauges: {', '.join(gauge_names)})")
                checked.append((key, tuple(value.items())))
            elif not isinstance(value, str) or not value.strip():
                raise ConfigError(f"{where}: key '{full}' must be a non-empty string, got {value!r}")
            else:
                checked.append((key, value))
        out.append((reader, tuple(checked)))
    return tuple(out)


def parse_temperature(text, *, where: str, key: str) -> float:
    """``"20 degC"`` or ``"293.15 K"`` -> 20.0 [°C], liquid water only (0-100 °C).

    Parameters
    ----------
    text : str
        Number and unit (``degC``, ``C`` or ``K``) separated by a space.
    where, key : str
        File and key, for the error message.
    """
    m = _QUANTITY.match(text) if isinstance(text, str) else None
    if not m or m.group(2) not in _TEMPERATURE_UNITS:
        raise ConfigError(f"{where}: key {key!r} = {text!r} is not \"<number> <unit>\" with a temperature unit "
                          f"({', '.join(_TEMPERATURE_UNITS)})")
    celsius = float(m.group(1)) + _TEMPERATURE_UNITS[m.group(2)]
    if not 0.0 <= celsius <= 100.0:
        raise ConfigError(f"{where}: key {key!r} = {text!r} is {celsius:g} degC, outside liquid water's 0-100 degC")
    return celsius


def water_kinematic_viscosity(temperature: float) -> float:
    """Kinematic viscosity of pure water at ``temperature`` [°C] and 1 atm, ν = μ/ρ [m²/s].

    μ from Vogel's equation μ = 2.414e-5 · 10^(247.8 / (T − 140)) Pa s (T in K; within 0.5 % of
    IAPWS at 10-40 °C), ρ from Tanaka et al. (2001, Metrologia 38, 301). 20 °C gives 1.004e-6 m²/s.
    """
    t = float(temperature)
    mu = 2.414e-5 * 10.0 ** (247.8 / (t + 273.15 - 140.0))
    rho = 999.974950 * (1.0 - (t - 3.983035) ** 2 * (t + 301.797) / (522528.9 * (t + 69.34881)))
    return mu / rho


def profiles_dir() -> Path:
    """The folder of bundled profiles (inside the wheel, or the source tree's top level)."""
    inside = Path(__file__).resolve().parent / "hardware_profiles"
    if inside.is_dir():
        return inside
    return Path(__file__).resolve().parent.parent / "hardware_profiles"


def available_flumes() -> list[str]:
    """Names of the bundled profiles."""
    return sorted(p.stem for p in profiles_dir().glob("*.toml"))


def _bed_points(raw, where: str) -> tuple:
    """``tank.bed`` as ((x [m], z [m]), ...): pairs of lengths with units, the first at x = 0 with z = 0
    (the bed at the paddle), x strictly increasing; ConfigError naming the point otherwise."""
    key = "tank.bed"
    if not isinstance(raw, list) or not raw:
        raise ConfigError(f"{where}: key '{key}' must be a list of [x, height] points, e.g. "
                          f"[[\"0 m\", \"0 m\"], [\"10 m\", \"0.2 m\"]], got {raw!r}")
    points = []
    for i, point in enumerate(raw):
        if not isinstance(point, list) or len(point) != 2:
            raise ConfigError(f"{where}: key '{key}[{i}]' = {point!r} must be a pair [x, height]")
        x = parse_quantity(point[0], "length", where=where, key=f"{key}[{i}] x", allow_zero=True)
        z = parse_quantity(point[1], "length", where=where, key=f"{key}[{i}] height", allow_zero=True,
                           allow_negative=True)
        if points and x <= points[-1][0]:
            raise ConfigError(f"{where}: key '{key}[{i}]': x = {x:g} m does not follow the previous point's "
                              f"x = {points[-1][0]:g} m (the points' x must increase)")
        points.append((x, z))
    if points[0] != (0.0, 0.0):
        raise ConfigError(f"{where}: key '{key}[0]' = ({points[0][0]:g} m, {points[0][1]:g} m): the first point is "
                          f"the bed at mid-stroke, [\"0 m\", \"0 m\"] (heights are above the bed at the paddle)")
    return tuple(points)


def _kind(value) -> str:
    """What a TOML value is, for an error message."""
    if isinstance(value, dict):
        return "a table"
    if isinstance(value, list):
        return "an array of tables" if value and all(isinstance(v, dict) for v in value) else "a list"
    return "a value"


def _check_keys(table: dict, expected: dict, where: str, section: str, optional=()) -> None:
    """ConfigError for the first key of ``table`` (of any type: value, list, table, array of tables) that is
    neither in ``expected`` nor in ``optional``, naming its dotted path and the closest known key; then for
    the first key of ``expected`` that ``table`` lacks."""
    prefix = f"{section}." if section else ""
    known = list(expected) + list(optional)
    for key, value in table.items():
        if key not in known:
            close = difflib.get_close_matches(key, known, n=1)
            hint = (f"did you mean '{prefix}{close[0]}'?" if close else
                    f"the known keys {'of [' + section + ']' if section else 'at the top level'} are "
                    f"{', '.join(known)}")
            kind = "" if _kind(value) == "a value" else f"{_kind(value)}; "
            raise ConfigError(f"{where}: unknown key '{prefix}{key}' ({kind}{hint})")
    for key in expected:
        if key not in table:
            raise ConfigError(f"{where}: missing key '{prefix}{key}'")


def load_flume(name_or_path) -> Flume:
    """Load a flume profile by bundled name (``"iitb_hr_wallingford"``) or by path.

    Parameters
    ----------
    name_or_path : str or os.PathLike
        A bundled profile's name, or the path of a TOML profile.

    Returns
    -------
    Flume

    Raises
    ------
    ConfigError
        Unknown name, unreadable file, missing/misspelt key, unit-less or negative value.
    """
    path = Path(name_or_path)
    if not (path.suffix == ".toml" or path.exists()):
        path = profiles_dir() / f"{name_or_path}.toml"
        if not path.exists():
            raise ConfigError(f"unknown flume {str(name_or_path)!r}; bundled profiles: "
                              f"{', '.join(available_flumes())} (or give the path of a .toml profile)")
    where = str(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ConfigError(f"{where}: no such flume profile") from None
    except OSError as exc:
        raise ConfigError(f"{where}: cannot read the flume profile ({exc.strerror or exc})") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{where}: not valid TOML: {exc}") from None

    values: dict = {}
    for section, keys in _SCHEMA.items():
        table = data if section == "" else data.get(section)
        if table is None:
            raise ConfigError(f"{where}: missing section [{section}]")
        if not isinstance(table, dict):
            raise ConfigError(f"{where}: key '{section}' is {_kind(table)}; it must be the table [{section}]")
        _check_keys(table, keys, where, section,
                    _OPTIONAL.get(section, {}) if section else [*_SCHEMA][1:] + [*_OTHER_SECTIONS])
        for key, dim in _OPTIONAL.get(section, {}).items():
            if key in table:
                full = f"{section}.{key}"
                if dim == "bed":
                    values[full] = _bed_points(table[key], where)
                    continue
                values[full] = (parse_temperature(table[key], where=where, key=full) if dim == "temperature"
                                else parse_quantity(table[key], dim, where=where, key=full,
                                                    allow_zero=full in _MAY_BE_ZERO))
        for key, dim in keys.items():
            full = f"{section}.{key}" if section else key
            raw = table[key]
            if dim is None:
                if not isinstance(raw, str) or not raw.strip():
                    raise ConfigError(f"{where}: key {full!r} must be a non-empty string, got {raw!r}")
                values[full] = raw
            else:
                values[full] = parse_quantity(raw, dim, where=where, key=full,
                                              allow_zero=full in _MAY_BE_ZERO)

    daq_units = values["daq.units"]
    if daq_units not in DAQ_UNITS:
        raise ConfigError(f"{where}: key 'daq.units' = {daq_units!r}; expected one of {', '.join(DAQ_UNITS)}")
    gauge_tables = data.get("gauges")
    if gauge_tables is None or gauge_tables == []:
        raise ConfigError(f"{where}: missing [[gauges]] (at least one gauge)")
    if _kind(gauge_tables) != "an array of tables":
        raise ConfigError(f"{where}: key 'gauges' is {_kind(gauge_tables)}; write each gauge as a [[gauges]] table")
    gauges = []
    for i, table in enumerate(gauge_tables):
        sec = f"gauges[{i}]"
        _check_keys(table, _GAUGE_KEYS, where, sec)
        if not isinstance(table["name"], str) or not table["name"].strip():
            raise ConfigError(f"{where}: key '{sec}.name' must be a non-empty string, got {table['name']!r}")
        gain, den = parse_gain(table["gain"], where=where, key=f"{sec}.gain")
        if den != daq_units:
            raise ConfigError(f"{where}: key '{sec}.gain' = {table['gain']!r} is per {den}, "
                              f"but daq.units is {daq_units!r}")
        offset = parse_quantity(table["offset"], "length", where=where, key=f"{sec}.offset",
                                allow_negative=True)
        gauges.append(Gauge(
            name=str(table["name"]),
            position=parse_quantity(table["position"], "length", where=where, key=f"{sec}.position",
                                    allow_zero=True),
            range=parse_quantity(table["range"], "length", where=where, key=f"{sec}.range"),
            resolution=parse_quantity(table["resolution"], "length", where=where, key=f"{sec}.resolution"),
            gain=gain, offset=offset))
    names = [g.name for g in gauges]
    if len(set(names)) != len(names):
        raise ConfigError(f"{where}: gauge names repeat: {names}")
    for i, g in enumerate(gauges):
        if g.position > values["tank.length"]:
            raise ConfigError(f"{where}: key 'gauges[{i}].position' = {g.position:g} m lies beyond the tank "
                              f"(tank.length = {values['tank.length']:g} m)")
    if values["tank.default_depth"] >= values["tank.height"]:
        raise ConfigError(f"{where}: key 'tank.default_depth' = {values['tank.default_depth']:g} m is not below "
                          f"tank.height = {values['tank.height']:g} m")
    bed = values.get("tank.bed", ())
    if bed and bed[-1][0] > values["tank.length"]:
        raise ConfigError(f"{where}: key 'tank.bed': the point at x = {bed[-1][0]:g} m lies beyond the tank "
                          f"(tank.length = {values['tank.length']:g} m)")
    if values["programme.ramp_blend"] * 2 > min(values["programme.ramp"], values["programme.retract"]):
        raise ConfigError(f"{where}: key 'programme.ramp_blend' is longer than half the ramp or retract")
    if "tank.water_temperature" in values and "tank.kinematic_viscosity" in values:
        raise ConfigError(f"{where}: give tank.water_temperature or tank.kinematic_viscosity, not both")

    flume = Flume(
        name=values["name"], description=values["description"], source=where,
        length=values["tank.length"], width=values["tank.width"], height=values["tank.height"],
        default_depth=values["tank.default_depth"],
        total_stroke=values["wavemaker.total_stroke"], max_velocity=values["wavemaker.max_velocity"],
        max_acceleration=values["wavemaker.max_acceleration"],
        controller_rate=values["wavemaker.controller_rate"], drive_format=values["wavemaker.drive_format"],
        ramp=values["programme.ramp"], hold_before=values["programme.hold_before"],
        hold_after=values["programme.hold_after"], retract=values["programme.retract"],
        ramp_blend=values["programme.ramp_blend"],
        sample_rate=values["daq.sample_rate"], daq_units=daq_units, gauges=tuple(gauges),
        readers=_reader_maps(data.get("readers"), where, names),
        water_temperature=values.get("tank.water_temperature"),
        kinematic_viscosity=values.get("tank.kinematic_viscosity"),
        side_gap=values.get("wavemaker.side_gap", 0.0), back_length=values.get("wavemaker.back_length"),
        bed=bed)
    return flume
