"""Synthetic recordings: the analysis recovers what the generator put in (recovery within the noise)."""

from __future__ import annotations

import numpy as np
import pytest

from labwave.analysis import analyse
from labwave.theory.damping import keulegan_amplitude
from labwave.analysis.repeatability import with_repeatability
from labwave.errors import ConfigError
from labwave.gauges.ingest import ingest_files, read_gauge_file
from labwave.gauges.synthetic import synthetic_recording, write_synthetic_recording

from .conftest import MUST_SHOW


@pytest.mark.parametrize("index", [0, 1, 2])
def test_truth_recovered_at_every_gauge(synthetic_files, index):
    """Noise 1 mm, offset 5 mm, 0.5 % dropouts: A within 1 %, c within 0.5 %, a'/A within 0.01."""
    path, truth = synthetic_files[index]
    assert truth.noise == 0.001 and truth.dropout == 0.005 and np.all(truth.offset == 0.005)
    ds = read_gauge_file(path, "iitb_hr_wallingford")
    # the 5 mm calibration offset is the still-water level found
    np.testing.assert_allclose(ds["still_water_level"].values, 0.005, atol=3e-4)
    result = analyse(ds)
    g = result.gauges
    np.testing.assert_allclose(g["amplitude_m"].values, truth.amplitude, rtol=0.01)
    np.testing.assert_allclose(g["arrival_s"].values, truth.arrival, atol=0.01)
    np.testing.assert_allclose(g["trailing_ratio"].values, truth.trailing_ratio, atol=0.01)
    assert (g["trailing_kind"] == "trough").all()
    run = result.runs[0]
    assert run["celerity_m_s"] == pytest.approx(truth.celerity, rel=0.005)
    assert run["celerity_xcorr_m_s"] == pytest.approx(truth.celerity, rel=0.005)
    for pair in run["celerity_pairs"]:
        assert pair["crest_m_s"] == pytest.approx(truth.celerity, rel=0.005)


@pytest.mark.parametrize("epsilon", [0.1, 0.6])
def test_truth_recovered_noise_free(tmp_path, epsilon):
    """Without noise the sub-sample measures are far tighter than the must-show bounds."""
    path = tmp_path / "clean.txt"
    truth = write_synthetic_recording(path, epsilon=epsilon, noise=0.0, dropout=0.0, offset=0.002,
                                      trailing_ratio=0.03)
    result = analyse(read_gauge_file(path, "iitb_hr_wallingford"))
    g = result.gauges
    np.testing.assert_allclose(g["amplitude_m"].values, truth.amplitude, rtol=1e-3)
    np.testing.assert_allclose(g["trailing_ratio"].values, truth.trailing_ratio, atol=2e-3)
    assert result.runs[0]["celerity_m_s"] == pytest.approx(truth.celerity, rel=1e-4)


def test_amplitudes_follow_keulegan(tmp_path, flume):
    rec = synthetic_recording(flume, epsilon=0.3, noise=0.0, dropout=0.0)
    expected = keulegan_amplitude(0.09, flume.gauge_positions, 0.3, flume.width)
    np.testing.assert_allclose(rec.truth.amplitude, expected)
    assert np.all(np.diff(rec.truth.amplitude) < 0)
    # the noise-free signal's crest is the amplitude put in
    np.testing.assert_allclose(rec.clean.max(axis=0), rec.truth.amplitude, rtol=2e-4)


def test_decay_as_asked_and_chosen_celerity(flume):
    amps = [0.09, 0.085, 0.08, 0.07]
    rec = synthetic_recording(flume, epsilon=0.3, decay=amps, celerity=1.9, noise=0.0, dropout=0.0)
    np.testing.assert_allclose(rec.truth.amplitude, amps)
    np.testing.assert_allclose(np.diff(rec.truth.arrival), np.diff(flume.gauge_positions) / 1.9)
    with pytest.raises(ConfigError, match="one value per gauge"):
        synthetic_recording(flume, decay=[0.1, 0.2])


