"""The numerical twin: a scene, the model that it needs from a registry, gauges out.

``run_twin(scene)`` chooses the cheapest registered model that can hold the
scene (:data:`~labwave.twin.models.MODELS`, :func:`~labwave.twin.run.choose_model`),
sizes it from the accuracy asked for and the model's measured convergence
(:mod:`~labwave.twin.sizing`), runs it and returns a GaugeDataset. The SPH
package (:mod:`labwave.twin.sph`) is imported only when it is used.
"""

from labwave.twin.models import MODELS, TwinModel, get_model
from labwave.twin.run import Plan, choose_model, plan_twin, run_twin, scene_needs
from labwave.twin.scene import Scene, make_scene
from labwave.twin.sgn import run_sgn
from labwave.twin.sizing import convergence_laws, size_for_tolerance

__all__ = ["MODELS", "Plan", "Scene", "TwinModel", "choose_model", "convergence_laws", "get_model",
           "make_scene", "plan_twin", "run_sgn", "run_twin", "scene_needs", "size_for_tolerance"]
