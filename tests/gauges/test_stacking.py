"""Stacked runs: what differs between the runs is a variable over ``run``, what is the same an
attribute; the shape survives netCDF, and files stacked in the older layout (attributes joined with
" | " or stored as arrays over the runs) are read into it."""

from __future__ import annotations

import numpy as np
import pytest

from labwave.analysis import analyse
from labwave.analysis.repeatability import repeatability, with_repeatability
from labwave.gauges.ingest import open_gauge_dataset, read_gauge_file, stack_runs, write_gauge_dataset
from labwave.gauges.schema import QUALITY_FLAGS
from labwave.gauges.stacking import run_attribute, select_run

from .test_netcdf import assert_read_back

FLUME = "iitb_hr_wallingford"


@pytest.fixture
def runs(tmp_path, small_text):
    """Two runs of the small file: the second's trigger one sample later, its operator named, and a
    blank cell (a different quality summary and still-water window)."""
    a = tmp_path / "a.txt"
    a.write_text(small_text)
    lines = small_text.replace("# trigger_s: 0.5", "# trigger_s: 0.6\n# operator: asha").split("\n")
    lines[12] = "0.2,,5.0"
    b = tmp_path / "b.txt"
    b.write_text("\n".join(lines).replace("# run: small", "# run: second"))
    return [read_gauge_file(p, FLUME) for p in (a, b)]


def same(a, b) -> bool:
    a, b = np.asarray(a), np.asarray(b)
    try:
        return np.array_equal(a, b, equal_nan=True)
    except TypeError:  # text
        return np.array_equal(a, b)


def test_differing_attributes_are_variables_over_run(runs):
    ds = stack_runs(runs)
    differing = [key for key in runs[0].attrs if not same(runs[0].attrs[key], runs[1].attrs[key])]
    assert {"file", "run", "trigger_s", "header_extra", "quality_summary"} <= set(differing)
    for key in differing:
        assert key not in ds.attrs, key
        if key == "run":
            assert ds["run"].values.tolist() == ["small", "second"]
            continue
        assert ds[key].dims[0] == "run", key
        for r, one in enumerate(runs):
            expected = one.attrs[key]
            got = run_attribute(ds, key, r)
            if isinstance(expected, np.ndarray):
                assert ds[key].dims == ("run", "gauge")
                np.testing.assert_array_equal(got, expected)
            else:
                assert got == expected and type(got) is type(expected), key
    assert "file" in ds.coords and "start" in ds.coords
    for key, value in ds.attrs.items():  # the rest: one value, the same for every run
        assert not (isinstance(value, str) and " | " in value), key
        assert key == "stack_notes" or same(value, runs[0].attrs[key]), key
    assert run_attribute(ds, "depth", 1) == 0.3 and run_attribute(ds, "no such key", 1, "x") == "x"
    assert ds["trigger_s"].values.tolist() == [0.5, 0.6]
    # one sample later on the same grid: kept exactly, not interpolated
    assert ds.attrs["stack_notes"] == "" and ds.sizes["time"] == 61
    np.testing.assert_array_equal(ds["raw"].values[1, :, :60], runs[1]["raw"].values)


def test_select_run_gives_back_each_run_as_it_was_read(runs):
    ds = stack_runs(runs)
    for r, one in enumerate(runs):
        got = select_run(ds, r)
        assert "run" not in got.dims and got.attrs["run"] == one.attrs["run"]
        assert got.attrs["trigger_s"] == one.attrs["trigger_s"]
        recorded = (got["quality"].values[0] & QUALITY_FLAGS["not_recorded"]) == 0  # not the stack's padding
        np.testing.assert_array_equal(got["eta"].values[:, recorded], one["eta"].values)
        np.testing.assert_array_equal(got["raw"].values[:, recorded], one["raw"].values)
    assert select_run(runs[0], 0) is runs[0]  # one run already


def test_stacked_runs_round_trip_through_netcdf(tmp_path, runs):
    ds = stack_runs(runs)
    # the epoch: the first run's trigger, start 2026-01-01T09:00:00 + trigger_s 0.5 s
    assert_read_back(ds, open_gauge_dataset(write_gauge_dataset(ds, tmp_path / "runs.nc")),
                     "2026-01-01T09:00:00.500000")


def test_stacking_adds_no_analysis_and_the_analysis_adds_repeatability(runs):
    ds = stack_runs(runs)
    assert not [name for name in ds.variables if name.startswith("repeatability")]
    rep = with_repeatability(ds)
    np.testing.assert_array_equal(rep["repeatability_amplitude_pct"].values, repeatability(ds)["amplitude_pct"])
    np.testing.assert_array_equal(rep["repeatability_profile_pct"].values, repeatability(ds)["profile_pct"])
    assert rep["repeatability_amplitude_pct"].dims == ("gauge",) and "repeatability_amplitude_pct" not in ds
    assert with_repeatability(runs[0]) is runs[0]  # one run: nothing to repeat


def _in_the_older_layout(ds):
    """``ds`` in the older stacked layout: differing strings joined with " | ", differing numbers as
    an array over the runs, differing per-gauge arrays joined as comma-separated numbers, and the
    files listed in a ``files`` attribute."""
    old = ds.copy()
    attrs = dict(ds.attrs)
    for name in [v for v in ds.data_vars if ds[v].dims[:1] == ("run",) and ds[v].dims in (("run",), ("run", "gauge"))
                 and ds[v].attrs.get("long_name", "").endswith(" of each run")]:
        values = ds[name].values
        if values.dtype.kind == "U":
            attrs[name] = " | ".join(values.tolist())
        elif values.ndim == 1:
            attrs[name] = values.astype(float)
        else:
            attrs[name] = " | ".join(",".join(f"{x:g}" for x in row) for row in values)
        old = old.drop_vars(name)
    attrs["run"] = " | ".join(ds["run"].values.tolist())
    attrs["file"] = " | ".join(ds["file"].values.tolist())
    attrs["files"] = attrs["file"]
    old.attrs = attrs
    return old


def test_a_file_in_the_older_stacked_layout_is_read_into_run_variables(tmp_path, runs):
    ds = stack_runs(runs)
    old = _in_the_older_layout(ds)
    assert isinstance(old.attrs["trigger_s"], np.ndarray) and " | " in old.attrs["quality_summary"]
    path = tmp_path / "old.nc"
    old.to_netcdf(path, format="NETCDF4", engine="netcdf4")
    back = open_gauge_dataset(path)
    assert "files" not in back.attrs
    assert not [k for k, v in back.attrs.items() if isinstance(v, str) and " | " in v]
    for name in ("quality_summary", "header_extra"):
        assert back[name].values.tolist() == ds[name].values.tolist(), name
    np.testing.assert_array_equal(back["trigger_s"].values, ds["trigger_s"].values)
    np.testing.assert_allclose(back["still_water_window_end_s"].values, ds["still_water_window_end_s"].values,
                               rtol=1e-5)  # written with 6 significant digits
    assert back["still_water_window_end_s"].dims == ("run", "gauge")
    assert set(back.attrs) == set(ds.attrs)
    a, b = analyse(back), analyse(ds)
    np.testing.assert_array_equal(a.gauges["amplitude_m"].values, b.gauges["amplitude_m"].values)
    assert [r["run"] for r in a.runs] == ["small", "second"]
