"""The LabVIEW TDMS reader: the same run as the text file gives the same η and analysis; properties,
trigger, profile mapping; every bad input a clear error naming file and channel/property, or flagged data."""

from __future__ import annotations

import warnings
from datetime import datetime

import numpy as np
import pytest

from labwave.analysis import analyse
from labwave.errors import ConfigError, IngestError, LabwaveWarning
from labwave.flume import load_flume
from labwave.gauges.ingest import ingest_files, read_gauge_file
from labwave.gauges.readers import read_tdms, sniff_format
from labwave.gauges.schema import QUALITY_FLAGS, validate_gauge_dataset

from .binary_samples import (
    MAT_SAMPLE,
    TDMS_SAMPLE,
    TEXT_SAMPLE,
    eta_tolerance,
    profile_with,
    small_columns,
    small_tdms,
)

FLUME = "iitb_hr_wallingford"
#: the TDMS sample holds float32 volts: each value within half an ulp, 2⁻²⁴ of itself, of the text's
FLOAT32_HALF_ULP = 2.0 ** -24


@pytest.fixture(scope="module")
def pair():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", LabwaveWarning)  # the samples' dropouts are flagged
        return read_gauge_file(TEXT_SAMPLE, FLUME), read_gauge_file(TDMS_SAMPLE, FLUME)


def test_sniffing_by_lead_in():
    assert sniff_format(TDMS_SAMPLE) == "tdms" and sniff_format(MAT_SAMPLE) == "mat"
    assert TDMS_SAMPLE.read_bytes()[:4] == b"TDSm"


def test_same_run_gives_the_text_files_eta_within_float32(pair):
    text, tdms = pair
    validate_gauge_dataset(tdms)
    # the calibrated values reach |still water + η| ≤ 96.3 mm here
    biggest = float(np.nanmax(np.abs(text["eta"].values + text["still_water_level"].values[:, None])))
    tol = eta_tolerance(biggest, FLOAT32_HALF_ULP)
    assert 2e-8 < tol < 3e-8  # 26 nm: 4000 times finer than the gauges' 0.1 mm
    a, b = text["eta"].values.astype(float), tdms["eta"].values.astype(float)
    assert np.array_equal(np.isnan(a), np.isnan(b))
    assert np.nanmax(np.abs(a - b)) <= tol
    assert np.nanmax(np.abs(a - b)) > 0  # float32 volts are not the text's decimals: the bound is the one at work
    np.testing.assert_allclose(tdms["still_water_level"].values, text["still_water_level"].values,
                               atol=FLOAT32_HALF_ULP * biggest)
    np.testing.assert_allclose(tdms["time"].values, text["time"].values, atol=1e-12)
    assert np.array_equal(tdms["x"].values, text["x"].values)
    assert np.array_equal(tdms["quality"].values, text["quality"].values)
    assert np.array_equal(tdms["quality_count"].values, text["quality_count"].values)
    # the raw volts are kept as read, in V, with the gain from the channels' properties
    assert tdms["raw"].attrs["units"] == "V"
    np.testing.assert_allclose(tdms["raw"].values * 50.0, text["raw"].values, rtol=FLOAT32_HALF_ULP, atol=0)
    np.testing.assert_allclose(tdms["calibration_gain"].values, 0.05)


def test_same_run_gives_the_same_provenance(pair):
    text, tdms = pair
    for key in ("source", "run", "trigger_s", "depth", "sample_rate_hz", "theory", "method", "epsilon", "flume",
                "quality_summary", "header_extra", "still_water_window", "range_m"):
        assert np.array_equal(tdms.attrs[key], text.attrs[key]), key
    assert tdms.attrs["reader"] == "tdms" and tdms.attrs["file"] == str(TDMS_SAMPLE)
    # wf_start_time is UTC; the text file's start is the same wall-clock time
    assert (datetime.fromisoformat(tdms.attrs["start"]).replace(tzinfo=None)
            == datetime.fromisoformat(text.attrs["start"]))
    assert "gain 50 mm/V (tdms file)" in tdms.attrs["calibration"]


