"""SPH's stored error law against the converged potential-flow model: recomputed from the runs it
was fitted from (docs/validation/speed_accuracy.csv), and used alike by the sizing and the chooser."""

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from labwave.twin.run import CONVERGENCE_FILE, choose_model, convergence_laws, plan_twin
from labwave.twin.scene import make_scene
from labwave.twin.sizing import model_error, predicted_error, sized_resolution

RUNS = Path(__file__).resolve().parents[2] / "docs" / "validation" / "speed_accuracy.csv"


@pytest.fixture(scope="module")
def seed_scene(flume):
    return make_scene(flume, "rayleigh", "gm", 0.3, 0.3)


@pytest.fixture(scope="module")
def runs():
    df = pd.read_csv(RUNS)
    pot = df[df.model == "potential"].sort_values("resolution").iloc[-1]
    sph = df[df.model == "sph"].sort_values("resolution")
    return pot, sph


def test_stored_sph_law_is_the_fit_against_the_finest_potential_run(runs, seed_scene):
    """The stored C, p and points are a log-log least-squares fit, redone here from the CSV's raw
    amplitudes, of SPH's 80 d amplitude error against the finest potential-flow run."""
    pot, sph = runs
    err = np.abs(sph.A_80d.to_numpy() / pot.A_80d - 1.0)
    assert np.all(sph.A_80d.to_numpy() < pot.A_80d)            # SPH's artificial viscosity only takes energy
    assert np.all(np.diff(err) < 0)                            # converging: 21 % -> 8.2 %
    # regression pin: the stored runs' errors at ny = 6 and 16 (the code's own earlier output), against the
    # converged potential reference (8 points per depth, 8 levels, CFL 0.5)
    assert err[0] == pytest.approx(0.2146, abs=1e-4) and err[-1] == pytest.approx(0.0817, abs=1e-4)
    beta_dx = seed_scene.wave.decay * seed_scene.depth / sph.resolution.to_numpy(float)
    p, log_c = np.polyfit(np.log(beta_dx), np.log(err), 1)
    law = json.loads(CONVERGENCE_FILE.read_text())["sph"]
    assert law["C"] == pytest.approx(math.exp(log_c), rel=1e-5)
    assert law["p"] == pytest.approx(p, abs=1e-4)
    assert np.allclose(np.array(law["points"]), np.column_stack([beta_dx, err]), rtol=1e-6)
    assert "potential" in law["metric"] and "potential" in law["reference"]
    assert convergence_laws()["sph"]["C"] == law["C"]
    # independent: the artificial viscosity ν = αhc_s/8 is proportional to h, so the error is first order
    assert 0.8 < law["p"] < 1.2
    # the fit against SGN (3.57 (βΔx)^1.51) is not what is stored: SGN's own 4.3 % model error is inside it
    sgn = sph.amplitude_error_sgn.to_numpy()
    p_sgn, _ = np.polyfit(np.log(beta_dx), np.log(sgn), 1)
    assert abs(p_sgn - law["p"]) > 0.3


def test_stored_sph_model_error_is_measured_against_potential(runs):
    """Amplitude, celerity and a'/A of SPH against the potential model, per ny, at the one ε and drive run."""
    pot, sph = runs
    me = convergence_laws()["sph"]["model_error"]
    assert me["reference"] == "potential" and me["epsilon"] == [0.3] and me["drives"] == [1]
    assert me["resolution"] == list(sph.resolution.astype(float))
    assert np.allclose(me["amplitude"], np.abs(sph.A_80d / pot.A_80d - 1.0), atol=1e-6)
    assert np.allclose(me["celerity"], sph.celerity / pot.celerity - 1.0, atol=1e-6)
    assert np.allclose(me["trailing_ratio"], sph.trailing_ratio - pot.trailing_ratio, atol=1e-6)
    # regression pin: SPH's own celerity excess in the stored runs, +0.20 ... +0.31 %, growing with ny
    assert 0.0019 < me["celerity"][0] < me["celerity"][-1] < 0.0032


def test_the_stored_runs_celerities_against_exact_answers(runs):
    """The measure the stored errors are made with, against exact values: the SGN rows' celerity is
    Rayleigh's √(g(d + A)), an exact SGN solution (the seed scene's GM paddle makes it); the potential
    reference's is the exact (Euler) solitary wave's at the mean of its 10 d and 80 d amplitudes."""
    from labwave.constants import GRAVITY
    from labwave.theory import get_theory

    df = pd.read_csv(RUNS)
    depth, amplitude = 0.3, 0.09
    sgn = df[df.model == "sgn"].sort_values("resolution").iloc[-1]
    assert sgn.celerity == pytest.approx(math.sqrt(GRAVITY * (depth + amplitude)), rel=1e-5)
    pot, _ = runs
    exact = get_theory("exact").from_epsilon(depth, 0.5 * (pot.A_10d + pot.A_80d) / depth)
    assert pot.celerity == pytest.approx(exact.celerity, rel=1e-3)


