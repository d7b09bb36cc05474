"""analyse() on whole GaugeDatasets, its JSON and tables, and the ``labwave analyse`` command."""

from __future__ import annotations

import json
import math
import warnings

import numpy as np
import pandas as pd
import pytest

from labwave.analysis import analyse, exact_celerity, format_report
from labwave.analysis.measures import exact_reference
from labwave.cli import main
from labwave.errors import LabwaveWarning
from labwave.gauges.ingest import ingest_files, read_gauge_file, write_gauge_dataset
from labwave.gauges.schema import make_gauge_dataset
from labwave.gauges.synthetic import write_synthetic_recording
from labwave.theory import THEORIES, get_theory

FLUME = "iitb_hr_wallingford"


@pytest.fixture(autouse=True)
def _quiet_flag_warnings():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", LabwaveWarning)
        yield


@pytest.fixture(scope="module")
def run_nc(tmp_path_factory):
    warnings.simplefilter("ignore", LabwaveWarning)
    folder = tmp_path_factory.mktemp("analyse")
    paths = []
    truths = []
    for seed in range(2):
        path = folder / f"r{seed}.txt"
        truths.append(write_synthetic_recording(path, epsilon=0.3, seed=seed, method="gm", run=f"r{seed}"))
        paths.append(path)
    single = write_gauge_dataset(read_gauge_file(paths[0], FLUME), folder / "single.nc")
    stacked = write_gauge_dataset(ingest_files(paths, FLUME), folder / "stacked.nc")
    return single, stacked, truths


def test_stability_is_relative_to_the_10d_gauge(tmp_path, flume):
    amps = [0.090, 0.088, 0.085, 0.081]
    path = tmp_path / "a.txt"
    write_synthetic_recording(path, epsilon=0.3, decay=amps, noise=0.0, dropout=0.0)
    result = analyse(read_gauge_file(path, flume))
    expected = 100 * (np.array(amps) - amps[0]) / amps[0]
    np.testing.assert_allclose(result.gauges["stability_pct"].values, expected, atol=0.02)
    assert result.runs[0]["stability_reference_gauge"] == "WG1"  # at 3 m = 10 d


def test_keulegan_prediction_from_the_reference_gauge(tmp_path, flume):
    """Plumbing, not physics: analyse() feeds the reference gauge's measured A, the gauge distances and
    the flume width to keulegan_amplitude, and the generator decayed its pulse with the same function,
    so agreement here says the wiring is right, not that eq. 32 is. Eq. 32 itself is checked against
    an independent ODE integration and the reference numbers in tests/theory/test_keulegan.py."""
    from labwave.theory.damping import keulegan_amplitude

    path = tmp_path / "k.txt"
    truth = write_synthetic_recording(path, epsilon=0.3, noise=0.0, dropout=0.0)  # decays as Keulegan
    g = analyse(read_gauge_file(path, flume)).gauges
    predicted = keulegan_amplitude(g["amplitude_m"].iloc[0], flume.gauge_positions - 3.0, 0.3, flume.width)
    np.testing.assert_allclose(g["keulegan_amplitude_m"].values, predicted)
    # the generator decays as Keulegan too, so measured and predicted damping agree
    np.testing.assert_allclose(g["keulegan_damping_pct"].values, g["measured_damping_pct"].values, atol=0.03)
    np.testing.assert_allclose(g["amplitude_m"].values, truth.amplitude, rtol=2e-4)


def test_celerity_deviation_from_the_exact_wave(run_nc):
    from labwave.gauges.ingest import open_gauge_dataset

    single, _, truths = run_nc
    result = analyse(open_gauge_dataset(single), theory="rayleigh")
    run = result.runs[0]
    c_ref, name, _ = exact_reference(0.3, 0.3)
    assert exact_celerity(0.3, 0.3) == c_ref
    assert run["celerity_reference"] == name == ("exact" if "exact" in THEORIES else "fenton")
    assert run["celerity_exact_m_s"] == pytest.approx(c_ref)
    assert run["celerity_deviation_pct"] == pytest.approx(100 * (run["celerity_m_s"] / c_ref - 1))
    # the synthetic crest speed is Rayleigh's (√(g(d + A)) = 1.95599 m/s); the exact wave's is ~0.24 % slower
    assert run["celerity_theory_m_s"] == pytest.approx(truths[0].celerity)
    assert run["celerity_deviation_pct"] == pytest.approx(100 * (truths[0].celerity / c_ref - 1), abs=0.05)


