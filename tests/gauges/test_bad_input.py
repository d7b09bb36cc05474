"""Bad input: each case ends in a clean dataset with the problem flagged, or an IngestError naming
the file, the line and what was expected. Never a traceback, never a silent drop."""

from __future__ import annotations

import numpy as np
import pytest

from labwave.errors import ConfigError, IngestError
from labwave.gauges.ingest import read_gauge_file
from labwave.gauges.schema import QUALITY_FLAGS, validate_gauge_dataset

FLUME = "iitb_hr_wallingford"
FIRST_DATA_LINE = 10  # in small_text: 8 header lines, the column row, then data


def write(tmp_path, text, name="run.txt"):
    path = tmp_path / name
    path.write_text(text)
    return path


def lines_of(text):
    return text.split("\n")


def flagged(ds, flag):
    return (ds["quality"].values & QUALITY_FLAGS[flag]) != 0


def test_clean_file_keeps_every_sample(tmp_path, small_text):
    ds = read_gauge_file(write(tmp_path, small_text), FLUME)
    validate_gauge_dataset(ds)
    assert ds.sizes["time"] == 60
    assert not ds["quality"].values.any()
    # time from the trigger (0.5 s on the logging clock)
    np.testing.assert_allclose(ds.time.values, np.arange(60) / 10 - 0.5)
    # still water 5 mm (+ the small ripple's mean) removed; raw kept as written
    assert ds["raw"].values[0, 0] == 5.0
    np.testing.assert_allclose(ds["still_water_level"].values, [0.0051, 0.00505], atol=2e-5)


@pytest.mark.parametrize("key", ["run", "start", "sample_rate_hz", "units", "channels"])
def test_missing_header_key(tmp_path, small_text, key):
    text = "\n".join(line for line in lines_of(small_text) if not line.startswith(f"# {key}:"))
    with pytest.raises(IngestError) as err:
        read_gauge_file(write(tmp_path, text), FLUME)
    assert err.value.line == 8  # the column row, where the header block ended
    assert repr(key) in str(err.value) and "run.txt" in str(err.value)


def test_misspelt_header_key_is_named(tmp_path, small_text):
    text = small_text.replace("# sample_rate_hz: 10", "# sample_rate: 10")
    with pytest.raises(IngestError, match="misspelling"):
        read_gauge_file(write(tmp_path, text), FLUME)


def test_contradictory_repeated_key(tmp_path, small_text):
    text = small_text.replace("# depth_m: 0.3\n", "# depth_m: 0.3\n# sample_rate_hz: 80\n")
    with pytest.raises(IngestError, match="contradicts line 3") as err:
        read_gauge_file(write(tmp_path, text), FLUME)
    assert err.value.line == 9


def test_positions_disagree_with_channels(tmp_path, small_text):
    text = small_text.replace("# positions_m: 3.0, 9.0", "# positions_m: 3.0, 9.0, 15.0")
    with pytest.raises(IngestError, match="one per channel") as err:
        read_gauge_file(write(tmp_path, text), FLUME)
    assert err.value.line == 6


def test_columns_disagree_with_channels(tmp_path, small_text):
    text = small_text.replace("time,WG1,WG2", "time,WG1,WG3")
    with pytest.raises(IngestError, match="disagree with header key 'channels'") as err:
        read_gauge_file(write(tmp_path, text), FLUME)
    assert err.value.line == 9


def test_bad_start_and_units(tmp_path, small_text):
    with pytest.raises(IngestError, match="ISO 8601"):
        read_gauge_file(write(tmp_path, small_text.replace("2026-01-01T09:00:00", "yesterday")), FLUME)
    with pytest.raises(IngestError, match="'units'") as err:
        read_gauge_file(write(tmp_path, small_text.replace("# units: mm", "# units: furlongs")), FLUME)
    assert err.value.line == 4


def test_time_spacing_disagrees_with_sample_rate(tmp_path, small_text):
    text = small_text.replace("# sample_rate_hz: 10", "# sample_rate_hz: 80")
    with pytest.raises(IngestError, match="disagrees with sample_rate_hz = 80") as err:
        read_gauge_file(write(tmp_path, text), FLUME)
    assert err.value.line == FIRST_DATA_LINE + 1


