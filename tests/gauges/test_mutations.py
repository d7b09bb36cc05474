"""Hypothesis: any mutation of a good lab file ends in a valid, flagged dataset or an IngestError."""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from labwave.errors import IngestError
from labwave.gauges.ingest import read_gauge_file
from labwave.gauges.schema import QUALITY_FLAGS, validate_gauge_dataset

from .conftest import SMALL_HEADER, small_rows

BASE = SMALL_HEADER + "\n".join(small_rows(40)) + "\n"
ALPHABET = "0123456789,.-+eE x#:\n\t;NaN"

mutation = st.one_of(
    st.tuples(st.just("replace"), st.integers(0, len(BASE) - 1), st.sampled_from(list(ALPHABET))),
    st.tuples(st.just("delete"), st.integers(0, len(BASE) - 1), st.integers(1, 30)),
    st.tuples(st.just("insert"), st.integers(0, len(BASE)), st.text(ALPHABET, min_size=1, max_size=12)),
    st.tuples(st.just("truncate"), st.integers(0, len(BASE)), st.just(None)),
    st.tuples(st.just("drop_line"), st.integers(0, 60), st.just(None)),
    st.tuples(st.just("dup_line"), st.integers(0, 60), st.just(None)),
)


def mutate(text: str, ops) -> str:
    for op, where, arg in ops:
        where = min(where, len(text))
        if op == "replace" and text:
            where = min(where, len(text) - 1)
            text = text[:where] + arg + text[where + 1:]
        elif op == "delete":
            text = text[:where] + text[where + arg:]
        elif op == "insert":
            text = text[:where] + arg + text[where:]
        elif op == "truncate":
            text = text[:where]
        elif op in ("drop_line", "dup_line"):
            lines = text.split("\n")
            k = where % max(1, len(lines))
            if op == "drop_line":
                del lines[k]
            else:
                lines.insert(k, lines[k])
            text = "\n".join(lines)
    return text


@settings(max_examples=250, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.lists(mutation, min_size=1, max_size=4))
def test_mutated_file_gives_dataset_or_ingest_error(tmp_path, ops):
    path = tmp_path / "mutated.txt"
    path.write_text(mutate(BASE, ops))
    try:
        ds = read_gauge_file(path, "iitb_hr_wallingford")
    except IngestError as exc:
        assert str(path) in str(exc)
        assert exc.line is None or (isinstance(exc.line, int) and exc.line >= 1)
        return
    validate_gauge_dataset(ds)
    raw = ds["raw"].values
    quality = ds["quality"].values
    # nothing lost silently: every NaN read is flagged, every sample has a row
    assert np.all((quality[np.isnan(raw)] & QUALITY_FLAGS["missing"]) != 0)
    assert ds.sizes["time"] >= 1
    assert np.all(np.diff(ds.time.values) > 0)
    finite_eta = np.isfinite(ds["eta"].values)
    assert np.array_equal(finite_eta, np.isfinite(raw))


# ---- the same for a TDMS file: truncated segments, a missing property, a channel of another length, bytes changed


TDMS_PROPERTIES = ("wf_increment", "unit_string", "wf_start_time", "position_m")
tdms_mutation = st.one_of(
    st.tuples(st.just("truncate"), st.integers(0, 10_000), st.just(None)),
    st.tuples(st.just("byte"), st.integers(0, 10_000), st.integers(0, 255)),
    st.tuples(st.just("delete"), st.integers(0, 10_000), st.integers(1, 40)),
)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(drop=st.lists(st.tuples(st.sampled_from(["WG1", "WG2"]), st.sampled_from(TDMS_PROPERTIES)), max_size=2),
       short=st.tuples(st.sampled_from(["WG1", "WG2"]), st.integers(0, 60)) | st.none(),
       segments=st.integers(1, 4), ops=st.lists(tdms_mutation, max_size=3))
def test_mutated_tdms_gives_dataset_or_ingest_error(tmp_path, drop, short, segments, ops):
    from .binary_samples import small_columns, small_tdms

    _, cols = small_columns()
    if short is not None:
        cols[short[0]] = cols[short[0]][: short[1]]
    props = {}
    for channel, name in drop:
        props.setdefault(channel, {})[name] = None
    path = small_tdms(tmp_path / "mutated.tdms", channels=cols, channel_properties=props, segments=segments)
    data = bytearray(path.read_bytes())
    for op, where, arg in ops:
        where = min(where, len(data))
        if op == "truncate":
            del data[where:]
        elif op == "byte" and where < len(data):
            data[where] = arg
        elif op == "delete":
            del data[where:where + arg]
    path.write_bytes(bytes(data))
    try:
        ds = read_gauge_file(path, "iitb_hr_wallingford")
    except IngestError as exc:
        assert str(path) in str(exc)
        assert exc.line is None or exc.line >= 1
        return
    validate_gauge_dataset(ds)
    raw = ds["raw"].values
    quality = ds["quality"].values
    assert np.all((quality[np.isnan(raw)] & QUALITY_FLAGS["missing"]) != 0)
    assert np.all(np.diff(ds.time.values) > 0)
    assert np.array_equal(np.isfinite(ds["eta"].values), np.isfinite(raw))


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(compress=st.booleans(), ops=st.lists(tdms_mutation, min_size=1, max_size=3))
def test_mutated_mat_gives_dataset_or_ingest_error(tmp_path, compress, ops):
    """The same for a .mat file, compressed (v7) or not (v6): bytes changed, deleted, cut."""
    from labwave.gauges.readers import write_mat

    from .binary_samples import small_columns

    t, cols = small_columns()
    path = write_mat(tmp_path / "mutated.mat", {"time": t, **cols, "channels": ["WG1", "WG2"], "units": "mm",
                                                "positions_m": np.array([3.0, 9.0]), "depth_m": 0.3,
                                                "trigger_s": 0.5}, struct="run", compress=compress, force=True)
    data = bytearray(path.read_bytes())
    for op, where, arg in ops:
        where = min(where, len(data))
        if op == "truncate":
            del data[where:]
        elif op == "byte" and where < len(data):
            data[where] = arg
        elif op == "delete":
            del data[where:where + arg]
    path.write_bytes(bytes(data))
    try:
        ds = read_gauge_file(path, "iitb_hr_wallingford")
    except IngestError as exc:
        assert str(path) in str(exc)
        return
    validate_gauge_dataset(ds)
    raw = ds["raw"].values
    assert np.all((ds["quality"].values[np.isnan(raw)] & QUALITY_FLAGS["missing"]) != 0)
    assert np.all(np.diff(ds.time.values) > 0)