def test_same_run_gives_the_same_analysis(pair):
    """Each figure moves by at most what an η change of ``tol`` can move it: A and a′ by tol (a′/A by
    tol/A), a crest time by tol over the pulse's slope (≈ A / FWHM), the celerity by two crest times
    over the 10d–80d travel time."""
    text, tdms = pair
    biggest = float(np.nanmax(np.abs(text["eta"].values + text["still_water_level"].values[:, None])))
    tol = eta_tolerance(biggest, FLOAT32_HALF_ULP)
    ra, rb = analyse(text, theory="rayleigh"), analyse(tdms, theory="rayleigh")
    ga, gb = ra.gauges, rb.gauges
    amp = ga["amplitude_m"].to_numpy()
    np.testing.assert_allclose(gb["amplitude_m"], amp, rtol=0, atol=tol)
    np.testing.assert_allclose(gb["trailing_ratio"], ga["trailing_ratio"], rtol=0, atol=2 * tol / amp.min())
    dt = tol / amp.min() * ga["fwhm_s"].max()
    np.testing.assert_allclose(gb["arrival_s"], ga["arrival_s"], rtol=0, atol=dt)
    travel = float(ga["arrival_s"].iloc[-1] - ga["arrival_s"].iloc[0])
    assert rb.runs[0]["celerity_m_s"] == pytest.approx(ra.runs[0]["celerity_m_s"], rel=2 * dt / travel)
    assert rb.runs[0]["celerity_m_s"] == pytest.approx(1.956, rel=0.005)  # and the run's truth (README)


def test_small_file_reads_its_properties(tmp_path):
    path = small_tdms(tmp_path / "s.tdms", group_properties={"theory": "fenton", "operator": "asha"})
    ds = read_gauge_file(path, None)  # no profile: positions, units, rate and depth are the file's
    assert ds.attrs["run"] == "small" and ds.attrs["sample_rate_hz"] == pytest.approx(10.0)
    assert ds.attrs["theory"] == "fenton" and "operator: asha" in ds.attrs["header_extra"]
    np.testing.assert_allclose(ds.x.values, [3.0, 9.0])
    np.testing.assert_allclose(ds.time.values[:2], [-0.5, -0.4])  # trigger_s = 0.5 s
    _, cols = small_columns()
    np.testing.assert_allclose(ds["eta"].values[0, 32], (cols["WG1"][32] - 5.0) * 1e-3, atol=2e-4)


def test_units_and_calibration_from_the_profile_where_the_file_has_none(tmp_path):
    path = small_tdms(tmp_path / "s.tdms", channel_properties={"WG1": {"unit_string": None},
                                                               "WG2": {"unit_string": None}})
    ds = read_gauge_file(path, FLUME)
    assert "units (mm) from the flume profile" in ds.attrs["notes"]
    assert "(profile iitb_hr_wallingford)" in ds.attrs["calibration"]
    with pytest.raises(IngestError, match=r"channel 'WG1' has no property 'unit_string'"):
        read_gauge_file(path, None)


def test_volts_with_gain_and_offset_properties(tmp_path):
    _, cols = small_columns()
    volts = {k: v / 40.0 for k, v in cols.items()}
    path = small_tdms(tmp_path / "v.tdms", channels=volts, units="Volts",
                      channel_properties={"WG1": {"gain": "40 mm/V", "offset": "1 mm"},
                                          "WG2": {"gain": "40 mm/V", "offset": "-2 mm"}})
    ds = read_gauge_file(path, None)
    np.testing.assert_allclose(ds["calibration_gain"].values, 0.04)
    np.testing.assert_allclose(ds["calibration_offset"].values, [0.001, -0.002])
    assert ds["raw"].attrs["units"] == "V"
    np.testing.assert_allclose(ds["eta"].values[0, 32], (cols["WG1"][32] - 5.0) * 1e-3, atol=2e-4)


