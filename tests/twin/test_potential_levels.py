"""The potential model's levels over the depth: the stored level errors are the largest changes of the
study's runs (docs/validation/potential_levels.csv) against their reference levels, recomputed here from
the raw amplitudes, and their stored costs the median wall time per node and step of the same runs (the
joint sizing of grid, levels and time step is tests/twin/test_potential_settings.py)."""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from labwave.errors import ConfigError

from labwave.twin.sizing import convergence_laws, level_error

RUNS = Path(__file__).resolve().parents[2] / "docs" / "validation" / "potential_levels.csv"

def test_stored_level_errors_are_the_largest_changes_of_the_study_runs():
    runs = pd.read_csv(RUNS)
    law = convergence_laws()["potential"]["levels"]
    reference = runs.levels.max()
    assert law["reference"] == reference
    gauges = runs.set_index(["epsilon", "points_per_depth", "levels"])
    for n, stored in law["error"].items():
        sel = runs[runs.levels == int(n)]
        # the last gauge's change, recomputed from the amplitudes, is within the stored largest change
        ref = gauges.loc[[(e, p, reference) for e, p in zip(sel.epsilon, sel.points_per_depth)]]
        last = np.abs(sel.A_last_over_target.to_numpy() / ref.A_last_over_target.to_numpy() - 1.0)
        assert np.all(last <= stored * (1 + 1e-5))   # stored to 6 digits
        assert stored == pytest.approx(sel.level_error.max(), rel=1e-5)
    # more levels, less error: the spectral vertical converges
    errors = [law["error"][n] for n in sorted(law["error"], key=int)]
    assert np.all(np.diff(errors) < 0)


def test_stored_level_costs_are_the_study_runs_wall_per_node_and_step():
    runs = pd.read_csv(RUNS)
    law = convergence_laws()["potential"]["levels"]
    per = runs.wall_s / (runs.nodes * runs.steps)
    fewest = runs.levels.min()
    for n, stored in law["relative_cost"].items():
        ratios = [per[(runs.levels == int(n)) & (runs.epsilon == e) & (runs.points_per_depth == p)].iloc[0]
                  / per[(runs.levels == fewest) & (runs.epsilon == e) & (runs.points_per_depth == p)].iloc[0]
                  for e, p in runs[runs.levels == int(n)][["epsilon", "points_per_depth"]].itertuples(index=False)]
        assert stored == pytest.approx(np.median(ratios), abs=1e-3)
    # more levels cost more per node and step (the band's LU grows as (levels − 2)²)
    costs = [law["relative_cost"][n] for n in sorted(law["relative_cost"], key=int)]
    assert np.all(np.diff(costs) > 0)


def test_level_error_of_an_unmeasured_count_is_the_next_fewer_measured_counts():
    """7 levels take 6's error, 10 take 8's (larger: a bound); fewer than the fewest measured are refused."""
    laws = {"potential": {"levels": {"reference": 12, "error": {"5": 2e-3, "6": 3e-4, "8": 7e-5}}}}
    assert level_error(6, laws=laws) == 3e-4 and level_error(12, laws=laws) == 0.0
    assert level_error(7, laws=laws) == 3e-4 and level_error(10, laws=laws) == 7e-5
    with pytest.raises(ConfigError, match=r"4 levels is fewer than the fewest measured \(5"):
        level_error(4, laws=laws)


def test_level_error_is_read_at_the_scenes_epsilon(flume):
    from labwave.twin.scene import make_scene

    runs = pd.read_csv(RUNS)
    law = convergence_laws()["potential"]["levels"]
    for entry in law["by_epsilon"]:
        at_eps = runs[runs.epsilon == entry["epsilon"]]
        scene = make_scene(flume, "rayleigh", "gm", 0.3, entry["epsilon"])
        for n, stored in entry["error"].items():
            assert stored == pytest.approx(at_eps[at_eps.levels == int(n)].level_error.max(), rel=1e-5)
            assert level_error(int(n), scene) == pytest.approx(stored, rel=1e-9)
            assert stored <= law["error"][n]                     # the largest over every ε bounds each ε's
    # between two measured ε the logarithm is linear in ε; beyond them the nearest ε's
    by_eps = {e["epsilon"]: e["error"]["6"] for e in law["by_epsilon"]}
    mid = make_scene(flume, "rayleigh", "gm", 0.3, 0.45)
    assert level_error(6, mid) == pytest.approx(np.sqrt(by_eps[0.3] * by_eps[0.6]), rel=1e-9)
    assert level_error(6, make_scene(flume, "rayleigh", "gm", 0.3, 0.7)) == pytest.approx(by_eps[0.6])
    assert level_error(6) == law["error"]["6"]
