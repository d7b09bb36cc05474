"""Synthetic gauge recordings in the lab text format, with their truth.

A *scene* is a flume profile (gauge names, positions, sample rate, units,
calibration, width), a depth and a target wave. :func:`synthetic_recording`
builds what the flume's gauges would log:

* a theory's profile η_th passing each gauge at a chosen celerity c (crest at
  gauge i at t_i = t_launch + x_i / c, times from the trigger = the start of
  the stroke phase, t_launch by default the stroke's crest time, as in the
  twin), its amplitude decaying from the
  paddle as Keulegan's eq. 32 (:func:`labwave.theory.damping.keulegan_amplitude`)
  with the flume's width, or not at all, or as given per gauge;
* a trailing oscillatory train behind the pulse: its first extremum, a trough of
  depth a′ = ratio · A_i, sits where the pulse has fallen to 1e-4 A_i (the
  theory's ``half_length`` behind the crest), reached by a Gaussian dip (no
  bump before it) and followed by a cosine train with a slow Gaussian decay;
* Gaussian noise, a calibration offset (the still-water reading), dropouts
  (blank cells), and quantisation to the gauge's resolution.

:func:`write_synthetic_recording` writes it atomically as a lab text file
(``docs/gauge_file_format.md``) and returns the truth, which is computed from
the noise-free signal on a fine grid, not from labwave's analysis;
:func:`write_synthetic_binary` writes the same recording as a LabVIEW TDMS or a
MATLAB ``.mat`` file.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from labwave import __version__
from labwave._io import atomic_write_text, check_writable
from labwave.theory.damping import keulegan_amplitude
from labwave.constants import WATER_KINEMATIC_VISCOSITY
from labwave.errors import ConfigError
from labwave.flume import Flume, load_flume
from labwave.gauges.readers import FILE_UNITS
from labwave.theory import get_theory


@dataclass(frozen=True)
class SyntheticTruth:
    """What a synthetic recording was built with (per gauge arrays, SI).

    Attributes
    ----------
    gauge : tuple of str
    x : numpy.ndarray
        Gauge positions [m].
    amplitude : numpy.ndarray
        Main-pulse amplitude A_i at each gauge [m].
    arrival : numpy.ndarray
        Crest time at each gauge from the trigger [s].
    celerity : float
        Crest speed [m/s].
    trailing_ratio : numpy.ndarray
        a′/A of the trailing trough closest behind the pulse [-] (from the noise-free signal).
    trailing_time : numpy.ndarray
        Time of that trough from the trigger [s].
    offset : numpy.ndarray
        Still-water reading of each calibrated channel [m].
    depth, epsilon : float
        d [m] and the target ε at the paddle [-].
    theory : str
    noise, dropout : float
        Noise σ [m] and dropout fraction [-].
    """

    gauge: tuple
    x: np.ndarray
    amplitude: np.ndarray
    arrival: np.ndarray
    celerity: float
    trailing_ratio: np.ndarray
    trailing_time: np.ndarray
    offset: np.ndarray
    depth: float
    epsilon: float
    theory: str
    noise: float
    dropout: float

    def as_dict(self) -> dict:
        """Plain-Python view (lists and floats), e.g. for JSON."""
        out = {}
        for key, value in self.__dict__.items():
            out[key] = value.tolist() if isinstance(value, np.ndarray) else (
                list(value) if isinstance(value, tuple) else value)
        return out


@dataclass(frozen=True)
class SyntheticRecording:
    """A synthetic recording, ready to write.

    Attributes
    ----------
    time : numpy.ndarray, shape (n,)
        Logging-clock time [s] (0 at the first sample).
    values : numpy.ndarray, shape (n, n_gauge)
        Channel values in ``units`` (NaN = dropout).
    units : str
    header : dict
        Header keys of the lab text format (strings).
    truth : SyntheticTruth
    clean : numpy.ndarray, shape (n, n_gauge)
        The noise-free η [m] at the samples (for tests and plots).
    """

    time: np.ndarray
    values: np.ndarray
    units: str
    header: dict
    truth: SyntheticTruth
    clean: np.ndarray = field(repr=False)


def _per_gauge(value, n, name):
    arr = np.broadcast_to(np.asarray(value, dtype=float), (n,)).copy() if np.ndim(value) == 0 \
        else np.asarray(value, dtype=float)
    if arr.shape != (n,):
        raise ConfigError(f"synthetic recording: {name} must be a number or one value per gauge ({n}), "
                          f"got {np.shape(value)}")
    return arr


def _trail(s, period):
    """Trailing train of unit first-trough depth, s = time after the first trough [s]."""
    # before the trough a plain Gaussian dip (no precursor bump), after it a slowly decaying cosine
    before = -np.exp(-(s / (0.25 * period)) ** 2)
    after = -np.exp(-(s / (3.0 * period)) ** 2) * np.cos(2.0 * math.pi * s / period)
    return np.where(s < 0, before, after)


def synthetic_recording(flume="iitb_hr_wallingford", *, depth=None, epsilon=0.3, theory="rayleigh",
                        celerity=None, decay="keulegan", trailing_ratio=0.05, trailing_period=None,
                        noise=0.001, offset=0.005, dropout=0.005, seed=0, launch_time=None,
                        record_before=8.0, record_after=12.0, run="synthetic",
                        start="2026-01-01T09:00:00", method="", nu=WATER_KINEMATIC_VISCOSITY,
                        include_time=True) -> SyntheticRecording:
    """Build a synthetic recording of one solitary wave passing a flume's gauges.

    Parameters
    ----------
    flume : Flume or str
        The flume profile (gauges, sample rate, units, calibration, width).
    depth : float, optional
        Still-water depth d [m] (default: the profile's).
    epsilon : float
        Target ε = A/d at the paddle [-].
    theory : str
        Theory whose profile is drawn.
    celerity : float, optional
        Crest speed [m/s] (default: the theory's at the target amplitude).
    decay : {'keulegan', 'none'} or sequence of float
        Keulegan's eq. 32 from the paddle with the flume's width, no decay, or A_i [m] per gauge.
    trailing_ratio : float or sequence
        a′/A of the trailing trough [-] (per gauge or one for all).
    trailing_period : float, optional
        Period of the trailing train [s] (default 1.5 × the pulse's full width at half maximum).
    noise : float
        Standard deviation of the Gaussian noise [m].
    offset : float or sequence
        Still-water reading of each calibrated channel [m] (a calibration offset to remove).
    dropout : float
        Fraction of samples left blank [-].
    seed : int
        Random seed.
    launch_time : float, optional
        Crest time at the paddle (x = 0) from the trigger [s]. The trigger is the start of the stroke
        phase (:attr:`labwave.wavemaker.Programme.trigger_time`, the twin's t = 0), so the default is
        the stroke's crest time, ``stroke_trajectory(target, method or "gm").crest_time``: a synthetic
        recording and a twin run of the same scene share one clock.
    record_before, record_after : float
        Logging starts this long before the first crest and ends this long after the last [s].
    run, start, method : str
        Header values.
    nu : float
        Kinematic viscosity for Keulegan [m²/s].
    include_time : bool
        Write a time column.

    Returns
    -------
    SyntheticRecording
    """
    flume = flume if isinstance(flume, Flume) else load_flume(flume)
    depth = float(depth if depth is not None else flume.default_depth)
    names = tuple(flume.gauge_names)
    x = flume.gauge_positions
    n = len(names)
    cls = get_theory(theory)
    target = cls.from_epsilon(depth, epsilon)
    c = float(celerity if celerity is not None else target.celerity)
    if isinstance(decay, str):
        if decay == "keulegan":
            amps = keulegan_amplitude(epsilon * depth, x, depth, flume.width, nu)
        elif decay == "none":
            amps = np.full(n, epsilon * depth)
        else:
            raise ConfigError(f"synthetic recording: decay = {decay!r}; expected 'keulegan', 'none' or "
                              f"amplitudes per gauge")
    else:
        amps = _per_gauge(decay, n, "decay")
    amps = np.atleast_1d(np.asarray(amps, dtype=float))
    ratios = _per_gauge(trailing_ratio, n, "trailing_ratio")
    offsets = _per_gauge(offset, n, "offset")
    if launch_time is None:
        # the trigger is the start of the stroke phase (labwave.wavemaker.Programme.trigger_time, the
        # twin's t = 0); the crest leaves the paddle (x = 0) at the stroke's crest time after it
        from labwave.wavemaker import stroke_trajectory

        launch_time = stroke_trajectory(target, method or "gm").crest_time
    arrivals = launch_time + x / c
    rate = flume.sample_rate
    t0 = float(arrivals.min() - record_before)
    t1 = float(arrivals.max() + record_after)
    count = int(math.floor((t1 - t0) * rate)) + 1
    time = t0 + np.arange(count) / rate               # from the trigger
    waves = [cls(depth=depth, amplitude=float(a)) for a in amps]
    fwhm = 2.0 * 2.0 * math.asinh(1.0) / (waves[0].decay * c)  # sech² at half height, in time
    period = float(trailing_period if trailing_period is not None else 1.5 * fwhm)
    clean = np.empty((count, n))
    trough_time = np.empty(n)
    trough_ratio = np.empty(n)
    for j, wave in enumerate(waves):
        gap = wave.half_length / c
        s1 = arrivals[j] + gap
        clean[:, j] = wave.eta(c * (time - arrivals[j])) + ratios[j] * amps[j] * _trail(time - s1, period)
        fine = s1 + np.linspace(-0.25, 0.25, 20001) * period
        signal = wave.eta(c * (fine - arrivals[j])) + ratios[j] * amps[j] * _trail(fine - s1, period)
        k = int(np.argmin(signal)) if ratios[j] > 0 else int(np.argmax(signal))
        trough_time[j] = fine[k]
        trough_ratio[j] = abs(signal[k]) / amps[j]
    rng = np.random.default_rng(seed)
    measured = clean + offsets + rng.normal(0.0, noise, size=clean.shape)
    gains = np.array([g.gain for g in flume.gauges])
    cal_off = np.array([g.offset for g in flume.gauges])
    units = flume.daq_units
    if units not in FILE_UNITS:
        raise ConfigError(f"synthetic recording: profile units {units!r} not one of {', '.join(FILE_UNITS)}")
    values = (measured - cal_off) / gains / FILE_UNITS[units]
    resolution = np.array([g.resolution for g in flume.gauges]) / gains / FILE_UNITS[units]
    values = np.round(values / resolution) * resolution
    if dropout > 0:
        values[rng.random(values.shape) < dropout] = np.nan
    header = {
        "run": run, "start": start, "sample_rate_hz": f"{rate:g}", "units": units,
        "channels": ", ".join(names), "positions_m": ", ".join(f"{v:g}" for v in x),
        "trigger_s": f"{-t0:.4f}", "depth_m": f"{depth:g}", "theory": theory, "method": method,
        "epsilon": f"{epsilon:g}", "generator": f"labwave.gauges.synthetic {__version__} (seed {seed})",
    }
    truth = SyntheticTruth(
        gauge=names, x=x, amplitude=amps, arrival=arrivals, celerity=c, trailing_ratio=trough_ratio,
        trailing_time=trough_time, offset=offsets, depth=depth, epsilon=float(epsilon), theory=theory,
        noise=float(noise), dropout=float(dropout))
    log_time = np.arange(count) / rate
    if not include_time:
        log_time = None
    return SyntheticRecording(time=log_time if log_time is not None else np.array([]), values=values,
                              units=units, header=header, truth=truth, clean=clean)


def _decimals(step: float) -> int:
    return max(0, int(math.ceil(-math.log10(step) - 1e-9))) if step < 1 else 0


def recording_text(rec: SyntheticRecording, resolution: float | None = None) -> str:
    """The recording in the lab text format (header block, column names, rows; blank = dropout)."""
    lines = [f"# {key}: {value}" for key, value in rec.header.items() if value != ""]
    names = rec.header["channels"].split(", ")
    step = resolution if resolution is not None else (0.1 if rec.units == "mm" else 1e-4)
    digits = _decimals(step)
    df = pd.DataFrame(rec.values, columns=names)
    if rec.time.size:
        df.insert(0, "time", rec.time)
    body = df.to_csv(index=False, na_rep="", float_format=f"%.{digits}f", lineterminator="\n")
    if rec.time.size:
        # the time column with 4 decimals (1/80 s = 0.0125 exactly)
        times = np.char.mod("%.4f", rec.time)
        rows = body.split("\n")
        rows = [rows[0]] + [f"{tt}{row[row.index(','):]}" for tt, row in zip(times, rows[1:-1])] + [""]
        body = "\n".join(rows)
    return "\n".join(lines) + "\n" + body


def write_synthetic_recording(path, *, force: bool = False, **scene) -> SyntheticTruth:
    """Write :func:`synthetic_recording` (``**scene``) to ``path`` atomically; return its truth.

    Raises
    ------
    ConfigError
        When ``path`` exists and ``force`` is False.
    """
    path = check_writable(path, force=force)
    rec = synthetic_recording(**scene)
    flume = scene.get("flume", "iitb_hr_wallingford")
    flume = flume if isinstance(flume, Flume) else load_flume(flume)
    step = min(g.resolution / g.gain for g in flume.gauges) / FILE_UNITS[rec.units]
    text = recording_text(rec, resolution=step)
    atomic_write_text(path, text, force=force)
    return rec.truth


def write_synthetic_binary(path, *, force: bool = False, mm_per_volt: float = 50.0, **scene) -> SyntheticTruth:
    """Write :func:`synthetic_recording` (``**scene``) as a LabVIEW TDMS or MATLAB v5 file, by suffix;
    return its truth. The same scene and seed as :func:`write_synthetic_recording` give the same run.

    Parameters
    ----------
    path : str or os.PathLike
        ``.tdms``: one group named after the run, one float32 (LabVIEW SGL) channel per gauge, in
        volts at ``mm_per_volt`` when the profile logs mm (its calibration then in the channels'
        ``gain`` / ``offset`` properties), each with ``wf_increment``, ``wf_start_time``,
        ``unit_string`` and ``position_m``; the header's other keys as group properties; written in
        four segments. ``.mat``: one struct ``run`` of ``time``, one double vector per gauge in the
        profile's units (NaN: a dropout) and the header's keys (docs/gauge_file_format.md).
    force : bool
        Replace an existing file.
    mm_per_volt : float
        The TDMS file's conditioning gain [mm/V].
    **scene
        Keywords of :func:`synthetic_recording`.

    Raises
    ------
    ConfigError
        When ``path`` exists and ``force`` is False, or its suffix is neither ``.tdms`` nor ``.mat``.
    """
    from labwave.gauges.readers import write_mat, write_tdms

    path = check_writable(path, force=force)
    suffix = path.suffix.lower()
    if suffix not in (".tdms", ".mat"):
        raise ConfigError(f"{path}: write_synthetic_binary writes .tdms or .mat files, not {suffix or 'no suffix'!r}")
    rec = synthetic_recording(**scene)
    h = rec.header
    gauges = h["channels"].split(", ")
    positions = [float(v) for v in h["positions_m"].split(",")]
    meta = {"trigger_s": float(h["trigger_s"]), "depth_m": float(h["depth_m"]), "epsilon": float(h["epsilon"]),
            **{k: h[k] for k in ("theory", "method", "generator") if h[k] != ""}}
    values = {g: rec.values[:, j] for j, g in enumerate(gauges)}
    if suffix == ".mat":
        write_mat(path, {"time": rec.time, **values, "channels": gauges, "units": rec.units,
                         "sample_rate_hz": float(h["sample_rate_hz"]), "start": h["start"], "run": h["run"],
                         "positions_m": np.array(positions), **meta}, struct="run", force=force)
        return rec.truth
    props = {g: {"position_m": x} for g, x in zip(gauges, positions)}
    units = rec.units
    if units == "mm":
        units = "V"
        values = {g: v / mm_per_volt for g, v in values.items()}
        flume = scene.get("flume", "iitb_hr_wallingford")
        flume = flume if isinstance(flume, Flume) else load_flume(flume)
        for g in flume.gauges:  # the profile's calibration, per volt of the conditioning unit
            props[g.name].update(gain=f"{g.gain * mm_per_volt:.12g} mm/V", offset=f"{g.offset * 1e3:.12g} mm")
    write_tdms(path, values, group=h["run"], increment=1.0 / float(h["sample_rate_hz"]), units=units,
               start=h["start"], dtype=np.float32, segments=4, group_properties=meta, channel_properties=props,
               force=force)
    return rec.truth
