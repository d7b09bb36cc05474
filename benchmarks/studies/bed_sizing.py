"""How a bed changes the grid error of the potential model and SGN, against what the flat-bed laws predict.

    nice python -m benchmarks.studies.bed_sizing                  # every scene and model, ≈ 10 min on 2 shared cores
    nice python -m benchmarks.studies.bed_sizing --scenes steep   # one scene (its rows replace the CSV's)
    nice python -m benchmarks.studies.bed_sizing --report         # the report from the CSV

Scenes (d = 0.3 m at the paddle, Rayleigh by GM, the bundled flume cut short, gauges G1 1.0 m,
G2 2.6 m, G3 4.5 m, G4 5.5 m as in benchmarks/studies/bed_models.py):

* ``shelf``: the bed_models scene: flat to 1.5 m, 1:20 up to a shelf at 0.625 d (3.75 m), ε = 0.1,
  wall at 7.5 m;
* ``steep``: flat to 1.5 m, 1:10 up to a shelf at 0.5 d (3.0 m), ε = 0.2, wall at 12 m (the wall's
  run-up on the shelf takes the potential model's surface to its bed at coarse grids before the run
  ends: a run that stops later than :data:`AFTER_LAST_CREST` after the crest reached the last gauge
  keeps the gauges it recorded, its stop in the CSV's ``stopped_s``);
* ``high``: the ``shelf`` scene's bed at ε = 0.3 (local ε 0.48), wall at 12 m;
* ``flat``: the ``shelf`` scene without its bed (what the flat law says at these short distances).

Each model runs each scene at a ladder of resolutions (grid intervals per depth at the paddle,
:data:`LADDER`) and at :data:`FINEST`, its reference; the potential model with 8 levels over the depth
throughout (the flat law's own runs had 8: the error measured is the grid's and the time step's, no
level error). Measured: per gauge, the incident crest (bed_models' measure: the largest η before
halfway to the far wall's reflection, a parabola through the largest sample) and its relative
difference from the finest run's. Beside it, the flat-bed grid law ε_A = C (βΔx)^p
(labwave/twin/data/convergence.json, the law's grid part, no level error):

(a) at the paddle's depth and ε (what the sizing used before it knew the bed);
(b) at the shallowest still depth h_min on the wave's path (paddle to the last gauge) with the local
    ε = A / h_min: ``labwave.twin.sizing.local_scene``, the grid's Δx = d / resolution read as
    h_min / Δx intervals per local depth.

Written: docs/validation/bed_sizing.csv (one row per scene, model, resolution and gauge) and
docs/validation/bed_sizing.md (made from the CSV).
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np
import pandas as pd

from benchmarks._common import VALIDATION as OUT, machine, parser, today, write_csv, write_text
from benchmarks.studies.bed_models import crests, incident_cut, travel_time
from labwave.errors import SimulationError
from labwave.flume import load_flume
from labwave.twin.models import MODELS
from labwave.twin.scene import make_scene
from labwave.twin.sizing import _beta_d, grid_law, local_scene, path_depth

DEPTH = 0.3
GAUGES = (("G1", 1.0), ("G2", 2.6), ("G3", 4.5), ("G4", 5.5))
SCENES = {
    "shelf": dict(bed=((0.0, 0.0), (1.5, 0.0), (3.75, 0.1125)), epsilon=0.1, length=7.5,
                  text="1:20 from 1.5 m to a shelf at 0.625 d (3.75 m), ε = 0.1, wall at 7.5 m"),
    "steep": dict(bed=((0.0, 0.0), (1.5, 0.0), (3.0, 0.15)), epsilon=0.2, length=12.0,
                  text="1:10 from 1.5 m to a shelf at 0.5 d (3.0 m), ε = 0.2, wall at 12 m (a run that stops "
                       "at the wall's run-up keeps the gauges it recorded before: `stopped_s` in the CSV)"),
    "high": dict(bed=((0.0, 0.0), (1.5, 0.0), (3.75, 0.1125)), epsilon=0.3, length=12.0,
                 text="the shelf scene's bed at ε = 0.3, wall at 12 m"),
    "flat": dict(bed=(), epsilon=0.1, length=7.5, text="the shelf scene's tank without its bed, ε = 0.1"),
}
MODELS_RUN = ("potential", "sgn")
LADDER = (1.5, 2.0, 3.0, 4.0)
FINEST = 8.0
LEVELS = 8
AFTER_LAST_CREST = 2.0
"""Seconds after the incident crest's long-wave arrival at the last gauge past which a run that stops
(the far wall's run-up on a shallow shelf) keeps its record [s]."""


def scene_of(name: str):
    """The study's scene ``name`` (module docstring)."""
    spec = SCENES[name]
    flume = dataclasses.replace(load_flume("iitb_hr_wallingford"), length=spec["length"], bed=spec["bed"])
    return make_scene(flume, "rayleigh", "gm", DEPTH, spec["epsilon"], gauges=GAUGES)


def law_error(model: str, resolution: float, scene) -> float:
    """The flat-bed grid law's relative amplitude error C (βΔx)^p at ``resolution`` on ``scene`` [-]
    (a scene or :func:`labwave.twin.sizing.local_scene`'s stand-in; no level error)."""
    law = grid_law(model, scene)
    return float(law["C"]) * (_beta_d(scene, law) / float(resolution)) ** float(law["p"])


def run(model: str, scene, resolution: float):
    """(dataset, wall seconds, far wall [m], the time a run stopped at or NaN) of one run of ``model`` at
    ``resolution``. A run that stops (SimulationError) later than :data:`AFTER_LAST_CREST` after the
    incident crest's long-wave arrival at the last gauge keeps its gauges until then (the crests are read
    before it stopped); an earlier stop is raised."""
    spec = MODELS[model]
    wall = float(spec.size(scene, resolution).domain_length)
    options = dict(levels=LEVELS) if model == "potential" else {}
    t0 = time.perf_counter()
    stopped = float("nan")
    try:
        ds = spec.run(scene, resolution, progress=False, **options)
    except SimulationError as exc:
        last = float(scene.trajectory.crest_time) + travel_time(scene, 0.0, float(np.max(scene.gauge_x)))
        if exc.partial is None or exc.time < last + AFTER_LAST_CREST:
            raise
        print(f"  stopped at {exc.time:.2f} s, {exc.time - last:.1f} s after the crest's arrival at the last "
              f"gauge: {exc}", flush=True)
        ds, stopped = exc.partial, float(exc.time)
    return ds, time.perf_counter() - t0, wall, stopped


def scene_rows(name: str, models) -> list:
    scene = scene_of(name)
    h_min, x_min = path_depth(scene)
    local = local_scene(scene)
    rows = []
    for model in models:
        runs = {}
        for res in (*LADDER, FINEST):
            ds, wall_s, wall, stopped = run(model, scene, res)
            amp, arrival = crests(ds, np.minimum(incident_cut(scene, wall), np.nan_to_num(stopped, nan=np.inf)))
            runs[res] = (amp, arrival, wall_s, stopped)
            print(f"{name} {model} {res:g}: {wall_s:.1f} s; A_max/A "
                  + ", ".join(f"{g} {a / scene.wave.amplitude:.5f}" for (g, _), a in zip(GAUGES, amp)), flush=True)
        ref = runs[FINEST][0]
        for res, (amp, arrival, wall_s, stopped) in runs.items():
            for k, (gauge, x) in enumerate(GAUGES):
                rows.append(dict(scene=name, model=model, resolution=res, gauge=gauge, x_m=x,
                                 still_depth_m=DEPTH - float(scene.flume.bed_height(x)),
                                 amplitude_over_A=amp[k] / scene.wave.amplitude, arrival_s=arrival[k],
                                 error_vs_finest=abs(amp[k] / ref[k] - 1.0),
                                 law_paddle=law_error(model, res, scene),
                                 law_local=law_error(model, res * h_min / DEPTH, local),
                                 h_min_m=h_min, x_h_min_m=x_min, epsilon_local=local.wave.epsilon,
                                 stopped_s=stopped, wall_s=round(wall_s, 2)))
    return rows


# ---- the report ------------------------------------------------------------------------------
def verdicts(frame: pd.DataFrame) -> pd.DataFrame:
    """Per scene, model and resolution below the finest: the last gauge's and the worst gauge's measured
    error, the two predictions, whether each bounds the last gauge's (the laws' own metric) and the
    factors by which they exceed it."""
    last = GAUGES[-1][0]
    out = []
    for (scene, model, res), grp in frame[frame.resolution < FINEST].groupby(["scene", "model", "resolution"],
                                                                             sort=False):
        g = grp.set_index("gauge")
        measured_last, measured_worst = float(g.error_vs_finest[last]), float(g.error_vs_finest.max())
        a, b = float(g.law_paddle.iloc[0]), float(g.law_local.iloc[0])
        out.append(dict(scene=scene, model=model, resolution=res, measured_last=measured_last,
                        measured_worst=measured_worst, law_paddle=a, law_local=b,
                        paddle_bounds=measured_last <= a, local_bounds=measured_last <= b,
                        paddle_over_measured=a / max(measured_last, 1e-300),
                        local_over_measured=b / max(measured_last, 1e-300)))
    return pd.DataFrame(out)


def report(frame: pd.DataFrame) -> str:
    table = verdicts(frame)
    lines = ["# How a bed changes the grid error of the potential model and SGN", "",
             "Measured by `nice python -m benchmarks.studies.bed_sizing` "
             f"({today()}, {machine()}); bed_sizing.csv beside this file holds every number.", "",
             f"d = {DEPTH} m at the paddle, Rayleigh by GM, gauges "
             + ", ".join(f"{g} {x:g} m" for g, x in GAUGES) + ". Scenes:", ""]
    for name in frame.scene.unique():
        row = frame[frame.scene == name].iloc[0]
        lines.append(f"* `{name}`: {SCENES[name]['text']}; shallowest still depth on the path "
                     f"h_min = {row.h_min_m:.4f} m at x = {row.x_h_min_m:g} m, local ε = A/h_min = "
                     f"{row.epsilon_local:.3f}.")
    lines += ["", f"Each model at {', '.join(f'{r:g}' for r in LADDER)} intervals per depth at the paddle against "
              f"its own run at {FINEST:g} (the potential model with {LEVELS} levels throughout). Measured: the "
              "incident crest's relative difference from the finest run's, at the last gauge (the laws' own "
              "metric, which the verdicts judge) and the worst over the gauges. Predicted by the flat-bed grid law C (βΔx)^p (no level error): (a) at the "
              "paddle's depth and ε; (b) at h_min with the local ε (Δx = d/resolution).", "",
              "| scene | model | per depth (paddle) | per depth (h_min) | measured, last gauge | measured, worst gauge "
              "| (a) paddle law | (b) local law | (a) bounds | (b) bounds | (a) / last | (b) / last |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in table.itertuples():
        h_min = float(frame[frame.scene == r.scene].h_min_m.iloc[0])
        lines.append(f"| {r.scene} | {r.model} | {r.resolution:g} | {r.resolution * h_min / DEPTH:.3g} | "
                     f"{r.measured_last:.2e} | {r.measured_worst:.2e} | {r.law_paddle:.2e} | {r.law_local:.2e} | "
                     f"{'yes' if r.paddle_bounds else 'no'} | {'yes' if r.local_bounds else 'no'} | "
                     f"{r.paddle_over_measured:.2g} | {r.local_over_measured:.2g} |")
    lines += ["", "## Per gauge", "",
              "| scene | model | per depth | " + " | ".join(f"{g} A_max/A | {g} error" for g, _ in GAUGES)
              + " | wall s |", "|---|---|---|" + "---|---|" * len(GAUGES) + "---|"]
    for (scene, model, res), grp in frame.groupby(["scene", "model", "resolution"], sort=False):
        g = grp.set_index("gauge")
        lines.append(f"| {scene} | {model} | {res:g} | "
                     + " | ".join(f"{g.amplitude_over_A[n]:.5f} | {g.error_vs_finest[n]:.1e}" for n, _ in GAUGES)
                     + f" | {g.wall_s.iloc[0]:.1f} |")
    bed = table[table.scene != "flat"]
    lines += ["", "## What it says", ""]
    for model in bed.model.unique():
        m = bed[bed.model == model]
        lines.append(f"* {model}: at the last gauge (a) bounds the measured error in {int(m.paddle_bounds.sum())} of "
                     f"{len(m)} bed runs ({m.paddle_over_measured.min():.2g} … {m.paddle_over_measured.max():.2g} "
                     f"times it), (b) in {int(m.local_bounds.sum())} of {len(m)} "
                     f"({m.local_over_measured.min():.2g} … {m.local_over_measured.max():.2g} times it).")
    flat = table[table.scene == "flat"]
    if not flat.empty:
        lines.append(f"* the flat bed (the same gauges): the law over the measured error "
                     f"{flat.paddle_over_measured.min():.2g} … {flat.paddle_over_measured.max():.2g} (it was "
                     f"measured at 80 d; here the last gauge is at {GAUGES[-1][1] / DEPTH:.3g} d).")
    over = bed.local_over_measured
    lines += ["", "So the flat law at the paddle's depth, (a), is no bound over a bed: on the steeper, shallower "
              "shelf and on the gentle one at ε = 0.3 it falls below the measured error at every resolution, down "
              f"to {bed.paddle_over_measured.min():.2g} of it. Read at the shallowest still depth on the path with the local ε, (b), it bounds every bed "
              "run here, conservatively: it asks for about (factor)^(1/p) more points per depth than needed, "
              f"{over.min() ** 0.25:.2g} to {over.max() ** 0.25:.2g} times at p ≈ 4. The twin's "
              "sizing uses (b) for SGN and the potential model over a bed (`labwave.twin.sizing."
              "sized_resolution_bed`). Not measured: slopes steeper than 1:10, shelves shallower than 0.5 d, "
              "local ε beyond 0.48, beaches that run dry, and SPH over a bed (its sizing stays the flat law's)."]
    return "\n".join(lines) + "\n"


def main(argv=None):
    ap = parser(__doc__)
    ap.add_argument("--scenes", nargs="*", default=list(SCENES), choices=list(SCENES))
    ap.add_argument("--models", nargs="*", default=list(MODELS_RUN), choices=list(MODELS_RUN))
    ap.add_argument("--report", action="store_true", help="only rebuild the report from the CSV")
    args = ap.parse_args(argv)
    csv = OUT / "bed_sizing.csv"
    if args.report:
        frame = pd.read_csv(csv)
    for name in ([] if args.report else args.scenes):      # each scene's rows written as it ends
        new = pd.DataFrame(scene_rows(name, args.models))
        if csv.exists():
            old = pd.read_csv(csv)
            keys = ["scene", "model"]
            redone = old.set_index(keys).index.isin(new.set_index(keys).index)
            new = pd.concat([old[~redone], new], ignore_index=True)
        order = {scene: k for k, scene in enumerate(SCENES)}
        frame = (new.assign(_s=new.scene.map(order)).sort_values(["_s", "model", "resolution"], kind="stable")
                 .drop(columns="_s"))
        write_csv(frame, csv)
    text = report(frame)
    write_text(OUT / "bed_sizing.md", text)
    print(text)


if __name__ == "__main__":
    main()
