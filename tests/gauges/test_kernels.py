"""The numba kernels of the ingest against their plain-numpy twins, and the flag counts recounted."""

from __future__ import annotations

import time
import warnings

import numpy as np
import pytest
import xarray as xr

from labwave.errors import IngestError
from labwave.gauges import _kernels, _reference, blocks, channels, ingest, stillwater, timeaxis
from labwave.gauges.calibration import calibrate
from labwave.gauges.readers import read_lab_text
from labwave.gauges.schema import QUALITY_FLAGS

#: the quality bits the ingest passes to the scan kernel: missing, clipped
BITS = np.array([QUALITY_FLAGS["missing"], QUALITY_FLAGS["clipped"]], dtype=np.int16)


def flag_counts(quality, bits):
    """Samples of each channel carrying each flag bit, int64[channel, flag] (a plain recount)."""
    return ((quality[:, :, None] & np.asarray(bits)[None, None, :]) != 0).sum(axis=1)


def calibrated(values, gain, offset, lo, hi):
    """clip(gain · raw + offset, lo, hi), NaN where raw is not finite [m]: the calibration, written
    out here independently of the ingest's kernels and twins."""
    cal = np.where(np.isfinite(values), values, np.nan) * gain[:, None] + offset[:, None]
    return np.minimum(np.maximum(cal, lo[:, None]), hi[:, None])


def inputs(seed=0, m=5, n=3000):
    rng = np.random.default_rng(seed)
    t = np.arange(n) / 80.0
    values = 5.0 + rng.normal(0, 1.0, (m, n)) + 80.0 / np.cosh(2.0 * (t - 20.0 - np.arange(m)[:, None])) ** 2
    values[rng.random((m, n)) < 0.01] = np.nan
    values[0, 100] = np.inf
    values[1, 2000:2010] = 400.0  # beyond a ±300 mm range
    values[2] = 5.0  # constant
    gain = np.full(m, 1e-3)
    offset = np.linspace(-0.002, 0.002, m)
    lo, hi = np.full(m, -0.3), np.full(m, 0.3)
    lo[4], hi[4] = -np.inf, np.inf  # no range known
    tol = np.full(m, 5e-5)
    base = np.full(m, 0.005)
    return values, gain, offset, lo, hi, tol, base


@pytest.mark.parametrize("seed, n, block", [(0, 3000, 5), (1, 3000, 5), (2, 9013, 5), (2, 9013, 7)])
def test_scan_kernel_matches_numpy(seed, n, block):
    """9013 samples: several stretches and a short last block; block 5 (the ingest's, its own loop) and 7."""
    values, gain, offset, lo, hi, tol, base = inputs(seed, n=n)
    values[3, -1] = np.nan  # in the short last block
    m = values.shape[0]
    floor = np.full(m, 1e-4)
    outs = []
    for fn in (_kernels.scan, _reference.scan):
        q = np.zeros((m, n), dtype=np.int16)
        q[:, 7] = QUALITY_FLAGS["time_gap"]
        stats, peak, cal = np.empty((m, 4)), np.empty((m, 2)), np.full((m, n), -99.0)
        fn(values, gain, offset, lo, hi, tol, base, floor, block, BITS, q, stats, peak, cal)
        outs.append((q, stats, peak, cal))
    (q1, s1, p1, c1), (q2, s2, p2, c2) = outs
    assert np.array_equal(q1, q2)
    # the calibrated values: exactly numpy's clip(gain * raw + offset), NaN where raw is not finite
    np.testing.assert_array_equal(c1, calibrated(values, gain, offset, lo, hi))
    np.testing.assert_array_equal(c1, c2)
    assert np.array_equal(np.isnan(c1), ~np.isfinite(values))
    assert np.nanmax(c1[1]) == 0.3  # clipped at the range limit
    np.testing.assert_array_equal(s1, s2)
    np.testing.assert_allclose(p1[:, 0], p2[:, 0], rtol=1e-9)
    np.testing.assert_array_equal(p1[:, 1], p2[:, 1])
    assert s1[1, 2] == 10 and (q1[1, 2000:2010] & QUALITY_FLAGS["clipped"]).all()
    assert s1[0, 1] == np.count_nonzero(~np.isfinite(values[0]))
    assert s1[0, 0] == n - s1[0, 1]
    # channel 2 is constant: it does not vary; the others do
    assert s1[2, 3] == 0 and (s1[[0, 1, 3, 4], 3] == 1).all()
    # untouched where nothing is flagged
    assert (q1[0][np.isfinite(values[0])] & ~QUALITY_FLAGS["time_gap"] == 0).all()


