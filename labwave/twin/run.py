"""The twin's dispatcher: choose the cheapest model a scene allows, size it, run it.

Models. ``sgn`` (:mod:`labwave.twin.sgn`) is a 1-D Serre–Green–Naghdi flume:
seconds per scene, exact for Rayleigh's solitary wave, but it has one
dimension — no gap under the paddle, no overturning crest, no flow field under
the surface. ``sph`` (:mod:`labwave.twin.sph`) is the 2-D weakly compressible
SPH flume of the seed paper: minutes to hours, but it has all three.

The choice (:func:`choose_model`):

* a gap under the paddle (``scene.gap > 0``) leaks water under the piston, a
  2-D flow → SPH;
* the flow field asked for (``flow_field=True``) → SPH;
* breaking expected → SPH. A solitary wave breaks once it would exceed the
  highest solitary wave, ε ≈ 0.833 (Longuet-Higgins & Fenton 1974,
  :data:`labwave.constants.HIGHEST_WAVE_EPSILON`). A piston drive overshoots its
  target: the seed's SPH runs of Rayleigh/GM at ε = 0.6 reached 15.3 % above the
  target at 80 d (seed §6.1). So breaking is expected from
  ε ≥ 0.833 / 1.153 = :data:`BREAKING_EPSILON` ≈ 0.72;
* otherwise → SGN.

Sizing (:func:`size_for_tolerance`). Each model's measured convergence —
the relative error of the amplitude at the last gauge against the converged
answer, as a power law ε_A = C (β Δx)^p in the grid spacing Δx made
dimensionless with the wave's decay β — is stored as data in
``labwave/twin/data/convergence.json`` with the study that measured it
(``benchmarks/sgn_refinement.py``, ``benchmarks/speed_accuracy.py``). The twin
takes the coarsest resolution whose predicted error is within the tolerance,
but never coarser than the coarsest resolution the study measured (the law is
not known beyond it).
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass
from functools import lru_cache
from pathlib import Path

from labwave.constants import HIGHEST_WAVE_EPSILON
from labwave.errors import ConfigError

MODELS = ("sgn", "sph")

PISTON_OVERSHOOT = 0.153
"""Largest amplitude overshoot of a piston-generated solitary wave in the seed (Rayleigh/GM, ε = 0.6, SPH, §6.1) [-]."""

BREAKING_EPSILON = HIGHEST_WAVE_EPSILON / (1.0 + PISTON_OVERSHOOT)
"""Target ε from which breaking is expected: the overshoot would pass the highest solitary wave [-]."""

CONVERGENCE_FILE = Path(__file__).resolve().parent / "data" / "convergence.json"

DEFAULT_SPH_NY = 16
"""Particles over the depth when no SPH convergence law is stored (the peer run's dp = d/16)."""

MAX_SPH_NY = 64
"""Most particles over the depth the sizing asks for: the seed's Fig. 10 finds ny ≥ 64 gives
acceptable dissipation; beyond it a run of the seed's scene takes days on a workstation.
Below it, the sizing asks for no finer SPH run than the finest its stored law was measured
with (``beta_dx_min_fitted``), and says so when the tolerance would need more."""


@lru_cache(maxsize=4)
def _read_convergence(path: str) -> dict:
    try:
        return json.loads(Path(path).read_text(encoding="utf-8"))
    except FileNotFoundError:
        return {}
    except json.JSONDecodeError as exc:
        raise ConfigError(f"{path}: not valid JSON: {exc}") from None


def convergence_laws(path=None) -> dict:
    """The stored convergence laws, one entry per model (read on first use, not at import)."""
    return _read_convergence(str(path or CONVERGENCE_FILE))


@dataclass(frozen=True)
class Plan:
    """What a twin run will be, before it runs.

    Attributes
    ----------
    model : str
        ``sgn`` or ``sph``.
    reason : str
        Why this model.
    resolution : float
        SGN: grid intervals per depth; SPH: particles over the depth (ny) [-].
    sizing : str
        How the resolution was set (and from which measured law).
    predicted_error : float or None
        The law's prediction of the relative amplitude error at the last gauge [-].
    cells : int or None
        SGN grid intervals [-].
    particles : int or None
        SPH particles (estimate) [-].
    steps : int or None
        Time steps [-] (None where the model sizes its step as it runs).
    run_time : float
        Simulated time [s].
    domain_length : float
        Far wall's distance from mid-stroke [m].
    """

    model: str
    reason: str
    resolution: float
    sizing: str
    predicted_error: float | None
    cells: int | None
    particles: int | None
    steps: int | None
    run_time: float
    domain_length: float

    def as_dict(self) -> dict:
        """The plan as a plain dict (for --json)."""
        return asdict(self)


def choose_model(scene, *, flow_field: bool = False) -> tuple[str, str]:
    """The cheapest model that can describe ``scene``, and why.

    Parameters
    ----------
    scene : labwave.twin.scene.Scene
    flow_field : bool
        The velocity/pressure field under the surface is wanted (only SPH has it).

    Returns
    -------
    (str, str)
        ``("sgn" | "sph", reason)``.
    """
    eps = scene.wave.epsilon
    if scene.gap > 0:
        return "sph", (f"a gap of {scene.gap * 1e3:g} mm under the paddle leaks water beneath the piston: "
                       f"a 2-D flow that a 1-D model cannot hold")
    if flow_field:
        return "sph", "the flow field under the surface was asked for: only the 2-D model has it"
    if eps >= BREAKING_EPSILON:
        return "sph", (f"breaking expected: ε = {eps:g} ≥ {BREAKING_EPSILON:.3f} (the highest solitary wave, "
                       f"ε = {HIGHEST_WAVE_EPSILON}, less the piston's {PISTON_OVERSHOOT:.1%} overshoot)")
    return "sgn", (f"one dimension describes this scene: no gap under the paddle, no breaking expected "
                   f"(ε = {eps:g} < {BREAKING_EPSILON:.3f}), no flow field asked for")


def size_for_tolerance(model: str, tolerance: float, scene=None, *, laws=None) -> float:
    """The coarsest resolution whose measured error law meets ``tolerance``.

    Parameters
    ----------
    model : {'sgn', 'sph'}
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
        SGN: grid intervals per depth; SPH: particles over the depth.
    """
    return _size(model, tolerance, scene, laws)[0]


def _size(model, tolerance, scene, laws):
    """(resolution, sizing text, predicted error)."""
    if tolerance <= 0:
        raise ConfigError(f"tolerance = {tolerance} must be positive")
    laws = convergence_laws() if laws is None else laws
    law = laws.get(model)
    if law is None:
        if model == "sph":
            return float(DEFAULT_SPH_NY), (f"no measured SPH convergence law is stored in {CONVERGENCE_FILE.name}; "
                                           f"ny = {DEFAULT_SPH_NY} (the peer DualSPHysics run's dp = d/16)"), None
        raise ConfigError(f"no convergence law for model {model!r} in {CONVERGENCE_FILE}; "
                          f"run benchmarks/sgn_refinement.py")
    c, p = float(law["C"]), float(law["p"])
    beta_d = (scene.wave.decay * scene.depth) if scene is not None else float(law["beta_d"])
    # ε = C (β Δx)^p  ->  β Δx = (tol / C)^(1/p);  resolution = d/Δx = β d / (β Δx)
    beta_dx = (tolerance / c) ** (1.0 / p)
    beta_dx = min(beta_dx, float(law["beta_dx_max"]))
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
        resolution = float(math.ceil(resolution * 4.0) / 4.0)
    predicted = c * (beta_d / resolution) ** p
    head = f"{law['metric']} ≈ {c:.3g} (βΔx)^{p:.2f}, measured by {law['measured_by']} ({law['date']}); "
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
                          if beyond else ""))
    return resolution, text, predicted


