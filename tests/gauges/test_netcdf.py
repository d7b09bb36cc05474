"""netCDF4 round trip (values, dtypes, attributes), atomic writes, no overwrite without force."""

from __future__ import annotations

import re

import numpy as np
import pytest
import xarray as xr

from labwave import __version__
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


#: a line of the global ``history`` the writer appends
HISTORY_LINE = re.compile(r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\dZ: labwave \S+ \S.*")
#: the synthetic runs' trigger on the clock: header start 2026-01-01T09:00:00 + trigger_s 4.5301 s
SYNTHETIC_EPOCH = "2026-01-01T09:00:04.530100"


def assert_read_back(a: xr.Dataset, b: xr.Dataset, epoch: str):
    """``b``, read back from the file of ``a``, is ``a`` exactly, plus what the file adds: ``time``'s
    ``epoch`` (the trigger's clock time) and one more ``history`` line."""
    assert b["time"].attrs["epoch"] == epoch
    lines = b.attrs["history"].split("\n")
    assert lines[:-1] == (a.attrs["history"].split("\n") if "history" in a.attrs else [])
    assert HISTORY_LINE.fullmatch(lines[-1]), lines[-1]
    b = b.copy()
    b.attrs = {k: v for k, v in b.attrs.items() if k != "history" or "history" in a.attrs}
    if "history" in a.attrs:
        b.attrs["history"] = a.attrs["history"]
    b["time"].attrs = {k: v for k, v in b["time"].attrs.items() if k != "epoch" or "epoch" in a["time"].attrs}
    assert_same(a, b)


def test_round_trip_single_run(tmp_path, synthetic_files):
    path, _ = synthetic_files[0]
    ds = read_gauge_file(path, "iitb_hr_wallingford")
    out = write_gauge_dataset(ds, tmp_path / "run.nc")
    assert_read_back(ds, open_gauge_dataset(out), SYNTHETIC_EPOCH)


def test_round_trip_stacked_runs(tmp_path, synthetic_files):
    ds = ingest_files([p for p, _ in synthetic_files], "iitb_hr_wallingford")
    assert ds["eta"].dims == ("run", "gauge", "time")
    out = write_gauge_dataset(ds, tmp_path / "runs.nc")
    back = open_gauge_dataset(out)
    assert_read_back(ds, back, SYNTHETIC_EPOCH)
    assert float(back["eta"].sel(run="R_GM_1", gauge="WG2").max()) == float(ds["eta"].sel(run="R_GM_1", gauge="WG2").max())


def test_a_file_read_and_written_again_keeps_its_epoch_and_adds_to_its_history(tmp_path, small_text):
    src = tmp_path / "small.txt"
    src.write_text(small_text)
    ds = read_gauge_file(src, "iitb_hr_wallingford")
    first = open_gauge_dataset(write_gauge_dataset(ds, tmp_path / "one.nc", history="test one"))
    assert first.attrs["history"].endswith(f": labwave {__version__} test one")
    second = open_gauge_dataset(write_gauge_dataset(first, tmp_path / "two.nc", history="test two"))
    assert_read_back(first, second, "2026-01-01T09:00:00.500000")  # start 09:00:00 + trigger_s 0.5 s
    assert len(second.attrs["history"].split("\n")) == 2 and second.attrs["history"].endswith("test two")
    assert second.sel(gauge="WG2")["x"].item() == 9.0


def test_on_disk_time_is_a_cf_time_coordinate_and_names_are_auxiliary(tmp_path, small_text):
    import netCDF4

    src = tmp_path / "small.txt"
    src.write_text(small_text.replace("# start: 2026-01-01T09:00:00", "# start: 2026-01-01T09:00:00+05:30"))
    out = write_gauge_dataset(read_gauge_file(src, "iitb_hr_wallingford"), tmp_path / "run.nc")
    with netCDF4.Dataset(out) as nc:
        time = nc["time"]
        assert time.units == "seconds since 2026-01-01T09:00:00.500000+05:30"
        assert time.calendar == "standard" and time.axis == "T" and time.standard_name == "time"
        assert "_FillValue" not in time.ncattrs() and "trigger" in time.comment
        assert time[0] == -0.5 and time[-1] == pytest.approx(5.4)  # the same numbers: seconds from the trigger
        # CF coordinate variables are numeric: the names are auxiliary coordinates over their dimension
        assert "gauge" not in nc.variables and list(nc["gauge_name"][:]) == ["WG1", "WG2"]
        assert nc["gauge_name"].dimensions == ("gauge",) and "gauge_name" in nc["eta"].coordinates
        assert "flag" not in nc.variables and nc["flag_name"].dimensions == ("flag",)
        assert nc.Conventions == "CF-1.10" and HISTORY_LINE.fullmatch(nc.history)
    back = open_gauge_dataset(out)
    assert back["time"].attrs["units"] == "s" and back["time"].dtype == np.float64
    assert back["time"].attrs["epoch"] == "2026-01-01T09:00:00.500000+05:30"


def test_a_twin_without_a_clock_gets_the_stated_placeholder_epoch(tmp_path):
    from labwave.gauges.netcdf import UNKNOWN_EPOCH
    from labwave.gauges.schema import make_gauge_dataset

    ds = make_gauge_dataset(np.zeros((1, 3)), [0.0, 0.1, 0.2], ["WG1"], [3.0], depth=0.3,
                            sample_rate_hz=10.0, source="sgn")
    out = write_gauge_dataset(ds, tmp_path / "twin.nc")
    with xr.open_dataset(out, decode_times=False) as f:
        assert f["time"].attrs["units"] == "seconds since 1970-01-01T00:00:00Z" == f"seconds since {UNKNOWN_EPOCH}"
        assert "not known" in f["time"].attrs["comment"]
    assert_read_back(ds, open_gauge_dataset(out), UNKNOWN_EPOCH)


def test_a_file_of_the_layout_before_cf_time_still_opens(tmp_path, old_layout_file):
    """Written before the CF rules: time in units s with a _FillValue, string dimension coordinates
    (gauge), no history; built here by hand with netCDF4."""
    path = old_layout_file
    ds = open_gauge_dataset(path)
    assert ds["time"].dtype == np.float64 and ds["time"].attrs["units"] == "s" and "epoch" not in ds["time"].attrs
    np.testing.assert_array_equal(ds["time"].values, [-0.1, 0.0, 0.1])
    assert float(ds["eta"].sel(gauge="WG1", time=0.1)) == np.float32(0.02) and "history" not in ds.attrs
    # and written again, it is a CF file whose epoch is the header's trigger
    again = open_gauge_dataset(write_gauge_dataset(ds, tmp_path / "new.nc"))
    assert_read_back(ds, again, "2026-01-01T09:00:00.500000")


def test_never_overwrites_without_force(tmp_path, synthetic_files):
    ds = read_gauge_file(synthetic_files[0][0], "iitb_hr_wallingford")
    target = tmp_path / "run.nc"
    target.write_bytes(b"precious")
    with pytest.raises(ConfigError, match="force"):
        write_gauge_dataset(ds, target)
    assert target.read_bytes() == b"precious"
    write_gauge_dataset(ds, target, force=True)
    assert_read_back(ds, open_gauge_dataset(target), SYNTHETIC_EPOCH)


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


def test_a_time_in_another_unit_than_seconds_is_refused_naming_the_file(tmp_path, small_text):
    src = tmp_path / "small.txt"
    src.write_text(small_text)
    ds = read_gauge_file(src, "iitb_hr_wallingford")
    path = tmp_path / "days.nc"
    ds.assign_coords(time=ds["time"].assign_attrs(units="days since 2026-01-01")).to_netcdf(path)
    with pytest.raises(IngestError, match=r"days.nc.*'days since 2026-01-01'"):
        open_gauge_dataset(path)


def test_stacked_runs_of_two_clocks_take_the_first_runs_trigger_as_epoch(tmp_path, small_text):
    import netCDF4

    from labwave.gauges.ingest import stack_runs

    a, b = tmp_path / "a.txt", tmp_path / "b.txt"
    a.write_text(small_text)
    b.write_text(small_text.replace("# run: small", "# run: later")
                 .replace("# start: 2026-01-01T09:00:00", "# start: 2026-01-01T10:30:00"))
    ds = stack_runs([read_gauge_file(p, "iitb_hr_wallingford") for p in (a, b)])
    out = write_gauge_dataset(ds, tmp_path / "runs.nc")
    with netCDF4.Dataset(out) as nc:
        assert nc["time"].units == "seconds since 2026-01-01T09:00:00.500000"
        assert "each run's paddle trigger" in nc["time"].comment and "first run's" in nc["time"].comment
        assert list(nc["run_name"][:]) == ["small", "later"]
    back = open_gauge_dataset(out)
    assert back["start"].sel(run="later").item() == "2026-01-01T10:30:00"
