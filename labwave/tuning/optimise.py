"""Paddle-motion optimisation: the tuned drive whose wave is purest in the potential-flow twin.

Search space (:mod:`labwave.tuning.shape`): the theory's GM/MMTM stroke at a drive ε
(ε_drive, which sets the stroke) times a smooth correction with ``modes`` Legendre
coefficients c_k in the stroke fraction ξ that keep the stroke's ends fixed.

Forward model: the potential twin (2-D, fully nonlinear, inviscid: SGN cannot judge
purity, Rayleigh's wave being exact in it) on the target's scene cut to two gauges, at
10 d and 80 d, without the boundary layers (``losses="none"``) unless asked for. The residuals, for scipy.optimize.least_squares, are

* ``amplitude_weight`` · (A(10 d)/A_target − 1): the amplitude wanted at 10 d;
* η(80 d, t)/A_target at every sample behind the main pulse, from one half-length of the
  target wave behind its crest (where the wave's own profile is below 1e-4 A) to the end
  of the record: the trailing wave, whatever its form;
* ``limit_weight`` · (use − 0.98) for a limit used past 98 %: the flume's limits.

The search may be staged (``stages``: points per depth and the runs allowed at each, each
stage starting from the last one's optimum with its Jacobian), and the result is judged at the last stage's resolution against the eight theory/method drives
(B, R, G, F by GM and MMTM at the target ε) in the same twin. The purity measure is
``tail_ratio``, the largest |η| behind the pulse at 80 d over the crest (an upper bound of
a′/A that has no detection floor); labwave.analysis's a′/A is reported beside it (NaN
where its detector, which needs 0.2 % of A, finds no trailing wave). Where the optimised
drive is no purer than the best theory drive, the result says so and its drive is that
theory drive.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field

import numpy as np
from scipy import optimize

from labwave.analysis.pulse import main_pulse, tail_ratio, trailing_wave
from labwave.errors import ConfigError, LabwaveError
from labwave.theory import get_theory
from labwave.tuning.correct import limit_margins
from labwave.tuning.shape import format_coefficients, tuned_programme, tuned_trajectory
from labwave.wavemaker import violations
from labwave.wavemaker.trajectory import METHODS

THEORY_DRIVES = tuple((theory, method) for theory in ("boussinesq", "rayleigh", "grimshaw", "fenton")
                      for method in METHODS)
"""The eight theory/method drives of the seed's tables, the optimum's yardstick."""

DEFAULT_STAGES = ((3.0, 16),)
"""(points per depth, evaluations) of each stage: one search at the resolution the twin takes
for the seed's scene at 1 % (3 points per depth). A coarser first stage misleads: at ε = 0.3 the
optimum of a search at 2 points per depth (tail ratio 3.1e-4 there) has 1.36e-3 at 3, its
cancellation of the tail being partly of the coarse grid's own error."""

STATIONS_D = (10.0, 80.0)
"""Where the amplitude is asked for and where the purity is judged [depths]."""

LIMIT_USE = 0.98
"""Fraction of each flume limit the search may use before it is penalised [-]."""


