"""The twin's model registry: what each numerical flume can hold, what it costs, how to size and run it.

``MODELS`` maps a model's name to its :class:`TwinModel`, cheapest first, in
the shape of the theory registry (:data:`labwave.theory.THEORIES`): the CLI's
choices, the sweep's validation and the chooser (:func:`labwave.twin.run.choose_model`)
all read it, and a new model is one module and one entry here.

* ``sgn`` (:mod:`labwave.twin.sgn`) — a 1-D Serre–Green–Naghdi flume: seconds
  per scene, exact for Rayleigh's solitary wave, but one dimension: a gap under
  the paddle only through the leak model, no overturning crest, no flow field
  under the surface; it holds a bed (Green–Naghdi over a variable bed, no gap over it);
* ``potential`` (:mod:`labwave.twin.potential`) — a 2-D fully nonlinear
  potential-flow flume: seconds (0.3–1.7 s of CPU on the seed's scene at 1 % to 1e-3),
  exact for inviscid irrotational water up to its discretisation (the inviscid truth), a gap only through the leak
  model, no breaking; it holds a bed (the σ-transform over h(x), flat under the piston's travel);

Both fast models hold the bed's and walls' boundary layers (``losses``) and the
leak model (``leak``) of :mod:`labwave.twin.losses`; SPH resolves the gap's flow
but has free-slip walls (no boundary-layer losses);
* ``sph`` (:mod:`labwave.twin.sph`) — the 2-D weakly compressible SPH flume of
  the seed paper: minutes to hours, but it holds all three, and a bed (wall particles along
  the profile's bed, on the CPU; :func:`labwave.twin.sph.geometry.flume_layout`).

A model's capabilities are the names in :data:`CAPABILITIES`; a scene's needs
(:func:`labwave.twin.run.scene_needs`) are a subset of them, and a model can
run the scene when it holds every need. The model's module is imported only
when the model is sized or run, so ``import labwave.twin`` loads no SPH kernel.

One interface. Every model runs as ``run_<name>(scene, resolution=None, *, progress=True,
checkpoint_path=None, resume=False, **options)`` (:func:`labwave.twin.sgn.run_sgn`,
:func:`labwave.twin.potential.run_potential`, :func:`labwave.twin.sph.solver.run_sph`):
``resolution`` in the model's :attr:`TwinModel.resolution_unit` (None: the scene's
``resolution``, else the model's default sizing); ``checkpoint_path`` and ``resume`` only
SPH uses (the fast models accept and ignore them: they run in seconds to a minute and keep
no checkpoint, so resuming one runs it from the start, which gives the resumed run's result).
Each returns a GaugeDataset with ``source`` = the model's name, and a diagnostic that
two models report has one name and one meaning in both:

* ``volume_error`` [-] (SGN, potential): the water between the piston and the far wall
  at the end of the run, less the volume at the start and less the volume leaked past
  the paddle (``leaked_volume``, 0 without a leak), over the still tank's water at the
  start, d (L − X_p(0)) per unit width; each model integrates with its own quadrature.
  SPH reports none.
* ``complete`` = 0 and ``failure`` (the error's text) on the gauges recorded until a run
  stopped (the :class:`~labwave.errors.SimulationError`'s ``partial``), every model.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Callable

from labwave._registry import lookup
from labwave.errors import ConfigError

CAPABILITIES = {
    "gap": "a gap under the paddle (leakage beneath the piston)",
    "side_gap": "a gap around the paddle's sides (a 3-D leak: no model holds its flow, the leak model carries it)",
    "flow_field": "the velocity and pressure field under the surface",
    "breaking": "an overturning or breaking crest",
    "losses": "viscous boundary-layer losses on the bed and walls",
    "leak": "a gap at the paddle through the leak model (an orifice law calibrated against SPH), not its flow field",
    "bed": "a bed that is not flat (the profile's tank.bed: a slope, a beach, a step)",
}
"""What a scene may need of a model, and what each need means."""


@dataclass(frozen=True)
class ModelSize:
    """How big a run of one model on one scene will be (before it runs): grid intervals ``cells``
    (grid models, else None) or ``particles`` (particle models, else None) [-], time ``steps`` [-]
    (None where the model sizes its step as it runs), simulated ``run_time`` [s], and the far wall's
    distance from mid-stroke ``domain_length`` [m]."""

    cells: int | None
    particles: int | None
    steps: int | None
    run_time: float
    domain_length: float


@dataclass(frozen=True)
class TwinModel:
    """One numerical flume of the twin.

    Attributes
    ----------
    name : str
        Registry key, also the dataset's ``source``.
    description : str
        One line: what the model is.
    scope : str
        What it resolves (``one dimension``, ``two dimensions``), used in the chooser's reasons.
    holds : frozenset of str
        The :data:`CAPABILITIES` it has.
    cost : str
        Its typical cost on the seed's scene, for people.
    resolution_unit : str
        What its resolution counts (``cells per depth``, ``particles over the depth``).
    integer_resolution : bool
        The resolution is a whole number (SPH's ny).
    options : tuple of str or None
        The keyword options :meth:`run` passes on; None: any (the model checks them).
    size : callable
        ``size(scene, resolution, **knobs) -> ModelSize`` (knobs: the run options its size depends on,
        :data:`labwave.twin.run.SIZING_OPTIONS`).
    runner : callable
        ``runner(scene, resolution, *, progress, checkpoint_path, resume, **options) -> Dataset``:
        the model's ``run_<name>`` (module docstring), imported when first called.
    refuses : callable or None
        ``refuses(scene) -> str or None``: why the model cannot hold this scene although it holds its
        needs (the potential model: a bed not flat under the piston's travel),
        None where it can; the chooser passes over a model that refuses. None: it refuses nothing.
    """

    name: str
    description: str
    scope: str
    holds: frozenset
    cost: str
    resolution_unit: str
    integer_resolution: bool
    options: tuple | None
    size: Callable = dataclasses.field(repr=False)
    runner: Callable = dataclasses.field(repr=False)
    refuses: Callable | None = dataclasses.field(default=None, repr=False)

    def error_laws(self) -> dict:
        """The model's measured error laws: its entry of ``labwave/twin/data/convergence.json``
        (written by ``python -m benchmarks.studies.convergence_laws --write``; empty where none
        is stored). ``C``, ``p`` and ``points`` are the law that sizes it — against its own finest
        run for SGN and potential, against the converged potential-flow model for SPH — and
        ``model_error`` its error against the potential model (SGN: per ε; SPH: per ny, the
        same law), read by :func:`labwave.twin.sizing.model_error`.

        Returns
        -------
        dict
            The stored entry (``metric``, ``C``, ``p``, ``beta_d``, ``points``, ``model_error``, …).
        """
        from labwave.twin.sizing import convergence_laws

        return convergence_laws().get(self.name, {})

    def can_hold(self, needs) -> bool:
        """Whether the model has every capability in ``needs`` (names of :data:`CAPABILITIES`)."""
        return set(needs) <= self.holds

    def run(self, scene, resolution: float, *, progress: bool = True, checkpoint_path=None,
            resume: bool = False, **options):
        """Run the model on ``scene`` at ``resolution``; a GaugeDataset with ``source = name``."""
        if self.options is not None:
            unknown = sorted(set(options) - set(self.options))
            if unknown:
                raise ConfigError(f"{self.name.upper()} model: unknown option(s) {', '.join(unknown)}; "
                                  f"it takes {', '.join(self.options) or 'none'}")
        return self.runner(scene, resolution, progress=progress, checkpoint_path=checkpoint_path,
                           resume=resume, **options)


def _sgn_size(scene, resolution, **knobs) -> ModelSize:
    from labwave.twin.sgn import size_sgn

    size = size_sgn(scene, resolution, **knobs)
    return ModelSize(size.cells, None, size.steps, size.run_time, size.length)


def _sgn_run(scene, resolution, **options):
    from labwave.twin.sgn import run_sgn

    return run_sgn(scene, resolution, **options)


def _potential_size(scene, resolution, **knobs) -> ModelSize:
    from labwave.twin.potential import size_potential

    size = size_potential(scene, resolution, **knobs)
    return ModelSize(size.nodes - 1, None, size.steps, size.run_time, size.length)


def _potential_run(scene, resolution, **options):
    from labwave.twin.potential import run_potential

    return run_potential(scene, resolution, **options)


def _potential_refuses(scene):
    from labwave.twin.potential import bed_refusal

    return bed_refusal(scene)


def _sph_module():
    try:
        from labwave.twin.sph import solver
    except ImportError as exc:  # pragma: no cover - numba missing from the installation
        raise ConfigError(f"the SPH model is not available in this installation ({exc})") from None
    return solver


def _sph_size(scene, resolution) -> ModelSize:
    solver = _sph_module()
    sim, _ = solver.build_flume(dataclasses.replace(scene, resolution=int(resolution)), solver.SPHOptions())
    steps = int(math.ceil(scene.run_time / sim.time_step(1.0 / scene.sample_rate)))
    return ModelSize(None, int(sim.n_particles), steps, scene.run_time, solver.sph_far_wall(scene))


def _sph_run(scene, resolution, **options):
    return _sph_module().run_sph(scene, resolution, **options)


MODELS: dict[str, TwinModel] = {m.name: m for m in (
    TwinModel(name="sgn", description="1-D Serre–Green–Naghdi flume (4th-order finite differences, RK4)",
              scope="one dimension", holds=frozenset({"losses", "leak", "bed"}), cost="seconds",
              resolution_unit="cells per depth", integer_resolution=False,
              options=("cfl", "losses", "leak", "discharge_coefficient", "wall_width"),
              size=_sgn_size, runner=_sgn_run),
    TwinModel(name="potential", description="2-D fully nonlinear potential flow (σ-transform, Chebyshev "
                                            "over the depth)",
              scope="a 2-D inviscid, irrotational flow", holds=frozenset({"losses", "leak", "bed"}),
              cost="seconds", resolution_unit="points per depth", integer_resolution=False,
              options=("levels", "cfl", "losses", "leak", "discharge_coefficient", "wall_width"),
              size=_potential_size, runner=_potential_run, refuses=_potential_refuses),
    TwinModel(name="sph", description="2-D weakly compressible SPH flume (seed §5)",
              scope="two dimensions", holds=frozenset({"gap", "flow_field", "breaking", "bed"}),
              cost="minutes to hours", resolution_unit="particles over the depth", integer_resolution=True,
              options=None, size=_sph_size, runner=_sph_run),
)}
"""The twin's models by name, cheapest first."""


def get_model(name: str) -> TwinModel:
    """The twin model registered under ``name`` (case-insensitive).

    Raises
    ------
    ConfigError
        If no model has that name; the message lists the valid names.
    """
    return lookup(MODELS, name, kind="twin model", plural="models")
