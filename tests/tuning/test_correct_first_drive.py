"""The loop's first drive on a calibrated profile (labwave.tuning.correct.first_drive): the calibrated twin inverted
for ε_drive, no lab run behind it; then the lab's run of it and one Newton step from that run.

The profile's calibration is a servo gain of 0.94 (tests/tuning/conftest.py); the twin is SGN at 2 cells per depth,
cut to WG1 (3 m). The plants are SGN with that servo gain, with and without a gauge response the calibration does
not know, so that every figure asserted has an independent value: the twin's own run at the drive found, the
plant's run of it, and the error one Newton step leaves on a plant that reads r of the twin's surface,
−(1 − r)² (the Newton step on the twin's slope s from a run r·T short moves A_plant by r·s·Δε = r(1 − r)T).
"""

from __future__ import annotations

import dataclasses

import pytest

from labwave.analysis.pulse import main_pulse
from labwave.errors import ConfigError
from labwave.flume import load_flume
from labwave.tuning import (
    correct_drive,
    first_drive,
    read_tuned_drive,
    synthetic_lab,
    tuned_programme,
    tuned_trajectory,
    write_correction,
    write_first_drive,
)
from labwave.tuning.correct import INVERSION_TOLERANCE
from labwave.wavemaker import read_drive_file, write_drive_file

FLUME = "iitb_hr_wallingford"
WG1 = [("WG1", 3.0)]
RES = 2
EPS = 0.3
KNOWN_GAIN = 0.94
"""The servo gain of the profile's calibration (tests/tuning/conftest.py) and the plants' [-]."""


@pytest.fixture(scope="module")
def theory_drive(tmp_path_factory):
    path = tmp_path_factory.mktemp("first_drive") / "drive0.csv"
    write_drive_file(tuned_programme(load_flume(FLUME), "rayleigh", "gm", 0.3, EPS), path)
    return path


@pytest.fixture(scope="module")
def first(theory_drive, gain_profile):
    """The first drive from the calibrated SGN twin (3 twin runs)."""
    return first_drive(theory_drive, flume=gain_profile, model="sgn", resolution=RES)


def _twin_at(epsilon_drive, *, servo_gain):
    """SGN's amplitude at WG1 on the UNcalibrated profile with ``servo_gain`` given: the twin run written out."""
    from labwave.twin import make_scene, run_twin

    scene = make_scene(load_flume(FLUME), "rayleigh", "gm", 0.3, EPS, gauges=WG1, resolution=RES,
                       servo_gain=servo_gain)
    scene = dataclasses.replace(scene, trajectory=tuned_trajectory("rayleigh", "gm", 0.3, epsilon_drive))
    ds = run_twin(scene, "sgn", progress=False)
    return main_pulse(ds["time"].values, ds["eta"].values[0]).amplitude


def _plant(drive, response):
    return synthetic_lab(drive, flume=FLUME, gauges=WG1, response=response, paddle_gain=KNOWN_GAIN, resolution=RES)


def test_the_first_drive_is_the_calibrated_twins_inverse(first, gain_profile, tmp_path):
    assert load_flume(gain_profile).calibration.value("servo_gain") == KNOWN_GAIN
    target = EPS * 0.3
    assert first.gauge == "WG1" and first.model == "sgn"
    assert abs(first.predicted_error) <= INVERSION_TOLERANCE
    assert 2 <= len(first.runs) <= 5
    # the twin's amplitude at the drive found, run again by hand with the gain set on an uncalibrated profile
    assert first.predicted_amplitude == pytest.approx(_twin_at(first.epsilon_drive, servo_gain=KNOWN_GAIN), rel=1e-9)
    # ... and the ideal (gain 1) twin at that drive overshoots: the calibration is in the inverse
    assert _twin_at(first.epsilon_drive, servo_gain=1.0) / target - 1.0 > 0.04
    # the prediction's uncertainty: σ = |d ln A / d gain| × SE of the gain (one parameter)
    cal = load_flume(gain_profile).calibration
    assert first.prediction_sigma == pytest.approx(abs(cal.amplitude_sensitivity[0][0]) * cal.standard_error("gain"),
                                                   rel=1e-12)
    assert first.prediction_sigma > 0
    out = tmp_path / "drive1.csv"
    write_first_drive(first, out)
    header = read_drive_file(out).header
    assert float(header["epsilon"]) == pytest.approx(first.epsilon_drive, rel=1e-5)
    assert header["correction_iteration"] == "0" and header["correction_gauge"] == "WG1"
    assert float(header["target_amplitude_m"]) == pytest.approx(target)
    back = read_tuned_drive(out, flume=gain_profile)
    assert back.iteration == 0 and back.target_amplitude == pytest.approx(target)