@dataclass(frozen=True)
class Candidate:
    """One drive run through the twin, and what it made.

    Attributes
    ----------
    label : str
        ``R GM`` for a theory drive, ``optimised`` for the tuned one.
    theory, method : str
    epsilon_drive : float
        [-].
    coefficients : tuple of float
        Shape coefficients [-] (none for a theory drive).
    amplitude_10d, amplitude_80d : float
        Crest height at 10 d and 80 d [m].
    amplitude_error : float
        A(10 d)/A_target − 1 [-].
    tail_ratio : float
        max |η| behind the pulse at 80 d over the crest there [-].
    trailing_ratio : float
        labwave.analysis's a′/A at 80 d (NaN: below its detection floor) [-].
    margins : dict
        Peak stroke, velocity and acceleration over the limits [-].
    resolution : float
        Points per depth of the run.
    time, eta_80d : numpy.ndarray
        The 80 d record (for the figure) [s, m].
    """

    label: str
    theory: str
    method: str
    epsilon_drive: float
    coefficients: tuple
    amplitude_10d: float
    amplitude_80d: float
    amplitude_error: float
    tail_ratio: float
    trailing_ratio: float
    margins: dict
    resolution: float
    time: np.ndarray = field(repr=False, default=None)
    eta_80d: np.ndarray = field(repr=False, default=None)

    def as_dict(self) -> dict:
        """The table row (no arrays)."""
        return {"drive": self.label, "theory": self.theory, "method": self.method,
                "epsilon_drive": self.epsilon_drive, "coefficients": format_coefficients(self.coefficients),
                "amplitude_10d_m": self.amplitude_10d, "amplitude_80d_m": self.amplitude_80d,
                "amplitude_error_10d": self.amplitude_error, "tail_ratio_80d": self.tail_ratio,
                "trailing_ratio_80d": self.trailing_ratio, "points_per_depth": self.resolution,
                **{f"{k}_use": v for k, v in self.margins.items()}}


def _stations(flume, depth: float):
    gauges = [(f"{s:g}d", s * depth) for s in STATIONS_D]
    if gauges[-1][1] >= flume.length:
        raise ConfigError(f"the purity is judged at 80 d = {gauges[-1][1]:g} m, beyond the {flume.name} "
                          f"flume's {flume.length:g} m at d = {depth:g} m")
    return gauges


class _Forward:
    """The twin as a function of (ε_drive, c_k), with its runs counted and remembered.

    The tail's residuals are η(80 d) at fixed times (interpolated), from one half-length of the
    target behind the first run's crest to the first run's record end, so the residual vector
    keeps its length and meaning from run to run. The Jacobian is found once by forward
    differences (one run per parameter) and then kept current by Broyden's rank-one updates
    from the runs the solver asks for, so that a stage costs a run per parameter and a run
    per step, not a run per parameter per step.
    """

    def __init__(self, flume, theory, method, depth, epsilon, resolution, amplitude_weight, limit_weight,
                 losses="none"):
        from labwave.twin import make_scene

        self.flume, self.theory, self.method, self.depth = flume, theory, method, depth
        self.target = get_theory("exact").from_epsilon(depth, epsilon)
        self.resolution = float(resolution)
        self.scene = make_scene(flume, theory, method, depth, epsilon, gauges=_stations(flume, depth))
        self.amplitude_weight, self.limit_weight = float(amplitude_weight), float(limit_weight)
        self.losses = losses
        self.memo: dict = {}
        self.evaluations = 0
        self.wall_s = 0.0
        self.window = None
        self.jacobian = None
        self._last = None  # (x, residuals) of the last run, for Broyden's update

    def run(self, epsilon_drive, coefficients, label="optimised") -> Candidate:
        from labwave.twin import run_twin

        key = (round(float(epsilon_drive), 12),) + tuple(round(float(c), 12) for c in coefficients)
        if key in self.memo:
            return self.memo[key]
        t0 = time.perf_counter()
        traj = tuned_trajectory(self.theory, self.method, self.depth, epsilon_drive, coefficients)
        margins = limit_margins(tuned_programme(self.flume, self.theory, self.method, self.depth, epsilon_drive,
                                                coefficients))
        ds = run_twin(dataclasses.replace(self.scene, trajectory=traj), "potential", progress=False,
                      resolution=self.resolution, losses=self.losses)
        t = ds["time"].values
        eta10, eta80 = ds["eta"].values
        p10, p80 = main_pulse(t, eta10), main_pulse(t, eta80)
        trailing = trailing_wave(t, eta80, p80)
        amp = self.target.amplitude
        cand = Candidate(label=label, theory=self.theory, method=self.method, epsilon_drive=float(epsilon_drive),
                         coefficients=tuple(float(c) for c in coefficients), amplitude_10d=p10.amplitude,
                         amplitude_80d=p80.amplitude, amplitude_error=p10.amplitude / amp - 1.0,
                         tail_ratio=tail_ratio(t, eta80, self.target), trailing_ratio=trailing.ratio,
                         margins=margins, resolution=self.resolution, time=t, eta_80d=eta80)
        self.memo[key] = cand
        self.evaluations += 1
        self.wall_s += time.perf_counter() - t0
        if self.window is None:
            first = t >= p80.arrival + self.target.half_length / self.target.celerity
            self.window = t[first]
        return cand

    def score(self, cand: Candidate) -> np.ndarray:
        """The residual vector of a run (module docstring)."""
        tail = np.interp(self.window, cand.time, cand.eta_80d) / self.target.amplitude
        limits = [self.limit_weight * max(0.0, v - LIMIT_USE) for v in cand.margins.values()]
        return np.concatenate([[self.amplitude_weight * cand.amplitude_error], tail, limits])

    def residuals(self, x) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        try:
            r = self.score(self.run(x[0], x[1:]))
        except LabwaveError:  # a shape that reverses the paddle, a run that fails: far from any optimum
            return np.full(self._size, 10.0)
        if self.jacobian is not None and self._last is not None:
            dx, dr = x - self._last[0], r - self._last[1]
            if np.dot(dx, dx) > 0:
                self.jacobian = self.jacobian + np.outer(dr - self.jacobian @ dx, dx) / np.dot(dx, dx)
        self._last = (x, r)
        return r

    @property
    def _size(self) -> int:
        return 1 + (0 if self.window is None else self.window.size) + 3

    def find_jacobian(self, x, steps) -> np.ndarray:
        """Forward differences at ``x`` with ``steps`` (one run per parameter)."""
        r0 = self.score(self.run(x[0], x[1:]))
        cols = []
        for i, h in enumerate(steps):
            xi = np.array(x, dtype=float)
            xi[i] += h
            cols.append((self.score(self.run(xi[0], xi[1:])) - r0) / h)
        self.jacobian = np.column_stack(cols)
        self._last = (np.asarray(x, dtype=float), r0)
        return self.jacobian


