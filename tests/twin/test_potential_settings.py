"""The potential model's grid, levels and time step sized together (labwave.twin.sizing.potential_settings).

On synthetic laws the choice is the least-cost one a brute-force search over grids, levels and CFL finds,
and its predicted error is the sum of the three laws' terms; on the stored laws the time-step law bounds
every run of its study (docs/validation/potential_time_step.csv, recomputed from the raw amplitudes), its
longest CFL is below every CFL that diverged there, and the sized runs of the sizing check
(docs/validation/potential_sizing_check.csv, benchmarks/studies/potential_sizing_check.py) landed within
their predicted error (recomputed) of each scene's Richardson-extrapolated 12-level reference, with that
reference's own bound added; with the walls' losses the time law still bounds its runs
(potential_time_step_walls.csv); a level count given alone is read as the next fewer measured one."""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from labwave.errors import ConfigError

from labwave.twin.potential import size_potential
from labwave.twin.scene import make_scene
from labwave.twin.sizing import POTENTIAL_BUDGET, convergence_laws, potential_settings, predicted_error, sized_resolution, time_error, \
    time_law

VALIDATION = Path(__file__).resolve().parents[2] / "docs" / "validation"

LAWS = {"potential": {"metric": "m", "C": 0.2, "p": 4.0, "beta_d": 0.8, "beta_dx_max": 0.4,
                      "beta_dx_min_fitted": 0.1, "measured_by": "x", "date": "d",
                      "levels": {"reference": 12, "error": {"5": 2e-3, "6": 3e-4, "8": 7e-5},
                                 "relative_cost": {"5": 1.0, "6": 1.8, "8": 4.0, "12": 11.0}, "measured_by": "y"},
                      "time_step": {"reference_cfl": 0.5, "max_cfl": 1.0, "measured_by": "z",
                                    "by_epsilon": [{"epsilon": 0.3, "C": 0.2, "r": 4.0, "q": 4.0}]}}}


def _brute_force(tolerance, beta_d):
    """The least cost ppd² × level cost / CFL over ppd in quarters from 2, the levels and CFL in hundredths."""
    best = None
    level = LAWS["potential"]["levels"]
    errors = {**{int(n): e for n, e in level["error"].items()}, 12: 0.0}
    for ppd in np.arange(2.0, 12.0, 0.25):
        bdx = beta_d / ppd
        for n, e in errors.items():
            for cfl in np.arange(0.5, 1.0 + 1e-9, 0.01):
                total = 0.2 * bdx ** 4 + e + 0.2 * bdx ** 4 * (cfl ** 4 - 0.5 ** 4)
                cost = ppd * ppd * level["relative_cost"][str(n)] / cfl
                if total <= tolerance and (best is None or cost < best[0] - 1e-9):
                    best = (cost, ppd, n, round(cfl, 2), total)
    return best


@pytest.mark.parametrize("tolerance", [1e-2, 3e-3, 1e-3, 3e-4])
def test_the_choice_is_the_least_cost_within_the_tolerance(flume, tolerance):
    scene = make_scene(flume, "rayleigh", "gm", 0.3, 0.3, tolerance=tolerance)
    chosen = potential_settings(tolerance, scene, laws=LAWS)
    cost, ppd, levels, cfl, total = _brute_force(POTENTIAL_BUDGET * tolerance, scene.wave.decay * scene.depth)
    assert (chosen.points_per_depth, chosen.levels) == (ppd, levels)
    assert chosen.cfl == pytest.approx(cfl, abs=0.011) and chosen.relative_cost == pytest.approx(cost, rel=0.02)
    bdx = scene.wave.decay * scene.depth / chosen.points_per_depth
    assert chosen.grid_error == pytest.approx(0.2 * bdx ** 4, rel=1e-12)
    assert chosen.time_error == pytest.approx(0.2 * bdx ** 4 * (chosen.cfl ** 4 - 0.5 ** 4), rel=1e-12)
    assert chosen.predicted == pytest.approx(chosen.grid_error + chosen.level_error + chosen.time_error, rel=1e-12)
    assert chosen.within and chosen.predicted <= POTENTIAL_BUDGET * tolerance
    # the twin's sizing reports the same choice and error
    ppd_sized, text, predicted = sized_resolution("potential", tolerance, scene, laws=LAWS)
    assert ppd_sized == chosen.points_per_depth and predicted == chosen.predicted
    assert f"{chosen.levels} levels over the depth, CFL {chosen.cfl:g}" in text


