"""The loop in the twin alone, as ``labwave sweep --job correct`` runs it."""

from __future__ import annotations

import pytest

from labwave.sweep import run_case
from labwave.sweep.cases import Case


def test_sweep_job_correct_runs_the_loop_and_reports_each_step():
    case = Case(theory="rayleigh", method="gm", depth=0.3, epsilon=0.3, gap=0.0, model="sgn", resolution=None)
    ds = run_case(case, job="correct")
    # Rayleigh's wave is exact in SGN and GM moves the paddle with its depth-averaged velocity, so the first
    # run's wave at 10 d is within 1 % of the target (the paddle's start is not exact); the loop takes it there
    assert abs(ds["correct_error_0"].item()) < 0.01
    # regression pin: the code's own earlier first run, 0.6 % low
    assert ds["correct_error_0"].item() == pytest.approx(-0.006, abs=0.003)
    assert abs(ds["correct_error_1"].item()) < 1e-3
    assert abs(ds["correct_error_2"].item()) < 1e-4
    assert ds["correct_epsilon_drive"].item() > 0.3
    # the dataset is the last run's, with the analysis of every gauge
    assert ds.sizes["gauge"] == 4 and "amplitude_m" in ds
    assert ds["amplitude_m"].values[0] == pytest.approx(0.09, rel=1e-3)