@dataclass
class Optimisation:
    """What :func:`optimise_drive` found.

    Attributes
    ----------
    target_amplitude : float
        [m].
    optimised : Candidate
        The search's optimum at the final resolution.
    theories : list of Candidate
        The eight theory/method drives in the same twin.
    beat : bool
        The optimum's tail ratio is below the best theory drive's.
    best : Candidate
        The drive to send: the optimum when it beat the theories, else the best theory drive.
    message : str
    stages : list of dict
        Per stage: points per depth, evaluations, wall time [s], the tail ratio and amplitude
        error of its optimum.
    wall_s : float
        The whole optimisation, baseline runs included [s].
    """

    target_amplitude: float
    optimised: Candidate
    theories: list
    beat: bool
    best: Candidate
    message: str
    stages: list
    wall_s: float
    flume: object = field(repr=False, default=None)
    depth: float = math.nan

    @property
    def best_theory(self) -> Candidate:
        """The theory drive with the smallest tail ratio."""
        return min(self.theories, key=lambda c: c.tail_ratio if math.isfinite(c.tail_ratio) else math.inf)

    def programme(self):
        """The programme of :attr:`best` (limit-checked by the caller)."""
        b = self.best
        return tuned_programme(self.flume, b.theory, b.method, self.depth, b.epsilon_drive, b.coefficients)

    def header_notes(self) -> dict:
        """Drive-file header lines: the target, the shape, what it achieved in the twin."""
        b, best_theory = self.best, self.best_theory
        notes = {"target_amplitude_m": f"{self.target_amplitude:.6g}",
                 "target_epsilon": f"{self.target_amplitude / self.depth:.6g}",
                 "optimise_twin": f"potential at {b.resolution:g} points per depth",
                 "optimise_amplitude_error_10d": f"{b.amplitude_error:.3e}",
                 "optimise_tail_ratio_80d": f"{b.tail_ratio:.3e}",
                 "optimise_best_theory": f"{best_theory.label} (tail ratio {best_theory.tail_ratio:.3e})",
                 "optimise_beat_theories": str(self.beat).lower()}
        if b.coefficients:
            notes["shape_coefficients"] = format_coefficients(b.coefficients)
        return notes

    def table(self):
        """The table of a′/A, tail ratio and amplitude error for each drive (pandas DataFrame)."""
        import pandas as pd

        return pd.DataFrame([c.as_dict() for c in [self.optimised, *self.theories]])


