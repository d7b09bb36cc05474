"""The MATLAB .mat reader: the same run as the text file gives the same η and analysis; the layout,
top-level variables, profile mapping (renamed variables, matrix columns); bad inputs named."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from labwave.analysis import analyse
from labwave.errors import IngestError, LabwaveWarning
from labwave.gauges.ingest import read_gauge_file
from labwave.gauges.readers import write_mat
from labwave.gauges.schema import QUALITY_FLAGS, validate_gauge_dataset

from .binary_samples import MAT_SAMPLE, TEXT_SAMPLE, eta_tolerance, profile_with, small_columns, small_mat

FLUME = "iitb_hr_wallingford"
#: the MAT sample holds float64 mm: each value within half an ulp, 2⁻⁵³ of itself, of the text's
FLOAT64_HALF_ULP = 2.0 ** -53


@pytest.fixture(scope="module")
def pair():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", LabwaveWarning)  # the samples' dropouts are flagged
        return read_gauge_file(TEXT_SAMPLE, FLUME), read_gauge_file(MAT_SAMPLE, FLUME)


def test_same_run_gives_the_text_files_eta_within_float64(pair):
    text, mat = pair
    validate_gauge_dataset(mat)
    biggest = float(np.nanmax(np.abs(text["eta"].values + text["still_water_level"].values[:, None])))
    tol = eta_tolerance(biggest, FLOAT64_HALF_ULP)
    assert tol < 2e-8  # two float32 ulps of 96 mm: the file itself adds 1e-17 m
    a, b = text["eta"].values.astype(float), mat["eta"].values.astype(float)
    assert np.array_equal(np.isnan(a), np.isnan(b))
    assert np.nanmax(np.abs(a - b)) <= tol
    np.testing.assert_allclose(mat["raw"].values, text["raw"].values, rtol=4 * FLOAT64_HALF_ULP, atol=0)
    np.testing.assert_allclose(mat["time"].values, text["time"].values, atol=1e-12)
    assert np.array_equal(mat["quality"].values, text["quality"].values)
    for key in ("source", "run", "start", "trigger_s", "depth", "sample_rate_hz", "theory", "method", "epsilon",
                "quality_summary", "header_extra", "calibration", "still_water_window"):
        assert np.array_equal(mat.attrs[key], text.attrs[key]), key
    assert mat.attrs["reader"] == "mat"


def test_same_run_gives_the_same_analysis(pair):
    """As for TDMS (test_readers_tdms): each figure within what an η change of ``tol`` can move it."""
    text, mat = pair
    biggest = float(np.nanmax(np.abs(text["eta"].values + text["still_water_level"].values[:, None])))
    tol = eta_tolerance(biggest, FLOAT64_HALF_ULP)
    ra, rb = analyse(text, theory="rayleigh"), analyse(mat, theory="rayleigh")
    amp = ra.gauges["amplitude_m"].to_numpy()
    np.testing.assert_allclose(rb.gauges["amplitude_m"], amp, rtol=0, atol=tol)
    np.testing.assert_allclose(rb.gauges["trailing_ratio"], ra.gauges["trailing_ratio"], rtol=0,
                               atol=2 * tol / amp.min())
    dt = tol / amp.min() * ra.gauges["fwhm_s"].max()
    np.testing.assert_allclose(rb.gauges["arrival_s"], ra.gauges["arrival_s"], rtol=0, atol=dt)
    assert rb.runs[0]["celerity_m_s"] == pytest.approx(ra.runs[0]["celerity_m_s"], rel=1e-6)


def test_top_level_variables_and_the_profiles_gauges(tmp_path):
    path = small_mat(tmp_path / "top.mat", struct=None, drop=("channels", "units"))
    ds = read_gauge_file(path, FLUME)  # gauges and units from the profile
    assert list(ds.gauge.values) == ["WG1", "WG2"] and ds["raw"].attrs["units"] == "mm"
    assert "gauges from the flume profile" in ds.attrs["notes"]
    np.testing.assert_allclose(ds.time.values[:2], [-0.5, -0.4])
    with pytest.raises(IngestError, match=r"top\.mat: variable 'channels' is absent"):
        read_gauge_file(path, None)


def test_rate_from_time_or_sample_rate(tmp_path):
    ds = read_gauge_file(small_mat(tmp_path / "a.mat", drop=("sample_rate_hz",)), None)
    assert ds.attrs["sample_rate_hz"] == pytest.approx(10.0)
    ds = read_gauge_file(small_mat(tmp_path / "b.mat", drop=("time",)), None)
    assert ds.attrs["sample_rate_hz"] == 10.0
    with pytest.raises(IngestError, match=r"variable 'run.time' steps by 0.1 s but variable 'run.sample_rate_hz'"):
        read_gauge_file(small_mat(tmp_path / "c.mat", sample_rate_hz=20.0), None)
    with pytest.raises(IngestError, match=r"variable 'run.sample_rate_hz' is absent and there is no variable 'run.time'"):
        read_gauge_file(small_mat(tmp_path / "d.mat", drop=("time", "sample_rate_hz")), None)


def test_volts_with_gain_and_offset(tmp_path):
    _, cols = small_columns()
    path = small_mat(tmp_path / "v.mat", WG1=cols["WG1"] / 40, WG2=cols["WG2"] / 40, units="V",
                     gain=["40 mm/V", "40 mm/V"], offset="1 mm, -2 mm")
    ds = read_gauge_file(path, None)
    np.testing.assert_allclose(ds["calibration_gain"].values, 0.04)
    np.testing.assert_allclose(ds["calibration_offset"].values, [0.001, -0.002])
    assert "(mat file)" in ds.attrs["calibration"]


def test_profile_maps_another_layout(tmp_path):
    """A lab's own layout: data.eta a matrix (samples x gauges), data.t, info.fs."""
    t, cols = small_columns()
    path = write_mat(tmp_path / "lab.mat", {"data": {"t": t, "eta": np.column_stack([cols["WG1"], cols["WG2"]])},
                                            "info": {"fs": 10.0, "unit": "mm", "trig": 0.5}}, force=True)
    profile = profile_with(tmp_path, """
[readers.mat]
channels = { "data.eta(:,1)" = "WG1", "data.eta(:,2)" = "WG2" }
variables = { time = "data.t", sample_rate_hz = "info.fs", units = "info.unit", trigger_s = "info.trig" }
""")
    ds = read_gauge_file(path, profile)
    assert list(ds.gauge.values) == ["WG1", "WG2"] and ds.attrs["trigger_s"] == 0.5
    np.testing.assert_allclose(ds["raw"].values[1], cols["WG2"])
    np.testing.assert_allclose(ds.x.values, [3.0, 9.0])  # positions from the profile
    bad = profile_with(tmp_path, '[readers.mat]\nchannels = { "data.eta(:,3)" = "WG1" }\n')
    with pytest.raises(IngestError, match=r"variable 'data.eta\(:,3\)': index 3 is outside 1..2"):
        read_gauge_file(path, bad)
    missing = profile_with(tmp_path, '[readers.mat]\nstruct = "run"\n')
    with pytest.raises(IngestError, match=r"variable 'run' is not in the file as a struct"):
        read_gauge_file(path, missing)


