"""The twin's dispatcher: the model choice, sizing from the measured convergence law, and running."""

import json
import math

import numpy as np
import pytest

from labwave.constants import HIGHEST_WAVE_EPSILON
from labwave.errors import ConfigError
from labwave.gauges.schema import validate_gauge_dataset
from labwave.twin.run import (
    BREAKING_EPSILON,
    CONVERGENCE_FILE,
    choose_model,
    convergence_laws,
    plan_twin,
    run_twin,
    scene_needs,
    size_for_tolerance,
)
from labwave.twin.scene import make_scene
from labwave.twin.sgn import run_sgn


@pytest.fixture(scope="module")
def seed_scene(flume):
    return make_scene(flume, "rayleigh", "gm", 0.3, 0.3)


def test_seed_scene_choice_follows_the_tolerance_and_sgns_measured_model_error(seed_scene):
    """SGN is taken only where its measured error against potential flow is within the tolerance."""
    import dataclasses

    from labwave.twin.sizing import model_error

    error = model_error("sgn", seed_scene)
    assert 0.01 < error < 0.2           # Rayleigh's wave is exact in SGN, not in the Euler equations
    model, reason = choose_model(dataclasses.replace(seed_scene, tolerance=0.9 * error))
    assert model == "potential"
    assert "sgn's measured model error at ε = 0.3" in reason and "no gap" in reason
    model, reason = choose_model(dataclasses.replace(seed_scene, tolerance=1.1 * error))
    assert model == "sgn"
    assert "no gap" in reason and "no breaking" in reason and "model error" not in reason
    assert choose_model(seed_scene)[0] == "potential"            # the default 1 %


def test_gap_goes_to_the_most_accurate_model_that_holds_it(flume):
    """A gap scene with no flow field or breaking goes to a fast model through the leak model where the
    leak's measured error (plus the model's own) is within the tolerance; where none is, to whichever of
    SPH (its law's error at the ny it would run) and the leak model is the more accurate."""
    import dataclasses

    from labwave.twin.losses import LEAK_AMPLITUDE_ERROR
    from labwave.twin.sizing import model_error

    scene = make_scene(flume, "rayleigh", "gm", 0.3, 0.3, gap=0.005)
    sph_error, sgn_error = model_error("sph", scene), model_error("sgn", scene)
    assert scene.tolerance < LEAK_AMPLITUDE_ERROR < sph_error   # nothing meets 1 %; the leak model is closer
    model, reason = choose_model(scene)
    assert model == "potential" and "5 mm" in reason and "leak model" in reason
    assert "most accurate" in reason and f"{LEAK_AMPLITUDE_ERROR:.1%}" in reason
    # a tolerance that the potential model with the leak meets, SGN with the leak not
    mid = dataclasses.replace(scene, tolerance=0.5 * (LEAK_AMPLITUDE_ERROR + sgn_error + LEAK_AMPLITUDE_ERROR))
    assert LEAK_AMPLITUDE_ERROR < mid.tolerance < sgn_error + LEAK_AMPLITUDE_ERROR
    model, reason = choose_model(mid)
    assert model == "potential" and "most accurate" not in reason
    loose = dataclasses.replace(scene, tolerance=1.01 * (sgn_error + LEAK_AMPLITUDE_ERROR))
    assert choose_model(loose)[0] == "sgn"
    # the leak model refused, or the flow field asked for: only SPH holds the gap
    model, reason = choose_model(scene, leak=False)
    assert model == "sph" and "5 mm" in reason
    assert choose_model(scene, flow_field=True)[0] == "sph"


def test_breaking_and_flow_field_choose_sph(flume, seed_scene):
    assert choose_model(seed_scene, flow_field=True)[0] == "sph"
    steep = make_scene(flume, "rayleigh", "gm", 0.3, 0.75)
    model, reason = choose_model(steep)
    assert model == "sph" and "breaking" in reason
    # the bound sits between the seed's steepest case and the highest solitary wave
    assert 0.6 < BREAKING_EPSILON < HIGHEST_WAVE_EPSILON