def test_given_knobs_are_kept_and_a_too_coarse_grid_says_so(flume):
    scene = make_scene(flume, "rayleigh", "gm", 0.3, 0.3, tolerance=1e-3)
    assert potential_settings(1e-3, scene, resolution=5.0, laws=LAWS).points_per_depth == 5.0
    fixed = potential_settings(1e-3, scene, resolution=5.0, levels=8, cfl=0.7, laws=LAWS)
    assert (fixed.levels, fixed.cfl) == (8, 0.7)
    coarse = potential_settings(1e-3, scene, resolution=2.0, laws=LAWS)    # grid error alone 1.9e-3
    assert not coarse.within and coarse.cfl == 0.5 and coarse.level_error <= 0.1 * coarse.grid_error
    assert "not met" in coarse.sentence(1e-3)
    assert predicted_error("potential", 2.0, scene, laws=LAWS) == coarse.predicted


def test_time_error_law(flume):
    scene = make_scene(flume, "rayleigh", "gm", 0.3, 0.3)
    bdx = scene.wave.decay * scene.depth / 4.0
    assert time_error(0.5, 4.0, scene, laws=LAWS) == 0.0 == time_error(0.3, 4.0, scene, laws=LAWS)
    assert time_error(1.0, 4.0, scene, laws=LAWS) == pytest.approx(0.2 * bdx ** 4 * (1 - 0.5 ** 4), rel=1e-12)
    assert time_error(1.0, 4.0, scene, laws={"potential": {}}) == 0.0


def test_stored_time_law_bounds_its_study_runs_and_stays_below_divergence(flume):
    runs = pd.read_csv(VALIDATION / "potential_time_step.csv")
    law = convergence_laws()["potential"]["time_step"]
    assert law["max_cfl"] < runs[runs.diverged].cfl.min()
    ran = runs[~runs.diverged.astype(bool)]
    for (depth, eps, ppd), grid in ran.groupby(["depth", "epsilon", "points_per_depth"]):
        scene = make_scene(flume, "rayleigh", "gm", depth, eps)
        reference = grid[grid.cfl == law["reference_cfl"]].A_last_over_target.iloc[0]
        for cfl, a_last in zip(grid.cfl, grid.A_last_over_target):
            change = abs(a_last / reference - 1.0)           # recomputed from the raw amplitudes
            assert change <= time_error(cfl, ppd, scene) * (1 + 1e-3) + 1e-12, (depth, eps, ppd, cfl)
    # RK4: about fourth order in the CFL at every ε
    for entry in law["by_epsilon"]:
        assert 3.5 < entry["q"] < 4.5
    assert time_law(None)["C"] == max(e["C"] for e in law["by_epsilon"])


def test_the_time_law_and_its_cap_hold_with_the_walls_losses_on_the_coarsest_grids(flume):
    """The law was fitted without losses; a default run has the walls' boundary layers (memory modes in
    the same RK4). On the coarsest grids the sizing takes (ε = 0.1 at 1.5 and 2, ε = 0.3 at 2 points per
    depth, 5 levels) with losses: every change against CFL 0.5 within the law, and the cap below every
    CFL seen to diverge, with or without losses (potential_time_step --losses walls)."""
    walls = pd.read_csv(VALIDATION / "potential_time_step_walls.csv")
    lossless = pd.read_csv(VALIDATION / "potential_time_step.csv")
    law = convergence_laws()["potential"]["time_step"]
    assert set(walls.losses) == {"walls"} and walls.cfl.max() > law["max_cfl"]
    diverged = pd.concat([walls[walls.diverged.astype(bool)], lossless[lossless.diverged.astype(bool)]])
    assert law["max_cfl"] < diverged.cfl.min()
    for (depth, eps, ppd), grid in walls.groupby(["depth", "epsilon", "points_per_depth"]):
        scene = make_scene(flume, "rayleigh", "gm", depth, eps)
        # the grids the sizing takes at 1 % and 1e-3 (the coarsest measured and the next)
        reference = grid[grid.cfl == law["reference_cfl"]].A_last_over_target.iloc[0]
        for cfl, a_last in zip(grid.cfl, grid.A_last_over_target):
            assert abs(a_last / reference - 1.0) <= time_error(cfl, ppd, scene) + 1e-12, (depth, eps, ppd, cfl)
    assert {(0.1, 1.5), (0.1, 2.0), (0.3, 2.0)} <= set(zip(walls.epsilon, walls.points_per_depth))


def test_a_run_is_sized_as_the_sizing_says(flume):
    for tolerance in (1e-2, 1e-3):
        scene = make_scene(flume, "rayleigh", "gm", 0.3, 0.3, tolerance=tolerance)
        chosen = potential_settings(tolerance, scene)
        size = size_potential(scene, chosen.points_per_depth)
        assert (size.levels, size.cfl) == (chosen.levels, chosen.cfl)
        assert size_potential(scene, 2.0, levels=10, cfl=0.5).levels == 10


def _check_rows(flume, select):
    runs = pd.read_csv(VALIDATION / "potential_sizing_check.csv")
    runs = runs[runs.independent]                                   # a reference finer than the run
    keys = [(float(d), float(e), float(t)) for d, e, t in zip(runs.depth, runs.epsilon, runs.tolerance)]
    return runs[[select(k) for k in keys]]