# ---- bad input -----------------------------------------------------------------------------------------


def test_wrong_variable_names_are_named(tmp_path):
    path = small_mat(tmp_path / "w.mat", channels=["WG1", "WG9"])
    with pytest.raises(IngestError, match=r"w\.mat: variable 'run.WG9' is not in the file \(gauge 'WG9'; variables: "):
        read_gauge_file(path, FLUME)
    path = small_mat(tmp_path / "u.mat", units="furlongs")
    with pytest.raises(IngestError, match=r"variable 'run.units': unit 'furlongs' is not one of mm, V"):
        read_gauge_file(path, FLUME)


def test_channel_of_another_length_is_named(tmp_path):
    _, cols = small_columns()
    path = small_mat(tmp_path / "l.mat", WG2=cols["WG2"][:50])
    with pytest.raises(IngestError, match=r"l\.mat: variable 'run.WG2' has 50 samples but variable 'run.WG1' has 60"):
        read_gauge_file(path, FLUME)


@pytest.mark.parametrize("change, message", [
    (dict(WG1="abc"), r"variable 'run.WG1' is text: expected a vector"),
    (dict(WG1=np.ones((3, 20))), r"variable 'run.WG1' has shape \(3, 20\)"),
    (dict(WG1={"a": 1.0}), r"variable 'run.WG1' is a struct"),
    (dict(depth_m=-1.0), r"variable 'run.depth_m': -1.0 must be positive"),
    (dict(positions_m=np.array([3.0])), r"variable 'run.positions_m' gives 1 values for 2 channels"),
    (dict(gain=["50 mm/V"] * 2), r"variable 'run.gain': gain '50 mm/V' is per V, but the values are in 'mm'"),
    (dict(start="yesterday"), r"variable 'run.start': 'yesterday' is not ISO 8601"),
    (dict(trigger_s="soon"), r"variable 'run.trigger_s': 'soon' is not a number"),
    (dict(quiet_window_s=np.array([3.0, 1.0])), r"variable 'run.quiet_window_s'"),
    (dict(time=np.arange(60.0)[::-1]), r"variable 'run.time': sample 2: time 58 s does not increase"),
])
def test_bad_variable_is_named(tmp_path, change, message):
    path = small_mat(tmp_path / "b.mat", **change)
    with pytest.raises(IngestError, match=r"b\.mat: " + message):
        read_gauge_file(path, FLUME)


