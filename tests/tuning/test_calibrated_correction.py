"""``labwave correct`` with a calibrated profile on a plant whose model is not the twin's (issue 29, item 4).

A small case of benchmarks/studies/calibrated_correction.py: the plant is the potential model at 2 points per
depth with a servo gain of 0.94 and one gauge (WG1, 3 m), 0.5 mm noise and 0.1 mm quantisation; the twin is SGN
at 2 cells per depth. SGN's gain is calibrated on the plant's runs at ε = 0.1 and 0.3, the calibrated profile is
written, and one correction step at ε = 0.2 (a target the calibration did not see) is judged by running the
corrected drive on the plant: from the theory's drive, and from the calibrated twin's own drive for the target
(``first_drive``, no plant run before it). Every figure asserted is the plant's, not a stored number.
"""

from __future__ import annotations

import pytest

from labwave.flume import calibrated_profile_text, load_flume
from labwave.gauges.netcdf import write_gauge_dataset
from labwave.tuning import (
    correct_drive,
    first_drive,
    synthetic_lab,
    tuned_programme,
    write_correction,
    write_first_drive,
)
from labwave.tuning.calibrate import calibrate
from labwave.wavemaker import write_drive_file

FLUME = "iitb_hr_wallingford"
GAUGES = [("WG1", 3.0)]
PLANT_GAIN = 0.94
RES = 2


def _plant(drive, seed):
    return synthetic_lab(drive, flume=FLUME, gauges=GAUGES, response=1.0, paddle_gain=PLANT_GAIN, noise=5e-4,
                         quantisation=1e-4, resolution=RES, model="potential", seed=seed)


def _drive(folder, eps):
    path = folder / f"drive_{eps}.csv"
    write_drive_file(tuned_programme(load_flume(FLUME), "rayleigh", "gm", 0.3, eps), path)
    return path


def _calibrated_on_the_plant(tmp_path):
    """The plant's runs at ε = 0.1 and 0.3, their drives, the SGN twin's gain calibrated on them, and the profile
    written with that calibration."""
    runs, drives = [], []
    for k, eps in enumerate((0.1, 0.3)):
        drives.append(_drive(tmp_path, eps))
        runs.append(tmp_path / f"run_{eps}.nc")
        write_gauge_dataset(_plant(drives[-1], seed=k), runs[-1])
    cal = calibrate(runs, drives, FLUME, fit="gain", model="sgn", resolution=RES)
    profile = tmp_path / "plant_flume.toml"
    profile.write_text(calibrated_profile_text(load_flume(FLUME), cal.flume_calibration()), encoding="utf-8")
    return runs, drives, cal, profile


@pytest.mark.slow
def test_one_step_from_the_calibrated_twin_brings_the_plant_to_its_target(tmp_path):
    runs, drives, cal, profile = _calibrated_on_the_plant(tmp_path)
    # the gain the plant hides: SGN's amplitude differs from the potential model's by a percent or two, which the
    # fitted gain takes up; it must still be nearer the plant's 0.94 than the profile's 1
    gain = cal.values["servo_gain"]
    assert abs(gain - PLANT_GAIN) < 0.03, gain

    drive = _drive(tmp_path, 0.2)
    before = _plant(drive, seed=2)
    c = correct_drive(before, drive, flume=profile, model="sgn", resolution=RES)
    assert c.step == "newton"
    assert c.sensitivity.model == "sgn"
    assert c.measured_error < -0.03          # the plant's servo leaves it several percent short
    corrected = tmp_path / "drive_0.2_1.csv"
    write_correction(c, corrected)
    after = correct_drive(_plant(corrected, seed=3), corrected, flume=profile, model="sgn", resolution=RES)
    # the plant's run of the corrected drive: within the 0.5 % of the target after the one step
    assert abs(after.measured_error) <= 0.005, (c.measured_error, after.measured_error)
    # the calibrated twin's slope against the plant's own (the secant of its two runs): within 5 %
    assert after.step == "secant"
    assert c.slope == pytest.approx(after.slope, rel=0.05)

    # the calibrated twin's own drive for the target, with no plant run before it: the plant's first run of it is
    # off by the calibration's prediction error only (the theory's drive was several percent short)
    first = first_drive(drive, flume=profile, model="sgn", resolution=RES)
    assert abs(first.predicted_error) <= 1e-4
    drive0 = tmp_path / "drive_0.2_twin.csv"
    write_first_drive(first, drive0)
    step = correct_drive(_plant(drive0, seed=4), drive0, flume=profile, model="sgn", resolution=RES)
    assert abs(step.measured_error) < 0.02 < abs(c.measured_error)
    drive1 = tmp_path / "drive_0.2_twin_1.csv"
    write_correction(step, drive1)
    again = correct_drive(_plant(drive1, seed=5), drive1, flume=profile, model="sgn", resolution=RES)
    assert abs(again.measured_error) <= 0.005, (step.measured_error, again.measured_error)


@pytest.mark.slow
def test_the_model_ratio_step_at_a_target_past_the_calibration(tmp_path):
    """At ε = 0.6, past the calibration's 0.1 and 0.3, the twin's slope is steeper than the plant's by far more
    than at 0.2; the model-ratio step (the calibration's ε = 0.3 run as the reference) must bring the plant's
    second run within 0.5 % and nearer the target than the plain Newton step from the same first run."""
    runs, drives, cal, profile = _calibrated_on_the_plant(tmp_path)
    first = first_drive(_drive(tmp_path, 0.6), flume=profile, model="sgn", resolution=RES)
    drive0 = tmp_path / "drive_0.6_twin.csv"
    write_first_drive(first, drive0)
    run1 = _plant(drive0, seed=6)
    errors = {}
    for label, references in (("newton", ()), ("model ratio", list(zip(runs, drives)))):
        step = correct_drive(run1, drive0, flume=profile, model="sgn", resolution=RES, reference_runs=references)
        assert step.step == label
        drive1 = tmp_path / f"drive_0.6_{label}.csv"
        write_correction(step, drive1)
        errors[label] = correct_drive(_plant(drive1, seed=7), drive1, flume=profile, model="sgn",
                                      resolution=RES).measured_error
        if references:
            assert step.reference.epsilon_drive == pytest.approx(0.3)     # the nearer of the two
    print(f"first run {step.measured_error:+.3%}; after one step: {errors}")
    assert abs(errors["model ratio"]) <= 0.005, errors
    assert abs(errors["model ratio"]) < abs(errors["newton"]), errors