def test_subtract_level_is_numpys_float64_subtraction():
    row = np.random.default_rng(2).normal(0.005, 0.01, 10_001).astype(np.float32)
    row[17] = np.nan
    level = 0.0051234567891
    expected = row.copy()
    np.subtract(expected, np.float64(level), out=expected)  # float64 arithmetic, one rounding
    assert expected.dtype == np.float32
    assert not np.array_equal(expected[:100], row[:100] - np.float32(level))  # float32 arithmetic differs
    _kernels.subtract_level(row, level)
    np.testing.assert_array_equal(row, expected)
    assert np.isnan(row[17])


def test_nanmedian_rows_is_the_lower_median_of_each_rows_finite_values():
    """Against a sort of each row's finite values, one row at a time (NaN and ±inf left out)."""
    rng = np.random.default_rng(1)
    for _ in range(300):
        a = rng.normal(size=(rng.integers(1, 6), rng.integers(0, 40))).round(1)  # ties too
        a[rng.random(a.shape) < rng.random()] = np.nan
        a[rng.random(a.shape) < 0.05] = np.inf
        a[rng.random(a.shape) < 0.05] = -np.inf
        expected = []
        for row in a:
            finite = np.sort(row[np.isfinite(row)])
            expected.append(finite[(finite.size - 1) // 2] if finite.size else np.nan)
        np.testing.assert_array_equal(stillwater.nanmedian_rows(a), expected)


def test_head_statistics_leave_out_missing_and_infinite_samples_silently():
    """The head's still water and noise from the finite samples only, with no numpy warning (inf - inf)."""
    rng = np.random.default_rng(6)
    values = 5.0 + rng.normal(0.0, 1.0, (3, 20_000))
    clean_base, clean_noise = stillwater.head_statistics(values, np.ones(3), np.zeros(3))
    values[0, 10:13] = np.inf  # three in a row
    values[1, 3:6] = -np.inf
    values[2, ::50] = np.nan
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        base, noise = stillwater.head_statistics(values, np.ones(3), np.zeros(3))
    for j in range(3):
        head = values[j, :2000]
        finite = np.sort(head[np.isfinite(head)])
        assert base[j] == finite[(finite.size - 1) // 2]
    np.testing.assert_allclose(noise, clean_noise, rtol=0.05)  # a few differences fewer
    np.testing.assert_allclose(noise, 1.0, rtol=0.1)


def test_scan_spread_reaches_floor_late_and_barely():
    """The spread is tracked until it reaches the floor: a channel that varies only at its end,
    or by less than the floor, is judged as a full min/max would judge it."""
    n = 20000
    values = np.full((3, n), 5.0)
    values[0, -1] = 5.2  # varies, in the last stretch only
    values[1, 3] = 5.0 + 0.99e-1  # spread 0.099 mm < floor 0.1 mm
    values[2, 100] = np.nan
    values[2, 101] = np.inf
    m = 3
    gain, offset = np.full(m, 1e-3), np.zeros(m)
    lo, hi, tol, base, floor = np.full(m, -np.inf), np.full(m, np.inf), np.zeros(m), np.full(m, 5e-3), np.full(m, 1e-4)
    for fn in (_kernels.scan, _reference.scan):
        stats, peak = np.empty((m, 4)), np.empty((m, 2))
        fn(values, gain, offset, lo, hi, tol, base, floor, 5, BITS, np.zeros((m, n), np.int16), stats, peak,
           np.empty((m, n)))
        assert stats[:, 3].tolist() == [1.0, 0.0, 0.0]
        assert stats[2, :3].tolist() == [n - 2, 2, 0]


@pytest.mark.parametrize("case", ["regular", "gaps", "backward", "slow", "two", "one", "none", "not finite"])
def test_time_steps_kernel_matches_numpy(case):
    rng = np.random.default_rng(3)
    t = np.arange(5000) / 80.0 + rng.normal(0, 1e-5, 5000)
    if case == "gaps":
        t[1000:] += 0.5 / 80
        t[3000:] += 3.0
    elif case == "backward":
        t[2500] = t[2498]
    elif case == "slow":
        t = np.arange(5000) / 40.0
    elif case == "two":
        t = t[:2]
    elif case == "one":
        t = t[:1]
    elif case == "none":
        t = t[:0]
    elif case == "not finite":  # the ingest fills these before; the kernel must still agree
        t[[10, 400]] = np.nan
        t[900] = np.inf
    a = _kernels.time_steps(t, 80.0, timeaxis.GAP_TOLERANCE, 0.5 * timeaxis.RATE_TOLERANCE)
    b = _reference.time_steps(t, 80.0, timeaxis.GAP_TOLERANCE, 0.5 * timeaxis.RATE_TOLERANCE)
    assert a[0] == b[0] and a[2] == b[2]
    np.testing.assert_array_equal(a[1], b[1])
    dt = np.diff(t)
    with np.errstate(invalid="ignore"):
        assert a[0] == (int(np.flatnonzero(dt <= 0)[0]) + 1 if (dt <= 0).any() else -1)
    if case == "gaps":
        assert a[1].tolist() == [1000, 3000]


def test_arrival_kernel_matches_numpy():
    values, gain, offset, lo, hi, _, _ = inputs(2)
    cal = calibrated(values, gain, offset, lo, hi)
    base = np.nanmedian(cal[:, :200], axis=1)
    threshold = np.full(cal.shape[0], 0.01)
    peak = np.argmax(blocks.block_departure(cal, base, 5), axis=1).astype(np.int64)
    a = _kernels.arrival(cal, base, threshold, peak, 5)
    b = _reference.arrival(cal, base, threshold, peak, 5)
    np.testing.assert_array_equal(a, b)
    first, crest = a
    assert first[2] == -1 and crest[2] == -1 and first[0] > 0
    # one wave each, its crest the largest departure; but channel 1's largest is a clipped spike after
    # its wave (samples 2000-2009, block 400), and the crest is the wave's own
    np.testing.assert_array_equal(crest[[0, 3, 4]], peak[[0, 3, 4]])
    assert peak[1] == 400 and first[1] < crest[1] < 380


def test_arrival_of_the_first_of_several_waves():
    """Two waves, the second larger on channel 0 and smaller on channel 1: the crest is the first wave's."""
    t = np.arange(20_000) / 80.0
    noise = 0.001 * np.random.default_rng(8).normal(size=(2, t.size))
    first_wave, second_wave = (1 / np.cosh(2 * (t - 60.0))) ** 2, (1 / np.cosh(2 * (t - 180.0))) ** 2
    cal = 0.005 + noise + np.array([[0.05], [0.06]]) * first_wave + np.array([[0.06], [0.05]]) * second_wave
    cal[0, 4795:4800] = np.nan  # a dropout inside the first wave's rise
    base, threshold = np.full(2, 0.005), np.full(2, 0.012)
    peak = np.argmax(blocks.block_departure(cal, base, 5), axis=1).astype(np.int64)
    assert peak[0] * 5 / 80 > 170 and peak[1] * 5 / 80 < 70
    for cal_dtype in (np.float64, np.float32):
        for fn in (_kernels.arrival, _reference.arrival):
            first, crest = fn(cal.astype(cal_dtype), base, threshold, peak, 5)
            assert 55 < first[0] * 5 / 80 < 60 and 55 < first[1] * 5 / 80 < 60
            np.testing.assert_allclose(crest * 5 / 80, 60.0, atol=0.15)  # not the record's largest, at 180 s
            assert crest[1] == peak[1]


def test_good_mean_kernel_matches_numpy():
    values, gain, offset, lo, hi, _, _ = inputs(4, n=2000)
    flags = np.zeros(values.shape, dtype=np.int16)
    flags[~np.isfinite(values)] = QUALITY_FLAGS["missing"]
    flags[:, 500:520] |= QUALITY_FLAGS["time_gap"]
    cal = calibrated(values, gain, offset, lo, hi)
    for j in range(values.shape[0]):
        level, count = _kernels.good_mean(cal[j], flags[j])
        good = flags[j] == 0
        assert count == np.count_nonzero(good)
        assert level == pytest.approx(np.mean(cal[j][good]), rel=1e-12)
    level, count = _kernels.good_mean(cal[0], np.ones(values.shape[1], np.int16))
    assert count == 0 and np.isnan(level)


def test_whole_ingest_same_with_and_without_numba(synthetic_files):
    """The ingest's steps that run kernels (the time axis, the channel passes), each with the numba
    kernels and with their numpy twins, on one recording: the rest of the ingest is numpy either way."""
    from labwave.flume import load_flume

    path, _ = synthetic_files[0]
    flume = load_flume("iitb_hr_wallingford")
    rec = read_lab_text(path, flume)
    cal = calibrate(rec, flume, path)
    axes = [timeaxis.time_axis(rec, path, [], numba=numba) for numba in (True, False)]
    np.testing.assert_array_equal(axes[0].time, axes[1].time)
    np.testing.assert_array_equal(axes[0].gaps, axes[1].gaps)
    window = stillwater.given_windows(None, rec, axes[0].time, path)
    fast, slow = (channels.channel_passes(rec, cal, axes[0], window, numba=numba) for numba in (True, False))
    np.testing.assert_array_equal(fast.quality, slow.quality)
    # the same float32 values, but for the still-water level's last float64 bits (summed in order by the
    # kernel, pairwise by numpy), which can move eta's rounding by one unit in its last place
    np.testing.assert_array_max_ulp(fast.eta, slow.eta, maxulp=1)
    assert fast.window_end.tolist() == slow.window_end.tolist()


def test_flag_counts_are_a_recount_of_quality(tmp_path, small_text):
    from .test_bad_input import FIRST_DATA_LINE, lines_of

    lines = lines_of(small_text)
    lines[FIRST_DATA_LINE - 1 + 3] = "0.3,,400.0"
    del lines[FIRST_DATA_LINE - 1 + 20]
    path = tmp_path / "a.txt"
    path.write_text("\n".join(lines).rstrip("\n")[:-2])  # and a truncated last line
    ds = ingest.read_gauge_file(path, "iitb_hr_wallingford")
    recount = flag_counts(ds["quality"].values, list(QUALITY_FLAGS.values()))
    np.testing.assert_array_equal(ds["quality_count"].values, recount)
    assert recount.sum() >= 6


@pytest.mark.parametrize("threads", [2, 3, 5])
def test_channels_in_threads_give_the_same_dataset(tmp_path, synthetic_files, small_text, threads):
    """Channels done side by side in threads give exactly the dataset of one thread (a flagged file,
    and a synthetic recording)."""
    from .test_bad_input import FIRST_DATA_LINE, lines_of

    lines = lines_of(small_text)
    lines[FIRST_DATA_LINE - 1 + 3] = "0.3,,400.0"
    flagged = tmp_path / "flagged.txt"
    flagged.write_text("\n".join(lines).rstrip("\n")[:-2])  # a blank cell, one at the limit, a truncated line
    for path, flume in [(flagged, "iitb_hr_wallingford"), (synthetic_files[0][0], "iitb_hr_wallingford")]:
        one = ingest.read_gauge_file(path, flume, threads=1)
        many = ingest.read_gauge_file(path, flume, threads=threads)  # at most one per channel
        xr.testing.assert_identical(one, many)


def test_channels_in_threads_keep_their_notes_in_order(monkeypatch, tmp_path):
    """Each channel's notes come in the channels' order even when a later channel's thread finishes
    first (channel 0, in the caller's thread, is held back)."""
    from .conftest import SMALL_HEADER

    rows = [f"{i / 10:.1f},{5.0 + (40.0 if 1 <= i <= 5 else 0.0) + 0.1 * (i % 3):.1f},"
            f"{5.0 + (35.0 if 2 <= i <= 6 else 0.0) + 0.1 * (i % 2):.1f}" for i in range(60)]
    path = tmp_path / "early.txt"  # both bumps at the start: no quiet window before either, two fallbacks
    path.write_text(SMALL_HEADER + "\n".join(rows) + "\n")
    still_water = channels.still_water

    def held_back(j, *args, **kwargs):
        if j == 0:
            time.sleep(0.2)
        return still_water(j, *args, **kwargs)

    monkeypatch.setattr(channels, "still_water", held_back)
    notes = ingest.read_gauge_file(path, "iitb_hr_wallingford", threads=2).attrs["notes"].splitlines()
    fallbacks = [note for note in notes if "no quiet window" in note]
    assert [note.split(":")[0] for note in fallbacks] == ["WG1", "WG2"]


def test_channels_in_threads_raise_the_lowest_channels_error():
    done = []

    def fn(j):
        if j in failing:
            raise IngestError(f"channel {j} failed", path="x.txt", line=3)
        done.append(j)

    failing = {5}  # in the second thread's run
    with pytest.raises(IngestError, match="channel 5 failed"):
        channels.each_channel(fn, 8, 2)
    assert sorted(done) == [0, 1, 2, 3, 4]  # the caller's run was done; the failing run stopped at 5
    for failing in ({1}, {1, 6}, {6, 1}):  # in the caller's own run, and in both
        done.clear()
        with pytest.raises(IngestError, match="channel 1 failed"):
            channels.each_channel(fn, 8, 2)


def test_records_of_a_million_samples_are_threaded(monkeypatch):
    import numba

    monkeypatch.setattr(channels.os, "sched_getaffinity", lambda pid: {0, 1, 2, 3}, raising=False)
    monkeypatch.setattr(numba.config, "NUMBA_NUM_THREADS", 4)
    assert channels.threads_for(16, 288000) == 4
    assert channels.threads_for(2, 600000) == 2  # at most one thread per channel
    assert channels.threads_for(16, 100) == 1  # small: one thread
    monkeypatch.setattr(numba.config, "NUMBA_NUM_THREADS", 3)  # as a sweep's worker sets it
    assert channels.threads_for(16, 288000) == 3
    assert channels.threads_for(16, 288000, threads=2) == 2
    assert channels.threads_for(16, 288000, threads=0) == 1


def test_kernels_have_no_quality_bits_of_their_own():
    """The bits are the schema's, passed in: a constant of the kernels' module would be frozen into
    numba's cached machine code and go on writing the old bit after QUALITY_FLAGS changed."""
    import ast
    import inspect

    assert not [name for name in vars(_kernels) if name.isupper()]
    tree = ast.parse(inspect.getsource(_kernels))
    ors = [node for node in ast.walk(tree) if isinstance(node, ast.AugAssign) and isinstance(node.op, ast.BitOr)]
    assert ors and not [node for node in ors if isinstance(node.value, ast.Constant)]
    values, gain, offset, lo, hi, tol, base = inputs(0, n=3000)
    m, n = values.shape
    for fn in (_kernels.scan, _reference.scan):
        q = np.zeros((m, n), dtype=np.int16)
        fn(values, gain, offset, lo, hi, tol, base, np.full(m, 1e-4), 5, np.array([64, 128], np.int16), q,
           np.empty((m, 4)), np.empty((m, 2)), np.empty((m, n)))
        assert set(np.unique(q).tolist()) == {0, 64, 128}
        assert (q[~np.isfinite(values)] == 64).all() and (q[1, 2000:2010] == 128).all()


@pytest.mark.parametrize("numba", [True, False])
def test_written_flags_are_the_schemas_bits(monkeypatch, tmp_path, small_text, numba):
    """With the schema's missing and clipped bits exchanged, the ingest writes the exchanged bits."""
    from labwave.flume import load_flume

    from .test_bad_input import FIRST_DATA_LINE, lines_of

    lines = lines_of(small_text)
    lines[FIRST_DATA_LINE - 1 + 3] = "0.3,,400.0"  # WG1 blank (missing), WG2 beyond the ±300 mm range
    path = tmp_path / "a.txt"
    path.write_text("\n".join(lines))
    monkeypatch.setitem(QUALITY_FLAGS, "missing", 2)
    monkeypatch.setitem(QUALITY_FLAGS, "clipped", 1)
    flume = load_flume("iitb_hr_wallingford")
    rec = read_lab_text(path, flume)
    axis = timeaxis.time_axis(rec, path, [], numba=numba)
    passes = channels.channel_passes(rec, calibrate(rec, flume, path), axis,
                                     stillwater.given_windows(None, rec, axis.time, path), numba=numba)
    assert passes.quality[0, 3] == 2 and passes.quality[1, 3] == 1
    if numba:
        ds = ingest.read_gauge_file(path, flume)
        assert ds["quality"].values[0, 3] == 2 and ds["quality"].values[1, 3] == 1
        assert ds["quality_count"].sel(flag="missing").values.tolist() == [1, 0]