def test_rate_from_a_time_channel(tmp_path):
    t, _ = small_columns()
    path = small_tdms(tmp_path / "t.tdms", extra={"Time": t}, channel_properties={
        "WG1": {"wf_increment": None}, "WG2": {"wf_increment": None}})
    ds = read_gauge_file(path, None)
    assert ds.attrs["sample_rate_hz"] == pytest.approx(10.0) and ds.sizes["gauge"] == 2
    assert "from the time channel 'Time'" in ds.attrs["notes"]
    bad = small_tdms(tmp_path / "t2.tdms", extra={"time": t * 1.1})  # wf_increment says 0.1 s
    with pytest.raises(IngestError, match=r"channel 'time'.*steps by 0.11 s but property 'wf_increment'"):
        read_gauge_file(bad, None)


def test_trigger_from_a_digital_channel(tmp_path):
    trig = np.zeros(60, dtype=bool)
    trig[7:] = True  # the paddle's stroke-start line goes high at sample 7: 0.7 s
    path = small_tdms(tmp_path / "d.tdms", group_properties={"trigger_s": None}, extra={"Trigger": trig})
    ds = read_gauge_file(path, None)
    assert ds.attrs["trigger_s"] == pytest.approx(0.7) and ds.time.values[7] == pytest.approx(0.0)
    assert list(ds.gauge.values) == ["WG1", "WG2"]  # the trigger is not a gauge
    flat = small_tdms(tmp_path / "f.tdms", group_properties={"trigger_s": None},
                      extra={"trigger": np.zeros(60)})
    with pytest.raises(IngestError, match=r"channel 'trigger' never changes"):
        read_gauge_file(flat, None)


def test_trigger_as_a_timestamp_property(tmp_path):
    path = small_tdms(tmp_path / "ts.tdms", group_properties={"trigger_s": np.datetime64("2026-01-01T09:00:01.2")})
    assert read_gauge_file(path, None).attrs["trigger_s"] == pytest.approx(1.2)


def test_profile_maps_other_names(tmp_path):
    _, cols = small_columns()
    chans = {"Dev1/ai0": cols["WG1"], "Dev1/ai1": cols["WG2"], "Dev1/ai7": cols["WG1"] * 0}
    common = {"dt": 0.1, "Unit": "mm", "unit_string": None, "wf_increment": None}
    path = small_tdms(tmp_path / "m.tdms", channels=chans, group="Run 3",
                      channel_properties={k: dict(common) for k in chans},
                      group_properties={"trigger_s": None, "Trig": 0.5})
    profile = profile_with(tmp_path, """
[readers.tdms]
group = "Run 3"
channels = { "Dev1/ai0" = "WG1", "Dev1/ai1" = "WG2" }
properties = { unit_string = "Unit", wf_increment = "dt", trigger_s = "Trig" }
""")
    ds = read_gauge_file(path, profile)
    assert list(ds.gauge.values) == ["WG1", "WG2"] and ds.attrs["trigger_s"] == 0.5
    np.testing.assert_allclose(ds.x.values, [3.0, 9.0])  # positions written in the file (position_m)
    assert "not read: Dev1/ai7" in ds.attrs["notes"]
    with pytest.raises(IngestError, match=r"channel 'Dev1/ai0' has no property 'unit_string'"):
        read_gauge_file(path, None)


def test_profile_reader_tables_are_checked(tmp_path):
    assert load_flume(FLUME).reader_map("tdms") == {}
    for table, message in [("[readers.tmds]\n", r"unknown section \[readers.tmds\].*did you mean \[readers.tdms\]"),
                           ("[readers.tdms]\ngruop = 'a'\n", r"unknown key 'readers.tdms.gruop'.*'group'"),
                           ("[readers.tdms]\nproperties = { units = 'U' }\n", r"maps 'units'"),
                           ("[readers.mat]\nchannels = { a = 'WG1', b = 'WG1' }\n", r"two file channels to one gauge"),
                           ("[readers.mat]\nstruct = 3\n", r"non-empty string")]:
        with pytest.raises(ConfigError, match=message):
            load_flume(profile_with(tmp_path, table))