def test_one_missing_time_step_is_flagged(tmp_path, small_text):
    lines = lines_of(small_text)
    del lines[FIRST_DATA_LINE - 1 + 20]  # the sample at t = 2.0 s never reached the file
    ds = read_gauge_file(write(tmp_path, "\n".join(lines)), FLUME)
    assert ds.sizes["time"] == 59
    gap = flagged(ds, "time_gap")
    assert gap.sum() == 2 and gap[:, 20].all()  # the sample after the gap, both gauges
    assert ds["quality_count"].sel(flag="time_gap").values.tolist() == [1, 1]


def test_time_going_backwards_is_refused(tmp_path, small_text):
    lines = lines_of(small_text)
    lines[FIRST_DATA_LINE - 1 + 5] = lines[FIRST_DATA_LINE - 1 + 5].replace("0.5,", "0.1,", 1)
    with pytest.raises(IngestError, match="does not increase") as err:
        read_gauge_file(write(tmp_path, "\n".join(lines)), FLUME)
    assert err.value.line == FIRST_DATA_LINE + 5


def test_non_numeric_cell_is_kept_as_flagged_nan(tmp_path, small_text):
    lines = lines_of(small_text)
    row = FIRST_DATA_LINE - 1 + 7
    lines[row] = lines[row].rsplit(",", 1)[0] + ",abc"
    path = write(tmp_path, "\n".join(lines))
    ds = read_gauge_file(path, FLUME)
    assert ds.sizes["time"] == 60
    assert np.isnan(ds["raw"].values[1, 7]) and np.isnan(ds["eta"].values[1, 7])
    assert flagged(ds, "missing")[1, 7] and flagged(ds, "missing").sum() == 1
    assert f"line {FIRST_DATA_LINE + 7}, column WG2: 'abc'" in ds.attrs["unreadable_cells"]
    with pytest.raises(IngestError, match="column WG2: not a number") as err:
        read_gauge_file(path, FLUME, strict=True)
    assert err.value.line == FIRST_DATA_LINE + 7


def test_blank_and_nan_samples_are_kept_flagged_and_counted(tmp_path, small_text):
    lines = lines_of(small_text)
    lines[FIRST_DATA_LINE - 1 + 3] = "0.3,,5.0"
    lines[FIRST_DATA_LINE - 1 + 4] = "0.4,NaN,5.0"
    lines[FIRST_DATA_LINE - 1 + 5] = "0.5,5.0,nan"
    ds = read_gauge_file(write(tmp_path, "\n".join(lines)), FLUME)
    assert ds.sizes["time"] == 60
    missing = flagged(ds, "missing")
    assert missing[0, 3] and missing[0, 4] and missing[1, 5] and missing.sum() == 3
    assert np.isnan(ds["eta"].values[missing]).all()
    assert ds["quality_count"].sel(flag="missing").values.tolist() == [2, 1]
    assert "WG1: 2 missing" in ds.attrs["quality_summary"]


def test_blank_line_in_the_middle_is_a_sample_with_nothing(tmp_path, small_text):
    lines = lines_of(small_text)
    lines.insert(FIRST_DATA_LINE - 1 + 10, "")
    # a blank row is a sample whose time is also unknown: with a time column it is filled and flagged
    ds = read_gauge_file(write(tmp_path, "\n".join(lines)), FLUME)
    assert ds.sizes["time"] == 61
    assert flagged(ds, "missing")[:, 10].all() and flagged(ds, "time_gap")[:, 10].all()


def test_truncated_last_line(tmp_path, small_text):
    text = small_text.rstrip("\n")
    text = text[: text.rindex(",") + 2]  # "5.9,5" of "5.9,5.0,5.1"... cut inside the last field
    last = text.split("\n")[-1]
    text = text[: len(text) - len(last)] + last.split(",")[0] + "," + last.split(",")[1][:1]
    ds = read_gauge_file(write(tmp_path, text), FLUME)
    assert ds.sizes["time"] == 60  # the cut sample is kept
    trunc = flagged(ds, "truncated")
    assert trunc[:, -1].all() and trunc.sum() == 2
    assert np.isnan(ds["raw"].values[1, -1]) and flagged(ds, "missing")[1, -1]
    assert "truncated" in ds.attrs["notes"]