def plan_twin(scene, model: str | None = None, *, flow_field: bool = False, resolution=None) -> Plan:
    """Choose (unless ``model`` is given) and size a twin run without running it.

    Parameters
    ----------
    scene : Scene
    model : {'sgn', 'sph'}, optional
        Force a model.
    flow_field : bool
        The flow field is wanted (steers the choice to SPH).
    resolution : float, optional
        Force a resolution (default ``scene.resolution``, else sized from ``scene.tolerance``).

    Returns
    -------
    Plan
    """
    if model is None:
        model, reason = choose_model(scene, flow_field=flow_field)
    else:
        model = str(model).strip().lower()
        if model not in MODELS:
            raise ConfigError(f"unknown twin model {model!r}; valid models: {', '.join(MODELS)}")
        auto, why = choose_model(scene, flow_field=flow_field)
        reason = f"forced by --model {model}" + ("" if auto == model else f" (the chooser would take {auto}: {why})")
    if resolution is None:
        resolution = scene.resolution
    if resolution is not None:
        res, sizing, predicted = float(resolution), "resolution given by the user", None
        law = convergence_laws().get(model)
        if law is not None:
            predicted = float(law["C"]) * (scene.wave.decay * scene.depth / res) ** float(law["p"])
    else:
        res, sizing, predicted = _size(model, scene.tolerance, scene, None)
    if model == "sgn":
        from labwave.twin.sgn import size_sgn
        size = size_sgn(scene, res)
        return Plan(model, reason, res, sizing, predicted, size.cells, None, size.steps,
                    size.run_time, size.length)
    particles = int(round(scene.tank_length * scene.depth / (scene.depth / res) ** 2))
    steps = None
    try:  # the SPH model's own layout and time-step limit (cheap: no time stepping)
        import dataclasses

        from labwave.twin.sph.solver import SPHOptions, build_flume
        sim, _ = build_flume(dataclasses.replace(scene, resolution=int(res)), SPHOptions())
        particles = int(sim.n_particles)
        steps = int(math.ceil(scene.run_time / sim.time_step(1.0 / scene.sample_rate)))
    except ImportError:  # pragma: no cover - SPH not installed: keep the area estimate
        pass
    return Plan(model, reason, res, sizing, predicted, None, particles, steps,
                scene.run_time, scene.tank_length)