@pytest.mark.parametrize("tolerance, bracket", [(0.2, (6, 8)), (0.1, (12, 16))])
def test_sph_sizing_lands_between_the_measured_runs(runs, seed_scene, tolerance, bracket):
    """The ny sized for a tolerance lies between the two kept runs whose measured errors against the
    potential model straddle it; the law's prediction there meets the tolerance."""
    pot, sph = runs
    err = dict(zip(sph.resolution.astype(int), np.abs(sph.A_80d / pot.A_80d - 1.0)))
    coarse, fine = bracket
    assert err[coarse] > tolerance > err[fine]
    ny, text, predicted = sized_resolution("sph", tolerance, seed_scene)
    assert coarse < ny <= fine and predicted <= tolerance and "within tolerance" in text
    law = convergence_laws()["sph"]
    beta_d = seed_scene.wave.decay * seed_scene.depth
    assert ny == math.ceil(beta_d / (tolerance / law["C"]) ** (1.0 / law["p"]))


def test_sph_sizing_at_one_percent_stops_at_ny_16_and_says_what_it_would_need(runs, seed_scene):
    pot, sph = runs
    law = convergence_laws()["sph"]
    beta_d = seed_scene.wave.decay * seed_scene.depth
    ny, text, predicted = sized_resolution("sph", 0.01, seed_scene)
    wanted = math.ceil(beta_d / (0.01 / law["C"]) ** (1.0 / law["p"]))
    assert ny == 16 and wanted > 64                           # first order: 1 % is far beyond the runs
    assert f"would need ny = {wanted}" in text and "beyond ny = 64" in text
    measured = abs(sph.A_80d.iloc[-1] / pot.A_80d - 1.0)     # ny = 16: 8.2 %
    assert predicted == pytest.approx(measured, rel=0.05)


def test_chooser_and_sizing_read_one_sph_law(flume, seed_scene):
    """On a gap scene without the leak model SPH is the only model that holds the gap's flow; at 1 % its
    error at the ny the sizing picks (the law's prediction at ny = 16) is past the tolerance and the
    reason says so."""
    gap = make_scene(flume, "rayleigh", "gm", 0.3, 0.3, gap=0.005)
    error = model_error("sph", gap)
    plan = plan_twin(gap, alternatives=True, leak=False)
    assert plan.model == "sph" and plan.resolution == 16
    assert error == pytest.approx(plan.predicted_error) == pytest.approx(predicted_error("sph", 16, gap))
    assert f"{error:.1%}" in plan.reason and "no model that holds this scene meets the tolerance 0.01" in plan.reason
    # with the leak model refused no fast model holds the gap; allowed, they are costed with its error
    assert plan.alternatives == ()
    others = {o["model"]: o for o in plan_twin(gap, "sph", alternatives=True).alternatives}
    assert set(others) == {"sgn", "potential"} and all(o["leak_error"] for o in others.values())
    # a loose tolerance that SPH's law meets: SPH is chosen for the flow field without the caveat
    loose = dataclasses.replace(seed_scene, tolerance=0.2)
    model, reason = choose_model(loose, flow_field=True)
    assert model == "sph" and "meets the tolerance" not in reason
    assert model_error("sph", loose) <= 0.2
    # on the seed scene, SPH's error as an alternative is the law's at its sized ny
    alt = {o["model"]: o for o in plan_twin(seed_scene, alternatives=True).alternatives}["sph"]
    assert alt["resolution"] == 16 and alt["model_error"] == pytest.approx(error)
    # a given ny is read where it is
    assert model_error("sph", seed_scene, resolution=8) == pytest.approx(predicted_error("sph", 8, seed_scene))


def test_the_registry_holds_each_models_error_laws():
    from labwave.twin.models import MODELS

    sph = MODELS["sph"].error_laws()
    assert sph["model_error"]["reference"] == "potential" and "potential" in sph["metric"]
    assert MODELS["sgn"].error_laws()["model_error"]["reference"] == "potential"
    assert "model_error" not in MODELS["potential"].error_laws()    # the reference itself