def evaluate_drive(flume, theory: str, method: str, depth: float, epsilon: float, epsilon_drive: float,
                   coefficients=(), *, resolution: float, losses: str = "none", label: str = "optimised") -> Candidate:
    """One tuned drive (target ``epsilon`` [-], drive ``epsilon_drive`` [-], shape ``coefficients``) in the
    potential twin at ``resolution`` points per depth, measured as the optimiser measures it."""
    fwd = _Forward(flume, theory, method, depth, epsilon, resolution, 1.0, 1.0, losses)
    return fwd.run(epsilon_drive, tuple(coefficients), label=label)


def evaluate_theories(flume, depth: float, epsilon: float, resolution: float, drives=THEORY_DRIVES, *,
                      losses: str = "none") -> list:
    """The theory/method drives at ``epsilon`` in the potential twin at ``resolution`` (points per depth)."""
    out = []
    for theory, method in drives:
        fwd = _Forward(flume, theory, method, depth, epsilon, resolution, 1.0, 1.0, losses)
        c = fwd.run(epsilon, (), label=f"{theory[0].upper()} {method.upper()}")
        out.append(c)
    return out


def optimise_drive(flume, theory: str, method: str, depth: float, epsilon: float, *, modes: int = 5,
                   stages=DEFAULT_STAGES, amplitude_weight: float = 30.0, limit_weight: float = 100.0,
                   theories=None, losses: str = "none", log=None) -> Optimisation:
    """The tuned drive of ``theory`` by ``method`` with the purest wave at 80 d and the target amplitude at 10 d.

    Parameters
    ----------
    flume : Flume
    theory, method : str
        The base trajectory.
    depth : float
        d [m].
    epsilon : float
        Target ε [-].
    modes : int
        Shape coefficients searched (besides ε_drive).
    stages : sequence of (float, int)
        (points per depth, largest number of twin runs) of each stage, coarsest first.
    amplitude_weight, limit_weight : float
        Weights of the amplitude and limit residuals against the tail's samples [-].
    theories : list of Candidate, optional
        The eight theory drives already run at the last stage's resolution (else they are run).
    losses : {'none', 'walls'}
        The twin's boundary layers. Default none: the inviscid flow, in which a pure solitary
        wave keeps its form, so that what follows the pulse is the drive's doing; with
        ``walls`` the damped wave sheds a shelf behind it that no paddle motion removes.
    log : callable, optional
        Called with one line of progress per stage.

    Returns
    -------
    Optimisation
    """
    if modes < 0:
        raise ConfigError(f"modes = {modes} must be ≥ 0")
    if not stages:
        raise ConfigError("at least one stage (points per depth, evaluations) is needed")
    t0 = time.perf_counter()
    x = np.concatenate([[epsilon], np.zeros(modes)])
    lower = np.concatenate([[0.8 * epsilon], np.full(modes, -0.4)])
    upper = np.concatenate([[1.2 * epsilon], np.full(modes, 0.4)])
    steps = np.concatenate([[0.01 * epsilon], np.full(modes, 0.01)])
    done, jacobian, fwd = [], None, None
    for ppd, evaluations in stages:
        fwd = _Forward(flume, theory, method, depth, epsilon, ppd, amplitude_weight, limit_weight, losses)
        start = fwd.run(x[0], x[1:])
        if int(evaluations) > 1:  # else the stage only runs the drive it starts from
            if jacobian is None or jacobian.shape[0] != fwd._size:
                jacobian = fwd.find_jacobian(x, steps)
            else:  # a finer stage: the coarse stage's sensitivities, kept current by Broyden's updates
                fwd.jacobian, fwd._last = jacobian, (x.copy(), fwd.score(start))
            left = int(evaluations) - fwd.evaluations
            if left > 0:
                optimize.least_squares(fwd.residuals, x, jac=lambda _x: fwd.jacobian, bounds=(lower, upper),
                                       method="trf", x_scale=steps, max_nfev=left)
            jacobian = fwd.jacobian
        best = min(fwd.memo.values(), key=lambda c: float(np.sum(fwd.score(c) ** 2)))  # the best run seen
        x = np.concatenate([[best.epsilon_drive], best.coefficients or np.zeros(modes)])
        done.append({"points_per_depth": ppd, "evaluations": fwd.evaluations, "wall_s": fwd.wall_s,
                     "tail_ratio": best.tail_ratio, "amplitude_error": best.amplitude_error,
                     "start_tail_ratio": start.tail_ratio, "start_amplitude_error": start.amplitude_error})
        if log:
            log(f"stage {len(done)}: potential at {ppd:g} points per depth, {fwd.evaluations} runs in "
                f"{fwd.wall_s:.0f} s: tail ratio {start.tail_ratio:.2e} → {best.tail_ratio:.2e}, amplitude at 10 d "
                f"{start.amplitude_error:+.2%} → {best.amplitude_error:+.2%}")
    optimum = fwd.run(x[0], x[1:])
    final_ppd = float(stages[-1][0])
    if theories is None:
        theories = evaluate_theories(flume, depth, epsilon, final_ppd, losses=losses)
    feasible = not violations(tuned_programme(flume, theory, method, depth, optimum.epsilon_drive,
                                              optimum.coefficients))
    beat, best, message = judge(optimum, theories, feasible=feasible)
    return Optimisation(target_amplitude=epsilon * depth, optimised=optimum, theories=list(theories), beat=beat,
                        best=best, message=message, stages=done,
                        wall_s=time.perf_counter() - t0, flume=flume, depth=depth)


