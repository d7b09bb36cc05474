"""Keulegan's (1948) boundary-layer damping of a solitary wave (seed eq. 32).

    (A/d)^(-1/4) = (A_i/d)^(-1/4) + (1/12)(1 + 2d/B) √(ν / (g^½ d^(3/2))) · x/d

with A_i the amplitude at the start of the stretch, x the distance travelled,
B the flume width and ν the kinematic viscosity.
"""

from __future__ import annotations

import math

import numpy as np

from labwave.constants import GRAVITY, WATER_KINEMATIC_VISCOSITY
from labwave.errors import ConfigError


def keulegan_rate(depth: float, width: float, nu: float = WATER_KINEMATIC_VISCOSITY,
                  g: float = GRAVITY) -> float:
    """Keulegan's coefficient k of eq. 32, so that (A/d)^(-1/4) grows by k per depth travelled [-].

    Parameters
    ----------
    depth : float
        Still-water depth d [m].
    width : float
        Flume width B [m] (``inf`` for bottom friction only).
    nu : float
        Kinematic viscosity ν [m²/s].
    g : float
        Gravitational acceleration [m/s²].
    """
    if not (depth > 0 and width > 0 and nu >= 0):
        raise ConfigError(f"Keulegan damping needs depth > 0, width > 0, nu >= 0; got d = {depth}, "
                          f"B = {width}, nu = {nu}")
    return (1.0 + 2.0 * depth / width) / 12.0 * math.sqrt(nu / (math.sqrt(g) * depth ** 1.5))


def keulegan_amplitude(initial_amplitude, distance, depth: float, width: float,
                       nu: float = WATER_KINEMATIC_VISCOSITY, g: float = GRAVITY):
    """Amplitude after travelling ``distance`` (seed eq. 32).

    Parameters
    ----------
    initial_amplitude : float or array_like
        Amplitude A_i at the start of the stretch [m].
    distance : float or array_like
        Distance travelled x [m] (≥ 0).
    depth, width : float
        Depth d and flume width B [m].
    nu, g : float
        Kinematic viscosity [m²/s] and gravity [m/s²].

    Returns
    -------
    float or numpy.ndarray
        A [m].
    """
    k = keulegan_rate(depth, width, nu, g)
    a_i = np.asarray(initial_amplitude, dtype=float) / depth
    x = np.asarray(distance, dtype=float)
    out = depth * (a_i ** -0.25 + k * x / depth) ** -4.0
    return float(out) if out.ndim == 0 else out


def keulegan_loss_pct(epsilon, distance_over_depth, depth: float, width: float,
                      nu: float = WATER_KINEMATIC_VISCOSITY, g: float = GRAVITY):
    """Amplitude lost over ``distance_over_depth`` depths, in % of the initial amplitude.

    Parameters
    ----------
    epsilon : float or array_like
        Initial A_i/d [-].
    distance_over_depth : float or array_like
        x/d [-].
    depth, width : float
        d and B [m].

    Returns
    -------
    float or numpy.ndarray
        100 (1 − A/A_i) [%].
    """
    eps = np.asarray(epsilon, dtype=float)
    a = keulegan_amplitude(eps * depth, np.asarray(distance_over_depth) * depth, depth, width, nu, g)
    out = 100.0 * (1.0 - np.asarray(a) / (eps * depth))
    return float(out) if np.ndim(out) == 0 else out
