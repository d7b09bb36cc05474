"""The closed loop (labwave.tuning.correct) on a synthetic lab that responds unlike the correction's twin.

The "lab" is the SGN twin on a scene cut to the first gauge, with an effect the
correction's model does not contain (the gauges read 0.93 of the surface; or the
piston makes 0.95 of each demanded excursion); the correction takes its slope from
the plain SGN twin (model="sgn": seconds, where the default, the twin's choice, is the
potential model). The full set (ε = 0.1, 0.3, 0.6, two theories, the potential
model as the lab) is benchmarks/studies/correction_study.py.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from labwave.errors import ConfigError, IngestError, LimitError
from labwave.gauges.schema import make_gauge_dataset
from labwave.tuning import correct_drive, read_tuned_drive, synthetic_lab, tuned_programme, write_correction
from labwave.wavemaker import max_feasible_epsilon, read_drive_file, violations, write_drive_file

FIRST = [("WG1", 3.0)]


def _loop(tmp_path, flume, theory, method, eps, *, response=1.0, paddle_gain=1.0, steps=2):
    """Measured error of the first gauge after each step (index 0: the uncorrected drive), and the corrections."""
    path = tmp_path / "drive0.csv"
    write_drive_file(tuned_programme(flume, theory, method, 0.3, eps), path)
    errors, corrections = [], []
    for k in range(steps + 1):
        lab = synthetic_lab(path, gauges=FIRST, response=response, paddle_gain=paddle_gain)
        c = correct_drive(lab, path, model="sgn")
        errors.append(c.measured_error)
        corrections.append(c)
        path = tmp_path / f"drive{k + 1}.csv"
        write_correction(c, path)
    return errors, corrections


def test_two_steps_reach_the_target_in_a_lab_with_a_gauge_response(tmp_path, flume):
    errors, steps = _loop(tmp_path, flume, "rayleigh", "gm", 0.3, response=0.93)
    assert errors[0] < -0.06  # the lab reads 7 % low of a wave the twin makes at the target
    assert abs(errors[1]) < 0.01
    assert abs(errors[2]) < 0.003
    assert [s.step for s in steps] == ["newton", "secant", "secant"]
    # the secant's slope is the lab's own, from the two runs the drive files carry
    eps0, eps1 = steps[0].drive.epsilon_drive, steps[1].drive.epsilon_drive
    lab_slope = (steps[1].pulse.amplitude - steps[0].pulse.amplitude) / (eps1 - eps0)
    assert steps[1].slope == pytest.approx(lab_slope, rel=1e-6)
    # the twin's slope is the twin's (no 0.93 in it): the lab's is 0.93 of it, to the nonlinearity
    assert lab_slope / steps[0].slope == pytest.approx(0.93, abs=0.02)
    assert steps[1].sensitivity is None and steps[0].sensitivity is not None
    assert steps[1].iteration == 2


@pytest.mark.slow
def test_two_steps_reach_the_target_with_a_paddle_that_falls_short(tmp_path, flume):
    errors, steps = _loop(tmp_path, flume, "grimshaw", "mmtm", 0.1, paddle_gain=0.95)
    assert errors[0] < -0.04
    assert abs(errors[1]) < 0.01
    assert abs(errors[2]) < 0.003
    header = read_drive_file(tmp_path / "drive2.csv").header
    assert float(header["target_amplitude_m"]) == pytest.approx(0.03)
    assert header["correction_gauge"] == "WG1"
    # the corrected drive is the theory's at the new ε: its stroke is the theory's stroke there
    assert float(header["epsilon"]) == pytest.approx(steps[1].epsilon_drive, rel=1e-5)


def test_a_correction_past_a_limit_is_refused_with_the_largest_feasible_offered(tmp_path, flume):
    path = tmp_path / "drive.csv"
    write_drive_file(tuned_programme(flume, "rayleigh", "gm", 0.3, 0.3), path)
    t = np.arange(0, 20, 1 / flume.sample_rate)
    lab = _record(0.083 / np.cosh(1.5 * (t - 8.0)) ** 2, flume, t)  # 8 % short of the drive's 90 mm
    slow = dataclasses.replace(flume, max_velocity=0.55)  # R GM at ε = 0.3 peaks at 0.48 m/s
    with pytest.raises(LimitError) as err:
        correct_drive(lab, path, target_amplitude=0.12, flume=slow, model="sgn")
    best = max_feasible_epsilon(slow, "rayleigh", "gm", 0.3)
    assert err.value.limit == "velocity" and 0.3 < best < 0.4
    assert err.value.limit in ("stroke", "velocity", "acceleration")
    assert f"breaks the {err.value.limit} limit" in str(err.value)
    assert "largest feasible correction is ε_drive" in str(err.value)
    assert err.value.max_feasible_epsilon == pytest.approx(best, abs=2e-3)
    taken = correct_drive(lab, path, target_amplitude=0.12, flume=slow, largest_feasible=True,
                          model="sgn")
    assert taken.epsilon_drive == pytest.approx(err.value.max_feasible_epsilon, rel=1e-9)
    assert math.isfinite(taken.clipped_from) and taken.clipped_from > taken.epsilon_drive
    assert not violations(taken.programme)
    assert max(taken.margins.values()) == pytest.approx(1.0, abs=2e-3)


def _record(eta_wg1, flume, t):
    return make_gauge_dataset(np.vstack([eta_wg1, np.zeros_like(eta_wg1)]), t, ["WG1", "WG4"], [3.0, 24.0],
                              depth=0.3, sample_rate_hz=flume.sample_rate, source="synthetic")


def test_a_recording_without_a_clear_pulse_is_refused(tmp_path, flume):
    path = tmp_path / "drive.csv"
    write_drive_file(tuned_programme(flume, "rayleigh", "gm", 0.3, 0.3), path)
    t = np.arange(0, 20, 1 / flume.sample_rate)
    rng = np.random.default_rng(1)
    quiet = _record(1e-3 * rng.standard_normal(t.size), flume, t)
    with pytest.raises(IngestError, match="no clear pulse at gauge WG1.*noise deviations"):
        correct_drive(quiet, path)
    pulse = 0.085 / np.cosh(1.5 * (t - 19.9)) ** 2  # cut off at its crest
    with pytest.raises(IngestError, match="ends before the pulse has fallen to half its crest"):
        correct_drive(_record(pulse, flume, t), path)
    with pytest.raises(IngestError, match="no clear pulse at gauge WG4.*no crest above still water"):
        correct_drive(_record(pulse, flume, t), path, gauge="WG4")
    small = 0.01 / np.cosh(1.5 * (t - 8)) ** 2
    with pytest.raises(IngestError, match="11% of the target"):
        correct_drive(_record(small, flume, t), path)
    with pytest.raises(ConfigError, match="no gauge 'WG9'; its gauges are WG1, WG4"):
        correct_drive(_record(small, flume, t), path, gauge="WG9")
    with pytest.raises(ConfigError, match="no gauge within"):
        correct_drive(_record(small, flume, t), path, x=12.0)


def test_a_drive_file_labwave_cannot_rebuild_is_refused(tmp_path, flume):
    path = tmp_path / "drive.csv"
    write_drive_file(tuned_programme(flume, "rayleigh", "gm", 0.3, 0.3), path)
    text = "\n".join(line for line in path.read_text().splitlines() if not line.startswith("# theory:"))
    bad = tmp_path / "foreign.csv"
    bad.write_text(text + "\n")
    with pytest.raises(IngestError, match="foreign.csv.*no 'theory'"):
        read_tuned_drive(bad)


def test_the_incident_pulse_is_measured_not_a_later_reflection(tmp_path, flume):
    from labwave.tuning import gauge_pulse

    t = np.arange(0, 30, 1 / flume.sample_rate)
    eta = 0.085 / np.cosh(1.5 * (t - 8.0)) ** 2 + 0.088 / np.cosh(1.5 * (t - 22.0)) ** 2  # a higher echo
    pulse = gauge_pulse(_record(eta, flume, t), target_amplitude=0.09)
    assert pulse.arrival == pytest.approx(8.0, abs=0.02)
    assert pulse.amplitude == pytest.approx(0.085, rel=1e-3)
