"""The optimiser's measure and its verdict (labwave.tuning.optimise); the search itself is slow."""

from __future__ import annotations

import numpy as np
import pytest

from labwave.analysis.pulse import tail_ratio
from labwave.theory import get_theory
from labwave.tuning.optimise import Candidate, judge, optimise_drive

WAVE = get_theory("exact").from_epsilon(0.3, 0.3)


def _record(trailing=0.0):
    t = np.arange(0.0, 20.0, 1 / 80)
    eta = WAVE.eta(WAVE.celerity * (t - 6.0))
    eta = eta + trailing * WAVE.amplitude * np.exp(-((t - 9.0) / 0.4) ** 2)
    return t, eta


def test_tail_ratio_sees_nothing_behind_an_exact_wave_and_a_trailing_trough_at_its_depth():
    t, eta = _record()
    assert tail_ratio(t, eta, WAVE) < 1e-4
    t, eta = _record(-0.004)  # a trough of 0.4 % of A, below labwave.analysis's 0.2 %·A floor twice over
    assert tail_ratio(t, eta, WAVE) == pytest.approx(0.004, rel=0.02)


def _cand(label, tail, error=0.0):
    return Candidate(label=label, theory="fenton", method="gm", epsilon_drive=0.3, coefficients=(),
                     amplitude_10d=0.09 * (1 + error), amplitude_80d=0.09, amplitude_error=error, tail_ratio=tail,
                     trailing_ratio=float("nan"), margins={}, resolution=2.0)


THEORIES = [_cand("R GM", 0.018), _cand("F GM", 0.0019), _cand("G GM", 0.0023), _cand("B GM", float("nan"))]


def test_judge_sends_the_optimum_only_when_it_beats_the_best_theory_drive():
    beat, best, message = judge(_cand("optimised", 0.0003), THEORIES)
    assert beat and best.label == "optimised" and "0.16 of the best theory drive's (F GM" in message
    beat, best, message = judge(_cand("optimised", 0.0025), THEORIES)
    assert not beat and best.label == "F GM" and "could not beat" in message and "returning F GM" in message
    beat, best, message = judge(_cand("optimised", 0.0003, error=0.015), THEORIES)
    assert not beat and best.label == "F GM" and "+1.50% of the target" in message
    beat, best, message = judge(_cand("optimised", 0.0003), THEORIES, feasible=False)
    assert not beat and "breaks a limit" in message


@pytest.mark.slow
def test_a_short_search_makes_a_purer_wave_at_the_target_amplitude(flume):
    """Two shape modes, seven runs of the potential twin at 2 points per depth (minutes)."""
    result = optimise_drive(flume, "fenton", "gm", 0.3, 0.3, modes=2, stages=((2.0, 7),), theories=THEORIES)
    start = result.stages[0]
    assert start["evaluations"] <= 7
    assert abs(result.optimised.amplitude_error) < 0.002 < abs(start["start_amplitude_error"])  # F GM: -0.5 %
    # measured: 1.93e-3 -> 1.59e-3 (0.82) with two modes in 7 runs, the amplitude error -0.50 % -> < 0.2 %
    # (the five modes of the default search reach 0.1 of it: docs/lab_loop.md)
    assert result.optimised.tail_ratio < 0.9 * start["start_tail_ratio"]
    # the verdict is against the theory drives given (F GM's 1.9e-3 here)
    assert result.beat == (result.optimised.tail_ratio < 0.0019)


def test_the_cli_refuses_stages_it_cannot_read(tmp_path, capsys):
    from labwave.cli import main

    assert main(["optimise", "--epsilon", "0.3", "--stages", "2-14", "--output", str(tmp_path / "d.csv")]) == 2
    assert "--stages '2-14'" in capsys.readouterr().err
    assert not (tmp_path / "d.csv").exists()
