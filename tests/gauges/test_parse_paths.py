"""The parse paths of the lab reader: a file large enough for pandas' parallel read, and the
no-copy view of pandas' 2-D block."""

from __future__ import annotations

import io
import warnings

import numpy as np
import pandas as pd
import pytest

from labwave.errors import IngestError, LabwaveWarning
from labwave.gauges import readers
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


def test_rows_of_one_block():
    block = np.arange(12.0).reshape(3, 4).copy()  # owns its 2-D buffer, as a pandas block does
    rows = [block[1], block[2]]
    view = readers._rows_of_one_block(rows)
    assert view is not None and np.shares_memory(view, block) and np.array_equal(view, block[1:])
    assert readers._rows_of_one_block([block[2], block[1]]) is None  # not in order
    assert readers._rows_of_one_block([block[0], np.arange(4.0)]) is None  # not one array
    assert readers._rows_of_one_block([block[0], block[2]]) is None  # not consecutive
    assert readers._rows_of_one_block([block[:, 1]]) is None  # not contiguous
