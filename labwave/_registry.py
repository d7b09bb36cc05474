"""Looking a name up in one of labwave's registries (theories, twin models), with the error a user reads."""

from __future__ import annotations

from labwave.errors import ConfigError


def lookup(registry: dict, name, *, kind: str, plural: str, names=None):
    """The entry of ``registry`` under ``name``, case-insensitive and with surrounding blanks ignored.

    Parameters
    ----------
    registry : dict
        Lower-case name → entry.
    name : str
        The name asked for.
    kind, plural : str
        What an entry is, in the singular and the plural (for the message).
    names : iterable of str, optional
        The valid names in the order the message lists them (default: the registry's).

    Raises
    ------
    ConfigError
        If no entry has that name; the message lists the valid names.
    """
    try:
        return registry[str(name).strip().lower()]
    except KeyError:
        listed = ", ".join(registry if names is None else names)
        raise ConfigError(f"unknown {kind} {name!r}; valid {plural}: {listed}") from None