def test_dropouts_offset_noise_as_asked(flume):
    rec = synthetic_recording(flume, epsilon=0.3, noise=0.001, offset=0.005, dropout=0.05, seed=3)
    frac = np.isnan(rec.values).mean()
    assert 0.04 < frac < 0.06
    quiet = rec.values[:200] * 1e-3  # mm -> m, before the wave
    assert np.nanmean(quiet) == pytest.approx(0.005, abs=3e-4)
    assert np.nanstd(quiet) == pytest.approx(0.001, rel=0.15)


def test_write_refuses_to_overwrite(tmp_path):
    path = tmp_path / "a.txt"
    write_synthetic_recording(path, **MUST_SHOW)
    with pytest.raises(ConfigError, match="exists"):
        write_synthetic_recording(path, **MUST_SHOW)


def test_stacked_runs_and_repeatability(tmp_path, flume):
    """Identical runs repeat to 0; a run 2 % larger shows as a 2/3·2 % departure from the mean."""
    paths = []
    for k, scale in enumerate([1.0, 1.0, 1.02]):
        path = tmp_path / f"r{k}.txt"
        amps = keulegan_amplitude(0.09, flume.gauge_positions, 0.3, flume.width) * scale
        write_synthetic_recording(path, epsilon=0.3, decay=amps, noise=0.0, dropout=0.0, seed=k,
                                  run=f"run{k}")
        paths.append(path)
    ds = with_repeatability(ingest_files(paths[:2], flume))
    np.testing.assert_allclose(ds["repeatability_amplitude_pct"].values, 0.0, atol=1e-9)
    ds = with_repeatability(ingest_files(paths, flume))
    assert list(ds.run.values) == ["run0", "run1", "run2"]
    assert ds["eta"].dims == ("run", "gauge", "time")
    # mean = 1.00667 A; largest departure = 0.01333/1.00667 = 1.325 % (files quantised to 0.1 mm:
    # ±0.05 mm in 90 mm, so ±0.01 percentage points)
    np.testing.assert_allclose(ds["repeatability_amplitude_pct"].values, 100 * (0.02 * 2 / 3) / (1 + 0.02 / 3),
                               atol=0.01)
    result = analyse(ds)
    assert len(result.runs) == 3 and len(result.gauges) == 12


@pytest.mark.parametrize("theory,method,periods", [("rayleigh", "gm", 1.0), ("fenton", "mmtm", 3.0)])
def test_synthetic_and_twin_share_one_clock(tmp_path, flume, theory, method, periods):
    """The trigger is the start of the stroke phase (Programme.trigger_time, the twin's t = 0): a
    lab-format synthetic recording's crest reaches the first gauge (10 d) when an SGN twin run of the
    same scene says it does (the programme's start is 92 s earlier).

    Keulegan's decay (synthetic only; the twin is inviscid) changes A, not the celerity, so it adds
    nothing here. What remains is the sampling and how far the twin's wave is from the target's:
    SGN's own solitary wave is Rayleigh's, so Rayleigh by GM agrees to 0.3 ms (bound: one 80 Hz
    sample period); Fenton's wave by MMTM reshapes off the paddle and its crest reaches 10 d 21 ms
    late in the twin at resolution 4 and 8 alike (bound: three sample periods)."""
    from labwave.analysis import main_pulse
    from labwave.twin import make_scene, run_twin

    first = (flume.gauge_names[0], float(flume.gauge_positions[0]))
    scene = make_scene(flume, theory, method, 0.3, 0.3, resolution=4, gauges=[first])
    twin = run_twin(scene, "sgn", progress=False)
    t_twin = main_pulse(twin["time"].values, twin["eta"].values[0]).arrival
    path = tmp_path / "s.txt"
    truth = write_synthetic_recording(path, epsilon=0.3, theory=theory, method=method, **MUST_SHOW)
    ds = read_gauge_file(path, "iitb_hr_wallingford")
    t_syn = float(analyse(ds).gauges["arrival_s"].iloc[0])
    bound = periods / flume.sample_rate
    assert t_syn == pytest.approx(t_twin, abs=bound)
    # and the recording's own truth says the same crest time
    assert truth.arrival[0] == pytest.approx(t_twin, abs=bound)