def _sph_runner():
    try:
        from labwave.twin.sph import run_sph
    except ImportError as exc:
        raise ConfigError(f"the SPH model is not available in this installation ({exc})") from None
    return run_sph


def run_twin(scene, model: str | None = None, *, progress: bool = True, flow_field: bool = False,
             checkpoint_path=None, resume: bool = False, **options):
    """Run the twin on ``scene`` with the chosen (or given) model.

    Parameters
    ----------
    scene : Scene
    model : {'sgn', 'sph'}, optional
        Force a model; chosen by :func:`choose_model` otherwise.
    progress : bool
        Show progress.
    flow_field : bool
        The flow field is wanted.
    checkpoint_path, resume
        Passed to SPH (an SGN run takes seconds and is not checkpointed).
    **options
        Passed to the model (``cfl`` for SGN; SPH's own options).

    Returns
    -------
    xarray.Dataset
        A GaugeDataset with attributes ``model``, ``reason``, ``resolution``,
        ``sizing`` added.
    """
    plan = plan_twin(scene, model, flow_field=flow_field, resolution=options.pop("resolution", None))
    if plan.model == "sgn":
        from labwave.twin.sgn import run_sgn
        unknown = sorted(set(options) - {"cfl"})
        if unknown:
            raise ConfigError(f"SGN model: unknown option(s) {', '.join(unknown)}; it takes cfl")
        ds = run_sgn(scene, cells_per_depth=plan.resolution, progress=progress, **options)
    else:
        import dataclasses
        run_sph = _sph_runner()
        sph_scene = dataclasses.replace(scene, resolution=int(plan.resolution))
        ds = run_sph(sph_scene, progress=progress, checkpoint_path=checkpoint_path, resume=resume, **options)
    ds.attrs.update(model=plan.model, reason=plan.reason, resolution=float(plan.resolution),
                    sizing=plan.sizing)
    return ds