def test_the_plants_first_run_and_one_newton_step_from_it(first, gain_profile, tmp_path):
    drive1 = tmp_path / "drive1.csv"
    write_first_drive(first, drive1)
    # a plant that is the calibrated twin: its first run is on the target (the record's sampling only)
    exact = correct_drive(_plant(drive1, 1.0), drive1, flume=gain_profile, model="sgn", resolution=RES)
    assert abs(exact.measured_error) < 1e-3
    # a plant whose gauges read 0.95 of it: the first run is 5 % short, one Newton step leaves −(1 − 0.95)²
    r = 0.95
    step = correct_drive(_plant(drive1, r), drive1, flume=gain_profile, model="sgn", resolution=RES)
    assert step.step == "newton" and step.iteration == 1
    assert step.measured_error == pytest.approx(r - 1.0, abs=1e-3)
    drive2 = tmp_path / "drive2.csv"
    write_correction(step, drive2)
    after = correct_drive(_plant(drive2, r), drive2, flume=gain_profile, model="sgn", resolution=RES)
    assert after.measured_error == pytest.approx(-(1.0 - r) ** 2, abs=3e-4)
    # the plant's own slope over the step (the secant) is r of the twin's, to the curvature of A(ε_drive)
    assert after.step == "secant"
    assert after.slope / step.slope == pytest.approx(r, abs=5e-3)


def test_an_uncalibrated_profile_has_no_first_drive(theory_drive):
    with pytest.raises(ConfigError, match=r"iitb_hr_wallingford.*no \[calibration\].*labwave calibrate"):
        first_drive(theory_drive, model="sgn", resolution=RES)


def test_the_first_drive_gauge_must_be_the_profiles(theory_drive, gain_profile):
    with pytest.raises(ConfigError, match="no gauge 'WG9'; its gauges are WG1"):
        first_drive(theory_drive, flume=gain_profile, gauge="WG9", model="sgn", resolution=RES)


def test_a_first_drive_past_a_limit_is_refused_or_the_largest_feasible_taken(theory_drive, gain_profile, first):
    from labwave.errors import LimitError
    from labwave.wavemaker import violations

    # R GM at ε = 0.3 peaks at 0.451 m/s; the 0.94 servo's drive (ε_drive ≈ 0.325) at 0.484 m/s, past 0.47 m/s
    slow = dataclasses.replace(load_flume(gain_profile), max_velocity=0.47)
    assert violations(first.drive.programme(first.epsilon_drive)) == []
    with pytest.raises(LimitError, match="correction refused.*where the calibrated twin gives 90.000 mm at WG1.*"
                                         "breaks the velocity limit.*largest feasible correction is ε_drive"):
        first_drive(theory_drive, flume=slow, model="sgn", resolution=RES)
    taken = first_drive(theory_drive, flume=slow, model="sgn", resolution=RES, largest_feasible=True)
    assert taken.clipped_from == pytest.approx(first.epsilon_drive, rel=1e-12)
    assert EPS < taken.epsilon_drive < first.epsilon_drive
    assert not violations(taken.programme)
    assert max(taken.margins.values()) == pytest.approx(1.0, abs=2e-3)
    # its amplitude is the twin's own run at the clipped drive, short of the target
    assert taken.runs[-1] == (taken.epsilon_drive, taken.predicted_amplitude)
    assert taken.predicted_amplitude == pytest.approx(_twin_at(taken.epsilon_drive, servo_gain=KNOWN_GAIN), rel=1e-9)
    assert taken.predicted_error < -0.01
    assert "largest feasible drive is taken" in taken.note()


def test_the_note_says_when_the_twin_is_not_the_calibrations(first):
    # the calibration (conftest) was fitted on SGN at 2, as this twin runs: nothing to say
    assert first.calibration_twin == ("sgn", 2.0) and not first.twin_differs
    assert "note: the calibration was fitted on" not in first.note()
    other = dataclasses.replace(first, resolution=3.0)
    assert other.twin_differs
    assert ("note: the calibration was fitted on sgn at 2, this twin is sgn at 3: their difference is in neither "
            "the prediction nor its ± (--model sgn --ny 2 matches the calibration)") in other.note()