def _within(flume, run):
    scene = make_scene(flume, "rayleigh", "gm", run.depth, run.epsilon, tolerance=run.tolerance)
    chosen = potential_settings(run.tolerance, scene)
    # the run is the one the sizing asks for today (else the check must be rerun)
    assert (chosen.points_per_depth, chosen.levels, chosen.cfl) == (run.points_per_depth, run.levels, run.cfl)
    fine, coarse = run.reference_points_per_depth, run.reference_coarse_points_per_depth
    assert run.reference_levels == convergence_laws()["potential"]["levels"]["reference"]
    converged = run.A_last_fine + (run.A_last_fine - run.A_last_coarse) / ((fine / coarse) ** run.richardson_order - 1)
    assert converged == pytest.approx(run.A_last_converged, rel=1e-9)
    bound = abs(run.A_last_fine / converged - 1.0)
    error = abs(run.A_last_over_target / converged - 1.0)
    # the promise is the tolerance; the laws' sum (kept within POTENTIAL_BUDGET of it) may be a little low
    return error + bound <= run.tolerance and error + bound <= chosen.predicted / POTENTIAL_BUDGET


def test_the_sizing_check_runs_landed_within_their_predicted_error(flume):
    """Each sized run of the check is within the error the sizing predicts *now* (recomputed with
    potential_settings, not read from the CSV) of its scene's converged answer — the Richardson extrapolate
    of two 12-level runs at CFL 0.5 (recomputed from their amplitudes) — with the reference's own error
    bound (the whole Richardson correction) added to the measured error, within the tolerance and within
    the prediction over POTENTIAL_BUDGET (the reserve the sizing keeps for the laws' own error)."""
    runs = _check_rows(flume, lambda key: True)
    assert len(runs) >= 7 and set(runs.tolerance) == {1e-2, 1e-3}
    for _, run in runs.iterrows():
        assert _within(flume, run), (run.depth, run.epsilon, run.tolerance)


@pytest.mark.parametrize("levels, read", [(7, 6), (10, 8), (5, 5), (13, None)])
def test_levels_given_alone_take_the_next_fewer_measured_count(flume, levels, read):
    """An unmeasured level count runs with the error of the next fewer measured count (larger: a bound),
    and the sizing text says so; at or above the reference levels the level error is 0."""
    from labwave.twin.potential import size_potential
    from labwave.twin.sizing import level_error

    scene = make_scene(flume, "rayleigh", "gm", 0.3, 0.3)
    size = size_potential(scene, 3.0, levels=levels)       # ran before the joint sizing; refused after it
    assert size.levels == levels
    chosen = potential_settings(scene.tolerance, scene, resolution=3.0, levels=levels)
    if read is None:
        assert chosen.level_error == 0.0
        return
    assert chosen.level_error == level_error(read, scene)
    # the measured errors fall with the count, so the fewer count's error bounds the unmeasured one's
    assert level_error(read, scene) >= level_error(8 if read < 8 else 12, scene)
    text = chosen.sentence(scene.tolerance)
    assert ("not measured" in text) == (read != levels)
    if read != levels:
        assert f"read as {read} levels'" in text


def test_fewer_levels_than_measured_are_refused_naming_the_limit(flume):
    scene = make_scene(flume, "rayleigh", "gm", 0.3, 0.3)
    with pytest.raises(ConfigError, match=r"convergence.json: potential.levels: 4 levels .* fewest measured \(5"):
        size_potential(scene, 3.0, levels=4)


def test_the_sizing_says_when_the_level_and_time_laws_are_extrapolated(flume):
    """ε beyond the levels' and time-step law's measured ε (0.1-0.6), and grids finer than they were
    measured on, are said in the sizing text; inside them nothing is added."""
    from labwave.twin.sizing import extrapolation_note

    inside = make_scene(flume, "rayleigh", "gm", 0.3, 0.3)
    assert "level error is read" not in extrapolation_note("potential", 3.0, inside)
    assert "time-step law is read" not in extrapolation_note("potential", 3.0, inside)
    steep = make_scene(flume, "rayleigh", "gm", 0.3, 0.65)
    note = extrapolation_note("potential", 3.0, steep, levels=5, cfl=0.9)
    assert "the level error is read at ε = 0.65 (measured 0.1-0.6)" in note
    assert "the time-step law is read at ε = 0.65 (measured 0.1-0.6)" in note
    fine = extrapolation_note("potential", 16.0, inside, levels=5, cfl=1.0)
    assert "16 points per depth (measured 1.5-14)" in fine
    assert "the time-step law is read at βΔx" in fine
    text = sized_resolution("potential", 1e-2, steep)[1]
    assert "ε = 0.65 (measured 0.1-0.6)" in text
