"""Fixtures for the gauge tests: synthetic lab files with known truth, and a small clean lab file."""

from __future__ import annotations

import warnings

import pytest

from labwave.errors import LabwaveWarning
from labwave.gauges.synthetic import write_synthetic_recording

#: the recovery scene: noise 1 mm, calibration offset 5 mm, 0.5 % dropouts
MUST_SHOW = dict(noise=0.001, offset=0.005, dropout=0.005)

SMALL_HEADER = """# run: small
# start: 2026-01-01T09:00:00
# sample_rate_hz: 10
# units: mm
# channels: WG1, WG2
# positions_m: 3.0, 9.0
# trigger_s: 0.5
# depth_m: 0.3
time,WG1,WG2
"""


def small_rows(n=60):
    """Rows of a 10 Hz two-channel file: a bump passing, still water reading 5 mm."""
    rows = []
    for i in range(n):
        t = i / 10
        bump1 = 40.0 if 30 <= i <= 34 else 0.0
        bump2 = 35.0 if 40 <= i <= 44 else 0.0
        rows.append(f"{t:.1f},{5.0 + bump1 + 0.1 * (i % 3):.1f},{5.0 + bump2 + 0.1 * (i % 2):.1f}")
    return rows


@pytest.fixture
def small_text():
    """A clean 60-sample lab file (header block + column row + rows), as text."""
    return SMALL_HEADER + "\n".join(small_rows()) + "\n"


@pytest.fixture(scope="session")
def synthetic_files(tmp_path_factory):
    """Three synthetic runs (ε = 0.3, Rayleigh, seeds 0–2) of the must-show scene, with truths."""
    folder = tmp_path_factory.mktemp("synthetic")
    out = []
    for seed in range(3):
        path = folder / f"eps0.3_seed{seed}.txt"
        truth = write_synthetic_recording(path, epsilon=0.3, theory="rayleigh", seed=seed,
                                          trailing_ratio=0.05, run=f"R_GM_{seed}", method="gm",
                                          **MUST_SHOW)
        out.append((path, truth))
    return out


@pytest.fixture(autouse=True)
def _quiet_flag_warnings():
    """Flagged-sample warnings are expected in these tests; tests that check them catch them."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", LabwaveWarning)
        yield


@pytest.fixture
def old_layout_file(tmp_path):
    """A GaugeDataset file of the layout before CF time, built by hand with netCDF4: time in units s with a
    _FillValue, a string dimension coordinate (gauge), no history; the header's start and trigger."""
    import netCDF4
    import numpy as np

    path = tmp_path / "old.nc"
    with netCDF4.Dataset(path, "w") as nc:
        nc.createDimension("gauge", 2)
        nc.createDimension("time", 3)
        gauge = nc.createVariable("gauge", str, ("gauge",))
        gauge[:] = np.array(["WG1", "WG2"], dtype=object)
        gauge.long_name = "gauge name"
        time = nc.createVariable("time", "f8", ("time",), fill_value=np.nan)
        time[:] = [-0.1, 0.0, 0.1]
        time.setncatts({"units": "s", "long_name": "time from the paddle trigger", "standard_name": "time"})
        x = nc.createVariable("x", "f8", ("gauge",), fill_value=np.nan)
        x[:] = [3.0, 9.0]
        x.setncatts({"units": "m", "long_name": "distance from the paddle's mid-stroke"})
        eta = nc.createVariable("eta", "f4", ("gauge", "time"), fill_value=np.float32(np.nan))
        eta[:] = np.array([[0.0, 0.01, 0.02], [0.0, 0.0, 0.005]], dtype=np.float32)
        eta.setncatts({"units": "m", "long_name": "free-surface elevation above still water", "coordinates": "x"})
        nc.setncatts({"Conventions": "CF-1.10", "title": "old layout", "depth": 0.3, "sample_rate_hz": 10.0, "source": "lab",
                      "labwave_version": "0.1.0", "start": "2026-01-01T09:00:00", "trigger_s": 0.5})
    return path
