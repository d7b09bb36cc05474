"""The sizing over a bed (labwave.twin.sizing.sized_resolution_bed) against what was measured: the grid errors
of SGN and the potential model over two shelves, one at two ε (docs/validation/bed_sizing.csv, written by
benchmarks/studies/bed_sizing.py against each model's run at 8 intervals per depth), and a flat scene's
sizing untouched by it."""

import dataclasses
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from labwave.flume import load_flume
from labwave.twin.scene import make_scene
from labwave.twin.sizing import (
    _beta_d,
    bed_note,
    bed_predicted_error,
    grid_law,
    local_scene,
    path_depth,
    predicted_error,
    sized_resolution,
)

MEASURED = Path(__file__).resolve().parents[2] / "docs" / "validation" / "bed_sizing.csv"
GAUGES = (("G1", 1.0), ("G2", 2.6), ("G3", 4.5), ("G4", 5.5))
BEDS = {"shelf": (((0.0, 0.0), (1.5, 0.0), (3.75, 0.1125)), 0.1, 7.5),
        "steep": (((0.0, 0.0), (1.5, 0.0), (3.0, 0.15)), 0.2, 12.0),
        "high": (((0.0, 0.0), (1.5, 0.0), (3.75, 0.1125)), 0.3, 12.0)}


def _scene(bed, epsilon, length, tolerance=0.01):
    flume = dataclasses.replace(load_flume("iitb_hr_wallingford"), length=length, bed=bed)
    return make_scene(flume, "rayleigh", "gm", 0.3, epsilon, gauges=GAUGES, tolerance=tolerance)


def _grid_part(model, resolution, scene):
    law = grid_law(model, scene)
    return float(law["C"]) * (_beta_d(scene, law) / resolution) ** float(law["p"])


def _last_gauge_runs():
    frame = pd.read_csv(MEASURED)
    return frame[(frame.gauge == GAUGES[-1][0]) & (frame.resolution < frame.resolution.max())]


@pytest.mark.parametrize("name", sorted(BEDS))
def test_the_local_law_bounds_the_measured_grid_error_where_the_paddles_law_does_not(name):
    """Each measured run over a bed (1.5 … 4 per depth against 8) is within the flat law read at the
    shallowest still depth on the path with the local ε (its grid part; the runs had 8 levels); on the
    steep shelf and at ε = 0.3 the law at the paddle's depth is below every measured error (why the bed's
    rule exists)."""
    scene = _scene(*BEDS[name])
    local = local_scene(scene)
    runs = _last_gauge_runs()
    runs = runs[runs.scene == name]
    assert set(runs.model) == {"sgn", "potential"} and len(runs) == 8
    for r in runs.itertuples():
        bound = _grid_part(r.model, r.resolution * local.depth / scene.depth, local)
        assert bound == pytest.approx(r.law_local, rel=1e-9)          # the CSV's column is this rule
        assert r.error_vs_finest <= bound, (r.model, r.resolution)
        paddle = _grid_part(r.model, r.resolution, scene)
        if name in ("steep", "high"):
            assert r.error_vs_finest > paddle, (r.model, r.resolution)


def test_the_shallowest_depth_on_the_path_and_the_local_wave():
    scene = _scene(*BEDS["steep"])
    assert path_depth(scene) == pytest.approx((0.15, 3.0))
    local = local_scene(scene)
    assert local.depth == pytest.approx(0.15) and local.wave.epsilon == pytest.approx(0.4)
    assert local.wave.amplitude == pytest.approx(scene.wave.amplitude)
    # a bed beyond the last gauge is not on the path
    beyond = _scene(((0.0, 0.0), (5.0, 0.0), (7.0, 0.15)), 0.1, 7.5)
    assert path_depth(beyond) == pytest.approx((0.3 - float(beyond.flume.bed_height(5.5)), 5.5))


@pytest.mark.parametrize("model", ["potential", "sgn"])
def test_a_bed_scene_is_sized_at_its_shallowest_depth_and_says_so(model):
    scene = _scene(*BEDS["steep"])
    local = local_scene(scene)
    per_local = sized_resolution(model, 0.01, local)[0]
    res, text, predicted = sized_resolution(model, 0.01, scene)
    assert res == math.ceil(per_local * 0.3 / 0.15 * 4.0 - 1e-9) / 4.0
    assert predicted == pytest.approx(bed_predicted_error(model, res, scene)) and predicted <= 0.01
    assert predicted_error(model, res, scene) == predicted
    assert res > sized_resolution(model, 0.01, _scene((), 0.2, 12.0))[0]     # finer than the flat scene's
    assert f"h = 0.15 m at x = 3 m, with its ε = 0.4: {per_local:g} per local depth, {res:g} per depth" in text
    assert "bed_sizing.py" in bed_note(model, scene) and bed_note(model, _scene((), 0.2, 12.0)) == ""
    assert "not yet measured" in bed_note("sph", scene)


@pytest.mark.parametrize("model", ["potential", "sgn", "sph"])
@pytest.mark.parametrize("tolerance", [0.01, 1e-3])
def test_a_flat_scene_is_sized_as_before_bit_for_bit(model, tolerance):
    """A flat bed — no points, or points all at height 0 — is sized by the flat path: the same resolution,
    text and predicted error as a scene whose flume has no bed; at 1 % on this scene (ε = 0.1, d = 0.3 m)
    the flat law asks for 1.5 per depth (potential, SGN: the coarsest measured)."""
    plain = _scene((), 0.1, 7.5, tolerance)
    zeros = _scene(((0.0, 0.0), (3.0, 0.0)), 0.1, 7.5, tolerance)
    assert sized_resolution(model, tolerance, plain) == sized_resolution(model, tolerance, zeros)
    assert predicted_error(model, 2.0, plain) == predicted_error(model, 2.0, zeros)
    if model != "sph" and tolerance == 0.01:
        assert sized_resolution(model, tolerance, plain)[0] == 1.5


@pytest.mark.slow
def test_the_potential_run_sized_over_the_shelf_is_within_its_predicted_error_of_a_finer_run():
    """The bed_models shelf at 1 %: the potential model at its bed-sized resolution (and its levels) against
    a run at 8 per depth with 8 levels: the last gauge's incident crest within the predicted error."""
    from labwave.twin.potential import run_potential

    scene = _scene(*BEDS["shelf"])
    res, _, predicted = sized_resolution("potential", 0.01, scene)
    crest = []
    for resolution, levels in ((res, None), (8.0, 8)):
        ds = run_potential(scene, resolution, levels=levels, progress=False)
        t = ds["time"].values
        window = t < 8.0                                    # before the far wall's reflection reaches G4
        crest.append(float(np.max(ds["eta"].values[-1, window])))
    assert abs(crest[0] / crest[1] - 1.0) <= predicted