def test_several_groups_need_a_choice(tmp_path):
    path = small_tdms(tmp_path / "g.tdms", group="run1")
    from nptdms import ChannelObject, TdmsWriter

    with TdmsWriter(str(path), mode="a") as w:
        w.write_segment([ChannelObject("run2", "WG1", np.ones(60), {"wf_increment": 0.1})])
    with pytest.raises(IngestError, match=r"holds 2 groups with channels \('run1', 'run2'\).*\[readers.tdms\] group"):
        read_gauge_file(path, FLUME)
    assert read_tdms(path, None, run="run1").header["run"] == "run1"
    with pytest.raises(IngestError, match=r"group 'run9' is not in the file"):
        read_gauge_file(path, FLUME, run="run9")


def test_groups_are_runs_stacked_by_ingest(tmp_path):
    """One group per run: ingest_files reads every group and stacks them along ``run``."""
    from nptdms import ChannelObject, GroupObject, TdmsWriter

    _, cols = small_columns()
    path = small_tdms(tmp_path / "runs.tdms", group="run1")
    with TdmsWriter(str(path), mode="a") as w:  # a second run: the same wave 2 mm higher, trigger 0.6 s
        w.write_segment([GroupObject("run2", {"trigger_s": 0.6, "depth_m": 0.3})]
                        + [ChannelObject("run2", name, v + 2.0, {"wf_increment": 0.1, "unit_string": "mm",
                                                                   "position_m": x})
                           for (name, v), x in zip(cols.items(), (3.0, 9.0))])
    ds = ingest_files([path], FLUME)
    assert list(ds.run.values) == ["run1", "run2"]
    # each run's own still water (5 and 7 mm) is taken off: the same η on each run's own clock
    np.testing.assert_allclose(ds["still_water_level"].values[:, 0], [0.005, 0.007], atol=2e-4)
    one = read_gauge_file(path, FLUME, run="run2")
    assert one.attrs["trigger_s"] == 0.6 and one.attrs["run"] == "run2"
    chosen = profile_with(tmp_path, '[readers.tdms]\ngroup = "run2"\n')
    assert "run" not in ingest_files([path], chosen).dims
    with pytest.raises(ConfigError, match=r"run='a', but a mat file holds one run"):
        read_gauge_file(MAT_SAMPLE, FLUME, run="a")


# ---- bad input: a clear error naming file and channel/property, or flagged data -------------------------


def test_truncated_last_segment_is_kept_and_flagged(tmp_path):
    path = small_tdms(tmp_path / "cut.tdms", segments=3)
    whole = path.read_bytes()
    path.write_bytes(whole[:-20])  # the last segment loses 20 bytes: WG2's last samples (non-interleaved)
    ds = read_gauge_file(path, None)
    validate_gauge_dataset(ds)
    assert ds.sizes["time"] == 60
    q = ds["quality"].values
    missing = np.isnan(ds["raw"].values)
    assert missing[1, -3:].all() and not missing[0].any()  # 20 bytes: 2.5 float64 samples of WG2
    assert (q[missing] & QUALITY_FLAGS["missing"]).all()
    assert (q[:, 57] & QUALITY_FLAGS["truncated"]).all() and int(ds["quality_count"].sel(flag="truncated")[0]) == 1
    assert "the file is truncated (the segment at byte" in ds.attrs["notes"]


def test_cut_inside_the_metadata_is_flagged_or_refused(tmp_path):
    path = small_tdms(tmp_path / "cut.tdms", segments=2)
    whole = path.read_bytes()
    second = whole.index(b"TDSm", 4)
    path.write_bytes(whole[:second + 40])  # the second segment's lead-in and a little of its metadata
    ds = read_gauge_file(path, None)
    assert ds.sizes["time"] == 30 and int(ds["quality_count"].sel(flag="truncated")[0]) == 1
    path.write_bytes(whole[:10])
    with pytest.raises(IngestError, match=r"cut\.tdms: the file: no group holds channels \(groups: none; the file is "
                                          r"truncated: the lead-in of the segment at byte 0 stops after 10 of 28"):
        read_gauge_file(path, None)


