"""Edge cases from review: byte-order marks, header offsets below zero, quiet windows, file permissions."""

import os
import stat

import numpy as np
import pytest

from labwave.errors import IngestError
from labwave.gauges.ingest import open_gauge_dataset, read_gauge_file, write_gauge_dataset


def test_byte_order_mark_is_still_the_lab_format(tmp_path, small_text):
    plain, bom = tmp_path / "plain.txt", tmp_path / "bom.txt"
    plain.write_text(small_text)
    bom.write_bytes(b"\xef\xbb\xbf" + small_text.encode())
    a, b = read_gauge_file(plain), read_gauge_file(bom)
    assert np.array_equal(a["eta"].values, b["eta"].values, equal_nan=True)
    assert list(b["gauge"].values) == ["WG1", "WG2"]


def test_negative_header_offset(tmp_path, small_text):
    # a calibration offset below zero shifts the calibrated channel down; η is measured from still water,
    # so η is unchanged and the still-water level moves by the offset
    base = tmp_path / "base.txt"
    base.write_text(small_text)
    shifted = tmp_path / "shifted.txt"
    shifted.write_text(small_text.replace("# depth_m: 0.3", "# depth_m: 0.3\n# offset: -2 mm, -2 mm"))
    a, b = read_gauge_file(base), read_gauge_file(shifted)
    # eta is float32: the calibrated values (5 to 45 mm here) are rounded to float32 first, then eta
    tolerance = 2 * np.spacing(np.float32(0.045))
    assert np.allclose(a["eta"].values, b["eta"].values, equal_nan=True, rtol=0, atol=tolerance)
    assert np.allclose(b["still_water_level"].values - a["still_water_level"].values, -0.002)


def test_quiet_window_ends_before_the_first_of_several_waves(tmp_path):
    """A record of two waves, the later one larger, the first inside the record's first tenth: the window
    ends before the first wave, and still water is not biased by it (a fallback to the first tenth would
    average the 40 mm wave in: about 0.8 mm too high)."""
    rate, duration = 80.0, 500.0
    t = np.arange(int(duration * rate)) / rate
    rng = np.random.default_rng(9)
    rows = ["time,WG1"]
    level = 5.0 + rng.normal(0.0, 0.3, t.size)
    def sech2(x):  # 1 / cosh(x)^2, without overflow far from the crest
        e = np.exp(-2.0 * np.abs(x))
        return 4.0 * e / (1.0 + e) ** 2

    level += 40.0 * sech2(2.0 * (t - 40.0)) + 50.0 * sech2(2.0 * (t - 300.0))
    rows += [f"{ti:.4f},{v:.1f}" for ti, v in zip(t, level)]
    header = ("# run: two\n# start: 2026-01-01T09:00:00\n# sample_rate_hz: 80\n# units: mm\n# channels: WG1\n"
              "# positions_m: 3.0\n# trigger_s: 0\n# depth_m: 0.3\n")
    path = tmp_path / "two.txt"
    path.write_text(header + "\n".join(rows) + "\n")
    ds = read_gauge_file(path)
    end = float(ds.attrs["still_water_window_end_s"][0])
    assert 30.0 < end < 39.0
    assert "no quiet window" not in ds.attrs["notes"]
    assert ds["still_water_level"].values[0] == pytest.approx(0.005, abs=5e-5)


@pytest.mark.parametrize("window", [(5.0, 1.0), (100.0, 200.0)])
def test_quiet_window_must_run_forwards_inside_the_record(tmp_path, small_text, window):
    path = tmp_path / "run.txt"
    path.write_text(small_text)
    with pytest.raises(IngestError, match="quiet window"):
        read_gauge_file(path, quiet=window)


def test_written_dataset_is_an_ordinary_file(tmp_path, small_text):
    path = tmp_path / "run.txt"
    path.write_text(small_text)
    out = write_gauge_dataset(read_gauge_file(path), tmp_path / "run.nc")
    mode = stat.S_IMODE(os.stat(out).st_mode)
    umask = os.umask(0)
    os.umask(umask)
    assert mode == 0o666 & ~umask
    assert open_gauge_dataset(out)["eta"].shape[0] == 2


def test_scalar_header_key_with_two_values_says_one_number(tmp_path, small_text):
    path = tmp_path / "run.txt"
    path.write_text(small_text.replace("# trigger_s: 0.5", "# trigger_s: 1, 2"))
    with pytest.raises(IngestError, match="expected one number") as err:
        read_gauge_file(path)
    assert err.value.line == small_text.splitlines().index("# trigger_s: 0.5") + 1
