"""Fixtures of the tuning tests: a profile calibrated to a known servo gain."""

from __future__ import annotations

import pytest

from labwave.flume import CalibrationRun, FlumeCalibration, calibrated_profile_text, load_flume


@pytest.fixture(scope="session")
def gain_profile(tmp_path_factory):
    """The bundled flume's profile with a ``[calibration]`` of servo gain 0.94 ± 0.003 (SGN at 2; d ln A / d gain = 1
    stored at WG1): a flume whose gain is known, not fitted here."""
    cal = FlumeCalibration(
        values=(("servo_gain", 0.94), ("wall_stress_factor", 1.0), ("gap", 0.0), ("trigger_delay", 0.0)),
        fitted=("gain",), standard_errors=(0.003,), correlation=((1.0,),), model="sgn", resolution=2.0,
        discharge_coefficient=0.66, date="2026-12-25T06:00:00Z",
        runs=(CalibrationRun("run_0.1.nc", "ab" * 32, "drive_0.1.csv", 0.1, "rayleigh", "gm", ("WG1",), (1e-3,),
                             (5e-4,)),),
        amplitude_sensitivity=((1.0,),), arrival_sensitivity=((0.0,),))
    path = tmp_path_factory.mktemp("gain_profile") / "my_flume.toml"
    path.write_text(calibrated_profile_text(load_flume("iitb_hr_wallingford"), cal), encoding="utf-8")
    return path
