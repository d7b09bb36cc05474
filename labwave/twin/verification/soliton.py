"""Rayleigh's solitary wave in a still SGN tank: the SGN model against an exact solution of its equations.

Used by tests/twin/test_sgn.py and ``python -m benchmarks.studies.sgn_refinement``.
"""

from __future__ import annotations

import math
import time as _time
from dataclasses import dataclass

import numpy as np

from labwave.constants import GRAVITY
from labwave.analysis.pulse import crest
from labwave.twin.fd import FixedWall
from labwave.twin.sgn import DEFAULT_CFL, SGNFlume


@dataclass(frozen=True)
class SolitonResult:
    """How well the SGN model keeps Rayleigh's solitary wave.

    Attributes
    ----------
    cells_per_depth : float
    epsilon : float
    distance : float
        Distance travelled [m].
    amplitude_error : float
        Relative crest-height error at the end (A_num − A)/A [-].
    celerity_error : float
        Relative error of the mean crest speed (c_num − c)/c [-].
    profile_error : float
        max|η_num − η_exact| / A at the end [-].
    volume_error : float
        Relative change of the water volume [-].
    wall_s : float
        Wall time [s].
    steps : int
    """

    cells_per_depth: float
    epsilon: float
    distance: float
    amplitude_error: float
    celerity_error: float
    profile_error: float
    volume_error: float
    wall_s: float
    steps: int


def rayleigh_soliton_test(epsilon: float = 0.3, depth: float = 0.3, cells_per_depth: float = 8.0, *,
                          distance_depths: float = 80.0, margin_depths: float = 20.0,
                          cfl: float = DEFAULT_CFL, g: float = GRAVITY) -> SolitonResult:
    """Start Rayleigh's solitary wave in a still tank and let it travel ``distance_depths`` d.

    Parameters
    ----------
    epsilon : float
        A/d [-].
    depth : float
        d [m].
    cells_per_depth : float
        Grid intervals per depth [-].
    distance_depths : float
        Distance to travel, in depths [-].
    margin_depths : float
        Still water between the walls and the pulse's crest at start and end, in depths [-].
    cfl : float
        Courant number [-].

    Returns
    -------
    SolitonResult
    """
    from labwave.theory.rayleigh import Rayleigh

    wave = Rayleigh.from_epsilon(depth, epsilon, g=g)
    c = wave.celerity
    x0 = margin_depths * depth
    length = (2.0 * margin_depths + distance_depths) * depth
    cells = int(round(length / depth * cells_per_depth))
    flume = SGNFlume(length, depth, cells, FixedWall(0.0), g=g)
    x = flume.nodes()
    eta0 = wave.eta(-(x - x0))
    flume.set_state(eta0, c * eta0 / (depth + eta0))
    volume0 = flume.volume()
    t_end = distance_depths * depth / c
    dx = length / cells
    speed = c + c * epsilon / (1.0 + epsilon)
    steps = int(math.ceil(t_end / (cfl * dx / speed)))
    dt = t_end / steps
    start = _time.perf_counter()
    flume.run(t_end, dt, every=steps)
    wall = _time.perf_counter() - start
    xc, ac = crest(x, flume.eta)
    exact = wave.eta(c * t_end - (x - x0))
    return SolitonResult(
        cells_per_depth=float(cells_per_depth), epsilon=float(epsilon), distance=distance_depths * depth,
        amplitude_error=ac / wave.amplitude - 1.0,
        celerity_error=(xc - x0) / t_end / c - 1.0,
        profile_error=float(np.max(np.abs(flume.eta - exact)) / wave.amplitude),
        volume_error=flume.volume() / volume0 - 1.0, wall_s=wall, steps=flume.steps)