def test_missing_property_on_one_channel_is_named(tmp_path):
    path = small_tdms(tmp_path / "p.tdms", channel_properties={"WG2": {"unit_string": None}})
    with pytest.raises(IngestError, match=r"p\.tdms: group 'small', channel 'WG2' has no property 'unit_string' but "
                                          r"channel 'WG1' has"):
        read_gauge_file(path, FLUME)
    path = small_tdms(tmp_path / "r.tdms", channel_properties={"WG1": {"wf_increment": None},
                                                               "WG2": {"wf_increment": None}})
    with pytest.raises(IngestError, match=r"channel 'WG1' has no property 'wf_increment' \(the sample interval"):
        read_gauge_file(path, FLUME)


def test_channel_of_another_length_is_named(tmp_path):
    _, cols = small_columns()
    path = small_tdms(tmp_path / "l.tdms", channels={"WG1": cols["WG1"], "WG2": cols["WG2"][:50]})
    with pytest.raises(IngestError, match=r"l\.tdms: channel 'WG2' has 50 samples but channel 'WG1' has 60"):
        read_gauge_file(path, FLUME)


@pytest.mark.parametrize("props, message", [
    ({"WG1": {"unit_string": "cm"}, "WG2": {"unit_string": "cm"}}, r"channel 'WG1', property 'unit_string': unit 'cm'"),
    ({"WG2": {"unit_string": "V"}}, r"channel 'WG2', property 'unit_string' is 'V' but channel 'WG1' says 'mm'"),
    ({"WG1": {"wf_increment": -0.1}, "WG2": {"wf_increment": -0.1}}, r"channel 'WG1', property 'wf_increment': -0.1 must be positive"),
    ({"WG2": {"wf_increment": 0.2}}, r"channel 'WG2', property 'wf_increment' is 0.2 s but channel 'WG1' says 0.1 s"),
    ({"WG1": {"gain": "50 mm/V"}, "WG2": {"gain": "50 mm/V"}}, r"channel 'WG1', property 'gain': gain '50 mm/V' is per V"),
    ({"WG1": {"gain": 50.0}, "WG2": {"gain": 50.0}}, r"channel 'WG1', property 'gain': 50.0 is not text"),
    ({"WG1": {"offset": "2 V"}, "WG2": {"offset": "0 mm"}}, r"channel 'WG1', property 'offset'.*length"),
    ({"WG1": {"position_m": "far"}}, r"channel 'WG1', property 'position_m': 'far' is not a number"),
    ({"WG2": {"wf_start_time": np.datetime64("2026-01-01T09:00:05")}}, r"channel 'WG2', property 'wf_start_time'"),
])
def test_bad_channel_property_is_named(tmp_path, props, message):
    path = small_tdms(tmp_path / "b.tdms", channel_properties=props)
    with pytest.raises(IngestError, match=r"b\.tdms: group 'small', " + message):
        read_gauge_file(path, FLUME)


@pytest.mark.parametrize("props, message", [
    ({"depth_m": -0.3}, r"group 'small', property 'depth_m': -0.3 must be positive"),
    ({"trigger_s": "soon"}, r"group 'small', property 'trigger_s': 'soon' is not a number"),
    ({"quiet_window_s": "3, 1"}, r"group 'small', property 'quiet_window_s'"),
])
def test_bad_group_property_is_named(tmp_path, props, message):
    path = small_tdms(tmp_path / "g.tdms", group_properties=props)
    with pytest.raises(IngestError, match=message):
        read_gauge_file(path, FLUME)


def test_non_numeric_samples_are_kept_as_flagged_nan(tmp_path):
    _, cols = small_columns()
    text = np.array([f"{v:.1f}" for v in cols["WG1"]], dtype=object)
    text[12], text[20] = "abc", ""
    path = small_tdms(tmp_path / "n.tdms", channels={"WG1": text, "WG2": cols["WG2"]})
    ds = read_gauge_file(path, FLUME)
    assert np.isnan(ds["raw"].values[0, [12, 20]]).all()
    assert (ds["quality"].values[0, [12, 20]] & QUALITY_FLAGS["missing"]).all()
    assert ds.attrs["unreadable_cells"] == "sample 13, channel WG1: 'abc'"
    with pytest.raises(IngestError, match=r"n\.tdms, line 13: column WG1: not a number"):
        read_gauge_file(path, FLUME, strict=True)


