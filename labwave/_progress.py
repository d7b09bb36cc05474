"""The one place a progress bar is made: a tqdm bar on stderr, shown by default only on a terminal.

A bar redraws itself with carriage returns; written to a log file or a pipe it
leaves a hundred half-lines behind, so a bar whose ``enabled`` is None shows
only when its stream (stderr unless ``file=`` is given) is a terminal. True
forces it, False hides it.
"""

from __future__ import annotations

import sys


def progress_bar(total, *, enabled: bool | None = None, **tqdm_kwargs):
    """A tqdm bar of ``total`` units, or a disabled one (whose calls do nothing).

    Parameters
    ----------
    total : int or float
        The count at which the bar is full, in its ``unit`` (steps, samples,
        simulated seconds, cases).
    enabled : bool or None
        True: show the bar; False: do not; None: show it only when its stream is
        a terminal (``isatty()``).
    **tqdm_kwargs
        Passed on to ``tqdm.auto.tqdm`` (``desc``, ``unit``, ``initial``,
        ``leave``, ``file``, ...); ``disable`` is decided here.

    Returns
    -------
    tqdm.tqdm
        The bar; when disabled, ``update``, ``set_postfix`` and ``close`` do nothing.
    """
    from tqdm.auto import tqdm

    if enabled is None:
        enabled = _is_terminal(tqdm_kwargs.get("file") or sys.stderr)
    return tqdm(total=total, disable=not enabled, **tqdm_kwargs)


def _is_terminal(stream) -> bool:
    """Whether ``stream`` is a terminal (False for a closed or missing stream)."""
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError, OSError):
        return False