def judge(optimum: Candidate, theories, *, feasible: bool = True, amplitude_tolerance: float = 0.01):
    """Whether ``optimum`` beats the theory drives, the drive to send, and why.

    It beats them when it breaks no limit, its amplitude at 10 d is within
    ``amplitude_tolerance`` of the target and its tail ratio is below the best theory
    drive's; otherwise the best theory drive (smallest tail ratio) is the drive to send.

    Returns
    -------
    (bool, Candidate, str)
    """
    best_theory = min(theories, key=lambda c: c.tail_ratio if math.isfinite(c.tail_ratio) else math.inf)
    beat = (feasible and abs(optimum.amplitude_error) <= amplitude_tolerance
            and optimum.tail_ratio < best_theory.tail_ratio)
    if beat:
        return True, optimum, (f"optimised {optimum.theory} {optimum.method.upper()}: tail ratio at 80 d "
                               f"{optimum.tail_ratio:.2e}, {optimum.tail_ratio / best_theory.tail_ratio:.2f} of the "
                               f"best theory drive's ({best_theory.label}: {best_theory.tail_ratio:.2e}); amplitude "
                               f"at 10 d {optimum.amplitude_error:+.2%} of the target")
    why = ("it breaks a limit" if not feasible else
           f"its amplitude at 10 d is {optimum.amplitude_error:+.2%} of the target"
           if abs(optimum.amplitude_error) > amplitude_tolerance else
           f"its tail ratio {optimum.tail_ratio:.2e} is not below {best_theory.label}'s {best_theory.tail_ratio:.2e}")
    return False, best_theory, (f"the optimiser could not beat the best theory drive ({why}): returning "
                                f"{best_theory.label}'s drive")
