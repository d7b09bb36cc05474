"""The model-ratio step of labwave correct: the twin's curve times the lab-to-twin ratio through a reference run.

The twin is SGN at 2 cells per depth cut to WG1 (3 m) on a profile calibrated to a servo gain of 0.94
(tests/tuning/conftest.py). The plant is that twin whose gauges read r(ε_drive) = k (1 + c (ε_drive − ε₀)) of its
surface (``synthetic_lab(response=...)``, the response set for each drive): A_lab(ε) = k A_twin(ε)(1 + c(ε − ε₀)),
a plant whose model differs from the twin's by a ratio that changes with the drive, as SGN's and the potential
model's do. Its tangent slope at the drive is measured independently, by two plant runs about it; the twin's
slope is c k A / s ≈ 15 % off it. The rule's slope must be the plant's, and its step land on the target to the
curvature of A(ε) (the plain Newton step misses by −e (s_plant/s_twin − 1) ≈ +0.3 %).
"""

from __future__ import annotations

import pytest

from labwave.errors import ConfigError
from labwave.flume import load_flume
from labwave.tuning import correct_drive, synthetic_lab, tuned_programme, write_correction
from labwave.tuning.correct import MIN_REFERENCE_SPAN
from labwave.wavemaker import write_drive_file

FLUME = "iitb_hr_wallingford"
WG1 = [("WG1", 3.0)]
RES = 2
DEPTH = 0.3
K, C, EPS0 = 0.93, 0.5, 0.2
"""The plant's ratio to the twin, r(ε_drive) = K (1 + C (ε_drive − EPS0)) [-]."""
GAIN = 0.94
EPS1 = 0.318
"""The run's ε_drive: about 0.3 / GAIN, so that the calibrated twin is near the target 0.3 d there and the run's
error is mostly the plant's ratio [-]."""
TARGET = 0.3 * DEPTH
"""[m]."""


def _ratio(eps):
    return K * (1.0 + C * (eps - EPS0))


def _drive(folder, eps, method="gm", depth=DEPTH):
    path = folder / f"drive_{method}_{depth}_{eps}.csv"
    write_drive_file(tuned_programme(load_flume(FLUME), "rayleigh", method, depth, eps), path, force=True)
    return path


def _plant(drive, eps, ratio=_ratio):
    return synthetic_lab(drive, flume=FLUME, gauges=WG1, response=ratio(eps), paddle_gain=GAIN, resolution=RES)


def _amplitude(ds):
    from labwave.tuning import gauge_pulse

    return gauge_pulse(ds, gauge="WG1", target_amplitude=0.3 * DEPTH).amplitude


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    folder = tmp_path_factory.mktemp("model_ratio")
    ref_drive, drive = _drive(folder, 0.2), _drive(folder, EPS1)
    return folder, (_plant(ref_drive, 0.2), ref_drive), (_plant(drive, EPS1), drive)


def test_the_model_ratio_step_takes_the_plants_slope_and_lands_on_the_target(runs, gain_profile):
    folder, reference, (run, drive) = runs
    step = correct_drive(run, drive, flume=gain_profile, model="sgn", resolution=RES, reference_runs=[reference],
                         target_amplitude=TARGET)
    assert step.step == "model ratio"
    # the two ratios measured are the plant's r(ε) (to the record's sampling)
    assert step.run_ratio == pytest.approx(_ratio(EPS1), abs=2e-3)
    assert step.reference.ratio == pytest.approx(_ratio(0.2), abs=2e-3)
    assert step.reference.epsilon_drive == pytest.approx(0.2)
    # the plant's own tangent slope, by two plant runs about the drive (independent of the rule)
    h = 0.01
    lo, hi = _drive(folder, EPS1 - h), _drive(folder, EPS1 + h)
    plant_slope = (_amplitude(_plant(hi, EPS1 + h)) - _amplitude(_plant(lo, EPS1 - h))) / (2 * h)
    assert step.slope == pytest.approx(plant_slope, rel=0.01)
    assert step.sensitivity.slope / plant_slope - 1.0 < -0.10     # the twin's slope alone is >10 % short
    # the step lands on the target; the plain Newton step from the same run misses by −e (s_plant/s_twin − 1)
    target = TARGET
    print(f"first run {step.measured_error:+.4%}; slopes: rule {step.slope * 1e3:.2f} mm, plant {plant_slope * 1e3:.2f}"
          f" mm, twin {step.sensitivity.slope * 1e3:.2f} mm")
    assert step.measured_error < -0.015
    corrected = folder / "ratio_1.csv"
    write_correction(step, corrected)
    after = _amplitude(_plant(corrected, step.epsilon_drive)) / target - 1.0
    newton = correct_drive(run, drive, flume=gain_profile, model="sgn", resolution=RES, target_amplitude=TARGET)
    assert newton.step == "newton" and newton.slope == pytest.approx(step.sensitivity.slope, rel=1e-12)
    corrected_newton = folder / "newton_1.csv"
    write_correction(newton, corrected_newton)
    after_newton = _amplitude(_plant(corrected_newton, newton.epsilon_drive)) / target - 1.0
    print(f"after one step: model ratio {after:+.4%}, Newton {after_newton:+.4%}")
    assert after_newton == pytest.approx(-step.measured_error * (plant_slope / newton.slope - 1.0), abs=5e-4)
    assert after_newton > 2e-3
    assert abs(after) < 5e-4
    # the drive file says what the step took
    from labwave.wavemaker import read_drive_file

    header = read_drive_file(corrected).header
    assert header["correction_step"] == "model ratio"
    assert float(header["correction_reference_epsilon"]) == pytest.approx(0.2)
    assert "lab-to-twin ratio" in step.note()
    assert step.as_dict()["reference"]["ratio"] == pytest.approx(step.reference.ratio)


