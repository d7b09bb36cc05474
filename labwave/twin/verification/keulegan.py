"""Keulegan's law as a result of the fast models: a solitary wave placed in a still tank with boundary layers.

:func:`placed_wave_damping` runs SGN (Rayleigh's wave, exact for SGN) or the
potential model (the exact wave) with the boundary layers of
:mod:`labwave.twin.losses`, their memory holding the wave's steady past
(:func:`labwave.twin.losses.steady_history`), and sets the crest's loss beside
Keulegan's eq. 32 (:mod:`labwave.theory.damping`). Used by the tests and by
``python -m benchmarks.studies.losses_validation`` and ``keulegan_kdv``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from labwave.constants import GRAVITY
from labwave.errors import ConfigError
from labwave.twin.losses import BoundaryLayer, steady_history


@dataclass(frozen=True)
class DampingResult:
    """A placed solitary wave's crest over a stretch of a tank with boundary layers.

    Attributes
    ----------
    model : str
        ``sgn`` (Rayleigh's wave) or ``potential`` (the exact wave).
    epsilon : float
        A/d placed [-].
    depth, width, nu : float
        d [m], B [m] (``inf``: the bed alone), ν [m²/s].
    resolution : float
        Cells (SGN) or points (potential) per depth [-].
    start_amplitude : float
        Crest height when the crest has travelled ``settle_depths`` [m] (the stretch's start).
    end_amplitude : float
        Crest height after a further ``distance_depths`` [m].
    loss : float
        1 − end/start over the stretch [-].
    keulegan_loss : float
        Keulegan's eq. 32 from ``start_amplitude`` over the stretch [-].
    distance : float
        The stretch travelled by the crest [m].
    wall_s : float
        Wall time [s].
    path : tuple of (float, float)
        With ``stations``: (distance from the stretch's start [m], crest height [m]) along the stretch.
    """

    model: str
    epsilon: float
    depth: float
    width: float
    nu: float
    resolution: float
    start_amplitude: float
    end_amplitude: float
    loss: float
    keulegan_loss: float
    distance: float
    wall_s: float
    path: tuple = ()

    @property
    def ratio(self) -> float:
        """The model's loss over Keulegan's [-]."""
        return self.loss / self.keulegan_loss


def placed_wave_damping(model: str = "sgn", epsilon: float = 0.3, depth: float = 0.3, width: float = 1.0, *,
                        nu: float = 1.0e-6, resolution: float | None = None, distance_depths: float = 80.0,
                        settle_depths: float = 0.0, margin_depths: float = 15.0, stations: int = 0,
                        g: float = GRAVITY) -> DampingResult:
    """Let a solitary wave travel through a still tank with boundary layers; its loss beside Keulegan's law.

    The wave is placed ``margin_depths`` from the left wall (SGN: Rayleigh's wave, an exact solution
    of the SGN equations; potential: the exact wave), the layers start from rest (their memory
    holding the history of the wave's steady travel (:func:`steady_history`)), and the crest is
    measured (quartic fit on the nodes) when it has travelled ``settle_depths`` and again
    ``distance_depths`` farther on. Keulegan's eq. 32 (:func:`labwave.theory.damping.keulegan_amplitude`)
    is evaluated from the first crest over the crest's measured path.

    Parameters
    ----------
    model : {'sgn', 'potential'}
    epsilon : float
        A/d of the placed wave [-].
    depth : float
        d [m].
    width : float
        Flume width B [m] (``math.inf``: the bed alone).
    nu : float
        Kinematic viscosity [m²/s].
    resolution : float, optional
        Cells (SGN, default 8) or points (potential, default 4) per depth [-].
    distance_depths, settle_depths, margin_depths : float
        The stretch, the settling run before it, and the still water beyond the crest at both
        ends, in depths [-].
    stations : int
        Also record the crest at this many equally spaced times along the stretch (``path``).

    Returns
    -------
    DampingResult
    """
    import time as _time

    from labwave.theory import get_theory
    from labwave.theory.damping import keulegan_amplitude
    from labwave.analysis.pulse import crest
    from labwave.twin.fd import FixedWall

    length = (2.0 * margin_depths + settle_depths + distance_depths) * depth
    x0 = margin_depths * depth
    if model == "sgn":
        from labwave.twin.sgn import DEFAULT_CFL, SGNFlume

        resolution = 8.0 if resolution is None else float(resolution)
        wave = get_theory("rayleigh").from_epsilon(depth, epsilon, g=g)
        cells = int(round(length / depth * resolution))
        flume = SGNFlume(length, depth, cells, FixedWall(0.0), g=g)
        x = flume.nodes()
        eta0 = wave.eta(-(x - x0))
        flume.set_state(eta0, wave.celerity * eta0 / (depth + eta0))
        speed = wave.celerity * (1.0 + epsilon / (1.0 + epsilon))
        dt_max = DEFAULT_CFL * (length / cells) / speed

        def advance(t_to, dt):
            flume.run(t_to, dt, every=max(1, int(round((t_to - flume.t) / dt))))

        def init_history(xc, c, rates):
            flume.z = steady_history(x, flume.velocity(), xc, c, rates)

        def eta_now():
            return flume.eta
    elif model == "potential":
        from labwave.twin.potential import DEFAULT_CFL, DEFAULT_LEVELS, PotentialFlume

        resolution = 4.0 if resolution is None else float(resolution)
        wave = get_theory("exact").from_epsilon(depth, epsilon, g=g)
        nodes = int(round(length / depth * resolution)) + 1
        flume = PotentialFlume(length, depth, nodes, DEFAULT_LEVELS, FixedWall(0.0), g=g)
        flume.place_wave(wave, x0)
        x = flume.x_of(np.arange(nodes))
        dt_max = DEFAULT_CFL * (length / (nodes - 1)) / math.sqrt(g * (depth + wave.amplitude))

        def advance(t_to, dt):
            for _ in range(int(round((t_to - flume.t) / dt))):
                flume.step(dt)

        def eta_now():
            return flume.eta

        def init_history(xc, c, rates):
            fields = flume.current_rates()[3]
            flume.set_memory(steady_history(x, fields["u_bed"], xc, c, rates),
                             steady_history(x, fields["u_mean"], xc, c, rates))
    else:
        raise ConfigError(f"placed_wave_damping: model {model!r} is not 'sgn' or 'potential'")
    c = wave.celerity
    t1 = settle_depths * depth / c
    t2 = t1 + distance_depths * depth / c
    steps = int(math.ceil(t2 / dt_max))
    dt = t2 / steps
    n1 = int(round(t1 / dt))
    layer = BoundaryLayer.for_step(nu, width, dt)
    flume.set_losses(layer)
    xc0, _ = crest(x, eta_now())
    init_history(xc0, c, layer.rates)                # the layers carry the wave's own past
    start = _time.perf_counter()
    advance(n1 * dt, dt)
    xa, a1 = crest(x, eta_now())
    path = []
    for j in range(1, stations + 1):
        advance((n1 + int(round(j * (steps - n1) / (stations + 1)))) * dt, dt)
        xj, aj = crest(x, eta_now())
        path.append((xj - xa, aj))
    advance(steps * dt, dt)
    xb, a2 = crest(x, eta_now())
    path.append((xb - xa, a2))
    wall = _time.perf_counter() - start
    expected = keulegan_amplitude(a1, xb - xa, depth, width, nu, g)
    return DampingResult(model=model, epsilon=float(epsilon), depth=float(depth), width=float(width), nu=float(nu),
                         resolution=float(resolution), start_amplitude=a1, end_amplitude=a2, loss=1.0 - a2 / a1,
                         keulegan_loss=1.0 - expected / a1, distance=float(xb - xa), wall_s=wall,
                         path=tuple(path) if stations else ())
