"""Closed-loop drive correction: from a recorded run and the drive that made it to the drive that is needed.

The lab's loop is drive → run → ingest → correct → run (docs/lab_loop.md). The
correction moves one number, the drive's ε (``epsilon_drive``: the theory's wave whose
stroke the paddle makes; a tuned drive keeps its shape coefficients), so that the
amplitude at one gauge (default the first) becomes the target:

* **first step (Newton)** — the twin gives the sensitivity dA/dε_drive of that gauge's
  amplitude from two cheap runs about the drive, ε_drive (1 ± ``step``), on a scene
  cut down to that one gauge (the model the twin chooses for it, or ``model``); the measured deficit A_target − A_measured divided by it
  is the change of ε_drive. The twin's slope is the only thing taken from the twin:
  the deficit is the lab's own, so whatever the twin leaves out (losses, a leak, a
  gauge's gain, a servo that falls short) is corrected for as long as it acts on the
  slope by little.
* **first step with a reference run (model ratio)** — where the lab gives another run of its own flume
  and wave family (a calibration run, say), the Newton step takes the lab's slope as the twin's curve
  times the lab-to-twin amplitude ratio m, linear in ε_drive through that run and the run corrected
  (:func:`model_ratio_slope`): the part of the twin's model error that changes with ε is then in the
  slope too (one more twin run, at the reference's drive).
* **later steps (secant)** — each corrected drive file carries the ε_drive and the
  amplitude measured of the drive it was corrected from; a run of the corrected drive,
  fed back in, gives the lab's own slope from those two runs, with no twin run.

On a calibrated profile (its ``[calibration]``, ``labwave calibrate``) the loop may start one run earlier:
:func:`first_drive` inverts the calibrated twin for the ε_drive that gives the target at the gauge, with no
lab run, so that the lab's first run is off by the calibration's prediction error only, and the Newton step
from that run shrinks what is left by the ratio of the twin's slope to the lab's.

The corrected programme is limit-checked like any other: a correction that would pass
the stroke, velocity or acceleration limit is refused with the limit named and the
largest feasible correction offered (:class:`~labwave.errors.LimitError`), or written
when asked for (``largest_feasible=True``).
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import xarray as xr

from labwave.analysis.measures import masked_eta
from labwave.analysis.pulse import main_pulse
from labwave.constants import HIGHEST_WAVE_EPSILON
from labwave.errors import ConfigError, IngestError, LimitError
from labwave.flume import load_flume
from labwave.gauges.netcdf import open_gauge_dataset
from labwave.gauges.stacking import run_names, select_run
from labwave.tuning.shape import format_coefficients, parse_coefficients, tuned_programme, tuned_trajectory
from labwave.wavemaker import read_drive_file, violations, write_drive_file

DEFAULT_MODEL = None
"""Twin model of the sensitivity runs: None, the twin's own choice for the cut scene at its 1 %
tolerance (the potential model on the seed's flume). Only the slope is taken from it; SGN's
slope (``model="sgn"``, seconds) is 5 % off the lab's at ε = 0.3 but 21 % off at ε = 0.6 for
Grimshaw by GM, too far for one step to reach 1 % (docs/lab_loop.md)."""

DEFAULT_STEP = 0.03
"""Relative step of ε_drive between the two sensitivity runs, ε_drive (1 ± step) [-]."""

MIN_PULSE_SNR = 10.0
"""A clear pulse stands at least this many noise standard deviations above still water [-]."""

MIN_PULSE_FRACTION = 0.25
"""... and reaches at least this fraction of the target amplitude [-] (a smaller one is another wave)."""

GAUGE_MATCH_DEPTHS = 1.0
"""``x=`` picks the nearest gauge when it lies within this many depths of x [-]."""


@dataclass(frozen=True)
class TunedDrive:
    """What a drive file says about the drive, as far as the correction needs it.

    Attributes
    ----------
    flume : Flume
    theory, method : str
    depth : float
        Still-water depth d [m].
    epsilon_drive : float
        The ε of the theory's wave whose stroke it makes [-].
    coefficients : tuple of float
        Shape coefficients of a tuned drive (:mod:`labwave.tuning.shape`); empty for a theory's drive.
    target_amplitude : float
        The amplitude it was made for [m] (the drive's own A when it was never corrected).
    iteration : int
        Corrections behind it (0: a drive from ``labwave drive`` or ``labwave optimise``).
    previous_epsilon, previous_amplitude : float
        The ε_drive of the drive it was corrected from and the amplitude measured of that
        drive's run [m] (NaN when not corrected).
    gauge : str
        The gauge the last correction aimed at ('' when none).
    path : str
    """

    flume: object
    theory: str
    method: str
    depth: float
    epsilon_drive: float
    coefficients: tuple = ()
    target_amplitude: float = math.nan
    iteration: int = 0
    previous_epsilon: float = math.nan
    previous_amplitude: float = math.nan
    gauge: str = ""
    path: str = ""

    def programme(self, epsilon_drive: float | None = None):
        """The drive's programme, or the same drive at another ε_drive (not limit-checked)."""
        eps = self.epsilon_drive if epsilon_drive is None else epsilon_drive
        return tuned_programme(self.flume, self.theory, self.method, self.depth, eps, self.coefficients)

    def trajectory(self, epsilon_drive: float | None = None):
        """The stroke phase of :meth:`programme`."""
        eps = self.epsilon_drive if epsilon_drive is None else epsilon_drive
        return tuned_trajectory(self.theory, self.method, self.depth, eps, self.coefficients)


def read_tuned_drive(path, flume=None) -> TunedDrive:
    """Read a labwave drive file (``labwave drive``, ``optimise`` or ``correct``) as a :class:`TunedDrive`.

    Parameters
    ----------
    path : str or os.PathLike
    flume : Flume or str, optional
        The flume (default: the one the header names).

    Raises
    ------
    IngestError
        The header lacks what rebuilding the drive needs (naming the file and key).
    """
    drive = read_drive_file(path)
    h = drive.header
    for key in ("theory", "method", "flume", "depth_m", "epsilon"):
        if not h.get(key):
            raise IngestError(f"drive file header has no {key!r}: not a labwave drive file, so the drive "
                              f"cannot be rebuilt at another ε", path=path)
    if flume is None:
        flume = load_flume(h["flume"])
    elif isinstance(flume, (str, Path)):
        flume = load_flume(flume)
    depth = drive.number("depth_m")
    eps = drive.number("epsilon")
    return TunedDrive(
        flume=flume, theory=h["theory"], method=h["method"], depth=depth, epsilon_drive=eps,
        coefficients=parse_coefficients(h.get("shape_coefficients", "")),
        target_amplitude=drive.number("target_amplitude_m", eps * depth),
        iteration=int(drive.number("correction_iteration", 0.0)),
        previous_epsilon=drive.number("correction_previous_epsilon", math.nan),
        previous_amplitude=drive.number("correction_measured_amplitude_m", math.nan),
        gauge=h.get("correction_gauge", ""), path=str(path))


@dataclass(frozen=True)
class GaugePulse:
    """The main pulse measured at one gauge of a run.

    Attributes
    ----------
    gauge : str
    x : float
        Gauge distance from mid-stroke [m].
    amplitude : float
        Crest height A [m] (mean over the runs of a stacked dataset).
    arrival : float
        Crest time [s] (first run).
    noise : float
        Sample-to-sample noise σ [m].
    runs : int
        Runs averaged.
    """

    gauge: str
    x: float
    amplitude: float
    arrival: float
    noise: float
    runs: int


def _pick_gauge(ds: xr.Dataset, gauge, x, where: str) -> int:
    return _pick_gauge_index([str(g) for g in ds["gauge"].values], np.asarray(ds["x"].values, dtype=float),
                             float(ds.attrs["depth"]), gauge, x, where)


def _pick_gauge_index(names, xs, depth: float, gauge, x, where: str) -> int:
    """The index of gauge ``gauge`` (a name) or of the gauge nearest ``x`` [m] (within :data:`GAUGE_MATCH_DEPTHS`
    depths ``depth`` [m]) among ``names`` at ``xs`` [m]; default the one nearest the paddle."""
    names = [str(n) for n in names]
    xs = np.asarray(xs, dtype=float)
    if gauge is not None and x is not None:
        raise ConfigError("give the gauge by name or by x, not both")
    if gauge is not None:
        if str(gauge) not in names:
            raise ConfigError(f"{where}: no gauge {gauge!r}; its gauges are {', '.join(names)}")
        return names.index(str(gauge))
    if x is not None:
        k = int(np.argmin(np.abs(xs - float(x))))
        if abs(xs[k] - float(x)) > GAUGE_MATCH_DEPTHS * depth:
            raise ConfigError(f"{where}: no gauge within {GAUGE_MATCH_DEPTHS:g} d = {GAUGE_MATCH_DEPTHS * depth:g} m "
                              f"of x = {float(x):g} m; its gauges are at "
                              + ", ".join(f"{n} {v:g} m" for n, v in zip(names, xs)))
        return k
    return int(np.argmin(xs))


def _first_pulse(t: np.ndarray, y: np.ndarray) -> np.ndarray:
    """``y`` with everything after the first pulse masked (NaN): the incident wave, not a later reflection.

    The first pulse is the first stretch of samples above half the record's highest, up to
    where the record falls back below a quarter of it.
    """
    top = np.nanmax(y, initial=-np.inf)
    if not top > 0:
        return y
    above = np.flatnonzero(y > 0.5 * top)
    low = np.flatnonzero((y < 0.25 * top) & (np.arange(y.size) > above[0]))
    if not low.size:
        return y
    out = y.copy()
    out[low[0]:] = np.nan
    return out


def gauge_pulse(recording, *, gauge=None, x=None, target_amplitude: float, path=None) -> GaugePulse:
    """The main pulse at one gauge of ``recording``, refused where it is not a clear pulse.

    The pulse is the first one to pass half the record's highest crest (so that a reflection
    from the far wall, later in the record and perhaps as high, is never taken).

    Parameters
    ----------
    recording : xarray.Dataset
        A GaugeDataset (lab, twin or synthetic); a stacked one (dim ``run``) is averaged over its runs.
    gauge : str, optional
        Gauge name; or ``x`` [m] (nearest gauge within :data:`GAUGE_MATCH_DEPTHS` depths);
        default the gauge nearest the paddle.
    target_amplitude : float
        The amplitude wanted there [m] (a pulse below :data:`MIN_PULSE_FRACTION` of it is refused).
    path : str, optional
        The recording's file, for messages.

    Raises
    ------
    IngestError
        No clear pulse at that gauge: too few samples, a crest within :data:`MIN_PULSE_SNR`
        noise deviations of still water or below :data:`MIN_PULSE_FRACTION` of the target,
        or a pulse the record cuts off (it does not fall below half its crest on both sides).
    ConfigError
        No such gauge.
    """
    where = str(path) if path is not None else "the recording"
    k = _pick_gauge(recording, gauge, x, where)
    name = str(recording["gauge"].values[k])
    gx = float(recording["x"].values[k])
    series = [masked_eta(select_run(recording, r)).isel(gauge=k).values
              for r in range(len(run_names(recording)))]
    t = np.asarray(recording["time"].values, dtype=float)
    amplitudes, first = [], None
    for r, y in enumerate(series):
        y = np.asarray(y, dtype=float)
        run = f" (run {r})" if len(series) > 1 else ""
        pulse = main_pulse(t, _first_pulse(t, y))
        if not (math.isfinite(pulse.amplitude) and pulse.amplitude > 0):
            raise IngestError(f"no clear pulse at gauge {name} (x = {gx:g} m){run}: no crest above still water "
                              f"in {int(np.isfinite(y).sum())} usable samples", path=where)
        snr = pulse.amplitude / pulse.noise if pulse.noise > 0 else math.inf
        if snr < MIN_PULSE_SNR:
            raise IngestError(f"no clear pulse at gauge {name} (x = {gx:g} m){run}: the highest crest, "
                              f"{pulse.amplitude * 1e3:.2f} mm, is {snr:.1f} noise deviations above still water "
                              f"(σ = {pulse.noise * 1e3:.2f} mm; a clear pulse needs {MIN_PULSE_SNR:g})", path=where)
        if pulse.amplitude < MIN_PULSE_FRACTION * target_amplitude:
            raise IngestError(f"no clear pulse at gauge {name} (x = {gx:g} m){run}: the highest crest, "
                              f"{pulse.amplitude * 1e3:.2f} mm, is {pulse.amplitude / target_amplitude:.0%} of the "
                              f"target {target_amplitude * 1e3:.2f} mm (a correction needs at least "
                              f"{MIN_PULSE_FRACTION:.0%}: is this the right gauge and drive?)", path=where)
        half = 0.5 * pulse.amplitude
        before, after = y[:pulse.index], y[pulse.index:]
        if not (np.nanmin(before, initial=np.inf) < half and np.nanmin(after, initial=np.inf) < half):
            side = "starts" if not np.nanmin(before, initial=np.inf) < half else "ends"
            raise IngestError(f"no clear pulse at gauge {name} (x = {gx:g} m){run}: the record {side} before the "
                              f"pulse has fallen to half its crest ({pulse.amplitude * 1e3:.2f} mm at "
                              f"t = {pulse.arrival:.2f} s)", path=where)
        amplitudes.append(pulse.amplitude)
        first = first or pulse
    return GaugePulse(name, gx, float(np.mean(amplitudes)), first.arrival, first.noise, len(series))


@dataclass(frozen=True)
class Sensitivity:
    """dA/dε_drive at one gauge, from two twin runs about the drive.

    Attributes
    ----------
    epsilons : tuple of float
        The two drive ε of the runs [-].
    amplitudes : tuple of float
        The twin's amplitude at the gauge in each [m].
    slope : float
        dA/dε_drive [m].
    model : str
    resolution : float
    wall_s : float
        Wall time of the two runs [s].
    """

    epsilons: tuple
    amplitudes: tuple
    slope: float
    model: str
    resolution: float
    wall_s: float


def twin_amplitude(drive: TunedDrive, epsilon_drive: float, gauge: str, x: float, *, model=DEFAULT_MODEL,
                   resolution=None, lab=None, target_amplitude=None) -> tuple[float, object]:
    """The twin's amplitude [m] at one gauge for ``drive`` at ``epsilon_drive``, on a scene cut to that gauge.

    The scene is the one of the drive's target wave (its size, run time and the chooser's
    judgement), with the drive's stroke phase at ``epsilon_drive`` in it.

    ``lab``: a callable ``lab(scene) -> scene`` that changes the scene first (the synthetic
    lab's drive-side effects, :func:`labwave.tuning.lab.synthetic_lab`). Returns the amplitude
    and the run's dataset. ``target_amplitude`` [m]: the wave wanted (default the drive's own target).
    """
    from labwave.twin import make_scene, run_twin

    # the scene is sized and judged (breaking expected?) for the wave wanted, which the drive aims at
    target = drive.target_amplitude if target_amplitude is None else float(target_amplitude)
    scene = make_scene(drive.flume, drive.theory, drive.method, drive.depth, target / drive.depth,
                       gauges=[(gauge, x)], resolution=resolution)
    scene = dataclasses.replace(scene, trajectory=drive.trajectory(epsilon_drive))
    if lab is not None:
        scene = lab(scene)
    ds = run_twin(scene, model, progress=False)
    return main_pulse(ds["time"].values, ds["eta"].values[0]).amplitude, ds


def twin_sensitivity(drive: TunedDrive, gauge: str, x: float, *, model=DEFAULT_MODEL, resolution=None,
                     step: float = DEFAULT_STEP, target_amplitude=None) -> Sensitivity:
    """dA/dε_drive of the amplitude at gauge ``gauge`` (at ``x`` [m]) from two twin runs, ε_drive (1 ± step),
    on the scene of the wave wanted, ``target_amplitude`` [m] (default the drive's own target)."""
    if not 0.0 < step < 0.5:
        raise ConfigError(f"sensitivity step {step:g} must lie in (0, 0.5)")
    eps = drive.epsilon_drive
    lo, hi = eps * (1.0 - step), min(eps * (1.0 + step), HIGHEST_WAVE_EPSILON - 1e-3)
    t0 = time.perf_counter()
    a_lo, ds = twin_amplitude(drive, lo, gauge, x, model=model, resolution=resolution,
                              target_amplitude=target_amplitude)
    a_hi, _ = twin_amplitude(drive, hi, gauge, x, model=model, resolution=resolution,
                             target_amplitude=target_amplitude)
    slope = (a_hi - a_lo) / (hi - lo)
    if not (math.isfinite(slope) and slope > 0):
        raise ConfigError(f"the {ds.attrs.get('model', model)} twin gives no rising amplitude at {gauge} about "
                          f"ε_drive = {eps:g} (A = {a_lo:.4g} m at {lo:g}, {a_hi:.4g} m at {hi:g}): "
                          f"no correction can be found from it")
    return Sensitivity((lo, hi), (a_lo, a_hi), float(slope), str(ds.attrs.get("model", model)),
                       float(ds.attrs.get("resolution", math.nan)), time.perf_counter() - t0)


def limit_margins(programme) -> dict:
    """Each limit's use by ``programme``: peak |value| over the flume's limit [-]."""
    f = programme.flume
    return {"stroke": float(np.max(np.abs(programme.x)) / f.half_stroke),
            "velocity": float(np.max(np.abs(programme.velocity)) / f.max_velocity),
            "acceleration": float(np.max(np.abs(programme.acceleration)) / f.max_acceleration)}


def _feasible(drive: TunedDrive, eps: float) -> bool:
    try:
        return not violations(drive.programme(eps))
    except ConfigError:
        return False


def largest_feasible_epsilon(drive: TunedDrive, start: float, wanted: float, *, tolerance: float = 1e-4) -> float:
    """The ε_drive nearest ``wanted`` on the way from ``start`` whose programme breaks no limit (NaN: none)."""
    if not _feasible(drive, start):
        return math.nan
    good, bad = start, wanted
    while abs(bad - good) > tolerance * max(abs(start), 1e-3):
        mid = 0.5 * (good + bad)
        good, bad = (mid, bad) if _feasible(drive, mid) else (good, mid)
    return good


MIN_REFERENCE_SPAN = 0.02
"""A reference run's ε_drive lies at least this far from the run's [-]: nearer, the ratio's slope is the gauges'
noise over a short span."""


@dataclass(frozen=True)
class ReferencePoint:
    """The plant-to-twin ratio of the amplitude at one gauge, measured at another run of the lab's own flume.

    Attributes
    ----------
    path : str
        The reference run's file ('' for a dataset).
    drive_path : str
        Its drive file.
    epsilon_drive : float
        Its drive's ε [-].
    lab_amplitude : float
        The amplitude the run measured at the gauge [m].
    twin_amplitude : float
        The twin's amplitude there for that drive [m] (same model and resolution as the slope's runs).
    """

    path: str
    drive_path: str
    epsilon_drive: float
    lab_amplitude: float
    twin_amplitude: float

    @property
    def ratio(self) -> float:
        """m = A_lab / A_twin at the reference drive [-]."""
        return self.lab_amplitude / self.twin_amplitude


@dataclass(frozen=True)
class Correction:
    """One step of the closed loop.

    Attributes
    ----------
    drive : TunedDrive
        The drive that made the run.
    pulse : GaugePulse
        What the run measured at the gauge.
    target_amplitude : float
        [m].
    epsilon_drive : float
        The corrected drive's ε [-].
    slope : float
        dA/dε_drive used [m].
    step : str
        ``newton`` (twin slope), ``model ratio`` (the twin's curve times the plant-to-twin ratio through a reference
        run and this one, :func:`model_ratio_slope`) or ``secant`` (the lab's own slope from two runs).
    predicted_amplitude : float
        Amplitude the corrected drive is predicted to give at the gauge [m] (linear in ε_drive).
    iteration : int
        Corrections behind the new drive (1 after the first).
    margins : dict
        Peak stroke, velocity and acceleration over the flume's limits [-].
    sensitivity : Sensitivity or None
        The twin runs of a Newton step.
    clipped_from : float
        The ε_drive the step asked for when the largest feasible one was taken instead (else NaN).
    programme : Programme
        The corrected programme (limit-checked).
    wall_s : float
        Time the step took [s].
    reference : ReferencePoint or None
        The reference run of a ``model ratio`` step.
    run_ratio : float
        A_lab / A_twin at this run's drive in a ``model ratio`` step (NaN otherwise) [-].
    """

    drive: TunedDrive
    pulse: GaugePulse
    target_amplitude: float
    epsilon_drive: float
    slope: float
    step: str
    predicted_amplitude: float
    iteration: int
    margins: dict
    sensitivity: Sensitivity | None = None
    clipped_from: float = math.nan
    programme: object = field(default=None, repr=False)
    wall_s: float = math.nan
    reference: ReferencePoint | None = None
    run_ratio: float = math.nan

    @property
    def measured_error(self) -> float:
        """Measured amplitude over the target, less one [-]."""
        return self.pulse.amplitude / self.target_amplitude - 1.0

    def header_notes(self) -> dict:
        """The drive-file header lines the next step reads (:func:`read_tuned_drive`)."""
        d = self.drive
        notes = {"target_amplitude_m": f"{self.target_amplitude:.6g}",
                 "target_epsilon": f"{self.target_amplitude / d.depth:.6g}",
                 "correction_iteration": str(self.iteration), "correction_step": self.step,
                 "correction_gauge": self.pulse.gauge, "correction_gauge_x_m": f"{self.pulse.x:.6g}",
                 "correction_previous_epsilon": f"{d.epsilon_drive:.10g}",
                 "correction_measured_amplitude_m": f"{self.pulse.amplitude:.8g}",
                 "correction_predicted_amplitude_m": f"{self.predicted_amplitude:.8g}",
                 "correction_slope_m": f"{self.slope:.8g}"}
        if d.coefficients:
            notes["shape_coefficients"] = format_coefficients(d.coefficients)
        if self.sensitivity is not None:
            notes["correction_twin"] = f"{self.sensitivity.model} at {self.sensitivity.resolution:g}"
        if self.reference is not None:
            r = self.reference
            notes["correction_reference_run"] = Path(r.path).name if r.path else "(dataset)"
            notes["correction_reference_epsilon"] = f"{r.epsilon_drive:.10g}"
            notes["correction_reference_ratio"] = f"{r.ratio:.8g}"
            notes["correction_run_ratio"] = f"{self.run_ratio:.8g}"
        if math.isfinite(self.clipped_from):
            notes["correction_clipped_from_epsilon"] = f"{self.clipped_from:.6g}"
        return notes

    def corrected_drive(self) -> TunedDrive:
        """The corrected drive as :func:`read_tuned_drive` reads it back from :func:`write_correction`'s file."""
        return dataclasses.replace(self.drive, epsilon_drive=self.epsilon_drive, target_amplitude=self.target_amplitude,
                                   iteration=self.iteration, previous_epsilon=self.drive.epsilon_drive,
                                   previous_amplitude=self.pulse.amplitude, gauge=self.pulse.gauge, path="")

    def as_dict(self) -> dict:
        """The step's figures (SI units) for --json."""
        out = {"gauge": self.pulse.gauge, "gauge_x_m": self.pulse.x, "runs_averaged": self.pulse.runs,
               "target_amplitude_m": self.target_amplitude, "measured_amplitude_m": self.pulse.amplitude,
               "measured_error": self.measured_error, "epsilon_drive_before": self.drive.epsilon_drive,
               "epsilon_drive": self.epsilon_drive, "slope_m": self.slope, "step": self.step,
               "predicted_amplitude_m": self.predicted_amplitude,
               "predicted_error": self.predicted_amplitude / self.target_amplitude - 1.0,
               "iteration": self.iteration, "limit_margins": self.margins,
               "clipped_from_epsilon": None if not math.isfinite(self.clipped_from) else self.clipped_from,
               "wall_s": self.wall_s}
        if self.sensitivity is not None:
            s = self.sensitivity
            out["twin"] = {"model": s.model, "resolution": s.resolution, "epsilons": list(s.epsilons),
                           "amplitudes_m": list(s.amplitudes), "wall_s": s.wall_s}
        if self.reference is not None:
            r = self.reference
            out["reference"] = {"run": r.path, "drive": r.drive_path, "epsilon_drive": r.epsilon_drive,
                                "lab_amplitude_m": r.lab_amplitude, "twin_amplitude_m": r.twin_amplitude,
                                "ratio": r.ratio, "run_ratio": self.run_ratio,
                                "twin_slope_m": self.sensitivity.slope}
        return out

    def note(self) -> str:
        """The lines a person reads before sending the corrected drive."""
        p, A = self.pulse, self.target_amplitude
        if self.step == "newton":
            how = (f"Newton step on the twin's slope dA/dε = {self.slope * 1e3:.2f} mm "
                   f"({self.sensitivity.model} at {self.sensitivity.resolution:g}, two runs in "
                   f"{self.sensitivity.wall_s:.1f} s)")
        elif self.step == "model ratio":
            r = self.reference
            how = (f"Newton step on the twin's curve times the lab-to-twin ratio m, dA/dε = {self.slope * 1e3:.2f} mm "
                   f"(the twin's own {self.sensitivity.slope * 1e3:.2f} mm, {self.sensitivity.model} at "
                   f"{self.sensitivity.resolution:g}; m = {self.run_ratio:.4f} here, {r.ratio:.4f} at the reference "
                   f"run {Path(r.path).name or '(dataset)'}, ε_drive {r.epsilon_drive:.5f})")
        else:
            how = f"secant step on the lab's own slope dA/dε = {self.slope * 1e3:.2f} mm from its last two runs"
        lines = [f"gauge {p.gauge} (x = {p.x:g} m): measured A = {p.amplitude * 1e3:.3f} mm "
                 f"({self.measured_error:+.2%} of the target {A * 1e3:.3f} mm"
                 + (f", mean of {p.runs} runs" if p.runs > 1 else "") + ")",
                 f"ε_drive {self.drive.epsilon_drive:.5f} → {self.epsilon_drive:.5f} by a {how}",
                 f"predicted A = {self.predicted_amplitude * 1e3:.3f} mm "
                 f"({self.predicted_amplitude / A - 1:+.2%} of the target)",
                 "limits used: " + ", ".join(f"{k} {v:.0%}" for k, v in self.margins.items()),
                 f"iteration {self.iteration} of the loop"]
        if math.isfinite(self.clipped_from):
            lines.insert(2, f"the step asked for ε_drive = {self.clipped_from:.5f}, past a limit: the largest "
                            f"feasible correction is taken")
        return "\n".join(lines)


def _as_dataset(recording):
    if isinstance(recording, xr.Dataset):
        return recording, None
    return open_gauge_dataset(recording), str(recording)


def _limit_checked(drive: TunedDrive, wanted: float, amplitude_at, target: float, purpose: str,
                   largest_feasible: bool):
    """(ε_drive, clipped_from, programme): ``drive`` at ``wanted`` where its programme breaks no limit; else the
    largest feasible ε_drive on the way from the drive's own (``largest_feasible``; ``clipped_from`` is then
    ``wanted``, else NaN), or a :class:`LimitError` that offers it. ``amplitude_at(ε_drive)``: the amplitude
    predicted there [m], against ``target`` [m]; ``purpose``: what the move is for, in the message."""
    eps = drive.epsilon_drive
    programme = drive.programme(wanted)
    found = violations(programme)
    if not found:
        return wanted, math.nan, programme
    best = largest_feasible_epsilon(drive, eps, wanted)
    v = found[0]
    if not math.isfinite(best) or not largest_feasible:
        offer = (f"the largest feasible correction is ε_drive = {best:.5f}, predicted A = "
                 f"{amplitude_at(best) * 1e3:.3f} mm ({amplitude_at(best) / target - 1:+.2%} of the target); "
                 f"ask for it with --largest-feasible" if math.isfinite(best) else
                 "the drive as it is already breaks a limit: no feasible correction")
        raise LimitError(f"correction refused: ε_drive {eps:.5f} → {wanted:.5f} ({purpose}) breaks the {v['limit']} "
                         f"limit: |{v['limit']}| = {abs(v['value']):.4g} {v['unit']} > {v['allowed']:.4g} "
                         f"{v['unit']} at t = {v['time']:.2f} s in the {v['phase']} phase; {offer}",
                         limit=v["limit"], value=v["value"], allowed=v["allowed"], time=v["time"],
                         phase=v["phase"], max_feasible_epsilon=best)
    return best, wanted, drive.programme(best)


@dataclass(frozen=True)
class _Reference:
    """A reference run checked against the run corrected, before any twin run."""

    ds: object
    where: str
    drive_path: str
    drive: TunedDrive


def _checked_reference(recording, reference_drive, drive: TunedDrive, pulse: GaugePulse) -> _Reference:
    """A reference run and its drive, refused (ConfigError naming the file and what differs) where it is not
    comparable with the run of ``drive`` measured as ``pulse``."""
    ds, where = _as_dataset(recording)
    where = where or str(ds.attrs.get("file") or "the reference run")
    if reference_drive is None:
        named = ds.attrs.get("drive")
        if not named:
            raise ConfigError(f"{where}: no drive file given for the reference run (--reference-drive) and none "
                              f"named in its metadata")
        reference_drive = (str(Path(where).parent / str(named)) if not Path(str(named)).is_absolute()
                           else str(named))
    ref = read_tuned_drive(reference_drive, drive.flume)
    shape = [format_coefficients(c) if c else "none" for c in (ref.coefficients, drive.coefficients)]
    differ = [f"{label} {a!r} in its drive, {b!r} in the drive corrected"
              for label, a, b in (("theory", ref.theory, drive.theory), ("method", ref.method, drive.method),
                                  ("shape", shape[0], shape[1])) if a != b]
    if abs(ref.depth - drive.depth) > 1e-6:
        differ.append(f"depth {ref.depth:g} m in its drive, {drive.depth:g} m in the drive corrected")
    if abs(float(ds.attrs["depth"]) - ref.depth) > 1e-3:
        differ.append(f"depth {float(ds.attrs['depth']):g} m in the run, {ref.depth:g} m in its drive")
    recorded, own = str(ds.attrs.get("flume", "") or ""), getattr(drive.flume, "name", "")
    if recorded and own and recorded != own:
        differ.append(f"recorded on the flume {recorded!r}, not on {own!r}")
    # the run must be its drive's, where its metadata says what it was (as labwave calibrate checks)
    for key, value in (("theory", ref.theory), ("method", ref.method)):
        if ds.attrs.get(key) and str(ds.attrs[key]) != value:
            differ.append(f"{key} {ds.attrs[key]!r} in the run, {value!r} in its drive")
    run_eps, ref_eps = float(ds.attrs.get("epsilon", math.nan)), ref.target_amplitude / ref.depth
    if math.isfinite(run_eps) and abs(run_eps - ref_eps) > 1e-3:
        differ.append(f"ε = {run_eps:g} in the run, {ref_eps:g} in its drive")
    if differ:
        raise ConfigError(f"{where}: the reference run (drive {reference_drive}) is not comparable with the run "
                          f"corrected: " + "; ".join(differ) + " (the lab-to-twin ratio is of one flume, one wave "
                          "family and one depth)")
    names = [str(g) for g in ds["gauge"].values]
    if pulse.gauge not in names:
        raise ConfigError(f"{where}: the reference run has no gauge {pulse.gauge}; its gauges are {', '.join(names)}")
    gx = float(ds["x"].values[names.index(pulse.gauge)])
    if abs(gx - pulse.x) > 0.01:
        raise ConfigError(f"{where}: gauge {pulse.gauge} is at x = {gx:g} m in the reference run, {pulse.x:g} m in "
                          f"the run corrected: not the same gauge")
    return _Reference(ds, str(where), str(reference_drive), ref)


def reference_point(recording, reference_drive, drive: TunedDrive, pulse: GaugePulse, sensitivity: Sensitivity,
                    ) -> ReferencePoint:
    """The lab-to-twin amplitude ratio at ``pulse``'s gauge on a reference run of the same flume and wave family.

    The reference run (a calibration run, say) must be comparable with the run corrected: its drive of the same
    theory, method, depth and shape as ``drive`` (only ε_drive differs), recorded on the same flume at the same
    gauge. The twin's amplitude there is run on the drive's flume (the
    calibrated profile) with the model and resolution of ``sensitivity``, on the scene of the reference drive's
    target.

    Parameters
    ----------
    recording : xarray.Dataset or path
        The reference run.
    reference_drive : path or None
        Its drive file (None: the one its ``drive`` attribute names, relative to the run's folder).
    drive : TunedDrive
        The drive of the run corrected.
    pulse : GaugePulse
        That run's pulse (its gauge and x).
    sensitivity : Sensitivity
        The twin's slope runs about the drive.

    Raises
    ------
    ConfigError
        The reference is not comparable (naming its file and what differs), names no drive, or lies within
        :data:`MIN_REFERENCE_SPAN` of the drive's ε_drive.
    IngestError
        No clear pulse at the gauge in the reference run.
    """
    checked = _nearest_reference([_checked_reference(recording, reference_drive, drive, pulse)], drive)
    return _measured_reference(checked, pulse, sensitivity)


def _measured_reference(checked: _Reference, pulse: GaugePulse, sensitivity: Sensitivity) -> ReferencePoint:
    ref = checked.drive
    lab = gauge_pulse(checked.ds, gauge=pulse.gauge, target_amplitude=ref.target_amplitude, path=checked.where)
    twin, _ = twin_amplitude(ref, ref.epsilon_drive, pulse.gauge, pulse.x, model=sensitivity.model,
                             resolution=sensitivity.resolution, target_amplitude=ref.target_amplitude)
    return ReferencePoint(path="" if checked.where == "the reference run" else checked.where,
                          drive_path=checked.drive_path, epsilon_drive=ref.epsilon_drive,
                          lab_amplitude=lab.amplitude, twin_amplitude=float(twin))


def model_ratio_slope(sensitivity: Sensitivity, epsilon_drive: float, lab_amplitude: float,
                      reference: ReferencePoint) -> tuple[float, float]:
    """The lab's slope dA/dε_drive at ``epsilon_drive`` from the twin's curve times a lab-to-twin ratio m(ε_drive).

    A_lab(ε) ≈ A_twin(ε) m(ε), with m linear through the two ratios measured, m₁ = A_lab/A_twin at this run and
    m_c at the reference run, so dA_lab/dε = s_twin m₁ + A_twin(ε₁) (m₁ − m_c)/(ε₁ − ε_c). A_twin(ε₁) is
    interpolated between the slope's two runs (ε₁(1 ± step)). A plant equal to the twin (m ≡ 1) gives the twin's
    slope; a plant of the form k A_twin(ε)(1 + c(ε − ε₀)) gives its own tangent slope exactly.

    Returns
    -------
    slope : float
        [m].
    run_ratio : float
        m₁ [-].
    """
    (lo, hi), (a_lo, a_hi) = sensitivity.epsilons, sensitivity.amplitudes
    twin_here = a_lo + (a_hi - a_lo) * (epsilon_drive - lo) / (hi - lo)
    m1 = lab_amplitude / twin_here
    dm = (m1 - reference.ratio) / (epsilon_drive - reference.epsilon_drive)
    return sensitivity.slope * m1 + twin_here * dm, m1


def correct_drive(recording, drive, *, gauge=None, x=None, target_amplitude=None, flume=None,
                  model=DEFAULT_MODEL, resolution=None, step: float = DEFAULT_STEP, secant: bool = True,
                  largest_feasible: bool = False, reference_runs=()) -> Correction:
    """One correction step: the drive that should give ``target_amplitude`` at the gauge.

    Parameters
    ----------
    recording : xarray.Dataset or path
        The run (GaugeDataset, or a netCDF file of one).
    drive : TunedDrive or path
        The drive file that made it.
    gauge, x
        The gauge, by name or position x [m] (default the first gauge).
    target_amplitude : float, optional
        Amplitude wanted there [m] (default the drive's target A).
    flume : Flume or str, optional
        Default: the drive file's.
    model : str, optional
        Twin model of the sensitivity runs (a Newton step); default the twin's choice.
    resolution : float, optional
        Their resolution (default: sized by the twin).
    step : float
        Relative ε step of the sensitivity runs [-].
    secant : bool
        Use the lab's own slope where the drive file carries the previous run (default True).
    largest_feasible : bool
        Where the step passes a limit, take the largest feasible correction instead of refusing.
    reference_runs : sequence of (recording, drive file or None)
        Other runs of the same flume and wave family (the calibration's, say), each with its drive (None: the one
        its metadata names). Where the step is a Newton step, the one whose ε_drive is nearest the drive's turns it
        into a ``model ratio`` step (:func:`model_ratio_slope`, :func:`reference_point`); a secant step ignores
        them.

    Returns
    -------
    Correction

    Raises
    ------
    IngestError
        No clear pulse at the gauge; a drive file labwave cannot rebuild.
    ConfigError
        A reference run not comparable with the run (another flume, theory, method, shape, depth or gauge; a drive
        within :data:`MIN_REFERENCE_SPAN`).
    LimitError
        The corrected programme passes a limit (unless ``largest_feasible``): the message names
        the limit and offers the largest feasible ε_drive and the amplitude it is predicted to give.
    """
    t0 = time.perf_counter()
    ds, where = _as_dataset(recording)
    if not isinstance(drive, TunedDrive):
        drive = read_tuned_drive(drive, flume)
    reference, run_ratio = None, math.nan
    target = float(target_amplitude) if target_amplitude is not None else drive.target_amplitude
    if not target > 0:
        raise ConfigError(f"target amplitude {target:g} m must be positive")
    pulse = gauge_pulse(ds, gauge=gauge, x=x, target_amplitude=target, path=where)
    eps = drive.epsilon_drive
    sens = None
    have_previous = (secant and drive.iteration >= 1 and drive.gauge == pulse.gauge
                     and math.isfinite(drive.previous_epsilon) and math.isfinite(drive.previous_amplitude)
                     and abs(eps - drive.previous_epsilon) > 1e-6 * eps)
    slope = ((pulse.amplitude - drive.previous_amplitude) / (eps - drive.previous_epsilon)
             if have_previous else math.nan)
    if have_previous and slope > 0:
        kind = "secant"
    else:
        # every reference run is checked before any twin run: nothing is computed on bad input
        checked = [_checked_reference(r, d, drive, pulse) for r, d in reference_runs]
        chosen = _nearest_reference(checked, drive) if checked else None
        sens = twin_sensitivity(drive, pulse.gauge, pulse.x, model=model, resolution=resolution, step=step,
                                target_amplitude=target)
        slope, kind = sens.slope, "newton"
        if chosen is not None:
            reference = _measured_reference(chosen, pulse, sens)
            slope, run_ratio = model_ratio_slope(sens, eps, pulse.amplitude, reference)
            kind = "model ratio"
            if not (math.isfinite(slope) and slope > 0):
                raise ConfigError(f"the model-ratio slope at {pulse.gauge} is {slope * 1e3:.4g} mm (the twin's "
                                  f"{sens.slope * 1e3:.4g} mm, ratio {run_ratio:.4f} here and {reference.ratio:.4f} "
                                  f"at {reference.path or 'the reference run'}): no correction can be found from "
                                  f"it; correct without the reference run")
    wanted = eps + (target - pulse.amplitude) / slope
    if not 0.0 < wanted < HIGHEST_WAVE_EPSILON:
        raise ConfigError(f"the correction asks for ε_drive = {wanted:.4g}, outside (0, {HIGHEST_WAVE_EPSILON}): "
                          f"measured A = {pulse.amplitude * 1e3:.3f} mm at {pulse.gauge} against the target "
                          f"{target * 1e3:.3f} mm is more than one drive can correct")
    wanted, clipped, programme = _limit_checked(
        drive, wanted, lambda e: pulse.amplitude + slope * (e - eps), target,
        f"to bring {pulse.gauge} from {pulse.amplitude * 1e3:.3f} mm to {target * 1e3:.3f} mm", largest_feasible)
    predicted = pulse.amplitude + slope * (wanted - eps)
    return Correction(drive=drive, pulse=pulse, target_amplitude=target, epsilon_drive=float(wanted),
                      slope=float(slope), step=kind, predicted_amplitude=float(predicted),
                      iteration=drive.iteration + 1, margins=limit_margins(programme), sensitivity=sens,
                      clipped_from=clipped, programme=programme, wall_s=time.perf_counter() - t0,
                      reference=reference, run_ratio=float(run_ratio))


def _nearest_reference(checked, drive: TunedDrive) -> _Reference:
    """Of the checked reference runs at least :data:`MIN_REFERENCE_SPAN` from ``drive``'s ε_drive, the nearest."""
    far = [r for r in checked if abs(r.drive.epsilon_drive - drive.epsilon_drive) >= MIN_REFERENCE_SPAN]
    if not far:
        raise ConfigError(", ".join(r.where for r in checked) + ": the reference runs' ε_drive ("
                          + ", ".join(f"{r.drive.epsilon_drive:.5f}" for r in checked) + f") lie within "
                          f"{MIN_REFERENCE_SPAN:g} of the run's {drive.epsilon_drive:.5f}: too near to measure a "
                          f"change of the lab-to-twin ratio (take a run further off, or none)")
    return min(far, key=lambda r: abs(r.drive.epsilon_drive - drive.epsilon_drive))


def write_correction(correction: Correction, path, *, force: bool = False) -> Path:
    """Write the corrected drive file, its header carrying what the next step needs."""
    return write_drive_file(correction.programme, path, force=force, notes=correction.header_notes())


INVERSION_TOLERANCE = 1e-4
"""The calibrated twin's drive gives the target at the gauge in the twin within this fraction [-]: far below the
calibration's own prediction error (0.1-1 % on the studies of docs/calibration.md)."""

INVERSION_RUNS = 8
"""Twin runs at most to find that drive (it takes 3-4: a first guess A ∝ ε_drive, then secant steps)."""


@dataclass(frozen=True)
class FirstDrive:
    """The lab's first drive on a calibrated profile: the ε_drive at which the calibrated twin gives the target.

    No lab run is behind it: the calibrated twin (the profile's ``[calibration]`` in the twin's scene) is inverted
    for ε_drive, so the lab's first run of it is off by the calibration's prediction error only; a correction from
    that run (:func:`correct_drive`, a Newton step on the twin's slope) is then the loop's first step.

    Attributes
    ----------
    drive : TunedDrive
        The drive it started from (its theory, method, shape and flume; the flume calibrated).
    gauge : str
    x : float
        The gauge aimed at and its distance from mid-stroke [m].
    target_amplitude : float
        [m].
    epsilon_drive : float
        The drive's ε [-].
    predicted_amplitude : float
        The calibrated twin's amplitude at the gauge for it [m] (a twin run at ``epsilon_drive``).
    slope : float
        The twin's dA/dε_drive from its last two runs [m].
    runs : tuple of (float, float)
        Each twin run's ε_drive [-] and amplitude at the gauge [m], in order.
    model : str
    resolution : float
    calibration : str
        The profile's calibration (its summary line).
    prediction_sigma : float
        The relative standard deviation of the predicted amplitude at the gauge that the calibration's standard
        errors carry (:meth:`labwave.flume.FlumeCalibration.prediction_uncertainty`) [-]; NaN where the
        calibration's runs had no such gauge. A model error of the twin (another physics than the flume's) is
        not in it.
    margins : dict
        Peak stroke, velocity and acceleration over the flume's limits [-].
    clipped_from : float
        The ε_drive found when the largest feasible one was taken instead (else NaN).
    programme : Programme
        The drive's programme (limit-checked).
    wall_s : float
        [s].
    """

    drive: TunedDrive
    gauge: str
    x: float
    target_amplitude: float
    epsilon_drive: float
    predicted_amplitude: float
    slope: float
    runs: tuple
    model: str
    resolution: float
    calibration: str
    prediction_sigma: float
    margins: dict
    clipped_from: float = math.nan
    programme: object = field(default=None, repr=False)
    wall_s: float = math.nan
    calibration_twin: tuple = ("", math.nan)

    @property
    def twin_differs(self) -> bool:
        """Whether this twin's model or resolution is not the one the calibration was fitted on."""
        model, resolution = self.calibration_twin
        return bool(model) and (model != self.model or not math.isclose(resolution, self.resolution,
                                                                        rel_tol=1e-9))

    @property
    def predicted_error(self) -> float:
        """The calibrated twin's amplitude over the target, less one [-]."""
        return self.predicted_amplitude / self.target_amplitude - 1.0

    def header_notes(self) -> dict:
        """The drive-file header lines: the target, the gauge and the twin's prediction (no lab run behind it,
        so the next :func:`correct_drive` takes a Newton step)."""
        d = self.drive
        notes = {"target_amplitude_m": f"{self.target_amplitude:.6g}",
                 "target_epsilon": f"{self.target_amplitude / d.depth:.6g}",
                 "correction_iteration": "0", "correction_step": "calibrated twin",
                 "correction_gauge": self.gauge, "correction_gauge_x_m": f"{self.x:.6g}",
                 "correction_predicted_amplitude_m": f"{self.predicted_amplitude:.8g}",
                 "correction_slope_m": f"{self.slope:.8g}",
                 "correction_twin": f"{self.model} at {self.resolution:g}",
                 "correction_calibration": self.calibration.replace("±", "+-")}
        if math.isfinite(self.prediction_sigma):
            notes["correction_prediction_sigma"] = f"{self.prediction_sigma:.4g}"
        if d.coefficients:
            notes["shape_coefficients"] = format_coefficients(d.coefficients)
        if math.isfinite(self.clipped_from):
            notes["correction_clipped_from_epsilon"] = f"{self.clipped_from:.6g}"
        return notes

    def as_dict(self) -> dict:
        """The figures (SI units) for --json."""
        return {"gauge": self.gauge, "gauge_x_m": self.x, "target_amplitude_m": self.target_amplitude,
                "step": "calibrated twin", "epsilon_drive_before": self.drive.epsilon_drive,
                "epsilon_drive": self.epsilon_drive, "predicted_amplitude_m": self.predicted_amplitude,
                "predicted_error": self.predicted_error, "slope_m": self.slope,
                "prediction_sigma": None if not math.isfinite(self.prediction_sigma) else self.prediction_sigma,
                "iteration": 0, "limit_margins": self.margins,
                "clipped_from_epsilon": None if not math.isfinite(self.clipped_from) else self.clipped_from,
                "twin": {"model": self.model, "resolution": self.resolution,
                         "epsilons": [e for e, _ in self.runs], "amplitudes_m": [a for _, a in self.runs]},
                "calibration": self.calibration, "wall_s": self.wall_s}

    def note(self) -> str:
        """The lines a person reads before sending the first drive."""
        A = self.target_amplitude
        sigma = (f"; the calibration's standard errors put the run within ±{self.prediction_sigma:.2%} (1 SE) of "
                 f"it, a model error of the twin not included" if math.isfinite(self.prediction_sigma) else
                 "; the calibration's runs had no such gauge: no uncertainty from it")
        lines = [f"no run given: the first drive from the calibrated twin ({self.calibration})",
                 f"gauge {self.gauge} (x = {self.x:g} m): target A = {A * 1e3:.3f} mm",
                 f"ε_drive {self.drive.epsilon_drive:.5f} → {self.epsilon_drive:.5f}: the calibrated twin "
                 f"({self.model} at {self.resolution:g}, {len(self.runs)} runs in {self.wall_s:.1f} s) gives A = "
                 f"{self.predicted_amplitude * 1e3:.3f} mm ({self.predicted_error:+.3%} of the target){sigma}",
                 "limits used: " + ", ".join(f"{k} {v:.0%}" for k, v in self.margins.items()),
                 "iteration 0 of the loop: run it, then correct from that run (a Newton step on the twin's slope)"]
        if math.isfinite(self.clipped_from):
            lines.insert(3, f"the twin asked for ε_drive = {self.clipped_from:.5f}, past a limit: the largest "
                            f"feasible drive is taken")
        if self.twin_differs:
            model, resolution = self.calibration_twin
            lines.insert(3, f"note: the calibration was fitted on {model} at {resolution:g}, this twin is "
                            f"{self.model} at {self.resolution:g}: their difference is in neither the prediction "
                            f"nor its ± (--model {model} --ny {resolution:g} matches the calibration)")
        return "\n".join(lines)


def first_drive(drive, *, gauge=None, x=None, target_amplitude=None, flume=None, model=DEFAULT_MODEL,
                resolution=None, step: float = DEFAULT_STEP, tolerance: float = INVERSION_TOLERANCE,
                largest_feasible: bool = False) -> FirstDrive:
    """The first drive on a calibrated profile, with no run: the ε_drive at which the calibrated twin gives
    ``target_amplitude`` at the gauge.

    The twin (the profile's calibrated servo gain, wall factor, leak and delay in its scene, cut to the gauge, as
    :func:`twin_amplitude` runs it) is run at the drive's ε_drive, then at ε_drive × target/A (the amplitude taken
    as proportional to the drive; at least ``step`` away), then by secant steps on its last two runs, until its
    amplitude is within ``tolerance`` of the target (:data:`INVERSION_RUNS` runs at most).

    Parameters
    ----------
    drive : TunedDrive or path
        The drive file to start from (``labwave drive``'s, ``optimise``'s): its theory, method and shape are kept.
    gauge, x
        The gauge of the profile, by name or position x [m] (default the gauge nearest the paddle).
    target_amplitude : float, optional
        Amplitude wanted there [m] (default the drive's target A).
    flume : Flume or str, optional
        The calibrated profile (default: the drive file's).
    model, resolution
        The twin's model and resolution (default: the twin's choice for the cut scene, sized by it).
    step : float
        The least relative change of ε_drive between the first two runs [-].
    tolerance : float
        [-].
    largest_feasible : bool
        Where the drive found passes a limit, take the largest feasible one instead of refusing.

    Returns
    -------
    FirstDrive

    Raises
    ------
    ConfigError
        A profile without a ``[calibration]`` (naming it: the first drive needs a calibrated twin); a twin whose
        amplitude does not rise with ε_drive, or that does not reach the tolerance within the runs.
    LimitError
        The drive found passes a limit (unless ``largest_feasible``), with the largest feasible one offered.
    """
    t0 = time.perf_counter()
    if not isinstance(drive, TunedDrive):
        drive = read_tuned_drive(drive, flume)
    elif flume is not None:
        drive = dataclasses.replace(drive, flume=load_flume(flume) if isinstance(flume, (str, Path)) else flume)
    cal = getattr(drive.flume, "calibration", None)
    if cal is None:
        raise ConfigError(f"{drive.flume.source}: the profile has no [calibration], so there is no calibrated twin "
                          f"to take the first drive from: give the run to correct from, or calibrate the profile "
                          f"first (labwave calibrate)")
    target = float(target_amplitude) if target_amplitude is not None else drive.target_amplitude
    if not target > 0:
        raise ConfigError(f"target amplitude {target:g} m must be positive")
    if not 0.0 < step < 0.5:
        raise ConfigError(f"step {step:g} must lie in (0, 0.5)")
    f = drive.flume
    k = _pick_gauge_index(f.gauge_names, f.gauge_positions, drive.depth, gauge, x, str(f.source))
    name, gx = str(f.gauge_names[k]), float(f.gauge_positions[k])
    top = HIGHEST_WAVE_EPSILON - 1e-3

    def run(eps):
        amplitude, ds = twin_amplitude(drive, eps, name, gx, model=model, resolution=resolution,
                                       target_amplitude=target)
        return float(amplitude), ds

    eps = drive.epsilon_drive
    a, ds = run(eps)
    runs = [(eps, a)]
    guess = eps * target / a if a > 0 else eps * (1.0 + step)
    if abs(guess - eps) < step * eps:
        guess = eps * (1.0 + step if target >= a else 1.0 - step)
    nxt = min(guess, top)
    slope = math.nan
    while True:
        if len(runs) >= INVERSION_RUNS:
            raise ConfigError(f"the {ds.attrs.get('model', model)} twin did not reach the target {target * 1e3:.3f} mm "
                              f"at {name} within {tolerance:.2%} in {INVERSION_RUNS} runs (last ε_drive "
                              f"{runs[-1][0]:.5f}: A = {runs[-1][1] * 1e3:.3f} mm)")
        a, ds = run(nxt)
        runs.append((nxt, a))
        (e0, a0), (e1, a1) = runs[-2], runs[-1]
        slope = (a1 - a0) / (e1 - e0)
        if not (math.isfinite(slope) and slope > 0):
            raise ConfigError(f"the {ds.attrs.get('model', model)} twin gives no rising amplitude at {name} between "
                              f"ε_drive = {e0:g} (A = {a0:.4g} m) and {e1:g} (A = {a1:.4g} m): no drive can be "
                              f"found from it")
        if abs(a1 / target - 1.0) <= tolerance:
            break
        nxt = e1 + (target - a1) / slope
        if not 0.0 < nxt < top:
            raise ConfigError(f"the calibrated twin asks for ε_drive = {nxt:.4g}, outside (0, {top:g}), to give "
                              f"{target * 1e3:.3f} mm at {name}")
    found, predicted = runs[-1]
    sigma = math.nan
    u = cal.prediction_uncertainty()
    if name in u["gauges"]:
        sigma = float(u["amplitude"][u["gauges"].index(name)])
    wanted, clipped, programme = _limit_checked(
        drive, found, lambda e: predicted + slope * (e - found), target,
        f"where the calibrated twin gives {target * 1e3:.3f} mm at {name}", largest_feasible)
    if math.isfinite(clipped):
        predicted, ds = run(wanted)
        runs.append((wanted, predicted))
    return FirstDrive(drive=drive, gauge=name, x=gx, target_amplitude=target, epsilon_drive=float(wanted),
                      predicted_amplitude=float(predicted), slope=float(slope), runs=tuple(runs),
                      model=str(ds.attrs.get("model", model)), resolution=float(ds.attrs.get("resolution", math.nan)),
                      calibration=cal.summary(), prediction_sigma=sigma, margins=limit_margins(programme),
                      calibration_twin=(str(cal.model), float(cal.resolution)),
                      clipped_from=clipped, programme=programme, wall_s=time.perf_counter() - t0)


def write_first_drive(first: FirstDrive, path, *, force: bool = False) -> Path:
    """Write the first drive's file, its header carrying the target, the gauge and the twin's prediction."""
    return write_drive_file(first.programme, path, force=force, notes=first.header_notes())