def test_empty_and_wrong_files(tmp_path):
    path = small_tdms(tmp_path / "e.tdms", channels={"WG1": np.array([]), "WG2": np.array([])})
    with pytest.raises(IngestError, match=r"e\.tdms: channel 'WG1' has no samples"):
        read_gauge_file(path, FLUME)
    empty = tmp_path / "z.tdms"
    empty.write_bytes(b"")
    with pytest.raises(IngestError, match=r"z\.tdms, line 1: the file is empty"):
        read_gauge_file(empty, FLUME)
    times = small_tdms(tmp_path / "tm.tdms", channels={"WG1": np.array(["2026-01-01"] * 3, dtype="datetime64[us]")})
    with pytest.raises(IngestError, match=r"channel 'WG1' holds times"):
        read_gauge_file(times, FLUME)
    text = tmp_path / "t.tdms"
    text.write_text("not a tdms file\n")
    with pytest.raises(IngestError, match=r"t\.tdms: byte 0: a segment starts with b'not '"):
        read_gauge_file(text, FLUME, format="tdms")


def test_gauge_unknown_to_file_and_profile_is_named(tmp_path):
    _, cols = small_columns()
    path = small_tdms(tmp_path / "u.tdms", channels={"Untitled": cols["WG1"], "WG2": cols["WG2"]},
                      channel_properties={"WG1": {"position_m": None}, "WG2": {"position_m": None}})
    with pytest.raises(IngestError, match=r"u\.tdms: group 'small', channel 'Untitled' has no position: give property "
                                          r"'position_m' \[m\], or a flume profile with a gauge 'Untitled' \(the "
                                          r"profile iitb_hr_wallingford has WG1, WG2, WG3, WG4; the profile's "
                                          r"\[readers.tdms\] channels maps"):
        read_gauge_file(path, FLUME)
    volts = small_tdms(tmp_path / "v.tdms", units="V")
    with pytest.raises(IngestError, match=r"channel 'WG1' is in V with no calibration gain \(the profile "
                                          r"iitb_hr_wallingford's calibration is per mm\): give property 'gain'"):
        read_gauge_file(volts, FLUME)


def test_an_unknown_binary_file_is_not_read_as_csv(tmp_path):
    """A binary format no reader knows (a MATLAB v4 file, a damaged TDMS lead-in) is named as such."""
    whole = TDMS_SAMPLE.read_bytes()
    path = tmp_path / "x.tdms"
    path.write_bytes(b"TDSM" + whole[4:])
    with pytest.raises(IngestError, match=r"x\.tdms, line 1: no reader recognises this file \(readers: labtext, tdms, "
                                          r"mat, csv\)"):
        read_gauge_file(path, FLUME)


def test_ni_linear_scale_of_raw_counts_is_applied(tmp_path):
    """A DAQ that logs int16 counts with NI's linear scale (0.01 mm per count): npTDMS scales them."""
    _, cols = small_columns()
    counts = {k: np.round(v * 100).astype(np.int16) for k, v in cols.items()}
    scale = {"NI_Scaling_Status": "unscaled", "NI_Number_Of_Scales": 1, "NI_Scale[0]_Scale_Type": "Linear",
             "NI_Scale[0]_Linear_Slope": 0.01, "NI_Scale[0]_Linear_Y_Intercept": 0.0,
             "NI_Scale[0]_Linear_Input_Source": 0xFFFFFFFF}
    path = small_tdms(tmp_path / "c.tdms", channels=counts, channel_properties={"WG1": dict(scale), "WG2": dict(scale)})
    ds = read_gauge_file(path, FLUME)
    np.testing.assert_allclose(ds["raw"].values, np.vstack([cols["WG1"], cols["WG2"]]), atol=1e-9)
    assert "scaled by npTDMS with the channels' NI_Scale properties" in ds.attrs["notes"]
