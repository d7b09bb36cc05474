"""Every registered theory's solitary wave at one depth and ε, side by side (``labwave theory``)."""

from __future__ import annotations

import math

from labwave.errors import ConfigError, LabwaveError
from labwave.theory import THEORIES, get_theory


def theory_row(name: str, depth: float, epsilon: float) -> dict:
    """One theory's wave at depth d [m] and ε = A/d [-], as a row of :func:`theory_table`.

    Parameters
    ----------
    name : str
        A theory of :data:`labwave.theory.THEORIES` (case-insensitive).
    depth : float
        Still-water depth d [m].
    epsilon : float
        Relative amplitude A/d [-].

    Returns
    -------
    dict
        ``theory``, ``depth_m``, ``epsilon``, ``celerity_m_s`` [m/s], ``froude`` [-],
        ``decay_per_m`` [1/m], ``volume_m2`` [m²], ``energy_j_per_m`` [J/m] (only where the
        theory defines the energy), ``valid`` and, where the theory refuses this wave,
        ``note`` (why).

    Raises
    ------
    ConfigError
        For an unknown theory, a depth or ε that is not a positive number.
    LabwaveError
        Where the theory cannot compute this wave (e.g. the exact solver outside its range).
    """
    _check(depth, epsilon)
    theory = get_theory(name)
    wave = theory.from_epsilon(depth, epsilon)
    row = {"theory": theory.name, "depth_m": depth, "epsilon": epsilon, "celerity_m_s": wave.celerity,
           "froude": wave.froude, "decay_per_m": wave.decay, "volume_m2": wave.volume}
    if wave.energy is not None:
        row["energy_j_per_m"] = wave.energy
    validity = wave.validity()
    row["valid"] = validity.ok
    if not validity.ok:
        row["note"] = validity.reason
    return row


def theory_table(depth: float, epsilon: float, names=None) -> list[dict]:
    """The rows of :func:`theory_row` for several theories at depth d [m] and ε = A/d [-].

    Parameters
    ----------
    depth : float
        Still-water depth d [m].
    epsilon : float
        Relative amplitude A/d [-].
    names : sequence of str, optional
        The theories, in this order (default: every registered theory).

    Returns
    -------
    list of dict
        One row per theory; a theory that cannot compute this wave gets a row with
        ``theory``, ``depth_m``, ``epsilon`` and ``error`` (its message) instead, so
        that every theory is listed.

    Raises
    ------
    ConfigError
        For a depth or ε that is not a positive number, or an unknown theory name.
    """
    _check(depth, epsilon)
    rows = []
    for name in (list(THEORIES) if names is None else [get_theory(n).name for n in names]):
        try:
            rows.append(theory_row(name, depth, epsilon))
        except LabwaveError as exc:
            rows.append({"theory": name, "depth_m": depth, "epsilon": epsilon, "error": str(exc)})
    return rows


def _check(depth: float, epsilon: float) -> None:
    if not (math.isfinite(depth) and depth > 0):
        raise ConfigError(f"depth {depth} m: the still-water depth must be a positive number of metres")
    if not (math.isfinite(epsilon) and epsilon > 0):
        raise ConfigError(f"epsilon {epsilon}: A/d must be positive")
