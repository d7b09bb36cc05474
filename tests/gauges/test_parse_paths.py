"""The parse paths of the lab reader: a file large enough for pandas' parallel read, and the
no-copy view of pandas' 2-D block."""

from __future__ import annotations

import io
import warnings

import numpy as np
import pandas as pd
import pytest

from labwave.errors import IngestError, LabwaveWarning
from labwave.gauges.readers import table
from labwave.gauges.ingest import read_gauge_file

from .conftest import SMALL_HEADER


def _big_file(path, rows=60000, bad_row=None):
    """A lab file above pandas' parallel-read threshold (5 MB)."""
    rng = np.random.default_rng(1)
    names = [f"WG{i + 1}" for i in range(16)]
    df = pd.DataFrame(5.0 + rng.normal(0, 1, (rows, 16)), columns=names)
    df.insert(0, "time", np.arange(rows) / 80.0)
    header = SMALL_HEADER.split("time,")[0].replace("sample_rate_hz: 10", "sample_rate_hz: 80").replace(
        "WG1, WG2", ", ".join(names)).replace("3.0, 9.0", ", ".join(str(1.5 * (i + 1)) for i in range(16)))
    body = df.to_csv(index=False, float_format="%.4f", lineterminator="\n")
    if bad_row is not None:
        lines = body.split("\n")
        lines[bad_row] += ",1.0"
        body = "\n".join(lines)
    path.write_text(header + body)
    return header.count("\n")


@pytest.mark.parametrize("bad_row", [None, 50000])
def test_a_file_pandas_may_read_in_parallel(tmp_path, bad_row):
    """Above 5 MB pandas may split the read of a path over threads: the values are still the
    file's own, and a bad row is still named by its line in the file."""
    path = tmp_path / "big.txt"
    header_lines = _big_file(path, bad_row=bad_row)
    assert path.stat().st_size > 5 * 2**20
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", LabwaveWarning)
        if bad_row is None:
            ds = read_gauge_file(path, None)
            ref = pd.read_csv(io.StringIO(path.read_text()), comment="#")
            np.testing.assert_array_equal(ds["raw"].values, ref.iloc[:, 1:].to_numpy().T)
        else:
            with pytest.raises(IngestError) as err:
                read_gauge_file(path, None)
            # body line bad_row (0 = the column row) is file line header_lines + bad_row + 1
            assert err.value.line == header_lines + bad_row + 1


def test_channel_rows_view_pandas_block_or_refuse():
    """The channels come as a view of pandas' one 2-D block, else None (the caller copies)."""
    values = np.arange(15.0).reshape(5, 3)
    one_block = pd.DataFrame(values, columns=["time", "a", "b"])
    view = table.channel_rows(one_block, [1, 2])
    assert view is not None and np.array_equal(view, values[:, 1:].T)
    assert np.shares_memory(view, one_block.iloc[:, 1].to_numpy())
    assert table.channel_rows(one_block, [2, 1]) is None  # not in the frame's order
    assert table.channel_rows(one_block, [0, 2]) is None  # not consecutive
    blocks = pd.DataFrame(values[:, :2].copy(), columns=["time", "a"])
    blocks["b"] = values[:, 2].copy()  # a column added later: a block of its own
    assert table.buffer_of(blocks.iloc[:, 1].to_numpy()) is not table.buffer_of(blocks.iloc[:, 2].to_numpy())
    assert table.channel_rows(blocks, [1, 2]) is None
    single = table.channel_rows(blocks, [2])
    assert single is not None and np.array_equal(single[0], values[:, 2])
    # and the reader's matrix is the same either way (a copy where no view is possible)
    for frame in (one_block, blocks):
        matrix, unreadable, listed = table.numeric_columns(frame, ["a", "b"], None, 1)
        assert np.array_equal(matrix, values[:, 1:].T) and not unreadable.any() and not listed


def test_numeric_of_a_float32_frame_is_float64_rows():
    """A frame of other float columns (no float64 block to view) gives the same channel-major rows."""
    values = np.arange(12.0).reshape(4, 3)
    frame = pd.DataFrame(values.astype(np.float32), columns=["time", "a", "b"])
    matrix, unreadable, listed = table.numeric_columns(frame, ["b", "a"], None, 1)
    assert matrix.dtype == np.float64 and np.array_equal(matrix, values[:, [2, 1]].T)
    assert not unreadable.any() and not listed
