"""The twin's dispatcher: choose the cheapest model a scene allows, size it, run it.

The models and what each can hold are in the registry
:data:`labwave.twin.models.MODELS`; the sizing laws in :mod:`labwave.twin.sizing`.

The choice (:func:`choose_model`): the scene's needs (:func:`scene_needs`) are

* a gap under the paddle (``scene.gap > 0``): water leaks under the piston, a
  2-D flow;
* the flow field asked for (``flow_field=True``);
* a bed that is not flat (the profile's ``tank.bed``): SGN, the potential model and SPH hold it (the
  cheapest within the tolerance is chosen, as on a flat bed; the potential model refuses a bed that is
  not flat under the piston's travel, :attr:`labwave.twin.models.TwinModel.refuses`, and the
  chooser passes over it then; a run that meets a breaking wave over the bed stops, and :func:`run_twin`
  says which model holds the scene then, or that none does);
* breaking expected. A solitary wave breaks once it would exceed the
  highest solitary wave, ε ≈ 0.833 (Longuet-Higgins & Fenton 1974,
  :data:`labwave.constants.HIGHEST_WAVE_EPSILON`). A piston drive overshoots its
  target: the seed's SPH runs of Rayleigh/GM at ε = 0.6 reached 15.3 % above the
  target at 80 d (seed §6.1). So breaking is expected from
  ε ≥ 0.833 / 1.153 = :data:`BREAKING_EPSILON` ≈ 0.72;

and the chooser takes the cheapest registered model that holds every need and
whose measured model error (:func:`labwave.twin.sizing.model_error`, against the
converged potential-flow model: SGN's at the scene's ε, SPH's by its law at the ny it
would run) is within ``scene.tolerance``: SGN for a long, low wave at a loose
tolerance, the potential model for the seed's scene at 1 %, SPH where there is
breaking or a flow field to hold (where its error is past the tolerance too, it is
still taken, as the most accurate model that holds the scene, and the reason says so).

A gap is held by SPH (its flow resolved) and by the fast models through the leak
model of :mod:`labwave.twin.losses` (``leak``): the chooser takes a fast model for a
gap scene when the leak model's measured error
(:data:`labwave.twin.losses.LEAK_AMPLITUDE_ERROR`, against SPH's gap runs) added to
the model's own error is within the tolerance; where neither that nor SPH meets the
tolerance, the fast model with the leak model when its summed error is below SPH's
(the leak model's error is measured against SPH's gap runs, SPH's against the potential
model: the two are added as if they shared a reference); always with ``leak=True``;
never with ``leak=False``. A fast model forced (``model=``) on a gap scene carries the gap
by the leak model unless ``leak=False``. The fast models also hold the bed's and side walls'
boundary layers (``losses="walls"``, the default where the flume has a width);
SPH's walls are free-slip, so an SPH run has none.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

from labwave.constants import HIGHEST_WAVE_EPSILON
from labwave.errors import ConfigError, SimulationError
from labwave.twin.models import MODELS, get_model
from labwave.twin.sizing import (  # noqa: F401  (public names of the sizing, also reached from here)
    CONVERGENCE_FILE,
    DEFAULT_SPH_NY,
    MAX_SPH_NY,
    bed_note,
    convergence_laws,
    extrapolation_note,
    model_error,
    model_error_resolution,
    predicted_error,
    size_for_tolerance,
    sized_resolution,
)

PISTON_OVERSHOOT = 0.153
"""Largest amplitude overshoot of a piston-generated solitary wave in the seed (Rayleigh/GM, ε = 0.6, SPH, §6.1) [-]."""

BREAKING_EPSILON = HIGHEST_WAVE_EPSILON / (1.0 + PISTON_OVERSHOOT)
"""Target ε from which breaking is expected: the overshoot would pass the highest solitary wave [-]."""


@dataclass(frozen=True)
class Plan:
    """What a twin run will be, before it runs.

    Attributes
    ----------
    model : str
        The model's name in :data:`~labwave.twin.models.MODELS`.
    reason : str
        Why this model.
    resolution : float
        The model's resolution (its ``resolution_unit``: SGN grid intervals per depth,
        potential points per depth, SPH particles over the depth ny) [-].
    sizing : str
        How the resolution was set (and from which measured law).
    predicted_error : float or None
        The law's prediction of the relative amplitude error at the last gauge [-].
    cells, particles, steps, run_time, domain_length
        The run's size, as :class:`~labwave.twin.models.ModelSize` gives it.
    alternatives : tuple of dict
        When asked for (``plan_twin(..., alternatives=True)``): what each other model that
        can hold the scene would be — ``model``, ``resolution``, ``resolution_unit``,
        ``cells``, ``particles``, ``steps``, ``cost``, ``model_error`` (against the potential model at
        that resolution; None: unmeasured) and ``leak_error`` (the leak model's measured error where
        the model would carry the scene's gap through it, else None); or ``model`` and ``refused``
        (the error's text) for a model that holds the scene's needs but refuses the scene at its sized
        resolution (SPH: a bed whose shallowest water its particles cannot fill).
    losses : str
        The boundary layers the run will have (``walls`` or ``none``; SPH: always ``none``).
    leak : bool
        The scene's gap is carried by the leak model (a fast model on a gap scene).
    sph_cost : dict or None
        With ``leak`` and ``alternatives``: what SPH would be on the scene (``resolution``,
        ``particles``, ``steps``, ``cost``).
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
    alternatives: tuple = ()
    losses: str = "none"
    leak: bool = False
    sph_cost: dict | None = None

    def as_dict(self) -> dict:
        """The plan as a plain dict (for --json)."""
        return asdict(self)


def scene_needs(scene, *, flow_field: bool = False) -> dict:
    """What ``scene`` needs of a model: capability name → why (see :data:`labwave.twin.models.CAPABILITIES`).

    Parameters
    ----------
    scene : labwave.twin.scene.Scene
    flow_field : bool
        The velocity/pressure field under the surface is wanted.

    Returns
    -------
    dict
        Empty when any model can run the scene.
    """
    eps = scene.wave.epsilon
    needs = {}
    if scene.gap > 0:
        needs["gap"] = (f"a gap of {scene.gap * 1e3:g} mm under the paddle leaks water beneath the piston: "
                        f"a 2-D flow that a 1-D model cannot hold")
    side_gap = float(getattr(scene.flume, "side_gap", 0.0) or 0.0)
    if side_gap > 0:
        needs["side_gap"] = (f"the profile's side gap of {side_gap * 1e3:g} mm around the paddle leaks water past "
                             f"it: a 3-D flow that only the leak model holds (SPH is 2-D)")
    if flow_field:
        needs["flow_field"] = "the flow field under the surface was asked for: only a 2-D model has it"
    bed = getattr(scene.flume, "bed", ())
    if any(z != 0.0 for _, z in bed):
        x, z = max(bed, key=lambda p: abs(p[1]))
        holders = [m.name for m in MODELS.values() if "bed" in m.holds]
        needs["bed"] = (f"the profile's bed is not flat (tank.bed: {z:g} m at x = {x:g} m): a model must hold a "
                        f"variable bed, which {_listed(holders) or 'none of the models'} "
                        f"{'does' if len(holders) < 2 else 'do'}")
    if eps >= BREAKING_EPSILON:
        needs["breaking"] = (f"breaking expected: ε = {eps:g} ≥ {BREAKING_EPSILON:.3f} (the highest solitary "
                             f"wave, ε = {HIGHEST_WAVE_EPSILON}, less the piston's {PISTON_OVERSHOOT:.1%} "
                             f"overshoot)")
    return needs


def _leak_allowed(model, needs, scene, leak, error) -> bool:
    """Whether ``model`` takes the scene's gap through the leak model (it holds ``leak``; ``leak`` True,
    or None and the leak's error plus the model's ``error`` within the tolerance)."""
    from labwave.twin.losses import LEAK_AMPLITUDE_ERROR

    if not {"gap", "side_gap"} & set(needs) or "leak" not in model.holds or leak is False:
        return False
    if "side_gap" in needs:                       # no other model holds it
        return True
    if "gap" in model.holds:
        return False
    return leak is True or (error or 0.0) + LEAK_AMPLITUDE_ERROR <= scene.tolerance


def _listed(names) -> str:
    """``a``, ``a and b``, ``a, b and c``."""
    return " and ".join(names) if len(names) < 3 else ", ".join(names[:-1]) + " and " + names[-1]


def _holds(model, needs, scene, leak, error=None) -> tuple[bool, bool]:
    """(holds every need, through the leak model) for ``model`` on ``scene``."""
    if model.can_hold(needs):
        return True, False
    via_leak = _leak_allowed(model, needs, scene, leak, error)
    return (via_leak and model.can_hold(set(needs) - {"gap", "side_gap"})), via_leak


def _leak_reasons(model, needs, scene) -> list[str]:
    """Why ``model`` may carry the scene's gap through the leak model, and the scene's other needs (list of str)."""
    from labwave.twin.losses import DISCHARGE_COEFFICIENT, LEAK_AMPLITUDE_ERROR

    leaks = [f"a gap of {scene.gap * 1e3:g} mm under the paddle"] if scene.gap > 0 else []
    if "side_gap" in needs:
        leaks.append(f"a side gap of {scene.flume.side_gap * 1e3:g} mm around it")
    rest = [why for need, why in needs.items() if need not in ("gap", "side_gap")]
    return [f"{' and '.join(leaks)} {'is' if len(leaks) == 1 else 'are'} carried by the leak model (orifice law, "
            f"C_d = {DISCHARGE_COEFFICIENT:g}, measured error {LEAK_AMPLITUDE_ERROR:.1%} of the amplitude "
            f"against SPH) in {model.scope}: no flow field asked for, no breaking expected "
            f"(ε = {scene.wave.epsilon:g} < {BREAKING_EPSILON:.3f})"] + rest


def choose_model(scene, *, flow_field: bool = False, leak: bool | None = None) -> tuple[str, str]:
    """The cheapest registered model that can describe ``scene`` within its tolerance, and why.

    A model must hold every need of :func:`scene_needs` (whose parameters these are), and its
    measured model error against the potential-flow model (:func:`~labwave.twin.sizing.model_error`:
    SGN's at the scene's ε; SPH's at the resolution it would run, from its sizing law), where
    one is stored, must be within ``scene.tolerance``. Where no model that holds the scene
    meets the tolerance (a gap, breaking or the flow field at a tolerance tighter than SPH's
    error at the finest run its law measured), the most accurate that holds it is taken and
    the reason says so (a fast model with the leak model counts, with the two errors added).
    A gap is held by a fast model through the leak model where its measured error, added,
    stays within the tolerance or is the smallest past it (``leak=None``), always
    (``leak=True``) or never (``leak=False``).

    Returns
    -------
    (str, str)
        The model's name in :data:`~labwave.twin.models.MODELS`, and the reason.

    Raises
    ------
    ConfigError
        No registered model holds what the scene needs.
    """
    needs = scene_needs(scene, flow_field=flow_field)
    eps = scene.wave.epsilon
    too_far = []
    fallback = None  # (model, error, via_leak): the most accurate model that holds the scene, past the tolerance
    from labwave.twin.losses import LEAK_AMPLITUDE_ERROR

    def keep_most_accurate(model, error, via_leak):
        nonlocal fallback
        if fallback is None or error < fallback[1]:
            fallback = (model, error, via_leak)

    for model in MODELS.values():  # cheapest first
        error = model_error(model.name, scene)
        if "leak" in model.holds and "gap" in needs and leak is None and model.can_hold(set(needs) - {"gap"}) \
                and (error or 0.0) + LEAK_AMPLITUDE_ERROR > scene.tolerance and \
                (error is None or error <= scene.tolerance):
            own = "" if error is None else f" and the model's ({error:.1%})"
            too_far.append(f"{model.name} with the leak model: the leak model's measured error against SPH's gap "
                           f"runs ({LEAK_AMPLITUDE_ERROR:.1%}){own} {'exceeds' if error is None else 'exceed'} "
                           f"the tolerance {scene.tolerance:g}")
            keep_most_accurate(model, (error or 0.0) + LEAK_AMPLITUDE_ERROR, True)
            continue
        held, via_leak = _holds(model, needs, scene, leak, error)
        if not held:
            continue
        refusal = model.refuses(scene) if model.refuses is not None else None
        if refusal:
            too_far.append(f"{model.name} refuses it: {refusal}")
            continue
        if error is not None and error > scene.tolerance:
            reference = convergence_laws()[model.name]["model_error"]["reference"]
            res = model_error_resolution(model.name, scene)
            what = (f"measured model error at ε = {eps:g}" if res is None else
                    f"model error at ε = {eps:g} and {res:g} {model.resolution_unit}, by its measured law,")
            too_far.append(f"{model.name}'s {what} is {error:.1%} of the amplitude at the last gauge against "
                           f"{reference} flow, more than the tolerance {scene.tolerance:g}")
            keep_most_accurate(model, error + (LEAK_AMPLITUDE_ERROR if via_leak else 0.0), via_leak)
            continue
        if via_leak:
            return model.name, "; ".join(too_far + _leak_reasons(model, needs, scene))
        why = "; ".join(needs.values()) if needs else (
            f"{model.scope} describes this scene: no gap under the paddle, no breaking expected "
            f"(ε = {eps:g} < {BREAKING_EPSILON:.3f}), no flow field asked for")
        return model.name, "; ".join(too_far + [why])
    if fallback is not None:
        model, error, via_leak = fallback
        taken = [f"no model that holds this scene meets the tolerance {scene.tolerance:g}: {model.name}"
                 f"{' with the leak model' if via_leak else ''}, the most accurate that does ({error:.1%}"
                 f"{', its own error and the leak model' if via_leak else ''}), is taken"]
        return model.name, "; ".join(too_far + taken + (_leak_reasons(model, needs, scene) if via_leak
                                                        else list(needs.values())))
    raise ConfigError("no twin model holds what this scene needs: "
                      + "; ".join(too_far + list(needs.values())))


SIZING_OPTIONS = {"potential": ("levels", "cfl"), "sgn": ("cfl",)}
"""The run options that change a model's size or predicted error (the potential's levels and CFL, SGN's CFL)."""


def _sized(spec, scene, resolution, options=None):
    """(resolution, sizing text, predicted error, ModelSize) of model ``spec`` on ``scene``, with the
    user's ``options`` that its size and predicted error depend on (:data:`SIZING_OPTIONS`)."""
    knobs = {key: value for key, value in (options or {}).items()
             if key in SIZING_OPTIONS.get(spec.name, ()) and value is not None}
    laws = {k: knobs[k] for k in ("levels", "cfl") if k in knobs and spec.name == "potential"}
    if resolution is not None:
        res, sizing = float(resolution), "resolution given by the user"
        predicted = predicted_error(spec.name, res, scene, **laws)
        sizing += extrapolation_note(spec.name, res, scene, **laws)
    else:
        res, sizing, predicted = sized_resolution(spec.name, scene.tolerance, scene, **laws)
    if knobs:
        sizing += "; " + ", ".join(f"{key} {value:g} given by the user" for key, value in knobs.items())
    sizing += bed_note(spec.name, scene)
    return res, sizing, predicted, spec.size(scene, res, **knobs)


def plan_twin(scene, model: str | None = None, *, flow_field: bool = False, resolution=None,
              alternatives: bool = False, losses: str | None = None, leak: bool | None = None,
              options: dict | None = None) -> Plan:
    """Choose (unless ``model`` is given) and size a twin run without running it.

    Parameters
    ----------
    scene : Scene
    model : str, optional
        Force a model (a name in :data:`~labwave.twin.models.MODELS`).
    flow_field : bool
        The flow field is wanted (steers the choice to a 2-D model).
    resolution : float, optional
        Force a resolution (default ``scene.resolution``, else sized from ``scene.tolerance``).
    alternatives : bool
        Also size every other model that can hold the scene (``Plan.alternatives``) and, when a
        fast model carries a gap through the leak model, what SPH would cost (``Plan.sph_cost``).
    losses : {'walls', 'none'}, optional
        The boundary layers (default ``walls`` where the flume has a width, for the models that
        hold them; an SPH run has none, and ``walls`` asked of SPH is refused).
    leak : bool, optional
        Carry a gap by the leak model in a fast model: None by the measured error and the tolerance
        (on a calibrated flume, :attr:`labwave.flume.Flume.calibration`, always: its gap is the leak
        model's effective gap), True always, False never (see :func:`choose_model`).
    options : dict, optional
        The run's options (:func:`run_twin`'s ``**options``): those the chosen model is sized by
        (:data:`SIZING_OPTIONS`: the potential's ``levels`` and ``cfl``, SGN's ``cfl``) are kept in its
        size and predicted error.

    Returns
    -------
    Plan
    """
    from labwave.twin.losses import resolve_losses

    if leak is None and getattr(scene.flume, "calibration", None) is not None:
        leak = True   # a calibrated flume's gap is the leak model's effective gap (labwave calibrate)
    auto, why = choose_model(scene, flow_field=flow_field, leak=leak)
    needs = scene_needs(scene, flow_field=flow_field)
    if model is None:
        spec, reason = get_model(auto), why
    else:
        spec = get_model(model)
        # a fast model forced on a gap scene carries the gap by the leak model unless that is refused
        via = _leak_allowed(spec, needs, scene, leak is not False, model_error(spec.name, scene))
        missing = [need for need in needs if not spec.can_hold({need}) and not (need in ("gap", "side_gap") and via)]
        if missing:
            raise ConfigError(f"the {spec.name} model cannot hold this scene: "
                              + "; ".join(needs[need] for need in missing) + f" (the chooser takes {auto})")
        reason = f"forced by --model {spec.name}" + ("" if auto == spec.name else
                                                      f" (the chooser would take {auto}: {why})")
    uses_leak = ("gap" in needs and "gap" not in spec.holds) or "side_gap" in needs
    if losses is not None and resolve_losses(losses, scene.flume) == "walls" and "losses" not in spec.holds:
        raise ConfigError(f"the {spec.name} model has no boundary-layer losses (its walls are free-slip): "
                          f"run it with losses='none'")
    kind = resolve_losses(losses, scene.flume) if "losses" in spec.holds else "none"
    if resolution is None:
        resolution = scene.resolution
    res, sizing, predicted, size = _sized(spec, scene, resolution, options)
    sph_cost = None
    if uses_leak and alternatives:
        sph = get_model("sph")
        s_res, _, _, s_size = _sized(sph, scene, None)
        sph_cost = {"resolution": s_res, "particles": s_size.particles, "steps": s_size.steps, "cost": sph.cost}
    others = []
    if alternatives:
        from labwave.twin.losses import LEAK_AMPLITUDE_ERROR

        for other in MODELS.values():
            # a fast model with the leak model counts too, unless the leak model is refused
            held, via_leak = _holds(other, needs, scene, leak is not False)
            if other is spec or not held:
                continue
            try:
                o_res, _, _, o_size = _sized(other, scene, None)
            except ConfigError as exc:      # it holds the needs, but not this scene at its size (SPH: a bed)
                others.append({"model": other.name, "refused": str(exc)})
                continue
            others.append({"model": other.name, "resolution": o_res, "resolution_unit": other.resolution_unit,
                           "cells": o_size.cells, "particles": o_size.particles, "steps": o_size.steps,
                           "cost": other.cost, "model_error": model_error(other.name, scene, resolution=o_res),
                           "leak_error": LEAK_AMPLITUDE_ERROR if via_leak else None})
    return Plan(spec.name, reason, res, sizing, predicted, size.cells, size.particles, size.steps,
                size.run_time, size.domain_length, tuple(others), losses=kind, leak=uses_leak, sph_cost=sph_cost)


def run_twin(scene, model: str | None = None, *, progress: bool = True, flow_field: bool = False,
             checkpoint_path=None, resume: bool = False, losses: str | None = None, leak: bool | None = None,
             device: str = "auto", **options):
    """Run the twin on ``scene`` with the chosen (or given) model.

    Parameters
    ----------
    scene : Scene
    model : str, optional
        Force a model (a name in :data:`~labwave.twin.models.MODELS`); chosen by
        :func:`choose_model` otherwise.
    progress : bool or None
        Show the model's progress bar on stderr; None: only when stderr is a terminal.
    flow_field : bool
        The flow field is wanted.
    checkpoint_path, resume
        Passed to the model; only SPH checkpoints (SGN and potential runs take seconds to a minute:
        they accept and ignore both, :mod:`labwave.twin.models`).
    losses : {'walls', 'none'}, optional
        The bed's and side walls' boundary layers (default ``walls`` where the flume has a width,
        in the models that hold them; see :func:`plan_twin`).
    leak : bool, optional
        Carry a gap by the leak model (see :func:`choose_model`).
    device : {'auto', 'cpu', 'gpu'}
        Where an SPH run goes (:mod:`labwave.twin.sph.device`; ``auto``: the GPU when numba sees
        one, else the CPU). The other models run on the CPU whatever it says.
    **options
        Passed to the model (``cfl`` for SGN; SPH's own options); ``resolution``
        forces the resolution.

    Returns
    -------
    xarray.Dataset
        A GaugeDataset with attributes ``model``, ``reason``, ``resolution``,
        ``sizing``, ``losses`` (``walls`` or ``none``), ``leak_model`` (1 where a gap went
        through the leak model) and the scene's flume parameters (``servo_gain``,
        ``wall_stress_factor``, ``trigger_delay_s``) added. The piston makes ``scene.servo_gain``
        of its demand (:func:`~labwave.twin.scene.moved_scene`), and the times are the DAQ's:
        the drive's less ``scene.trigger_delay``.
    """
    from labwave.twin.scene import moved_scene

    delay, scene_gain = float(scene.trigger_delay), float(scene.servo_gain)
    scene = moved_scene(scene)
    plan = plan_twin(scene, model, flow_field=flow_field, resolution=options.pop("resolution", None),
                     losses=losses, leak=leak, options=options)
    if scene.wall_stress_factor != 1.0 and plan.losses == "none":
        raise ConfigError(f"a wall stress factor of {scene.wall_stress_factor:g} needs the boundary layers, but "
                          f"this {plan.model} run has none (losses = 'none'): run it with losses='walls'")
    spec = get_model(plan.model)
    if "losses" in spec.holds:
        options["losses"] = plan.losses
    if plan.leak:
        options["leak"] = True
    if spec.name == "sph":
        options["device"] = device
    try:
        ds = spec.run(scene, plan.resolution, progress=progress, checkpoint_path=checkpoint_path,
                      resume=resume, **options)
    except SimulationError as exc:
        need = getattr(exc, "need", None)   # the run met what the model cannot hold (SGN: breaking)
        if need is None:
            raise
        needs = set(scene_needs(scene, flow_field=flow_field)) | {need}
        holders = [m.name for m in MODELS.values() if m.can_hold(needs)]
        hand = (f"hand the scene to {holders[0]}" if holders else
                f"no model holds it ({', '.join(sorted(needs))}: "
                + "; ".join(f"{m.name} holds {', '.join(sorted(needs & m.holds)) or 'none of them'}"
                            for m in MODELS.values()) + ")")
        message = str(exc).split(": ", 1)[1]
        raise SimulationError(f"{message}; {hand}", step=exc.step, time=exc.time, partial=exc.partial) from None
    ds.attrs.update(model=plan.model, reason=plan.reason, resolution=float(plan.resolution),
                    sizing=plan.sizing, losses=plan.losses, leak_model=int(plan.leak))
    if delay != 0.0:   # the DAQ's clock lags the drive: the record's times are the drive's less the delay
        time = ds["time"]
        ds = ds.assign_coords(time=(time.dims, time.values - delay, time.attrs))
    ds.attrs.update(servo_gain=float(scene_gain), wall_stress_factor=float(scene.wall_stress_factor),
                    trigger_delay_s=delay, gap_m=float(scene.gap))
    used = dict(servo_gain=scene_gain, wall_stress_factor=float(scene.wall_stress_factor), gap=float(scene.gap),
                trigger_delay=delay)
    return _with_calibration(ds, getattr(scene.flume, "calibration", None), scene.flume.source, used)


CALIBRATED_FIELDS = ("servo_gain", "wall_stress_factor", "gap", "trigger_delay")
"""The scene's flume parameters a calibration holds."""


def _with_calibration(ds, calibration, profile, used):
    """``ds`` with the flume calibration its twin ran on: attributes ``flume_calibration`` (its one-line
    summary), ``flume_calibration_profile`` (the profile file) and ``flume_calibration_toml`` (the whole
    ``[calibration]`` table), and per gauge the prediction's uncertainty (``prediction_sigma_amplitude``
    [-], ``prediction_sigma_arrival`` [s]; NaN at a gauge the calibration's runs did not have), or
    ``flume_calibration = "none"`` on an uncalibrated profile. ``used``: the run's values of
    :data:`CALIBRATED_FIELDS`; where one is not the calibrated value (e.g. an explicit gap), the summary
    says which and no uncertainty is attached: the calibration's standard errors are not this run's."""
    from pathlib import Path

    import numpy as np

    from labwave.flume import calibration_toml

    if calibration is None:
        ds.attrs.update(flume_calibration="none", flume_calibration_profile=Path(str(profile)).name)
        return ds
    overridden = [f"{f} {used[f]:g} (calibrated {calibration.value(f):g})" for f in CALIBRATED_FIELDS
                  if not np.isclose(used[f], calibration.value(f), rtol=1e-12, atol=1e-15)]
    summary = calibration.summary() + (f"; overridden by the run: {', '.join(overridden)}" if overridden else "")
    ds.attrs.update(flume_calibration=summary, flume_calibration_profile=Path(str(profile)).name,
                    flume_calibration_toml=calibration_toml(calibration))
    u = calibration.prediction_uncertainty()
    if overridden or not u["gauges"]:
        return ds
    names = [str(g) for g in ds["gauge"].values]
    amp = dict(zip(u["gauges"], u["amplitude"]))
    arr = dict(zip(u["gauges"], u["arrival"]))
    ds["prediction_sigma_amplitude"] = ("gauge", np.array([amp.get(g, np.nan) for g in names], dtype=float),
                                        {"long_name": "relative standard uncertainty of the crest amplitude "
                                                      "from the flume calibration", "units": "1"})
    ds["prediction_sigma_arrival"] = ("gauge", np.array([arr.get(g, np.nan) for g in names], dtype=float),
                                      {"long_name": "standard uncertainty of the crest time from the flume "
                                                    "calibration", "units": "s"})
    return ds