def test_convergence_law_is_measured_data():
    laws = json.loads(CONVERGENCE_FILE.read_text())
    sgn = laws["sgn"]
    for key in ("C", "p", "beta_d", "beta_dx_max", "points", "measured_by", "date", "metric"):
        assert key in sgn
    assert convergence_laws()["sgn"]["C"] == sgn["C"]
    # the stored points follow the stored law within a factor 2 over the fitted range
    pts = np.array(sgn["points"])
    fitted = pts[pts[:, 0] >= sgn["beta_dx_min_fitted"] * (1 - 1e-9)]
    pred = sgn["C"] * fitted[:, 0] ** sgn["p"]
    assert np.all(np.abs(np.log(fitted[:, 1] / pred)) < math.log(2.0))
    # the scheme is 4th order: the measured law must say so
    assert sgn["p"] == pytest.approx(4.0, abs=0.5)


def test_sizing_is_monotone_and_meets_the_law(seed_scene):
    law = convergence_laws()["sgn"]
    coarse = size_for_tolerance("sgn", 1e-2, seed_scene)
    fine = size_for_tolerance("sgn", 1e-5, seed_scene)
    assert fine > coarse
    beta_d = seed_scene.wave.decay * seed_scene.depth
    assert law["C"] * (beta_d / fine) ** law["p"] <= 1e-5 * (1 + 1e-9)
    # never coarser than the coarsest resolution measured
    assert beta_d / coarse <= law["beta_dx_max"] * (1 + 1e-9)
    with pytest.raises(ConfigError):
        size_for_tolerance("sgn", 0.0, seed_scene)


def test_sized_run_meets_its_tolerance(seed_scene):
    # the resolution picked for a tolerance must deliver it against a much finer run
    tol = 3e-4
    n = size_for_tolerance("sgn", tol, seed_scene)
    from labwave.analysis.compare import gauge_pulses
    a = gauge_pulses(run_sgn(seed_scene, resolution=n, progress=False))[-1][0].amplitude
    ref = gauge_pulses(run_sgn(seed_scene, resolution=8, progress=False))[-1][0].amplitude
    assert abs(a / ref - 1) <= tol


def test_plan_sizes_without_running(flume, seed_scene):
    plan = plan_twin(seed_scene)
    assert plan.model == "potential" and plan.cells > 0 and plan.steps > 0
    assert plan.domain_length >= seed_scene.tank_length
    forced = plan_twin(seed_scene, "sph", resolution=16)
    assert forced.model == "sph" and forced.particles > 0 and "forced" in forced.reason
    assert "potential" in forced.reason  # says what the chooser would have taken
    with pytest.raises(ConfigError, match="valid models"):
        plan_twin(seed_scene, "lbm")


def test_run_twin_sgn_records_the_choice(seed_scene):
    import dataclasses

    loose = dataclasses.replace(seed_scene, tolerance=0.1)
    ds = run_twin(loose, progress=False)
    validate_gauge_dataset(ds)
    assert ds.attrs["model"] == "sgn" and ds.attrs["source"] == "sgn"
    assert "one dimension" in ds.attrs["reason"]
    assert ds.attrs["cells"] == plan_twin(loose).cells


def test_run_twin_dispatches_to_sph(flume):
    pytest.importorskip("labwave.twin.sph")
    scene = make_scene(flume, "rayleigh", "gm", 0.3, 0.3, gap=0.005, resolution=6)
    ds = run_twin(scene, progress=False, until=0.05, leak=False)
    assert ds.attrs["model"] == "sph" and ds.attrs["source"] == "sph"
    assert "gap" in ds.attrs["reason"]


def test_run_twin_refuses_unknown_sgn_options(seed_scene):
    with pytest.raises(ConfigError, match="unknown option"):
        run_twin(seed_scene, "sgn", progress=False, ny=8)


def test_sph_sizing_from_a_law_is_capped(seed_scene):
    from labwave.twin.sizing import MAX_SPH_NY
    # a first-order law: ε = 0.5 βΔx  →  ny = βd / (tol/0.5)
    law = {"sph": {"metric": "m", "C": 0.5, "p": 1.0, "beta_d": 0.832, "beta_dx_max": 0.2,
                   "measured_by": "test", "date": "today"}}
    beta_d = seed_scene.wave.decay * seed_scene.depth
    assert size_for_tolerance("sph", 0.05, seed_scene, laws=law) == math.ceil(beta_d / 0.1)
    assert size_for_tolerance("sph", 1e-4, seed_scene, laws=law) == MAX_SPH_NY
    # without a law: the default, and the reason says so
    from labwave.twin.sizing import DEFAULT_SPH_NY, sized_resolution
    res, text, pred = sized_resolution("sph", 0.01, seed_scene, laws={})
    assert res == DEFAULT_SPH_NY and pred is None and "no measured SPH" in text


