"""Solitary-wave solutions: one module per theory, and a registry.

``THEORIES`` maps a name to its :class:`~labwave.theory.base.SolitaryWave`
subclass; a new theory is one module and one line here.
"""

from __future__ import annotations

from labwave._registry import lookup
from labwave.theory.base import SolitaryWave, Validity
from labwave.theory.boussinesq import Boussinesq
from labwave.theory.exact import Exact
from labwave.theory.fenton import Fenton
from labwave.theory.grimshaw import Grimshaw
from labwave.theory.rayleigh import Rayleigh

THEORIES: dict[str, type[SolitaryWave]] = {
    cls.name: cls for cls in (Boussinesq, Rayleigh, Grimshaw, Fenton, Exact)
}


def get_theory(name: str) -> type[SolitaryWave]:
    """The solitary-wave class registered under ``name`` (case-insensitive).

    Raises
    ------
    ConfigError
        If no theory has that name; the message lists the valid names.
    """
    return lookup(THEORIES, name, kind="theory", plural="theories", names=sorted(THEORIES))


def solitary_wave(name: str, depth: float, epsilon: float) -> SolitaryWave:
    """Build theory ``name`` at depth d [m] and relative amplitude ε [-]."""
    return get_theory(name).from_epsilon(depth, epsilon)


__all__ = ["THEORIES", "get_theory", "solitary_wave", "SolitaryWave", "Validity"]
