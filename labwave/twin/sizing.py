"""The twin's sizing laws: the coarsest resolution whose *measured* error meets a tolerance.

Each model's measured convergence — the relative error of the amplitude at the
last gauge against the model's own finest run (SGN, potential) or, for SPH, against
the converged potential-flow model (the inviscid answer SPH tends to; its own
finest run, ny = 16, is 8 % from it), as a power law ε_A = C (β Δx)^p in the
grid spacing Δx made dimensionless with the wave's decay β — is stored as data in
``labwave/twin/data/convergence.json`` with the study that measured it (see
``benchmarks/README.md``). A model is sized at the
coarsest resolution whose predicted error is within the tolerance (the potential model: below), but never
coarser than the coarsest resolution the study measured (the law is not known
beyond it), and an SPH run never finer than the finest one measured (nor than
:data:`MAX_SPH_NY`).

The potential model's law is measured per ε (its entry's ``by_epsilon``: at ε = 0.6 the
amplitude converges at a lower order and with a larger constant than at ε = 0.3, which no one
law in βΔx covers): its C and p at a scene's ε are interpolated linearly in ε between the
measured ε (log C and p, so the predicted error's logarithm is linear in ε at a fixed βΔx),
and beyond the measured ε the nearest one's law is kept (and said to be an extrapolation).

The potential model has three knobs, sized together by :func:`potential_settings`: the grid
(points per depth), the Chebyshev levels over the depth and the time step (a Courant number).
Its predicted error is the sum of three measured parts — the grid law above (measured at CFL 0.5,
so it holds that step's error), the level error (the law's ``levels`` entry: the change against
12 levels on the same grid, per ε) and the time-step law (the ``time_step`` entry: the change against
CFL 0.5 on the same grid, C_t (βΔx)^r (CFL^q − 0.5^q)) — and the sizing takes, of the combinations
whose sum is within :data:`POTENTIAL_BUDGET` (0.95) of the tolerance, the one of least cost, points per depth² × the levels' measured
cost per node and step / CFL (nodes ∝ points per depth, steps ∝ points per depth / CFL), with the
CFL at most the law's ``max_cfl`` (a margin below the shortest CFL seen to diverge).

Resolution means grid intervals per depth for a grid model (SGN, potential) and particles
over the depth (ny) for SPH; in both, Δx = d / resolution.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from labwave.errors import ConfigError

CONVERGENCE_FILE = Path(__file__).resolve().parent / "data" / "convergence.json"

DEFAULT_SPH_NY = 16
"""Particles over the depth when no SPH convergence law is stored (the peer run's dp = d/16)."""

MAX_SPH_NY = 64
"""Most particles over the depth the sizing asks for: the seed's Fig. 10 finds ny ≥ 64 gives
acceptable dissipation; beyond it a run of the seed's scene takes days on a workstation.
Below it, the sizing asks for no finer SPH run than the finest its stored law was measured
with (``beta_dx_min_fitted``), and says so when the tolerance would need more."""


DEFAULT_POTENTIAL_CFL = 0.5
"""The potential model's Courant number where no time-step law is stored: the one its grid law was measured at."""


@lru_cache(maxsize=4)
def _read_convergence(path: str) -> dict:
    try:
        return json.loads(Path(path).read_text(encoding="utf-8"))
    except FileNotFoundError:
        return {}
    except json.JSONDecodeError as exc:
        raise ConfigError(f"{path}: not valid JSON: {exc}") from None


def convergence_laws(path=None) -> dict:
    """The stored convergence laws, one entry per model (read on first use, not at import).

    Parameters
    ----------
    path : str or os.PathLike, optional
        A convergence file (default :data:`CONVERGENCE_FILE`).

    Returns
    -------
    dict
        Model name → law (keys ``C``, ``p``, ``beta_d``, ``beta_dx_max``,
        ``beta_dx_min_fitted``, ``metric``, ``measured_by``, ``date``, ...).
    """
    return _read_convergence(str(path or CONVERGENCE_FILE))


def _beta_d(scene, law) -> float:
    """β d of the scene's target wave [-], or the law's own scene's without a scene."""
    return (scene.wave.decay * scene.depth) if scene is not None else float(law["beta_d"])


def grid_law(model: str, scene=None, *, laws=None) -> dict | None:
    """The model's grid law at the scene's ε: ``C``, ``p``, ``beta_dx_max``, ``beta_dx_min_fitted`` [-].

    A law measured per ε (the entry's ``by_epsilon`` list, the potential model's) is interpolated
    linearly in ε between the measured ε — log C, p and the measured βΔx range — and beyond them
    keeps the nearest measured ε's law; without a scene, or without ``by_epsilon``, it is the entry's
    own C and p (its own scene's). The entry's other keys (``metric``, ``measured_by``, ...) come along.

    Parameters
    ----------
    model : str
        A twin model's name.
    scene : Scene, optional
        Gives ε.
    laws : dict, optional
        Convergence laws (default: the package's stored ones).

    Returns
    -------
    dict or None
        The law (None without a stored one); ``epsilon_range`` holds the measured ε where per ε.
    """
    laws = convergence_laws() if laws is None else laws
    law = laws.get(model)
    if law is None:
        return None
    per_eps = law.get("by_epsilon")
    if not per_eps or scene is None:
        return dict(law)
    interp = _in_epsilon(per_eps, scene.wave.epsilon)
    eps = sorted(float(e["epsilon"]) for e in per_eps)
    return {**law, "metric": law.get("by_epsilon_metric", law["metric"]),
            "measured_by": law.get("by_epsilon_measured_by", law["measured_by"]),
            "date": law.get("by_epsilon_date", law["date"]), "C": interp("C", log=True), "p": interp("p"),
            "beta_dx_max": interp("beta_dx_max"), "beta_dx_min_fitted": interp("beta_dx_min_fitted"),
            "epsilon_range": [eps[0], eps[-1]]}


def _in_epsilon(per_eps, epsilon: float):
    """``interp(key, log=False)``: an entry's ``key`` read at ``epsilon`` [-] from per-ε entries (each with an
    ``epsilon``), linearly in ε (in log where ``log``), the nearest measured ε's beyond them."""
    per_eps = sorted(per_eps, key=lambda entry: float(entry["epsilon"]))
    eps = np.array([float(e["epsilon"]) for e in per_eps])
    at = float(np.clip(epsilon, eps[0], eps[-1]))

    def interp(key, log=False):
        values = np.array([float(e[key]) for e in per_eps])
        value = np.interp(at, eps, np.log(values) if log else values)
        return float(np.exp(value) if log else value)

    return interp


def _epsilon_note(law: dict, scene) -> str:
    """``""``, or a clause saying the scene's ε is beyond those a per-ε law was measured at."""
    if "epsilon_range" not in law:
        return ""
    low, high = law["epsilon_range"]
    if low - 1e-9 <= scene.wave.epsilon <= high + 1e-9:
        return ""
    return (f"; ε = {scene.wave.epsilon:g} is outside the {low:g}-{high:g} its law was measured at: "
            f"the predicted error is an extrapolation")


def measured_levels(levels: int, *, laws=None) -> int:
    """The level count whose measured error stands for ``levels`` Chebyshev levels [-].

    ``levels`` itself where measured (or at or above the reference levels); else the next *fewer*
    measured count, whose error is larger (the level error falls with the count at every ε measured),
    so the prediction is conservative. Below the fewest measured count no error is known: refused.

    Parameters
    ----------
    levels : int
        Chebyshev levels over the depth [-].
    laws : dict, optional
        Convergence laws (default: the package's stored ones).

    Returns
    -------
    int
        The measured count read (``levels`` where measured or where no level entry is stored).

    Raises
    ------
    ConfigError
        ``levels`` below the fewest measured count.
    """
    law = (convergence_laws() if laws is None else laws).get("potential", {}).get("levels")
    if law is None or int(levels) >= int(law["reference"]):
        return int(levels)
    measured = sorted(int(n) for n in law["error"])
    fewer = [n for n in measured if n <= int(levels)]
    if not fewer:
        raise ConfigError(f"{CONVERGENCE_FILE.name}: potential.levels: {levels} levels is fewer than the fewest "
                          f"measured ({measured[0]}; measured: {', '.join(map(str, measured))}, reference "
                          f"{law['reference']}): no level error is known for it; give at least {measured[0]} levels")
    return fewer[-1]


def level_error(levels: int, scene=None, *, laws=None) -> float:
    """The potential model's measured level error with ``levels`` Chebyshev levels [-].

    The largest change of a gauge's amplitude against the study's reference levels on the same grid
    (the potential law's ``levels`` entry, ``benchmarks/studies/potential_levels.py``): at a scene's ε
    over the grids run at each measured ε (``by_epsilon``), read in ε as the grid law is (its logarithm
    linear in ε between the measured ε, the nearest beyond them); without a scene, the largest over every
    ε. 0 at the reference levels or without a stored entry. A count not measured takes the error of
    the next fewer measured count (:func:`measured_levels`: conservative); one below the fewest
    measured is refused.

    Parameters
    ----------
    levels : int
        Chebyshev levels over the depth [-].
    scene : Scene, optional
        Gives ε.
    laws : dict, optional
        Convergence laws (default: the package's stored ones).
    """
    laws = convergence_laws() if laws is None else laws
    law = laws.get("potential", {}).get("levels")
    if law is None or int(levels) >= int(law["reference"]):
        return 0.0
    read = measured_levels(levels, laws=laws)
    errors = {int(n): float(e) for n, e in law["error"].items()}
    per_eps = sorted(law.get("by_epsilon", []), key=lambda entry: float(entry["epsilon"]))
    if scene is None or not per_eps:
        return errors[read]
    eps = np.array([float(e["epsilon"]) for e in per_eps])
    values = np.log([float(e["error"][str(read)]) for e in per_eps])
    return float(np.exp(np.interp(float(np.clip(scene.wave.epsilon, eps[0], eps[-1])), eps, values)))


def time_law(scene=None, *, laws=None) -> dict | None:
    """The potential model's time-step law at the scene's ε: ``C``, ``r``, ``q`` [-], ``reference_cfl``, ``max_cfl``.

    Measured per ε (the ``time_step`` entry's ``by_epsilon``) and read in ε as the grid law is (log C,
    r and q linear in ε between the measured ε, the nearest beyond them); without a scene, the measured
    ε with the largest C (the most cautious). None without a stored entry.

    Parameters
    ----------
    scene : Scene, optional
        Gives ε.
    laws : dict, optional
        Convergence laws (default: the package's stored ones).
    """
    law = (convergence_laws() if laws is None else laws).get("potential", {}).get("time_step")
    if law is None:
        return None
    per_eps = law["by_epsilon"]
    if scene is None:
        picked = max(per_eps, key=lambda entry: float(entry["C"]))
        return {**law, **{k: float(picked[k]) for k in ("C", "r", "q")}}
    interp = _in_epsilon(per_eps, scene.wave.epsilon)
    return {**law, "C": interp("C", log=True), "r": interp("r"), "q": interp("q")}


def time_error(cfl: float, resolution: float, scene=None, *, laws=None) -> float:
    """The potential model's predicted time error at Courant number ``cfl`` on the grid ``resolution`` [-].

    The time-step law's change of the amplitude at the last gauge against the grid law's CFL
    (``reference_cfl``, 0.5, whose time error the grid law already holds): C (βΔx)^r (CFL^q − 0.5^q),
    0 at or below 0.5 and without a stored law.

    Parameters
    ----------
    cfl : float
        Courant number against √(g(d + A)) [-].
    resolution : float
        Grid intervals per depth [-].
    scene : Scene, optional
        Gives ε and β d.
    laws : dict, optional
        Convergence laws (default: the package's stored ones).
    """
    law = time_law(scene, laws=laws)
    if law is None or cfl <= float(law["reference_cfl"]):
        return 0.0
    grid = grid_law("potential", scene, laws=laws)
    beta_dx = _beta_d(scene, grid) / float(resolution)
    return float(law["C"]) * beta_dx ** float(law["r"]) * (cfl ** float(law["q"])
                                                            - float(law["reference_cfl"]) ** float(law["q"]))


@dataclass(frozen=True)
class PotentialSettings:
    """The potential model's grid, levels and time step for a tolerance, and their predicted errors.

    Attributes
    ----------
    points_per_depth : float
        Grid intervals per depth along the tank [-].
    levels : int
        Chebyshev levels over the depth [-].
    cfl : float
        Courant number against √(g(d + A)) [-].
    grid_error, level_error, time_error : float
        The three parts of the predicted error [-] (the grid law's at CFL 0.5, the levels', the
        longer step's over CFL 0.5's).
    predicted : float
        Their sum: the predicted relative error of the amplitude at the last gauge [-].
    relative_cost : float
        points per depth² × the levels' cost per node and step / CFL [-] (what was minimised).
    within : bool
        The predicted error is within :data:`POTENTIAL_BUDGET` of the tolerance.
    levels_measured : int or None
        The measured level count whose error was read for ``levels`` (the next fewer measured where
        ``levels`` was not measured, :func:`measured_levels`); None: ``levels`` itself.
    """

    points_per_depth: float
    levels: int
    cfl: float
    grid_error: float
    level_error: float
    time_error: float
    predicted: float
    relative_cost: float
    within: bool
    levels_measured: int | None = None

    def sentence(self, tolerance: float) -> str:
        """What was chosen and why, in one clause."""
        parts = (f"grid {self.grid_error:.1e} + levels {self.level_error:.1e} + time step {self.time_error:.1e} "
                 f"= {self.predicted:.1e}")
        read = ("" if self.levels_measured in (None, self.levels) else
                f" (not measured: its level error read as {self.levels_measured} levels', the next fewer "
                f"measured count, a bound)")
        return (f"{self.levels} levels over the depth{read}, CFL {self.cfl:g}: {parts}"
                + (f", the least cost (points per depth² × levels' cost / CFL) within {POTENTIAL_BUDGET:g} of the "
                   f"tolerance {tolerance:g}" if self.within else f", the tolerance {tolerance:g} not met at this grid"))


def _level_options(scene, laws) -> dict:
    """Level count → (measured level error at the scene's ε, cost per node and step relative to the fewest levels)."""
    law = laws.get("potential", {}).get("levels")
    if law is None:
        return {}
    costs = {int(n): float(c) for n, c in law.get("relative_cost", {}).items()}
    options = {int(n): level_error(int(n), scene, laws=laws) for n in law["error"]}
    options[int(law["reference"])] = 0.0
    # a level count without a measured cost: the band's LU, about (levels − 2)² per node
    return {n: (e, costs.get(n, (n - 2) ** 2 / (min(options) - 2) ** 2)) for n, e in options.items()}


def _longest_cfl(budget: float, resolution: float, scene, laws) -> float:
    """The longest CFL (to 0.01, within the law's ``max_cfl``) whose time error is within ``budget``."""
    law = time_law(scene, laws=laws)
    if law is None:
        return DEFAULT_POTENTIAL_CFL
    c, r, q, ref = (float(law[k]) for k in ("C", "r", "q", "reference_cfl"))
    beta_dx = _beta_d(scene, grid_law("potential", scene, laws=laws)) / float(resolution)
    cfl = (ref ** q + max(budget, 0.0) / (c * beta_dx ** r)) ** (1.0 / q)
    return max(ref, min(float(law["max_cfl"]), math.floor(cfl * 100.0 + 1e-9) / 100.0))


POTENTIAL_BUDGET = 0.95
"""Share of the tolerance the potential model's predicted error may take [-]. The laws' sum was measured
up to 1.6 % under a sized run's error against an independent converged answer (d = 0.25 m at 1e-3,
``benchmarks/studies/potential_sizing_check.py``); the rest of the tolerance is that reserve."""


def potential_settings(tolerance: float, scene=None, *, resolution=None, levels=None, cfl=None,
                       laws=None) -> PotentialSettings:
    """The potential model's grid, levels and CFL of least cost whose predicted error meets ``tolerance``.

    The predicted error is grid + levels + time step (module docstring); each given knob
    (``resolution``, ``levels``, ``cfl``) is kept and the others chosen. The grid runs over quarter
    points per depth from the coarsest the grid law was measured at; each level count measured, and
    the reference levels, is tried; the CFL is the longest whose time error fits what the grid and
    the levels leave (at most ``max_cfl``); the cheapest combination within :data:`POTENTIAL_BUDGET` of
    the tolerance is taken.
    Where none is (a given grid too coarse for the tolerance), the given grid is run with the fewest
    levels whose error is within a tenth of its grid error (else the reference levels) at CFL 0.5.

    Parameters
    ----------
    tolerance : float
        Relative error allowed on the amplitude at the last gauge [-].
    scene : Scene, optional
        Gives ε and β d (default: the grid law's own scene's).
    resolution : float, optional
        Grid intervals per depth, if given [-].
    levels : int, optional
        Chebyshev levels over the depth, if given [-].
    cfl : float, optional
        Courant number against √(g(d + A)), if given [-].
    laws : dict, optional
        Convergence laws (default: the package's stored ones).

    Returns
    -------
    PotentialSettings
    """
    if tolerance <= 0:
        raise ConfigError(f"tolerance = {tolerance} must be positive")
    laws = convergence_laws() if laws is None else laws
    law = grid_law("potential", scene, laws=laws)
    if law is None:
        raise ConfigError(f"no convergence law for model 'potential' in {CONVERGENCE_FILE}; "
                          f"run the convergence study (benchmarks/README.md)")
    c, p, beta_d = float(law["C"]), float(law["p"]), _beta_d(scene, law)
    options = _level_options(scene, laws) or {int(levels or 8): (0.0, 1.0)}
    if levels is not None:
        options = {int(levels): (level_error(int(levels), scene, laws=laws), options.get(int(levels), (0, 1.0))[1])}
    cheapest_level = min(cost for _, cost in options.values())
    max_cfl = float((time_law(scene, laws=laws) or {}).get("max_cfl", DEFAULT_POTENTIAL_CFL))
    budget = POTENTIAL_BUDGET * tolerance

    def settings(ppd, n, step):
        grid = c * (beta_d / ppd) ** p
        vertical, level_cost = options[n]
        if step is None:
            step = _longest_cfl(budget - grid - vertical, ppd, scene, laws)
        timing = time_error(step, ppd, scene, laws=laws)
        total = grid + vertical + timing
        return PotentialSettings(float(ppd), int(n), float(step), grid, vertical, timing, total,
                                 ppd * ppd * level_cost / step, total <= budget * (1 + 1e-12),
                                 measured_levels(n, laws=laws))

    if resolution is not None:
        grids = [float(resolution)]
    else:
        # from the coarsest measured grid, in quarter points per depth, while a finer grid could still be cheaper
        coarsest = math.ceil(beta_d / float(law["beta_dx_max"]) * 4.0 - 1e-9) / 4.0
        grids = [coarsest + 0.25 * k for k in range(400)]
    best = None
    for ppd in grids:
        if best is not None and ppd * ppd * cheapest_level / (cfl or max_cfl) > best.relative_cost:
            break
        for n in options:
            found = settings(ppd, n, cfl)
            if found.within and (best is None or found.relative_cost < best.relative_cost):
                best = found
    if best is not None:
        return best
    ppd = grids[0] if resolution is not None else grids[-1]
    grid = c * (beta_d / ppd) ** p
    fewest = [n for n in sorted(options) if options[n][0] <= 0.1 * grid]
    return settings(ppd, fewest[0] if fewest else max(options), cfl or DEFAULT_POTENTIAL_CFL)


def _knob_note(chosen: PotentialSettings, scene, laws) -> str:
    """``""``, or clauses saying the level or time-step law is read beyond the ε or grids it was measured on.

    The level error is measured at the levels entry's ``epsilon`` on its ``points_per_depth``; the
    time-step law at its ``by_epsilon`` ε, each over its ``beta_dx`` range (read in ε as the law is).
    Beyond them each law keeps its nearest measured value (its ε clipped, its βΔx power law carried on).
    """
    potential = laws.get("potential", {})
    eps = None if scene is None else float(scene.wave.epsilon)
    notes = []
    levels = potential.get("levels")
    if levels is not None and chosen.level_error > 0:
        eps_range = [float(e) for e in levels.get("epsilon", [])]
        grids = [float(g) for g in levels.get("points_per_depth", [])]
        outside = []
        if eps is not None and eps_range and not min(eps_range) - 1e-9 <= eps <= max(eps_range) + 1e-9:
            outside.append(f"ε = {eps:g} (measured {min(eps_range):g}-{max(eps_range):g})")
        if grids and not min(grids) - 1e-9 <= chosen.points_per_depth <= max(grids) + 1e-9:
            outside.append(f"{chosen.points_per_depth:g} points per depth (measured {min(grids):g}-{max(grids):g})")
        if outside:
            notes.append(f"; the level error is read at {' and '.join(outside)}: an extrapolation")
    timing = potential.get("time_step")
    if timing is not None and chosen.time_error > 0:
        per_eps = sorted(timing["by_epsilon"], key=lambda entry: float(entry["epsilon"]))
        measured = np.array([float(e["epsilon"]) for e in per_eps])
        at = None if eps is None else float(np.clip(eps, measured[0], measured[-1]))
        outside = []
        if eps is not None and not measured[0] - 1e-9 <= eps <= measured[-1] + 1e-9:
            outside.append(f"ε = {eps:g} (measured {measured[0]:g}-{measured[-1]:g})")
        if at is not None and all("beta_dx" in e for e in per_eps):
            low = float(np.interp(at, measured, [float(e["beta_dx"][0]) for e in per_eps]))
            high = float(np.interp(at, measured, [float(e["beta_dx"][1]) for e in per_eps]))
            beta_dx = scene.wave.decay * scene.depth / chosen.points_per_depth
            if not low * (1 - 1e-3) <= beta_dx <= high * (1 + 1e-3):
                outside.append(f"βΔx = {beta_dx:.3g} (measured {low:.3g}-{high:.3g})")
        if outside:
            notes.append(f"; the time-step law is read at {' and '.join(outside)}: an extrapolation")
    return "".join(notes)


def predicted_error(model: str, resolution: float, scene=None, *, laws=None, levels=None,
                    cfl=None) -> float | None:
    """The stored law's relative amplitude error at ``resolution`` [-], or None without a law.

    Parameters
    ----------
    model : str
        A twin model's name.
    resolution : float
        Grid intervals per depth (SGN, potential) or particles over the depth (SPH) [-].
    scene : Scene, optional
        Gives β d (default: the law's own scene's); over a bed (SGN, potential), the law is read at
        the shallowest still depth on the wave's path (:func:`bed_predicted_error`).
    laws : dict, optional
        Convergence laws (default: the package's stored ones).
    levels, cfl : optional
        The potential model's levels and Courant number where given (else sized with the grid).
    """
    if _sized_over_bed(model, scene):
        return bed_predicted_error(model, resolution, scene, laws=laws)
    laws = convergence_laws() if laws is None else laws
    law = grid_law(model, scene, laws=laws)
    if law is None:
        return None
    if model == "potential" and scene is not None:
        return potential_settings(scene.tolerance, scene, resolution=resolution, levels=levels, cfl=cfl,
                                  laws=laws).predicted
    return float(law["C"]) * (_beta_d(scene, law) / float(resolution)) ** float(law["p"])


def extrapolation_note(model: str, resolution: float, scene=None, *, laws=None, levels=None, cfl=None) -> str:
    """What the sizing adds for a resolution outside the βΔx its model's law was measured over
    (the potential model's: and its level and time-step laws read beyond their measured ε or grids).

    Parameters are those of :func:`predicted_error`.

    Returns
    -------
    str
        ``""`` inside the measured range or without a law; else a clause (starting ``"; "``)
        saying that the predicted error is an extrapolation.
    """
    if _sized_over_bed(model, scene):
        local = local_scene(scene)
        return extrapolation_note(model, float(resolution) * local.depth / scene.depth, local, laws=laws,
                                  levels=levels, cfl=cfl)
    laws = convergence_laws() if laws is None else laws
    law = grid_law(model, scene, laws=laws)
    if law is None or "beta_dx_max" not in law:
        return ""
    note = _epsilon_note(law, scene)
    if model == "potential" and scene is not None:
        note += _knob_note(potential_settings(scene.tolerance, scene, resolution=resolution, levels=levels,
                                              cfl=cfl, laws=laws), scene, laws)
    beta_dx = _beta_d(scene, law) / float(resolution)
    finest, coarsest = float(law.get("beta_dx_min_fitted", 0.0)), float(law["beta_dx_max"])
    if finest * (1 - 1e-9) <= beta_dx <= coarsest * (1 + 1e-9):
        return note
    return note + (f"; βΔx = {beta_dx:.3g} is outside the {finest:.3g}-{coarsest:.3g} its law was "
                   f"measured over: the predicted error is an extrapolation")


def model_error(model: str, scene, *, resolution=None, laws=None) -> float | None:
    """The model's measured error against the reference model on ``scene`` [-], or None unmeasured.

    The model's entry of the convergence file holds it as ``model_error``, in one of two forms:

    * per ε (SGN): the largest relative error of the amplitude at the last gauge over the
      drives measured at each ε, against the converged potential-flow model, whatever the
      grid; between the measured ε it is interpolated linearly from 0 at ε = 0, beyond the
      largest it keeps the last value;
    * per resolution (SPH, whose entry lists ``resolution``): the model's own law
      C (βΔx)^p is its error against the converged potential-flow model (SPH is sized
      by it), so the model error is that law's prediction at ``resolution`` — by default
      ``scene.resolution`` where given, else the resolution the sizing picks for
      ``scene.tolerance`` (:func:`sized_resolution`, capped at the finest run measured).

    Parameters
    ----------
    model : str
        A twin model's name.
    scene : Scene
        Gives ε (and β d, the tolerance and a given resolution).
    resolution : float, optional
        The resolution of the run, for a per-resolution law [-].
    laws : dict, optional
        Convergence laws (default: the package's stored ones).
    """
    laws = convergence_laws() if laws is None else laws
    law = laws.get(model, {}).get("model_error")
    if law is None:
        return None
    if "resolution" in law:
        if resolution is None:
            resolution = model_error_resolution(model, scene, laws=laws)
        return predicted_error(model, resolution, scene, laws=laws)
    eps = [0.0, *map(float, law["epsilon"])]
    err = [0.0, *map(float, law["amplitude"])]
    return float(np.interp(scene.wave.epsilon, eps, err))


def model_error_resolution(model: str, scene, *, laws=None) -> float | None:
    """The resolution at which :func:`model_error` reads a per-resolution law by default [-].

    ``scene.resolution`` where given, else the one the sizing picks for ``scene.tolerance``;
    None for a model whose model error does not depend on its resolution (or is unmeasured).

    Parameters
    ----------
    model : str
        A twin model's name.
    scene : Scene
        Gives the resolution or the tolerance (and β d).
    laws : dict, optional
        Convergence laws (default: the package's stored ones).

    Returns
    -------
    float or None
        Resolution in the model's unit (SPH: particles over the depth) [-].
    """
    laws = convergence_laws() if laws is None else laws
    if "resolution" not in laws.get(model, {}).get("model_error", {}):
        return None
    if getattr(scene, "resolution", None) is not None:
        return float(scene.resolution)
    return sized_resolution(model, scene.tolerance, scene, laws=laws)[0]


def size_for_tolerance(model: str, tolerance: float, scene=None, *, laws=None) -> float:
    """The coarsest resolution whose measured error law meets ``tolerance`` (the potential model's: that of
    the least-cost grid, levels and time step within it, :func:`potential_settings`).

    Parameters
    ----------
    model : str
        A twin model's name (``sgn``, ``potential``, ``sph``).
    tolerance : float
        Relative error allowed on the amplitude at the last gauge [-].
    scene : Scene, optional
        Gives the wave's decay β and depth d (the law is in β Δx); without it
        the law's own scene (the seed's, β d = 0.832) is assumed.
    laws : dict, optional
        Convergence laws (default: the package's stored ones).

    Returns
    -------
    float
        Grid intervals per depth (SGN, potential) or particles over the depth (SPH) [-].
    """
    return sized_resolution(model, tolerance, scene, laws=laws)[0]


def sized_resolution(model: str, tolerance: float, scene=None, *, laws=None, levels=None, cfl=None):
    """The resolution for ``tolerance``, how it was found, and the error the law predicts there.

    Parameters are those of :func:`size_for_tolerance`; ``levels`` and ``cfl``: the potential
    model's, where given (kept by :func:`potential_settings`; other models ignore them). A scene over
    a bed is sized, for SGN and the potential model, by :func:`sized_resolution_bed` (which does not
    take them); a flat one (and SPH's) as below.

    Returns
    -------
    (float, str, float or None)
        Resolution [-], a sentence saying which law sized it and how, the
        predicted relative amplitude error [-] (None without a stored law).
    """
    if tolerance <= 0:
        raise ConfigError(f"tolerance = {tolerance} must be positive")
    if _sized_over_bed(model, scene):
        return sized_resolution_bed(model, tolerance, scene, laws=laws)
    laws = convergence_laws() if laws is None else laws
    law = grid_law(model, scene, laws=laws)
    if law is None:
        if model == "sph":
            return float(DEFAULT_SPH_NY), (f"no measured SPH convergence law is stored in {CONVERGENCE_FILE.name}; "
                                           f"ny = {DEFAULT_SPH_NY} (the peer DualSPHysics run's dp = d/16)"), None
        raise ConfigError(f"no convergence law for model {model!r} in {CONVERGENCE_FILE}; "
                          f"run the convergence study (benchmarks/README.md)")
    c, p = float(law["C"]), float(law["p"])
    beta_d = _beta_d(scene, law)
    head = (f"{law['metric']} ≈ {c:.3g} (βΔx)^{p:.2f}"
            + (f" at ε = {scene.wave.epsilon:g} (read in ε from the laws measured at ε = "
               + ", ".join(f"{float(e['epsilon']):g}" for e in law["by_epsilon"]) + ")"
               if "epsilon_range" in law else "")
            + f", measured by {law['measured_by']} ({law['date']}); ")
    if model == "potential":
        # the grid, the levels over the depth and the time step sized together (potential_settings)
        chosen = potential_settings(tolerance, scene, levels=levels, cfl=cfl, laws=laws)
        finest = law.get("beta_dx_min_fitted")
        beyond = finest is not None and beta_d / chosen.points_per_depth < float(finest) * (1.0 - 1e-9)
        sources = ", ".join(law[k]["measured_by"] for k in ("levels", "time_step") if k in law)
        text = (head + f"{chosen.points_per_depth:g} points per depth, " + chosen.sentence(tolerance)
                + (f" (levels and time step: {sources})" if sources else "")
                + (f" (extrapolated: the finest run measured had {beta_d / float(finest):.3g})" if beyond else "")
                + _epsilon_note(law, scene) + _knob_note(chosen, scene, laws))
        return chosen.points_per_depth, text, chosen.predicted
    # ε = C (β Δx)^p  ->  β Δx = (tol / C)^(1/p);  resolution = d/Δx = β d / (β Δx)
    beta_dx = min((tolerance / c) ** (1.0 / p), float(law["beta_dx_max"]))
    resolution = beta_d / beta_dx
    finest = law.get("beta_dx_min_fitted")
    capped = False
    if model == "sph":
        resolution = float(math.ceil(resolution))
        wanted = resolution
        # an SPH run finer than the finest one measured is both outside the law and, on a
        # small machine, hours long: size to the finest measured and say what was asked
        limit = MAX_SPH_NY if finest is None else min(MAX_SPH_NY, math.ceil(beta_d / float(finest) - 1e-9))
        if resolution > limit:
            resolution, capped = float(limit), True
    else:
        # (less a round-off: βd over a βΔx measured at a quarter step must give that step back)
        resolution = float(math.ceil(resolution * 4.0 - 1e-9) / 4.0)
    predicted = c * (beta_d / resolution) ** p
    if capped and resolution == MAX_SPH_NY:
        text = head + (f"tolerance {tolerance:g} not reachable up to ny = {MAX_SPH_NY} (seed Fig. 10): "
                       f"capped there")
    elif capped:
        text = head + (f"tolerance {tolerance:g} would need ny = {wanted:g}, finer than the finest run "
                       f"measured: ny = {resolution:g} used "
                       + (f"(give --ny {wanted:g} to run the finer one)" if wanted <= MAX_SPH_NY
                          else f"(and beyond ny = {MAX_SPH_NY}, seed Fig. 10)"))
    else:
        beyond = finest is not None and beta_d / resolution < float(finest) * (1.0 - 1e-9)
        text = head + (f"coarsest resolution within tolerance {tolerance:g}"
                       + (" (clamped to the coarsest resolution measured)"
                          if beta_dx == float(law["beta_dx_max"]) else "")
                       + (f" (extrapolated: the finest run measured had {beta_d / float(finest):.3g})"
                          if beyond else "")) + _epsilon_note(law, scene)
    return resolution, text, predicted


# ---- over a bed ---------------------------------------------------------------------------------
def path_depth(scene) -> tuple[float, float]:
    """The shallowest still depth on the wave's path, paddle (x = 0) to the last gauge, and its x [m].

    The bed is linear between its points (:meth:`labwave.flume.Flume.bed_height`), so the shallowest
    depth is at one of them or at an end of the path; the first such x is returned.

    Parameters
    ----------
    scene : Scene

    Returns
    -------
    (float, float)
        Still depth h_min = d − b [m] and its x from mid-stroke [m] (d and 0 on a flat bed).
    """
    last = float(np.max(scene.gauge_x))
    xs = np.array(sorted({0.0, last, *(float(x) for x, _ in scene.flume.bed if 0.0 <= float(x) <= last)}))
    depths = scene.depth - scene.flume.bed_height(xs)
    k = int(np.argmin(depths))
    return float(depths[k]), float(xs[k])


def local_scene(scene):
    """The scene's wave as the flat-bed laws see it at the shallowest still depth on its path.

    The target amplitude A = ε d over h_min (:func:`path_depth`): the same theory's wave of
    ε = A / h_min on h_min, with the scene's tolerance; what :func:`bed_predicted_error` and
    :func:`sized_resolution_bed` read the flat-bed laws at.

    Returns
    -------
    types.SimpleNamespace
        ``wave`` (SolitaryWave), ``depth`` [m], ``tolerance`` [-], ``resolution`` (None).
    """
    from types import SimpleNamespace

    h_min, _ = path_depth(scene)
    wave = type(scene.wave).from_epsilon(h_min, scene.wave.amplitude / h_min)
    return SimpleNamespace(wave=wave, depth=h_min, tolerance=scene.tolerance, resolution=None)


def bed_predicted_error(model: str, resolution: float, scene, *, laws=None) -> float | None:
    """The flat-bed law's relative amplitude error at the shallowest still depth on the wave's path [-].

    The grid's spacing Δx = d / ``resolution`` (d the paddle's depth) is h_min / Δx intervals per local
    depth; the law is read there with the local ε = A / h_min (:func:`local_scene`). On a flat bed it
    is :func:`predicted_error`'s.

    Parameters
    ----------
    model : str
        ``sgn`` or ``potential``.
    resolution : float
        Grid intervals per depth at the paddle [-].
    scene : Scene
    laws : dict, optional
        Convergence laws (default: the package's stored ones).
    """
    local = local_scene(scene)
    return predicted_error(model, float(resolution) * local.depth / scene.depth, local, laws=laws)


BED_SIZED_MODELS = ("sgn", "potential")
"""Models whose sizing over a bed reads the flat law at the shallowest still depth on the wave's path
(:func:`sized_resolution_bed`): those ``benchmarks/studies/bed_sizing.py`` measured over a bed."""

BED_SIZING_STUDY = "benchmarks/studies/bed_sizing.py"


def _sized_over_bed(model: str, scene) -> bool:
    """Whether ``model`` on ``scene`` is sized by the bed's rule: a scene whose flume's bed is not flat."""
    flume = getattr(scene, "flume", None)
    return model in BED_SIZED_MODELS and flume is not None and not flume.flat_bed


def sized_resolution_bed(model: str, tolerance: float, scene, *, laws=None):
    """:func:`sized_resolution` over a bed: the flat law read at the shallowest still depth on the path.

    The resolution the flat law asks for at h_min with the local ε = A / h_min (:func:`local_scene`),
    in intervals per local depth, times d / h_min: grid intervals per depth at the paddle, rounded up
    to a quarter. ``benchmarks/studies/bed_sizing.py`` measured it: on a 1:20 slope to a shelf at
    0.625 d (at ε = 0.1 and 0.3) and a 1:10 slope to one at 0.5 d (ε = 0.2) it bounds the grid error at
    the last gauge of SGN and the potential model at every resolution run (1.5 … 4 per depth against 8),
    by 2.9 to 100 times; the flat law at the paddle's depth fell below the measured error at every
    resolution on the steeper shelf and at ε = 0.3, to 0.057 of it (docs/validation/bed_sizing.md). Not
    measured beyond those slopes, shelves and local ε (≤ 0.48), nor on a beach that runs dry.

    Parameters
    ----------
    model : str
        ``sgn`` or ``potential``.
    tolerance : float
        Relative error allowed on the amplitude at the last gauge [-].
    scene : Scene
        Over a bed.
    laws : dict, optional
        Convergence laws (default: the package's stored ones).

    Returns
    -------
    (float, str, float or None)
        As :func:`sized_resolution`: grid intervals per depth at the paddle [-], how it was found, the
        predicted relative amplitude error [-].
    """
    local = local_scene(scene)
    h_min, x_min = path_depth(scene)
    per_local, text, _ = sized_resolution(model, tolerance, local, laws=laws)
    resolution = float(math.ceil(per_local * scene.depth / h_min * 4.0 - 1e-9) / 4.0)
    predicted = bed_predicted_error(model, resolution, scene, laws=laws)
    head = (f"over the bed, the flat law read at the shallowest still depth on the wave's path, h = {h_min:.4g} m "
            f"at x = {x_min:g} m, with its ε = {local.wave.epsilon:.3g}: {per_local:g} per local depth, "
            f"{resolution:g} per depth at the paddle; ")
    return resolution, head + text, predicted


def bed_note(model: str, scene) -> str:
    """What a twin's sizing text adds for a bed: ``""`` on a flat bed; for a model sized over a bed by
    :func:`sized_resolution_bed`, that the rule was measured (and by which study); else that the law is
    a flat bed's, its error over a bed not yet measured.

    Parameters
    ----------
    model : str
    scene : Scene
    """
    if scene.flume.flat_bed:
        return ""
    if model in BED_SIZED_MODELS:
        return (f"; over the bed the predicted error is the flat law's at the shallowest still depth on the "
                f"wave's path, a rule measured to bound the grid error over two shelves, where the law at the "
                f"paddle's depth did not ({BED_SIZING_STUDY}, docs/validation/bed_sizing.md)")
    return "; the law is measured on a flat bed: the bed's effect on the error is not yet measured"
