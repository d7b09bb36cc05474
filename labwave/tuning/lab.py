"""A synthetic lab: the twin with effects that a correction's model does not contain.

To show that the loop corrects the lab, not the twin, the "lab" must respond unlike
the twin the correction asks for its slope. Two effects, each a plain number:

* ``response`` — every gauge reads this fraction of the twin's surface (an amplitude
  response below one, as losses or a gauge's gain would give) [-];
* ``paddle_gain`` — the piston moves this fraction of the demanded excursion about
  mid-stroke (a servo that falls short: a drive-side effect) [-];

and the lab may run another model than the correction's (``model``: the potential
model's 2-D flow against SGN's slope), with or without the twin's boundary layers
(``losses``; a gap under the paddle goes through the twin's leak model or SPH).
"""

from __future__ import annotations

import dataclasses

from labwave.tuning.correct import TunedDrive, read_tuned_drive
from labwave.wavemaker.export import SampledTrajectory


def lab_effects(scene, *, paddle_gain: float = 1.0):
    """``scene`` with the lab's drive-side effect: the piston makes ``paddle_gain`` of each demanded excursion."""
    if paddle_gain == 1.0:
        return scene
    traj = scene.trajectory
    moved = SampledTrajectory(t=traj.t, x=paddle_gain * traj.x, tau=traj.tau, method=traj.method)
    return dataclasses.replace(scene, trajectory=moved)


def synthetic_lab(drive, *, gauges=None, response: float = 0.93, paddle_gain: float = 1.0, model: str = "sgn",
                  resolution=None, flume=None, losses=None):
    """The run a lab with ``response`` and ``paddle_gain`` would record of ``drive``.

    Parameters
    ----------
    drive : TunedDrive or path
        The drive file sent (its sampled programme is what the paddle follows).
    gauges : sequence of (name, x [m]), optional
        Default the flume's gauges.
    response : float
        Fraction of the surface the gauges read [-].
    paddle_gain : float
        Fraction of the demanded excursion the piston makes [-].
    model : str
        The twin model standing in for the water.
    resolution : float, optional
    flume : Flume or str, optional
    losses : {'walls', 'none'}, optional
        The twin's boundary layers (default: the twin's, ``walls`` where the flume has a width).

    Returns
    -------
    xarray.Dataset
        A GaugeDataset with ``source = "synthetic"``, the model in ``model`` and the effects in
        ``lab_response`` and ``lab_paddle_gain``.
    """
    from labwave.twin import make_scene, run_twin

    if not isinstance(drive, TunedDrive):
        drive = read_tuned_drive(drive, flume)
    scene = make_scene(drive.flume, drive.theory, drive.method, drive.depth, drive.target_amplitude / drive.depth,
                       gauges=gauges, resolution=resolution)
    traj = drive.trajectory()
    sampled = drive.programme()
    stroke = sampled.phase == "stroke"
    ts = sampled.t[stroke]
    scene = dataclasses.replace(scene, trajectory=SampledTrajectory(t=ts - ts[0], x=sampled.x[stroke],
                                                                    tau=traj.tau, method=traj.method))
    scene = lab_effects(scene, paddle_gain=paddle_gain)
    ds = run_twin(scene, model, progress=False, losses=losses)
    out = ds.copy()
    out["eta"] = ds["eta"] * response
    out["eta"].attrs = ds["eta"].attrs
    out.attrs.update(source="synthetic", lab_response=float(response), lab_paddle_gain=float(paddle_gain),
                     lab_model=str(ds.attrs.get("model", model)), lab_losses=str(ds.attrs.get("losses", "none")))
    return out