def test_non_numeric_cells_are_kept_as_flagged_nan(tmp_path):
    _, cols = small_columns()
    cell = np.array(list(cols["WG1"]), dtype=object)
    cell[12] = "abc"
    path = small_mat(tmp_path / "n.mat", WG1=cell)
    ds = read_gauge_file(path, FLUME)
    assert np.isnan(ds["raw"].values[0, 12]) and ds["quality"].values[0, 12] & QUALITY_FLAGS["missing"]
    assert ds.attrs["unreadable_cells"] == "sample 13, channel WG1: 'abc'"
    with pytest.raises(IngestError, match=r"n\.mat, line 13: column WG1: not a number"):
        read_gauge_file(path, FLUME, strict=True)


def test_truncated_empty_and_v73_files(tmp_path):
    whole = small_mat(tmp_path / "t.mat").read_bytes()
    cut = tmp_path / "cut.mat"
    cut.write_bytes(whole[: len(whole) // 2])
    with pytest.raises(IngestError, match=r"cut\.mat: the file is not a readable MAT v5 file: byte 128: a data "
                                          r"element of \d+ bytes runs past the end"):
        read_gauge_file(cut, FLUME)
    broken = bytearray(whole)
    broken[300] ^= 0xFF  # a byte inside the compressed variable: zlib refuses it
    cut.write_bytes(bytes(broken))
    with pytest.raises(IngestError, match=r"cut\.mat: byte 128: a compressed variable does not decompress"):
        read_gauge_file(cut, FLUME)
    header_only = tmp_path / "h.mat"
    header_only.write_bytes(whole[:128])
    with pytest.raises(IngestError, match=r"h\.mat: the file holds no variables"):
        read_gauge_file(header_only, None)
    empty = small_mat(tmp_path / "e.mat", time=np.array([]), WG1=np.array([]), WG2=np.array([]))
    with pytest.raises(IngestError, match=r"e\.mat: variable 'run.WG1' has no samples"):
        read_gauge_file(empty, FLUME)
    v73 = tmp_path / "new.mat"
    v73.write_bytes(b"MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: ... HDF5 schema 1.00 ." + bytes(64))
    with pytest.raises(IngestError, match=r"new\.mat: the file is a MATLAB 7.3 \(HDF5\) MAT file: save it as v7"):
        read_gauge_file(v73, FLUME)


def test_written_twice_is_the_same_file(tmp_path):
    a = small_mat(tmp_path / "a.mat").read_bytes()
    b = small_mat(tmp_path / "b.mat").read_bytes()
    assert a == b and a.startswith(b"MATLAB 5.0 MAT-file, written by labwave")


def test_corrupt_data_type_is_refused_before_scipy_parses_it(tmp_path):
    """An uncompressed file whose small element's type is garbage: scipy.io's C reader crashes the
    interpreter on it (found by mutating files); the layout check refuses it first."""
    t, cols = small_columns()
    path = write_mat(tmp_path / "raw.mat", {"run": {"time": t, **cols, "channels": ["WG1", "WG2"], "units": "mm",
                                                    "positions_m": np.array([3.0, 9.0]), "depth_m": 0.3}},
                     compress=False, force=True)
    assert read_gauge_file(path, None).sizes["gauge"] == 2
    data = bytearray(path.read_bytes())
    tag = data.index(b"\x10\x00\x03\x00WG2")  # the small element (miUTF8, 3 bytes) of the text 'WG2' in channels
    data[tag + 1] = 175  # its type becomes 0xAF10
    path.write_bytes(bytes(data))
    with pytest.raises(IngestError, match=rf"raw\.mat: the file is not a readable MAT v5 file: .*byte {tag}: "
                                          r"unknown data type 44816"):
        read_gauge_file(path, None)


def test_gauge_unknown_to_file_and_profile_is_named(tmp_path):
    _, cols = small_columns()
    path = small_mat(tmp_path / "u.mat", drop=("positions_m",), channels=["eta1", "WG2"], eta1=cols["WG1"])
    with pytest.raises(IngestError, match=r"u\.mat: variable 'run.eta1' has no position: give variable "
                                          r"'run.positions_m' \[m\], or a flume profile with a gauge 'eta1'"):
        read_gauge_file(path, FLUME)
    with pytest.raises(IngestError, match=r"variable 'run.WG1' is in V with no calibration gain \(no profile gauge"):
        read_gauge_file(small_mat(tmp_path / "v.mat", units="V"), None)


@pytest.mark.parametrize("scene", [dict(epsilon=0.6, theory="fenton", method="mmtm", seed=5, trailing_ratio=0.03),
                                   dict(epsilon=0.1, theory="rayleigh", method="gm", seed=6, depth=0.25)])
def test_other_runs_agree_in_all_three_formats(tmp_path, scene):
    """Other amplitudes, theories and depths: TDMS (float32 volts) and MAT give the text file's η within
    each file's precision, the same flags, and the same amplitudes."""
    from .binary_samples import three_formats

    text, tdms, mat, truth = three_formats(tmp_path, noise=0.001, offset=0.005, dropout=0.005, **scene)
    ref = read_gauge_file(text, FLUME)
    biggest = float(np.nanmax(np.abs(ref["eta"].values + ref["still_water_level"].values[:, None])))
    amp = analyse(ref).gauges["amplitude_m"].to_numpy()
    np.testing.assert_allclose(amp, truth.amplitude, rtol=0.03)  # the run is what it says
    for path, precision in ((tdms, 2.0 ** -24), (mat, FLOAT64_HALF_ULP)):
        ds = read_gauge_file(path, FLUME)
        assert ds.attrs["depth"] == ref.attrs["depth"] and np.array_equal(ds["quality"].values, ref["quality"].values)
        tol = eta_tolerance(biggest, precision)
        assert np.nanmax(np.abs(ds["eta"].values.astype(float) - ref["eta"].values)) <= tol
        np.testing.assert_allclose(analyse(ds).gauges["amplitude_m"], amp, rtol=0, atol=tol)


def test_write_synthetic_binary_refuses_other_suffixes_and_overwriting(tmp_path):
    from labwave.errors import ConfigError
    from labwave.gauges.synthetic import write_synthetic_binary

    with pytest.raises(ConfigError, match=r"writes .tdms or .mat files, not '.h5'"):
        write_synthetic_binary(tmp_path / "run.h5", seed=1)
    path = tmp_path / "run.mat"
    path.write_text("keep me")
    with pytest.raises(ConfigError, match="exists"):
        write_synthetic_binary(path, seed=1)
    assert path.read_text() == "keep me"
