"""The full paddle programme as it is sent to the controller (seed §4, Fig. 6).

ramp (mid-stroke → stroke start) · hold · stroke · hold · retract (→ mid-stroke),
sampled at the controller rate. The ramp and the retract are linear moves whose
ends accelerate uniformly over the profile's ``ramp_blend`` so that the velocity
never jumps; the stroke phase is the trajectory of
:mod:`labwave.wavemaker.trajectory` sampled exactly.

Velocity and acceleration of the programme are those *of the samples as sent*
(central differences at the controller rate), so that a jump between phases
shows up as the acceleration it would demand.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from labwave.flume import Flume
from labwave.theory.base import SolitaryWave
from labwave.wavemaker.trajectory import Trajectory, check_method, stroke_trajectory

PHASES = ("ramp", "hold", "stroke", "hold", "retract")


@dataclass(frozen=True, eq=False)
class Programme:
    """A sampled paddle programme.

    Attributes
    ----------
    t : numpy.ndarray
        Time from the start of the programme [s], at the controller rate.
    x : numpy.ndarray
        Position from mid-stroke [m].
    velocity : numpy.ndarray
        Velocity of the sampled positions [m/s].
    acceleration : numpy.ndarray
        Acceleration of the sampled positions [m/s²].
    phase : numpy.ndarray of str
        ``ramp``, ``hold``, ``stroke`` or ``retract`` per sample.
    trajectory : Trajectory
        The stroke phase it contains.
    flume : Flume
    trigger_time : float
        Programme time at which the stroke phase starts (the gauges' t = 0) [s].
    """

    t: np.ndarray = field(repr=False)
    x: np.ndarray = field(repr=False)
    velocity: np.ndarray = field(repr=False)
    acceleration: np.ndarray = field(repr=False)
    phase: np.ndarray = field(repr=False)
    trajectory: Trajectory
    flume: Flume = field(repr=False)
    trigger_time: float

    @property
    def wave(self) -> SolitaryWave:
        """The target wave."""
        return self.trajectory.wave

    @property
    def method(self) -> str:
        """Generation method (``gm`` or ``mmtm``)."""
        return self.trajectory.method

    @property
    def rate(self) -> float:
        """Sample rate [Hz]."""
        return self.flume.controller_rate

    def summary(self) -> dict:
        """The figures a person checks before sending a drive (SI units).

        Built from the programme alone (no search): the largest feasible ε on
        the flume is :func:`labwave.wavemaker.limits.max_feasible_epsilon`'s to find.
        """
        wave = self.wave
        return {
            "flume": self.flume.name, "theory": wave.name, "method": self.method,
            "depth_m": wave.depth, "amplitude_m": wave.amplitude, "epsilon": wave.epsilon,
            "celerity_m_s": wave.celerity, "stroke_m": self.trajectory.stroke,
            "stroke_travel_m": self.trajectory.x_end - self.trajectory.x_start,
            "tau_s": self.trajectory.tau, "duration_s": self.trajectory.duration,
            "programme_length_s": float(self.t[-1]), "samples": int(self.t.size),
            "controller_rate_hz": self.rate, "trigger_time_s": self.trigger_time,
            "peak_velocity_m_s": float(np.max(np.abs(self.velocity))),
            "peak_acceleration_m_s2": float(np.max(np.abs(self.acceleration))),
            "max_abs_position_m": float(np.max(np.abs(self.x))),
        }


def linear_move(t, x0: float, x1: float, duration: float, blend: float):
    """Position [m] of a linear move from x0 to x1 [m] over ``duration`` [s].

    The velocity rises and falls uniformly over ``blend`` [s] at each end
    (a trapezoidal velocity profile), so position and velocity are continuous.
    """
    t = np.clip(np.asarray(t, dtype=float), 0.0, duration)
    distance = x1 - x0
    if blend <= 0.0:
        return x0 + distance * t / duration
    v = distance / (duration - blend)
    acc = v / blend
    start = 0.5 * acc * t**2
    middle = 0.5 * acc * blend**2 + v * (t - blend)
    tail = duration - t
    end = distance - 0.5 * acc * tail**2
    return x0 + np.where(t < blend, start, np.where(t > duration - blend, end, middle))


def build_programme(flume: Flume, wave: SolitaryWave, method: str = "gm", *,
                    trajectory: Trajectory | None = None) -> Programme:
    """Build the five-phase programme for ``wave`` by ``method`` on ``flume``.

    Parameters
    ----------
    flume : Flume
        Supplies the phase durations and the controller rate.
    wave : SolitaryWave
        Target wave.
    method : {'gm', 'mmtm'}
    trajectory : Trajectory, optional
        A stroke phase to send instead of ``stroke_trajectory(wave, method)`` (a
        tuned one, :mod:`labwave.tuning`); its ``wave`` and ``method`` should be these.

    Returns
    -------
    Programme
        Not yet checked against the flume's limits: see
        :func:`labwave.wavemaker.limits.check_limits`.
    """
    traj = stroke_trajectory(wave, check_method(method)) if trajectory is None else trajectory
    dt = 1.0 / flume.controller_rate
    bounds = np.cumsum([0.0, flume.ramp, flume.hold_before, traj.duration,
                        flume.hold_after, flume.retract])
    n = int(np.floor(bounds[-1] / dt + 1e-9)) + 1
    t = np.arange(n) * dt
    if t[-1] < bounds[-1] - 1e-12:  # end exactly at mid-stroke
        t = np.append(t, bounds[-1])
    index = np.clip(np.searchsorted(bounds, t, side="right") - 1, 0, 4)
    x = np.empty_like(t)
    blend = flume.ramp_blend
    for k in range(5):
        sel = index == k
        local = t[sel] - bounds[k]
        if k == 0:
            x[sel] = linear_move(local, 0.0, traj.x_start, flume.ramp, blend)
        elif k == 1:
            x[sel] = traj.x_start
        elif k == 2:
            x[sel] = traj.position(local)
        elif k == 3:
            x[sel] = traj.x_end
        else:
            x[sel] = linear_move(local, traj.x_end, 0.0, flume.retract, blend)
    velocity = np.gradient(x, t)
    acceleration = np.gradient(velocity, t)
    phase = np.array(PHASES, dtype=object)[index].astype(str)
    return Programme(t=t, x=x, velocity=velocity, acceleration=acceleration, phase=phase,
                     trajectory=traj, flume=flume, trigger_time=float(bounds[2]))