def test_exact_celerity_against_the_reference_table(reference_dir):
    """Whatever gives the 'exact' celerity (exact theory, else Fenton), it is within 0.05 % of the
    reference's exact Froude numbers up to ε = 0.5."""
    table = pd.read_csv(reference_dir / "exact_solitary_wave.csv", comment="#")
    for eps in (0.1, 0.3, 0.5):
        froude = float(np.interp(eps, table["epsilon"], table["froude"]))
        c = exact_celerity(1.0, eps)
        assert c / math.sqrt(9.81) == pytest.approx(froude, rel=5e-4)


def test_json_has_the_documented_keys(run_nc, capsys):
    single, _, truths = run_nc
    assert main(["analyse", str(single), "--theory", "rayleigh", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert {"celerity_m_s", "celerity_deviation_pct", "gauges"} <= set(out)
    assert out["celerity_m_s"] == pytest.approx(truths[0].celerity, rel=0.005)
    assert len(out["gauges"]) == 4
    for row, a in zip(out["gauges"], truths[0].amplitude):
        assert {"gauge", "x_m", "amplitude_m", "arrival_s", "trailing_ratio", "stability_pct"} <= set(row)
        assert row["amplitude_m"] == pytest.approx(a, rel=0.01)
    # without a theory there is no deviation to report
    assert main(["analyse", str(single), "--json"]) == 0
    assert "celerity_deviation_pct" not in json.loads(capsys.readouterr().out)


def test_stacked_runs_report_per_run(run_nc, capsys):
    _, stacked, _ = run_nc
    assert main(["analyse", str(stacked), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert [r["run"] for r in out["runs"]] == ["r0", "r1"]


def test_table_and_plot(run_nc, tmp_path, capsys):
    single, _, _ = run_nc
    table, plot = tmp_path / "t.csv", tmp_path / "p.png"
    assert main(["analyse", str(single), "--theory", "rayleigh", "--table", str(table),
                 "--plot", str(plot)]) == 0
    printed = capsys.readouterr().out
    assert "Seed Tables 1-2 layout" in printed and "R GM" in printed
    df = pd.read_csv(table)
    assert list(df.columns[:7]) == ["nonlinearity", "case", "run", "gauge", "x_over_d", "trailing_ratio",
                                    "celerity_deviation_pct"]
    assert len(df) == 4 and (df["case"] == "R GM").all()
    assert plot.stat().st_size > 20_000 and plot.read_bytes()[:4] == b"\x89PNG"
    # existing outputs are not overwritten without --force
    assert main(["analyse", str(single), "--table", str(table)]) == 2
    assert "--force" in capsys.readouterr().err


def test_analyse_a_twin_like_dataset_made_in_memory():
    """Any producer's GaugeDataset (here a hand-made 'sgn' one) is analysed the same way."""
    wave = get_theory("rayleigh").from_epsilon(0.3, 0.3)
    t = np.arange(0, 20, 0.01)
    x = np.array([3.0, 24.0])
    eta = np.stack([wave.eta(wave.celerity * t - (xi - 2.0)) for xi in x])
    ds = make_gauge_dataset(eta, t, ["G1", "G2"], x, depth=0.3, sample_rate_hz=100.0, source="sgn",
                            theory="rayleigh", method="gm", epsilon=0.3)
    result = analyse(ds, theory="rayleigh", width=1.0)
    assert result.runs[0]["celerity_m_s"] == pytest.approx(wave.celerity, rel=1e-5)
    np.testing.assert_allclose(result.gauges["amplitude_m"], 0.09, rtol=1e-4)
    assert "sgn" in format_report(result)


def test_unknown_theory_is_refused(run_nc, capsys):
    single, _, _ = run_nc
    assert main(["analyse", str(single), "--theory", "airy"]) == 2
    assert "valid theories" in capsys.readouterr().err


def _moving_pulse_dataset(x, arrivals, *, amplitude=0.09, depth=0.3, epsilon=None, noise=0.0):
    """Rayleigh pulses of amplitude A crossing gauges at x [m] at the given crest times [s]."""
    wave = get_theory("rayleigh")(depth=depth, amplitude=amplitude)
    t = np.arange(0.0, 30.0, 0.01)
    eta = np.stack([wave.eta(wave.celerity * (t - ta)) for ta in arrivals])
    eta = eta + noise * np.random.default_rng(1).normal(size=eta.shape)
    extra = {} if epsilon is None else {"epsilon": epsilon}
    return make_gauge_dataset(eta, t, [f"G{i}" for i in range(len(x))], np.asarray(x, float), depth=depth,
                              sample_rate_hz=100.0, source="sgn", **extra)


def test_celerity_over_the_seeds_10d_to_80d_stretch():
    """Seed §6.3 measures c between the gauges at 10 d and 80 d; gauges outside that stretch
    (here at 5 d and 100 d, their crests 0.05 s late) must not enter δ."""
    x = np.array([1.5, 3.0, 15.0, 24.0, 30.0])  # 5d, 10d, 50d, 80d, 100d at d = 0.3 m
    c = 1.9
    arrivals = 2.0 + x / c + np.array([0.05, 0.0, 0.0, 0.0, 0.05])
    run = analyse(_moving_pulse_dataset(x, arrivals, epsilon=0.3), width=1.0).runs[0]
    assert run["celerity_stretch"] == "10d-80d" and run["celerity_gauges"] == "G1 -> G3"
    assert run["celerity_m_s"] == pytest.approx(c, rel=1e-4)
    assert run["celerity_10d_80d_m_s"] == pytest.approx(c, rel=1e-4)
    assert run["celerity_first_last_m_s"] == pytest.approx((30.0 - 1.5) / (28.5 / c), rel=1e-4)
    c_ex = exact_celerity(0.3, 0.3)
    assert run["celerity_deviation_pct"] == pytest.approx(100 * (c / c_ex - 1), abs=0.01)
    # without a gauge near 80 d (here at 70 d and 100 d): first -> last, and it says so
    x2 = np.array([3.0, 15.0, 21.0, 30.0])
    run = analyse(_moving_pulse_dataset(x2, 2.0 + x2 / c, epsilon=0.3), width=1.0).runs[0]
    assert run["celerity_stretch"] == "first-last" and run["celerity_gauges"] == "G0 -> G3"
    assert "celerity_10d_80d_m_s" not in run
    assert run["celerity_m_s"] == pytest.approx(c, rel=1e-4)


@pytest.mark.parametrize("amplitude,why", [(1e-6, "below the solver's range"),
                                           (0.83 * 0.3, "between the solver's limit")])
def test_measured_epsilon_outside_the_exact_range_gives_nan_delta(amplitude, why, capsys):
    """A quiet (still-water) record without a target ε, or a wave above ε = 0.825: δ is NaN with a note,
    the rest of the analysis stands."""
    x = np.array([3.0, 24.0])
    if amplitude < 1e-3:  # noise only: 1 µm
        ds = _moving_pulse_dataset(x, [2.0, 13.0], amplitude=1e-9, noise=1e-6)
    else:
        ds = _moving_pulse_dataset(x, 2.0 + x / 2.2, amplitude=amplitude)
    result = analyse(ds, theory="rayleigh", width=1.0)
    run = result.runs[0]
    assert math.isnan(run["celerity_exact_m_s"]) and math.isnan(run["celerity_deviation_pct"])
    assert why in run["celerity_note"]
    assert math.isfinite(run["celerity_m_s"]) and len(result.gauges) == 2
    assert "δ not computed" in format_report(result)
    assert result.to_json()["celerity_deviation_pct"] is None


def test_each_run_of_a_stack_is_measured_with_its_own_provenance():
    """Runs stacked with different target ε and flume widths (variables over ``run``): each run's
    celerity reference and Keulegan prediction use its own, as when it is analysed alone."""
    from labwave.gauges.ingest import stack_runs

    x = np.array([3.0, 24.0])
    runs = [_moving_pulse_dataset(x, 2.0 + x / 1.9, epsilon=eps) for eps in (0.3, 0.31)]
    for ds, width in zip(runs, (1.0, 0.5)):
        ds.attrs["flume_width"] = width
    stacked = stack_runs(runs, names=["a", "b"])
    assert stacked["epsilon"].dims == ("run",) and stacked["flume_width"].dims == ("run",)
    result = analyse(stacked)
    assert [r["celerity_reference_epsilon"] for r in result.runs] == [0.3, 0.31]
    for name, ds in zip(("a", "b"), runs):
        alone = analyse(ds).gauges
        rows = result.gauges[result.gauges["run"] == name]
        np.testing.assert_allclose(rows["keulegan_amplitude_m"].values, alone["keulegan_amplitude_m"].values)
    assert result.meta["flume_width_m"] == 1.0 and result.meta["epsilon_target"] == 0.3
