"""The exact solitary wave in a still potential-flow tank: the potential model against the Euler equations' wave.

Used by tests/twin/test_potential.py, tests/twin/test_potential_validation.py and
``python -m benchmarks.studies.potential_validation`` (part ``steady``).
"""

from __future__ import annotations

import math
import time as _time
from dataclasses import dataclass

import numpy as np

from labwave.constants import GRAVITY
from labwave.analysis.pulse import crest
from labwave.twin.fd import FixedWall
from labwave.twin.potential import DEFAULT_CFL, DEFAULT_LEVELS, PotentialFlume


@dataclass(frozen=True)
class PropagationResult:
    """How well the potential model keeps the exact solitary wave travelling in a still tank.

    Attributes
    ----------
    epsilon : float
        A/d [-].
    points_per_depth : float
    levels : int
    distance : float
        Distance travelled [m].
    amplitude_change : float
        (A_end − A_start)/A_start of the crest height [-].
    celerity_error : float
        (c_num − c)/c of the mean crest speed against the exact celerity [-].
    volume_error : float
        Relative change of ∫η dx [-].
    energy_error : float
        Relative change of the energy in the tank [-].
    wall_s : float
        Wall time [s].
    steps : int
    """

    epsilon: float
    points_per_depth: float
    levels: int
    distance: float
    amplitude_change: float
    celerity_error: float
    volume_error: float
    energy_error: float
    wall_s: float
    steps: int


def propagation_test(epsilon: float = 0.3, depth: float = 0.3, points_per_depth: float = 4.0, *,
                     levels: int = DEFAULT_LEVELS, cfl: float = DEFAULT_CFL, distance_depths: float = 80.0,
                     margin_depths: float = 20.0, g: float = GRAVITY) -> PropagationResult:
    """Place the exact solitary wave of crest height ``epsilon`` · ``depth`` [-, m] in a still tank
    and let it travel ``distance_depths`` depths, with ``margin_depths`` of still water between
    each wall and the crest at the start and at the end; ``points_per_depth``, ``levels`` and
    ``cfl`` set the grid and the time step as for :func:`labwave.twin.potential.run_potential`.

    Returns
    -------
    PropagationResult
    """
    from labwave.theory import get_theory

    wave = get_theory("exact").from_epsilon(depth, epsilon, g=g)
    length = (2.0 * margin_depths + distance_depths) * depth
    nodes = int(round(length / depth * points_per_depth)) + 1
    flume = PotentialFlume(length, depth, nodes, levels, FixedWall(0.0), g=g)
    x0 = margin_depths * depth
    flume.place_wave(wave, x0)
    x = flume.x_of(np.arange(nodes))
    xc0, a0 = crest(x, flume.eta)
    volume0, energy0 = flume.volume(), flume.energy()
    t_end = distance_depths * depth / wave.celerity
    dx = length / (nodes - 1)
    steps = int(math.ceil(t_end / (cfl * dx / math.sqrt(g * (depth + wave.amplitude)))))
    start = _time.perf_counter()
    for _ in range(steps):
        flume.step(t_end / steps)
    wall = _time.perf_counter() - start
    xc1, a1 = crest(x, flume.eta)
    return PropagationResult(
        epsilon=float(epsilon), points_per_depth=float(points_per_depth), levels=int(levels),
        distance=distance_depths * depth, amplitude_change=a1 / a0 - 1.0,
        celerity_error=(xc1 - xc0) / t_end / wave.celerity - 1.0,
        volume_error=float(flume.volume() / volume0 - 1.0), energy_error=float(flume.energy() / energy0 - 1.0),
        wall_s=wall, steps=flume.steps)