def test_too_many_fields_is_refused_with_its_line(tmp_path, small_text):
    lines = lines_of(small_text)
    lines[FIRST_DATA_LINE - 1 + 12] += ",7.0"
    with pytest.raises(IngestError, match="expected 3 fields") as err:
        read_gauge_file(write(tmp_path, "\n".join(lines)), FLUME)
    assert err.value.line == FIRST_DATA_LINE + 12


def test_samples_at_the_range_limit_are_clipped_and_flagged(tmp_path, small_text):
    lines = lines_of(small_text)
    lines[FIRST_DATA_LINE - 1 + 31] = "3.1,300.0,5.0"   # at the +300 mm limit of a 600 mm gauge
    lines[FIRST_DATA_LINE - 1 + 32] = "3.2,350.0,5.0"   # beyond it
    ds = read_gauge_file(write(tmp_path, "\n".join(lines)), FLUME)
    clipped = flagged(ds, "clipped")
    assert clipped[0, 31] and clipped[0, 32] and clipped.sum() == 2
    assert ds["raw"].values[0, 32] == 350.0            # raw kept as written
    swl = float(ds["still_water_level"].values[0])
    assert ds["eta"].values[0, 32] == pytest.approx(0.300 - swl)  # clipped to the limit


def test_dead_channel_is_flagged_and_analysis_skips_it(tmp_path, small_text):
    from labwave.analysis import analyse

    lines = lines_of(small_text)
    for i in range(60):
        k = FIRST_DATA_LINE - 1 + i
        lines[k] = lines[k].rsplit(",", 1)[0] + ",5.0"
    ds = read_gauge_file(write(tmp_path, "\n".join(lines)), FLUME)
    dead = flagged(ds, "dead_channel")
    assert dead[1].all() and not dead[0].any()
    result = analyse(ds)
    assert np.isnan(result.gauges["amplitude_m"].iloc[1])
    assert result.gauges["amplitude_m"].iloc[0] > 0.03


def test_dead_channel_warns(tmp_path, small_text):
    from labwave.errors import LabwaveWarning

    lines = lines_of(small_text)
    for i in range(60):
        k = FIRST_DATA_LINE - 1 + i
        lines[k] = lines[k].rsplit(",", 1)[0] + ",5.0"
    with pytest.warns(LabwaveWarning, match="WG2: 60 dead_channel"):
        read_gauge_file(write(tmp_path, "\n".join(lines)), FLUME)


def test_no_samples(tmp_path, small_text):
    header_only = small_text.split("time,WG1,WG2")[0] + "time,WG1,WG2\n"
    with pytest.raises(IngestError, match="no samples") as err:
        read_gauge_file(write(tmp_path, header_only), FLUME)
    assert err.value.line == FIRST_DATA_LINE


def test_no_column_row(tmp_path, small_text):
    header_only = small_text.split("time,WG1,WG2")[0]
    with pytest.raises(IngestError, match="no row of column names"):
        read_gauge_file(write(tmp_path, header_only), FLUME)


def test_empty_file(tmp_path):
    with pytest.raises(IngestError, match="empty") as err:
        read_gauge_file(write(tmp_path, ""), FLUME)
    assert err.value.path.endswith("run.txt")


def test_missing_file(tmp_path):
    with pytest.raises(IngestError, match="cannot open"):
        read_gauge_file(tmp_path / "nope.txt", FLUME)


def test_channel_without_position(tmp_path, small_text):
    text = small_text.replace("# positions_m: 3.0, 9.0\n", "").replace("WG2", "WGX")
    with pytest.raises(IngestError, match="'WGX' has no position"):
        read_gauge_file(write(tmp_path, text), FLUME)


def test_volts_without_gain(tmp_path, small_text):
    text = small_text.replace("# units: mm", "# units: V")
    with pytest.raises(IngestError, match="give header key 'gain'"):
        read_gauge_file(write(tmp_path, text), FLUME)


def test_unknown_reader_name(tmp_path, small_text):
    with pytest.raises(ConfigError, match="readers: labtext, tdms, mat, csv"):
        read_gauge_file(write(tmp_path, small_text), FLUME, format="hdf5")