def test_sph_sizing_stops_at_the_finest_run_its_law_measured(seed_scene):
    """A tolerance the stored law would meet only beyond its finest run is sized to that run, and
    the sizing says what the tolerance would need; a looser one gets the law's own answer."""
    from labwave.twin.sizing import sized_resolution
    law = {"sph": {"metric": "m", "C": 0.5, "p": 1.0, "beta_d": 0.832, "beta_dx_max": 0.2,
                   "beta_dx_min_fitted": 0.05, "measured_by": "test", "date": "today"}}
    beta_d = seed_scene.wave.decay * seed_scene.depth
    finest = math.ceil(beta_d / 0.05)
    res, text, pred = sized_resolution("sph", 0.01, seed_scene, laws=law)      # would need βΔx = 0.02
    assert res == finest and f"would need ny = {math.ceil(beta_d / 0.02)}" in text
    assert pred == pytest.approx(0.5 * beta_d / finest)
    res, text, _ = sized_resolution("sph", 0.05, seed_scene, laws=law)         # βΔx = 0.1: inside the measured range
    assert res == math.ceil(beta_d / 0.1) and "within tolerance" in text


def test_run_sgn_and_run_twin_size_one_request_on_one_grid(flume):
    """Without a resolution, run_sgn sizes from the scene's own β d, as run_twin and plan_twin do
    (sizing from the stored law's β d gave another grid whenever the scene's wave was not the law's)."""
    scene = make_scene(flume, "rayleigh", "gm", 0.3, 0.1, tolerance=1e-4)
    from_law_scene = size_for_tolerance("sgn", scene.tolerance)   # the law's own β d (the seed's)
    planned = plan_twin(scene, "sgn").resolution
    assert planned != from_law_scene  # the case tells the two apart
    alone = run_sgn(scene, progress=False)
    twin = run_twin(scene, "sgn", progress=False)
    assert alone.attrs["cells_per_depth"] == twin.attrs["resolution"] == planned
    assert alone.attrs["cells"] == twin.attrs["cells"] == plan_twin(scene, "sgn").cells


def test_a_forced_model_that_cannot_hold_the_scene_is_refused(flume):
    gap = make_scene(flume, "rayleigh", "gm", 0.3, 0.3, gap=0.005)
    for model in ("sgn", "potential"):
        with pytest.raises(ConfigError, match=r"cannot hold this scene: a gap of 5 mm.*chooser takes sph"):
            plan_twin(gap, model, leak=False)
        forced = plan_twin(gap, model)          # forced, a fast model carries the gap by the leak model
        assert forced.model == model and forced.leak and "forced" in forced.reason
    assert plan_twin(gap, "sph").model == "sph"


def test_a_given_resolution_outside_the_measured_range_is_flagged_as_extrapolated(seed_scene):
    """The law's prediction at a resolution the study did not span is said to be an extrapolation."""
    law = convergence_laws()["sgn"]
    beta_d = seed_scene.wave.decay * seed_scene.depth
    inside = beta_d / (0.5 * (law["beta_dx_max"] + law["beta_dx_min_fitted"]))
    assert "extrapolation" not in plan_twin(seed_scene, "sgn", resolution=inside).sizing
    coarse = plan_twin(seed_scene, "sgn", resolution=0.5 * beta_d / law["beta_dx_max"])
    fine = plan_twin(seed_scene, "sgn", resolution=2.0 * beta_d / law["beta_dx_min_fitted"])
    assert "extrapolation" in coarse.sizing and "extrapolation" in fine.sizing


