"""The common interface of every solitary-wave solution.

A theory is one subclass of :class:`SolitaryWave` that supplies three hooks —
``_celerity``, ``_decay`` and ``_eta`` — and, where it has one, a closed form
for the volume. The base class normalises inputs once (scalars or arrays of
θ), provides the cumulative volume used by the wavemaker, and checks where a
theory stops making sense (:meth:`SolitaryWave.validity`).

Conventions (seed paper, eqs. 3, 7): the profile is written in the phase
θ = c t − x [m], is even in θ and has its crest η = A at θ = 0; the *decay*
β [1/m] is the seed's outskirts coefficient, so that far from the crest
η ∝ exp(−β |θ|) (η = A sech²(βθ/2) for the first-order waves).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from functools import cached_property
from typing import ClassVar

import numpy as np
from scipy import integrate, optimize

from labwave.constants import FASTEST_FROUDE, GRAVITY, HIGHEST_WAVE_EPSILON
from labwave.errors import ConfigError, LabwaveWarning


def sech2(x):
    """sech²(x) without overflow for large |x| [-]."""
    e = np.exp(-2.0 * np.abs(x))
    return 4.0 * e / (1.0 + e) ** 2


@dataclass(frozen=True)
class Validity:
    """Where a theory stands at one ε.

    Attributes
    ----------
    ok : bool
        False where the theory must not be used (refuse).
    warnings : tuple of str
        Doubts that do not forbid use (warn).
    reason : str
        Why it was refused ('' when ``ok``).
    """

    ok: bool
    warnings: tuple[str, ...] = ()
    reason: str = ""


@dataclass(frozen=True, eq=False)
class SolitaryWave:
    """A solitary wave of permanent form on still water of constant depth.

    Parameters
    ----------
    depth : float
        Still-water depth d [m].
    amplitude : float
        Crest height above still water A [m].
    g : float, optional
        Gravitational acceleration [m/s²].
    """

    depth: float
    amplitude: float
    g: float = GRAVITY

    name: ClassVar[str] = ""
    label: ClassVar[str] = ""
    #: ε above which the theory is outside the range its author claims (warn).
    recommended_max_epsilon: ClassVar[float] = HIGHEST_WAVE_EPSILON

    def __post_init__(self):
        for key in ("depth", "amplitude", "g"):
            value = getattr(self, key)
            if not (isinstance(value, (int, float, np.floating, np.integer))
                    and math.isfinite(value) and value > 0):
                raise ConfigError(f"{self.name or 'solitary wave'}: {key} must be a positive "
                                  f"finite number, got {value!r}")

    # ---- construction -------------------------------------------------
    @classmethod
    def from_epsilon(cls, depth: float, epsilon: float, g: float = GRAVITY) -> "SolitaryWave":
        """Build the wave from its depth d [m] and relative amplitude ε = A/d [-]."""
        return cls(depth=depth, amplitude=epsilon * depth, g=g)

    @classmethod
    def from_volume(cls, depth: float, volume: float, g: float = GRAVITY,
                    epsilon_max: float = 0.75) -> "SolitaryWave":
        """The wave of this theory that holds ``volume`` [m²] (∫η dθ per unit width) at depth d [m].

        Solved for ε between 1e-3 and ``epsilon_max`` [-] (the volume grows with ε there);
        a volume outside that range raises ConfigError with the range it had.
        """
        def held(eps):
            return cls.from_epsilon(depth, eps, g).volume

        lo, hi = 1e-3, float(epsilon_max)
        low, high = held(lo), held(hi)
        if not low < volume < high:
            raise ConfigError(f"{cls.name or 'solitary wave'}: no wave at depth {depth:g} m holds volume "
                              f"{volume:.6g} m²; ε = {lo:g} … {hi:g} hold {low:.6g} … {high:.6g} m²")
        eps = optimize.brentq(lambda e: held(e) - volume, lo, hi, xtol=1e-13, rtol=1e-12)
        return cls.from_epsilon(depth, eps, g)

    # ---- the interface --------------------------------------------------
    @property
    def epsilon(self) -> float:
        """Relative amplitude ε = A/d [-]."""
        return self.amplitude / self.depth

    @cached_property
    def celerity(self) -> float:
        """Phase speed c [m/s]."""
        return float(self._celerity())

    @property
    def froude(self) -> float:
        """Froude number c/√(g d) [-]."""
        return self.celerity / math.sqrt(self.g * self.depth)

    @cached_property
    def decay(self) -> float:
        """Outskirts decay coefficient β [1/m] (η ∝ exp(−β|θ|) far from the crest)."""
        return float(self._decay())

    def eta(self, theta):
        """Free-surface elevation η(θ) [m] above still water, θ = c t − x [m].

        Parameters
        ----------
        theta : float or array_like
            Phase [m]; the crest is at θ = 0.

        Returns
        -------
        float or numpy.ndarray
            η [m], of the same shape as ``theta``.
        """
        theta_arr = np.asarray(theta, dtype=float)
        out = self._eta(theta_arr)
        return float(out) if np.ndim(theta) == 0 else out

    @cached_property
    def volume(self) -> float:
        """Volume of the wave per unit crest width, ∫η dθ over the real line [m²]."""
        return float(self._volume())

    @property
    def energy(self) -> float | None:
        """Total (kinetic + potential) energy per unit width [J/m], where the theory defines it."""
        return None

    @cached_property
    def half_length(self) -> float:
        """Distance from the crest where η falls to 1e-4 A [m] (the wave's own half-length)."""
        # far field η ≈ 4 A exp(−βθ) for sech²-like profiles; refine numerically
        guess = math.log(4.0e4) / self.decay
        theta = np.linspace(0.0, 3.0 * guess, 4001)
        eta = np.abs(self.eta(theta))
        above = np.nonzero(eta > 1e-4 * self.amplitude)[0]
        return float(theta[above[-1] + 1]) if len(above) and above[-1] + 1 < len(theta) else 3 * guess

    def cumulative_volume(self, theta):
        """∫ from −∞ to θ of η dθ' [m²], for θ [m] scalar or array (monotone sampling not needed)."""
        theta = np.asarray(theta, dtype=float)
        return self._cumulative_volume(theta)

    def validity(self) -> Validity:
        """Say whether this theory makes sense at this ε, and what is doubtful.

        Refused: ε at or above the highest solitary wave (ε ≈ 0.833); a celerity
        above the fastest solitary wave's (c/√(gd) = 1.294211); a profile
        that dips below still water or rises above its own crest (the series or
        the approximation has stopped describing a solitary wave).
        Warned: ε above the theory's recommended range.
        """
        eps = self.epsilon
        if eps >= HIGHEST_WAVE_EPSILON:
            return Validity(False, reason=(f"ε = {eps:.4g} is at or above the highest solitary wave "
                                           f"(ε ≈ {HIGHEST_WAVE_EPSILON}); no such wave exists"))
        if self.froude > FASTEST_FROUDE * (1.0 + 1e-6):
            return Validity(False, reason=(f"{self.name} gives c/√(gd) = {self.froude:.5f} at ε = {eps:.4g}, "
                                           f"faster than any solitary wave of the Euler equations "
                                           f"(at most {FASTEST_FROUDE}): the approximation has broken down"))
        theta = np.linspace(0.0, self.half_length, 2001)
        eta = self.eta(theta)
        lowest, highest = float(eta.min()), float(eta.max())
        if lowest < -1e-6 * self.amplitude:
            return Validity(False, reason=(f"{self.name} profile dips below still water "
                                           f"(η_min = {lowest / self.depth:.3g} d) at ε = {eps:.4g}"))
        if highest > 1.001 * self.amplitude:
            return Validity(False, reason=(f"{self.name} profile rises above its crest "
                                           f"(η_max = {highest / self.amplitude:.4f} A) at ε = {eps:.4g}"))
        notes = []
        if eps > self.recommended_max_epsilon:
            notes.append(f"{self.name} is recommended only up to ε = {self.recommended_max_epsilon}; "
                         f"ε = {eps:.4g} is outside that range")
        notes.extend(self._extra_warnings())
        return Validity(True, warnings=tuple(notes))

    def check(self) -> "SolitaryWave":
        """Raise ConfigError where :meth:`validity` refuses; warn (LabwaveWarning) where it doubts."""
        v = self.validity()
        if not v.ok:
            raise ConfigError(v.reason)
        for note in v.warnings:
            warnings.warn(note, LabwaveWarning, stacklevel=2)
        return self

    # ---- hooks ----------------------------------------------------------
    def _celerity(self) -> float:
        raise NotImplementedError

    def _decay(self) -> float:
        raise NotImplementedError

    def _eta(self, theta: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def _extra_warnings(self) -> list[str]:
        return []

    def _volume(self) -> float:
        value, _ = integrate.quad(lambda t: float(self._eta(np.asarray(t))), 0.0, np.inf,
                                  limit=200, epsabs=1e-14 * self.amplitude * self.depth)
        return 2.0 * value

    def _cumulative_volume(self, theta: np.ndarray) -> np.ndarray:
        # Even profile: V(θ) = V/2 + sign(θ) ∫_0^|θ| η.  Integrate on a fine grid once.
        grid, cum = self._cumulative_table
        half = np.interp(np.abs(theta), grid, cum, right=cum[-1])
        return 0.5 * self.volume + np.sign(theta) * half

    @cached_property
    def _cumulative_table(self):
        top = 2.0 * self.half_length
        grid = np.linspace(0.0, top, 20001)
        cum = integrate.cumulative_simpson(self._eta(grid), x=grid, initial=0.0)
        # the tail beyond the grid is below 1e-8 A: close the table onto the exact half volume
        cum *= (0.5 * self.volume) / cum[-1]
        return grid, cum


class Sech2Wave(SolitaryWave):
    """First-order waves η = A sech²(βθ/2) (Boussinesq, Rayleigh): closed forms everywhere."""

    def _eta(self, theta):
        return self.amplitude * sech2(0.5 * self.decay * theta)

    def _volume(self):
        return 4.0 * self.amplitude / self.decay

    def _cumulative_volume(self, theta):
        return 0.5 * self.volume * (1.0 + np.tanh(0.5 * self.decay * theta))