def test_a_plant_equal_to_the_twin_gives_the_plain_newton_step(runs, gain_profile):
    folder, (_, ref_drive), (_, drive) = runs
    one = lambda eps: 1.0  # noqa: E731
    step = correct_drive(_plant(drive, EPS1, one), drive, flume=gain_profile, model="sgn", resolution=RES,
                         reference_runs=[(_plant(ref_drive, 0.2, one), ref_drive)], target_amplitude=TARGET)
    assert step.step == "model ratio"
    assert step.run_ratio == pytest.approx(1.0, abs=2e-3) and step.reference.ratio == pytest.approx(1.0, abs=2e-3)
    assert step.slope == pytest.approx(step.sensitivity.slope, rel=5e-3)


def test_the_nearest_reference_far_enough_is_taken(runs, gain_profile, monkeypatch):
    folder, reference, (run, drive) = runs
    near = _drive(folder, EPS1 + 0.5 * MIN_REFERENCE_SPAN)
    far = _drive(folder, 0.1)
    # the near one is skipped (too near to measure the ratio's change), then 0.2 is nearer than 0.1
    refs = [(_plant(far, 0.1), far), (_plant(near, EPS1), near), reference]
    step = correct_drive(run, drive, flume=gain_profile, model="sgn", resolution=RES, reference_runs=refs,
                         target_amplitude=TARGET)
    assert step.reference.epsilon_drive == pytest.approx(0.2)
    import labwave.tuning.correct as correct

    monkeypatch.setattr(correct, "twin_amplitude", lambda *a, **k: (_ for _ in ()).throw(AssertionError("twin run")))
    with pytest.raises(ConfigError, match=r"within 0.02 of the run's 0.31800: too near"):
        correct_drive(run, drive, flume=gain_profile, model="sgn", resolution=RES, target_amplitude=TARGET,
                      reference_runs=[(_plant(near, EPS1), near)])


@pytest.mark.parametrize("method, depth, message", [
    ("mmtm", DEPTH, r"not comparable with the run corrected: method 'mmtm' in its drive, 'gm' in the drive"),
    ("gm", 0.25, r"not comparable.*depth 0.25 m in its drive, 0.3 m in the drive corrected"),
])
def test_a_reference_of_another_wave_or_depth_is_refused_before_any_twin_run(runs, gain_profile, monkeypatch,
                                                                              method, depth, message):
    import labwave.tuning.correct as correct

    folder, (record, _), (run, drive) = runs
    other = _drive(folder, 0.2, method=method, depth=depth)

    def no_twin(*args, **kwargs):
        raise AssertionError("a twin run on bad input")

    monkeypatch.setattr(correct, "twin_amplitude", no_twin)
    with pytest.raises(ConfigError, match=message):
        correct_drive(run, drive, flume=gain_profile, model="sgn", resolution=RES, reference_runs=[(record, other)],
                      target_amplitude=TARGET)


def test_a_reference_that_is_not_its_drives_run_or_lacks_the_gauge_is_refused(runs, gain_profile, monkeypatch):
    import labwave.tuning.correct as correct

    folder, (record, ref_drive), (run, drive) = runs
    monkeypatch.setattr(correct, "twin_amplitude", lambda *a, **k: (_ for _ in ()).throw(AssertionError("twin run")))
    # the ε = 0.2 run given with the ε = 0.1 drive
    with pytest.raises(ConfigError, match=r"not comparable.*ε = 0.2 in the run, 0.1 in its drive"):
        correct_drive(run, drive, flume=gain_profile, model="sgn", resolution=RES, target_amplitude=TARGET,
                      reference_runs=[(record, _drive(folder, 0.1))])
    moved = record.assign_coords(gauge=["WG2"])
    with pytest.raises(ConfigError, match="the reference run has no gauge WG1; its gauges are WG2"):
        correct_drive(run, drive, flume=gain_profile, model="sgn", resolution=RES, target_amplitude=TARGET,
                      reference_runs=[(moved, ref_drive)])