def test_too_many_fields_in_the_first_row_is_refused(tmp_path, small_text):
    """pandas would drop the extra field of the first row with only a warning: refused instead."""
    lines = lines_of(small_text)
    lines[FIRST_DATA_LINE - 1] += ",7.0"
    with pytest.raises(IngestError, match="expected 3 fields") as err:
        read_gauge_file(write(tmp_path, "\n".join(lines)), FLUME)
    assert err.value.line == FIRST_DATA_LINE


def _without_time_column(text):
    """small_text with its time column left out (times from the sample rate)."""
    head, body = text.split("time,WG1,WG2\n")
    return head + "WG1,WG2\n" + "\n".join(row.split(",", 1)[1] for row in body.strip().split("\n")) + "\n"


@pytest.mark.parametrize("rate", ["1e308", "1e-310", "5e-324", "1e-307"])
def test_sample_rate_with_no_time_axis_is_refused_at_its_line(tmp_path, small_text, rate):
    """No time column: 1e308 Hz gives steps of 1e-308 s, lost next to the 0.5 s trigger; 1e-310 Hz and
    5e-324 Hz have no finite period; 1e-307 Hz (a period of 1e307 s) overflows by the 60th sample."""
    text = _without_time_column(small_text).replace("# sample_rate_hz: 10", f"# sample_rate_hz: {rate}")
    with pytest.raises(IngestError, match="sample_rate_hz") as err:
        read_gauge_file(write(tmp_path, text), FLUME)
    assert err.value.line == 3 and "run.txt" in str(err.value)


def test_sample_rate_refused_for_the_files_sample_count(tmp_path, small_text):
    """1e-300 Hz (a period of 1e300 s) gives finite times for 60 samples and is kept; it is the sample
    count that makes 1e-307 Hz fail."""
    text = _without_time_column(small_text).replace("# sample_rate_hz: 10", "# sample_rate_hz: 1e-300")
    ds = read_gauge_file(write(tmp_path, text), FLUME)
    validate_gauge_dataset(ds)
    assert np.isfinite(ds.time.values).all() and (np.diff(ds.time.values) > 0).all()


def test_a_time_axis_lost_in_the_trigger_is_an_ingest_error(tmp_path, small_text):
    """A trigger so far from the logging clock's times that their 0.1 s steps are lost in its rounding:
    the dataset would fail the schema, and the error names the file."""
    text = small_text.replace("# trigger_s: 0.5", "# trigger_s: 1e20")
    with pytest.raises(IngestError, match="increase strictly") as err:
        read_gauge_file(write(tmp_path, text), FLUME)
    assert "run.txt" in str(err.value)


def test_a_readers_rate_with_no_time_axis_is_an_ingest_error(tmp_path):
    """A reader of another format that gives a rate with no usable time axis: an IngestError naming
    the file (its header has no line to name)."""
    from labwave.gauges.readers import READERS, RawRecording, register_reader

    def read(path, flume=None):
        return RawRecording(path=str(path), reader="rate", channels=["WG1"], values=np.ones((1, 50)), units="mm",
                            sample_rate_hz=1e308, time=None, first_line=1,
                            header={"run": "r", "start": "", "trigger_s": 0.5, "positions_m": [1.0],
                                    "depth_m": 0.3})

    register_reader("rate", lambda head: head.startswith(b"RATE"), read)
    try:
        path = tmp_path / "run.rate"
        path.write_bytes(b"RATE")
        with pytest.raises(IngestError, match="sample_rate_hz = 1e\\+308") as err:
            read_gauge_file(path, None)
        assert "run.rate" in str(err.value) and err.value.line is None
    finally:
        READERS.pop("rate")


def test_validator_refuses_a_time_axis_that_is_not_finite(small_text, tmp_path):
    from labwave.errors import SchemaError

    ds = read_gauge_file(write(tmp_path, small_text), FLUME).isel(time=slice(0, 2))
    validate_gauge_dataset(ds)
    with pytest.raises(SchemaError, match="finite"):
        validate_gauge_dataset(ds.assign_coords(time=("time", [0.0, np.inf], ds.time.attrs)))