def test_a_sloping_bed_goes_to_the_cheapest_model_that_holds_it_and_is_checked_against_the_scenes_depth(flume):
    """A profile's tank.bed that is not flat: SGN, the potential model and SPH hold it; at ε = 0.3 and 1 %
    SGN's model error is past the tolerance, so the chooser takes the potential model; SGN and SPH forced
    are sized on it; a bed the potential model cannot hold (not flat under the piston's travel) sends the
    chooser past it, saying why, and the potential model forced is refused naming x; a scene deeper
    than the bed's top is built, a shallower one is refused."""
    import dataclasses

    beach = dataclasses.replace(flume, bed=((0.0, 0.0), (20.0, 0.0), (40.0, 0.2)))
    scene = make_scene(beach, "rayleigh", "gm", 0.3, 0.3)
    assert "bed" in scene_needs(scene) and "0.2 m at x = 40 m" in scene_needs(scene)["bed"]
    plan = plan_twin(scene)
    assert plan.model == "potential" and "a model must hold a variable bed, which sgn, potential and sph do" \
        in plan.reason and "sgn's measured model error at ε = 0.3" in plan.reason
    assert "over the bed, the flat law read at the shallowest still depth on the wave's path" in plan.sizing
    assert "benchmarks/studies/bed_sizing.py" in plan.sizing
    assert plan_twin(scene, "sgn").model == "sgn"
    sph = plan_twin(scene, "sph", resolution=12)
    assert sph.model == "sph" and "the bed's effect on the error is not yet measured" in sph.sizing
    with pytest.raises(ConfigError, match=r"the water over the bed at x = 40 m is 0.1 m deep, less than 4 SPH"):
        plan_twin(scene, "sph", resolution=6)                # λ = 0.05 m: 2 particles over the shelf
    at_paddle = make_scene(dataclasses.replace(flume, bed=((0.0, 0.0), (0.05, 0.0), (40.0, 0.2))),
                           "rayleigh", "gm", 0.3, 0.3)
    plan = plan_twin(at_paddle)
    assert plan.model != "potential" and "potential refuses it: " in plan.reason
    with pytest.raises(ConfigError, match=r"key 'tank\.bed': potential model over a bed: the bed at x = [-0-9.]+ m, "
                                          r"under the piston's travel"):
        plan_twin(at_paddle, "potential")
    to_wall = dataclasses.replace(flume, bed=((0.0, 0.0), (20.0, 0.0), (flume.length, 0.2)))   # held
    assert plan_twin(make_scene(to_wall, "rayleigh", "gm", 0.3, 0.3), "potential").model == "potential"
    with pytest.raises(ConfigError, match=r"the bed at x = 40 m is 0.2 m high, at or above the still water"):
        make_scene(beach, "rayleigh", "gm", 0.15, 0.3)
    flat = dataclasses.replace(flume, bed=((0.0, 0.0), (40.0, 0.0)))     # points all at height 0: flat
    assert "bed" not in scene_needs(make_scene(flat, "rayleigh", "gm", 0.3, 0.3))


def test_the_plan_keeps_a_users_levels_and_cfl(seed_scene):
    """run_twin(scene, "potential", cfl=0.5) runs at CFL 0.5: the plan's steps and predicted error are
    that run's (size_potential and potential_settings with the given knobs), not the sized CFL's."""
    from labwave.twin.potential import size_potential
    from labwave.twin.sizing import potential_settings

    sized = plan_twin(seed_scene, "potential")
    given = plan_twin(seed_scene, "potential", options={"cfl": 0.5, "levels": 8})
    run = size_potential(seed_scene, given.resolution, levels=8, cfl=0.5)
    assert given.steps == run.steps and given.steps > sized.steps
    expected = potential_settings(seed_scene.tolerance, seed_scene, levels=8, cfl=0.5)
    assert given.predicted_error == pytest.approx(expected.predicted, rel=1e-12)
    assert given.predicted_error != pytest.approx(sized.predicted_error, rel=1e-3)
    assert "cfl 0.5 given by the user" in given.sizing and "levels 8 given by the user" in given.sizing
    # at a given grid too
    at = plan_twin(seed_scene, "potential", resolution=3.0, options={"cfl": 0.5})
    assert at.steps == size_potential(seed_scene, 3.0, cfl=0.5).steps
    assert at.predicted_error == pytest.approx(
        potential_settings(seed_scene.tolerance, seed_scene, resolution=3.0, cfl=0.5).predicted, rel=1e-12)
