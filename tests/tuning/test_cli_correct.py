"""labwave correct on files: the note, the JSON, the corrected drive, the refusals' exit status."""

from __future__ import annotations

import json

import numpy as np
import pytest

from labwave.cli import main
from labwave.gauges.netcdf import write_gauge_dataset
from labwave.gauges.schema import make_gauge_dataset
from labwave.wavemaker import read_drive_file


@pytest.fixture()
def files(tmp_path, flume):
    drive = tmp_path / "drive.csv"
    assert main(["drive", "--epsilon", "0.3", "--output", str(drive)]) == 0
    t = np.arange(0, 20, 1 / flume.sample_rate)
    eta = np.vstack([0.0855 / np.cosh(1.5 * (t - 8.0)) ** 2, np.zeros_like(t)])  # 5 % short at WG1
    run = tmp_path / "run.nc"
    write_gauge_dataset(make_gauge_dataset(eta, t, ["WG1", "WG4"], [3.0, 24.0], depth=0.3,
                                           sample_rate_hz=flume.sample_rate, source="synthetic"), run)
    return drive, run


def test_correct_writes_a_drive_for_the_target_and_says_why(files, tmp_path, capsys):
    drive, run = files
    out = tmp_path / "drive2.csv"
    assert main(["correct", str(run), "--drive", str(drive), "--output", str(out), "--model", "sgn", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["measured_error"] == pytest.approx(-0.05, abs=2e-3)
    assert summary["step"] == "newton" and summary["iteration"] == 1
    # Newton: the predicted amplitude is the target; the drive rises by the deficit over the slope
    assert summary["predicted_amplitude_m"] == pytest.approx(0.09, rel=1e-9)
    assert summary["epsilon_drive"] - 0.3 == pytest.approx((0.09 - summary["measured_amplitude_m"])
                                                           / summary["slope_m"], rel=1e-9)
    header = read_drive_file(out).header
    assert float(header["epsilon"]) == pytest.approx(summary["epsilon_drive"], rel=1e-5)
    assert set(summary["limit_margins"]) == {"stroke", "velocity", "acceleration"}
    assert main(["correct", str(run), "--drive", str(drive), "--output", str(out)]) == 2  # no --force
    assert "exists" in capsys.readouterr().err


def test_correct_refuses_a_gauge_without_a_pulse(files, tmp_path, capsys):
    drive, run = files
    code = main(["correct", str(run), "--drive", str(drive), "--gauge", "WG4", "--output", str(tmp_path / "x.csv")])
    assert code == 2
    err = capsys.readouterr().err
    assert "no clear pulse at gauge WG4" in err and "run.nc" in err
    assert not (tmp_path / "x.csv").exists()


def test_correct_without_a_run_takes_the_first_drive_from_the_calibrated_twin(files, gain_profile, tmp_path, capsys):
    drive, _ = files
    out = tmp_path / "drive1.csv"
    assert main(["correct", "--drive", str(drive), "--flume", str(gain_profile), "--output", str(out),
                 "--model", "sgn", "--ny", "2", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["step"] == "calibrated twin" and summary["iteration"] == 0
    assert abs(summary["predicted_error"]) <= 1e-4
    # a servo of 0.94 needs a larger drive than the theory's for the same wave
    assert summary["epsilon_drive"] > 0.3 * 1.03
    assert summary["prediction_sigma"] == pytest.approx(0.003, rel=1e-9)    # |d ln A/d gain| = 1 × SE 0.003
    assert float(read_drive_file(out).header["epsilon"]) == pytest.approx(summary["epsilon_drive"], rel=1e-5)
    assert main(["correct", "--drive", str(drive), "--flume", str(gain_profile), "--output", str(tmp_path / "n.csv"),
                 "--model", "sgn", "--ny", "2"]) == 0
    note = capsys.readouterr().out
    assert "first drive from the calibrated twin" in note and "±0.30% (1 SE)" in note


def test_correct_without_a_run_refuses_an_uncalibrated_profile(files, tmp_path, capsys):
    drive, _ = files
    out = tmp_path / "drive1.csv"
    assert main(["correct", "--drive", str(drive), "--output", str(out), "--model", "sgn"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "no [calibration]" in err and "iitb_hr_wallingford" in err
    assert main(["correct", "--drive", str(drive), "--output", str(out), "--newton"]) == 2
    assert "--newton: no run given" in capsys.readouterr().err
    assert not out.exists()


def _reference_files(tmp_path, flume, method="gm"):
    """A reference run at ε = 0.2 (a sech² record 0.3 % short of its 60 mm at WG1) and its drive."""
    drive = tmp_path / f"drive_0.2_{method}.csv"
    assert main(["drive", "--epsilon", "0.2", "--method", method, "--output", str(drive)]) == 0
    t = np.arange(0, 20, 1 / flume.sample_rate)
    eta = np.vstack([0.0598 / np.cosh(1.2 * (t - 8.5)) ** 2, np.zeros_like(t)])
    run = tmp_path / f"run_0.2_{method}.nc"
    write_gauge_dataset(make_gauge_dataset(eta, t, ["WG1", "WG4"], [3.0, 24.0], depth=0.3,
                                           sample_rate_hz=flume.sample_rate, source="synthetic"), run)
    return drive, run


def test_correct_with_a_reference_run_takes_the_model_ratio_step(files, flume, tmp_path, capsys):
    drive, run = files
    ref_drive, ref_run = _reference_files(tmp_path, flume)
    capsys.readouterr()
    out = tmp_path / "drive2.csv"
    assert main(["correct", str(run), "--drive", str(drive), "--output", str(out), "--model", "sgn", "--ny", "2",
                 "--reference-run", str(ref_run), "--reference-drive", str(ref_drive), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["step"] == "model ratio"
    ref = summary["reference"]
    assert ref["epsilon_drive"] == pytest.approx(0.2) and ref["run"].endswith("run_0.2_gm.nc")
    assert ref["lab_amplitude_m"] == pytest.approx(0.0598, rel=2e-3)
    # the slope: s_twin m₁ + A_twin(ε₁) (m₁ − m_c) / (ε₁ − ε_c), A_twin(ε₁) between the twin's two runs
    (lo, hi), (a_lo, a_hi) = summary["twin"]["epsilons"], summary["twin"]["amplitudes_m"]
    here = a_lo + (a_hi - a_lo) * (0.3 - lo) / (hi - lo)
    assert ref["run_ratio"] == pytest.approx(summary["measured_amplitude_m"] / here, rel=1e-12)
    assert summary["slope_m"] == pytest.approx(
        ref["twin_slope_m"] * ref["run_ratio"] + here * (ref["run_ratio"] - ref["ratio"]) / (0.3 - 0.2), rel=1e-9)
    assert read_drive_file(out).header["correction_step"] == "model ratio"


def test_correct_refuses_a_reference_run_of_another_wave(files, flume, tmp_path, capsys):
    drive, run = files
    ref_drive, ref_run = _reference_files(tmp_path, flume, method="mmtm")
    capsys.readouterr()
    out = tmp_path / "x.csv"
    assert main(["correct", str(run), "--drive", str(drive), "--output", str(out), "--model", "sgn",
                 "--reference-run", str(ref_run), "--reference-drive", str(ref_drive)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "run_0.2_mmtm.nc" in err and "method 'mmtm' in its drive" in err
    assert main(["correct", str(run), "--drive", str(drive), "--output", str(out), "--reference-run", str(ref_run),
                 "--reference-drive", str(ref_drive), "--reference-drive", str(ref_drive)]) == 2
    assert "1 --reference-run but 2 --reference-drive" in capsys.readouterr().err
    assert main(["correct", "--drive", str(drive), "--output", str(out), "--reference-run", str(ref_run)]) == 2
    assert "--reference-run: no run given" in capsys.readouterr().err
    assert not out.exists()
