"""The potential model's grid law per ε: each stored law bounds the refinement runs it was fitted to
(recomputed here from their raw amplitudes against each scene's finest run, in
docs/validation/potential_refinement.csv and potential_refinement_scenes.csv), and the sizing reads it
at a scene's ε (interpolated between the measured ε, the nearest one's beyond them, said so)."""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from labwave.twin.scene import make_scene
from labwave.twin.sizing import convergence_laws, extrapolation_note, grid_law, potential_settings, predicted_error, \
    sized_resolution

VALIDATION = Path(__file__).resolve().parents[2] / "docs" / "validation"


def _runs() -> pd.DataFrame:
    seed = pd.read_csv(VALIDATION / "potential_refinement.csv").assign(depth=0.3, epsilon=0.3)
    seed = seed.rename(columns={"A_80d_over_target": "A_last_over_target"})
    scenes = pd.read_csv(VALIDATION / "potential_refinement_scenes.csv")
    cols = ["depth", "epsilon", "points_per_depth", "beta_dx", "A_last_over_target"]
    return pd.concat([seed[cols], scenes[cols]], ignore_index=True)


def test_each_law_bounds_every_run_it_was_fitted_to():
    runs = _runs()
    laws = {law["epsilon"]: law for law in convergence_laws()["potential"]["by_epsilon"]}
    assert sorted(laws) == sorted(runs.epsilon.unique()) == [0.1, 0.3, 0.6]
    for (depth, eps), scene in runs.groupby(["depth", "epsilon"]):
        scene = scene.sort_values("points_per_depth")
        law = laws[eps]
        _, finest, own, order = next(r for r in law["references"] if r[0] == depth)
        a, n = scene.A_last_over_target.to_numpy(), scene.points_per_depth.to_numpy()
        assert finest == n[-1]
        if own != 0.0:
            # the converged answer is Richardson's from the three finest runs at the stored order
            h = 1.0 / n[-3:]
            assert (a[-1] - a[-2]) / (a[-2] - a[-3]) == pytest.approx(
                (h[1] ** order - h[2] ** order) / (h[0] ** order - h[1] ** order), rel=1e-2)
            richardson = a[-1] + (a[-1] - a[-2]) * h[2] ** order / (h[1] ** order - h[2] ** order)
            assert a[-1] * (1.0 + own) == pytest.approx(richardson, rel=1e-5)
        error = np.abs(a[:-1] / (a[-1] * (1.0 + own)) - 1.0)
        bound = law["C"] * scene.beta_dx.to_numpy()[:-1] ** law["p"]
        assert np.all(error <= bound * (1 + 1e-5)), (depth, eps)
    # the envelope is tight but for the margin between runs: some run of each ε lies on the bound over it
    for eps, law in laws.items():
        tight = max(e / (law["C"] * b ** law["p"]) for _, _, b, e in law["points"])
        assert tight == pytest.approx(1.0 / law["between_runs"], rel=2e-4)   # stored to 4 digits
        # the margin is the largest excess of a run over the log-log line through its neighbours
        excess = 1.0
        for d in {pt[0] for pt in law["points"]}:
            b, e = np.array([[pt[2], pt[3]] for pt in law["points"] if pt[0] == d]).T
            for i in range(1, len(e) - 1):
                line = e[i - 1] * (b[i] / b[i - 1]) ** (np.log(e[i + 1] / e[i - 1]) / np.log(b[i + 1] / b[i - 1]))
                excess = max(excess, e[i] / line)
        assert law["between_runs"] == pytest.approx(excess, rel=1e-4) and law["between_runs"] >= 1.0


def test_the_law_is_read_at_the_scenes_epsilon(flume):
    laws = convergence_laws()
    stored = {law["epsilon"]: law for law in laws["potential"]["by_epsilon"]}
    for eps in (0.1, 0.3, 0.6):
        law = grid_law("potential", make_scene(flume, "rayleigh", "gm", 0.3, eps))
        assert law["C"] == pytest.approx(stored[eps]["C"]) and law["p"] == pytest.approx(stored[eps]["p"])
    # between two measured ε the predicted error's logarithm is linear in ε at a fixed βΔx
    mid = make_scene(flume, "rayleigh", "gm", 0.3, 0.45)
    law = grid_law("potential", mid)
    bdx = 0.2
    ends = [stored[e]["C"] * bdx ** stored[e]["p"] for e in (0.3, 0.6)]
    assert law["C"] * bdx ** law["p"] == pytest.approx(np.sqrt(ends[0] * ends[1]), rel=1e-9)
    # beyond the measured ε: the nearest law, and the sizing says it extrapolates
    steep = make_scene(flume, "rayleigh", "gm", 0.3, 0.7)
    assert grid_law("potential", steep)["C"] == pytest.approx(stored[0.6]["C"])
    assert "outside the 0.1-0.6" in extrapolation_note("potential", 4.0, steep)
    assert "outside the 0.1-0.6" in sized_resolution("potential", 0.01, steep)[1]
    assert "outside the 0.1-0.6" not in sized_resolution("potential", 0.01, mid)[1]
    assert extrapolation_note("potential", 4.0, mid).find("ε =") < 0


@pytest.mark.parametrize("epsilon", [0.1, 0.3, 0.6])
@pytest.mark.parametrize("tolerance", [1e-2, 1e-3])
def test_sized_resolution_is_the_cheapest_within_the_tolerance(flume, epsilon, tolerance):
    scene = make_scene(flume, "rayleigh", "gm", 0.3, epsilon, tolerance=tolerance)
    ppd, text, predicted = sized_resolution("potential", tolerance, scene)
    assert predicted == pytest.approx(predicted_error("potential", ppd, scene))
    law = grid_law("potential", scene)
    assert predicted <= tolerance
    # one step coarser or finer, with its own levels and time step, would not meet it or would cost more
    # (the steps coarser than the coarsest run measured are not tried)
    chosen = potential_settings(tolerance, scene)
    for other in (ppd - 0.25, ppd + 0.25):
        if other >= scene.wave.decay * scene.depth / law["beta_dx_max"]:
            beside = potential_settings(tolerance, scene, resolution=other)
            assert not beside.within or beside.relative_cost >= chosen.relative_cost
    assert f"at ε = {epsilon:g}" in text
