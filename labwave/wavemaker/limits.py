"""Hardware limits of the piston, checked on the programme as it will be sent.

A violation raises :class:`~labwave.errors.LimitError` naming the limit, the
value, where in the programme it happens and the largest ε that this theory,
method and depth can drive on the flume.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from labwave.constants import HIGHEST_WAVE_EPSILON
from labwave.errors import ConfigError, LimitError
from labwave.flume import Flume
from labwave.theory import THEORIES, get_theory
from labwave.wavemaker.programme import build_programme
from labwave.wavemaker.trajectory import METHODS

# relative slack for rounding in the drive file (0.1 µm positions)
_TOLERANCE = 1e-9


def violations(programme) -> list[dict]:
    """Every limit the programme breaks, first occurrence of each, in order stroke, velocity, acceleration.

    Returns
    -------
    list of dict
        Keys ``limit``, ``value`` (the worst), ``allowed``, ``time`` and ``phase``
        (where the limit is first broken), ``worst_time``, ``unit``.
    """
    flume = programme.flume
    found = []
    for limit, series, allowed, unit in (
            ("stroke", programme.x, flume.half_stroke, "m"),
            ("velocity", programme.velocity, flume.max_velocity, "m/s"),
            ("acceleration", programme.acceleration, flume.max_acceleration, "m/s²")):
        over = np.abs(series) > allowed * (1.0 + _TOLERANCE)
        if over.any():
            worst = int(np.argmax(np.abs(series)))
            first = int(np.argmax(over))
            found.append({"limit": limit, "value": float(series[worst]), "allowed": allowed,
                          "time": float(programme.t[first]), "phase": str(programme.phase[first]),
                          "worst_time": float(programme.t[worst]), "unit": unit})
    return found


def _feasible(flume: Flume, theory: str, method: str, depth: float, epsilon: float) -> bool:
    wave = get_theory(theory).from_epsilon(depth, epsilon)
    if not wave.validity().ok:
        return False
    return not violations(build_programme(flume, wave, method))


@lru_cache(maxsize=1024)
def _max_feasible(flume: Flume, theory: str, method: str, depth: float, resolution: float) -> float:
    lo, hi = 0.0, HIGHEST_WAVE_EPSILON - 1e-6
    if _feasible(flume, theory, method, depth, hi):
        return hi
    while hi - lo > resolution:
        mid = 0.5 * (lo + hi)
        if _feasible(flume, theory, method, depth, mid):
            lo = mid
        else:
            hi = mid
    return lo


def max_feasible_epsilon(flume: Flume, theory: str, method: str, depth: float,
                         resolution: float = 1e-3) -> float:
    """Largest ε = A/d [-] that ``theory`` by ``method`` at ``depth`` [m] can drive on ``flume``.

    Feasible means: the theory is valid at that ε (see
    :meth:`~labwave.theory.base.SolitaryWave.validity`) and the programme
    breaks no limit. Found by bisection to within ``resolution``, assuming
    feasibility falls off monotonically with ε. Returns 0.0 when nothing is
    feasible at that depth.
    """
    if depth <= 0 or depth >= flume.height:
        raise ConfigError(f"depth {depth} m must be positive and below the tank height {flume.height} m")
    return _max_feasible(flume, str(theory).lower(), str(method).lower(), float(depth), float(resolution))


def check_limits(programme):
    """Check ``programme`` as it will be sent against its flume's limits.

    Parameters
    ----------
    programme : Programme
        The sampled programme (positions [m], velocities [m/s], accelerations [m/s²]).

    Returns
    -------
    Programme
        The same programme, when every sample lies within every limit.

    Raises
    ------
    LimitError
        For the first limit broken (stroke, then velocity, then acceleration):
        the message names the limit, the worst value, the time and phase where it
        is first broken, any other limit broken, and the largest feasible ε.
    """
    found = violations(programme)
    if not found:
        return programme
    v = found[0]
    wave, flume = programme.wave, programme.flume
    best = max_feasible_epsilon(flume, wave.name, programme.method, wave.depth)
    scale, unit = (1e3, "mm") if v["limit"] == "stroke" else (1.0, v["unit"])
    if v["limit"] == "stroke":
        what = (f"stroke limit: the paddle reaches x = {v['value'] * scale:+.1f} mm from mid-stroke "
                f"(stroke S = {programme.trajectory.stroke * 1e3:.1f} mm) but the piston travels only "
                f"±{v['allowed'] * scale:.1f} mm (total stroke {flume.total_stroke * 1e3:.0f} mm)")
    else:
        what = (f"{v['limit']} limit: |{v['limit']}| = {abs(v['value']):.4g} {unit} exceeds the "
                f"{flume.name} limit of {v['allowed']:.4g} {unit}")
    others = "".join(f"; also {o['limit']} ({abs(o['value']):.4g} > {o['allowed']:.4g} {o['unit']})"
                     for o in found[1:])
    message = (f"{what}; first broken at t = {v['time']:.2f} s in the {v['phase']} phase, worst at "
               f"t = {v['worst_time']:.2f} s{others}. "
               f"Largest feasible ε for {wave.name}/{programme.method} at d = {wave.depth:.3f} m on "
               f"{flume.name}: {best:.3f} (asked for {wave.epsilon:.3f})")
    raise LimitError(message, limit=v["limit"], value=v["value"], allowed=v["allowed"],
                     time=v["time"], phase=v["phase"], max_feasible_epsilon=best)


def feasibility_envelope(flume: Flume, depths, theories=None, methods=METHODS):
    """Largest feasible ε against depth for each theory and method.

    Parameters
    ----------
    flume : Flume
    depths : array_like
        Still-water depths [m].
    theories : sequence of str, optional
        Default: every registered theory.
    methods : sequence of str

    Returns
    -------
    xarray.DataArray
        ``max_epsilon`` over ``(theory, method, depth)``.
    """
    import xarray as xr

    theories = list(theories or THEORIES)
    depths = np.asarray(depths, dtype=float)
    values = np.array([[[max_feasible_epsilon(flume, th, m, float(d)) for d in depths]
                        for m in methods] for th in theories])
    return xr.DataArray(values, dims=("theory", "method", "depth"),
                        coords={"theory": theories, "method": list(methods),
                                "depth": ("depth", depths, {"units": "m"})},
                        name="max_epsilon", attrs={"long_name": "largest feasible A/d", "flume": flume.name})
