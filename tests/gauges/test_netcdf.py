"""netCDF4 round trip (values, dtypes, attributes), atomic writes, no overwrite without force."""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr

from labwave.errors import ConfigError, IngestError
from labwave.gauges.ingest import ingest_files, open_gauge_dataset, read_gauge_file, write_gauge_dataset


def assert_same(a: xr.Dataset, b: xr.Dataset):
    xr.testing.assert_identical(a, b)
    for name in a.variables:
        assert a[name].dtype == b[name].dtype, name
        assert np.array_equal(a[name].values, b[name].values, equal_nan=a[name].dtype.kind == "f"), name
    assert set(a.attrs) == set(b.attrs)
    for key, value in a.attrs.items():
        other = b.attrs[key]
        if isinstance(value, np.ndarray):
            assert other.dtype == value.dtype and np.array_equal(value, other, equal_nan=True), key
        elif isinstance(value, float) and np.isnan(value):
            assert np.isnan(other), key
        else:
            assert value == other and type(np.asarray(value).item()) is type(np.asarray(other).item()), key


def test_round_trip_single_run(tmp_path, synthetic_files):
    path, _ = synthetic_files[0]
    ds = read_gauge_file(path, "iitb_hr_wallingford")
    out = write_gauge_dataset(ds, tmp_path / "run.nc")
    assert_same(ds, open_gauge_dataset(out))


def test_round_trip_stacked_runs(tmp_path, synthetic_files):
    ds = ingest_files([p for p, _ in synthetic_files], "iitb_hr_wallingford")
    assert ds["eta"].dims == ("run", "gauge", "time")
    out = write_gauge_dataset(ds, tmp_path / "runs.nc")
    assert_same(ds, open_gauge_dataset(out))


def test_never_overwrites_without_force(tmp_path, synthetic_files):
    ds = read_gauge_file(synthetic_files[0][0], "iitb_hr_wallingford")
    target = tmp_path / "run.nc"
    target.write_bytes(b"precious")
    with pytest.raises(ConfigError, match="force"):
        write_gauge_dataset(ds, target)
    assert target.read_bytes() == b"precious"
    write_gauge_dataset(ds, target, force=True)
    assert_same(ds, open_gauge_dataset(target))


def test_failed_write_leaves_nothing_behind(tmp_path, synthetic_files, monkeypatch):
    ds = read_gauge_file(synthetic_files[0][0], "iitb_hr_wallingford")
    target = tmp_path / "run.nc"
    target.write_bytes(b"precious")

    def boom(self, *args, **kwargs):
        raise RuntimeError("disk full")

    monkeypatch.setattr(xr.Dataset, "to_netcdf", boom)
    with pytest.raises(RuntimeError):
        write_gauge_dataset(ds, target, force=True)
    assert target.read_bytes() == b"precious"
    assert [p.name for p in tmp_path.iterdir()] == ["run.nc"]  # no temporary file left


def test_open_refuses_a_non_dataset(tmp_path):
    bad = tmp_path / "bad.nc"
    bad.write_text("not netCDF")
    with pytest.raises(IngestError, match="bad.nc"):
        open_gauge_dataset(bad)


def test_stacking_pads_and_interpolates(tmp_path, small_text):
    from labwave.gauges.ingest import stack_runs
    from labwave.gauges.schema import QUALITY_FLAGS

    a = tmp_path / "a.txt"
    a.write_text(small_text)
    b = tmp_path / "b.txt"  # started one sample later and 3 samples shorter: same grid, padded
    lines = small_text.split("\n")
    b.write_text("\n".join(lines[:9] + lines[10:-4]) + "\n")
    c = tmp_path / "c.txt"  # trigger a third of a sample off the grid: interpolated
    c.write_text(small_text.replace("# trigger_s: 0.5", "# trigger_s: 0.5333"))
    ra, rb, rc = (read_gauge_file(p, "iitb_hr_wallingford") for p in (a, b, c))
    ds = stack_runs([ra, rb])
    assert ds.sizes["time"] == 60
    assert ds["eta"].dtype == np.float32 and ds["raw"].dtype == np.float64  # padding keeps the dtypes
    np.testing.assert_array_equal(ds["raw"].values[1, :, 1:57], rb["raw"].values)  # exact, not resampled
    assert (ds["quality"].values[1, :, 0] == QUALITY_FLAGS["not_recorded"]).all()
    assert np.isnan(ds["eta"].values[1, :, -3:]).all()
    ds = stack_runs([ra, rc])
    assert "interpolated" in ds.attrs["stack_notes"]
    assert ds["eta"].dtype == np.float32  # interpolated in float64, stored as float32
    with pytest.raises(IngestError, match="differ from the first run"):
        d = tmp_path / "d.txt"
        d.write_text(small_text.replace("# positions_m: 3.0, 9.0", "# positions_m: 3.0, 9.5"))
        stack_runs([ra, read_gauge_file(d, "iitb_hr_wallingford")])
