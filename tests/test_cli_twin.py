"""`labwave twin` and `labwave compare` end to end."""

import json

import pandas as pd
import pytest

from labwave.cli import main
from labwave.gauges.ingest import open_gauge_dataset
from labwave.theory import get_theory

SEED = ["--flume", "iitb_hr_wallingford", "--theory", "rayleigh", "--method", "gm",
        "--depth", "0.3", "--epsilon", "0.3"]


def _json(capsys):
    return json.loads(capsys.readouterr().out)


def test_dry_run_seed_scene_at_a_loose_tolerance_chooses_sgn(capsys, tmp_path):
    out = tmp_path / "twin.nc"
    assert main(["twin", *SEED, "--tolerance", "0.1", "--dry-run", "--json", "--output", str(out)]) == 0
    s = _json(capsys)
    assert s["model"] == "sgn" and "one dimension" in s["reason"]
    assert s["cells"] > 0 and s["steps"] > 0 and s["dry_run"] is True
    assert not out.exists()


@pytest.mark.parametrize("tolerance", ["0.01", "0.001"])
def test_dry_run_seed_scene_at_one_percent_or_less_chooses_potential(capsys, tolerance):
    assert main(["twin", *SEED, "--tolerance", tolerance, "--dry-run"]) == 0
    text = capsys.readouterr().out
    assert text.startswith("model: potential — sgn's measured model error at ε = 0.3")
    assert "points per depth" in text


def test_dry_run_with_gap_and_no_leak_model_chooses_sph(capsys):
    assert main(["twin", *SEED, "--gap", "0.005", "--leak", "no", "--dry-run", "--json"]) == 0
    s = _json(capsys)
    assert s["model"] == "sph" and "gap" in s["reason"]
    assert s["particles"] > 1000


def test_dry_run_prints_choice_and_reason(capsys):
    assert main(["twin", *SEED, "--gap", "0.005", "--leak", "no", "--dry-run"]) == 0
    text = capsys.readouterr().out
    assert text.startswith("model: sph") and "particles" in text


@pytest.mark.parametrize("tolerance, ny", [("0.01", 16), ("0.1", 13), ("0.2", 7)])
def test_dry_run_costs_sph_by_its_law_against_potential_flow(capsys, tolerance, ny):
    """The seed scene's dry run says what SPH would cost, sized by and with the error of its stored law
    against the potential model (ny between the kept runs straddling the tolerance; 16, the finest, at 1 %)."""
    from labwave.twin.run import convergence_laws

    assert main(["twin", *SEED, "--tolerance", tolerance, "--dry-run"]) == 0
    text = capsys.readouterr().out
    law = convergence_laws()["sph"]
    error = law["C"] * (law["beta_d"] / ny) ** law["p"]
    assert f"instead: sph at {ny} particles over the depth" in text
    assert f"measured model error {error:.1%} against the tolerance {tolerance}" in text


def test_dry_run_gap_scene_says_why_and_what_the_others_cost(capsys):
    """At 1 % nothing holds a 5 mm gap: the leak model (1.5 %) in potential flow is closer than SPH at ny = 16."""
    assert main(["twin", *SEED, "--gap", "0.005", "--dry-run"]) == 0
    text = capsys.readouterr().out
    assert text.startswith("model: potential")
    assert "no model that holds this scene meets the tolerance 0.01: potential with the leak model" in text
    assert "sph's model error at ε = 0.3 and 16 particles over the depth" in text
    assert "SPH would resolve the gap's flow at ny = 16" in text
    assert "instead: sgn with the leak model at 2 cells per depth" in text and "the leak model's 1.5%" in text
    assert "instead: sph at 16 particles over the depth" in text


def test_forced_model_and_resolution(capsys):
    assert main(["twin", *SEED, "--model", "sph", "--ny", "12", "--dry-run", "--json"]) == 0
    s = _json(capsys)
    assert s["model"] == "sph" and s["resolution"] == 12 and "forced" in s["reason"]


@pytest.fixture(scope="module")
def twin_file(tmp_path_factory):
    out = tmp_path_factory.mktemp("twin") / "twin.nc"
    # inviscid: the exact Rayleigh wave is what the compare tests below measure against
    assert main(["twin", *SEED, "--model", "sgn", "--ny", "3", "--losses", "none", "--json", "--output",
                 str(out)]) == 0
    return out


def test_twin_writes_a_gauge_dataset(twin_file):
    ds = open_gauge_dataset(twin_file)
    assert ds.attrs["source"] == "sgn" and ds.attrs["model"] == "sgn"
    assert "paddle_x" in ds and ds.sizes["gauge"] == 4
    assert ds.attrs["cells_per_depth"] == 3


def test_twin_refuses_to_overwrite(twin_file, capsys):
    capsys.readouterr()
    assert main(["twin", *SEED, "--model", "sgn", "--ny", "3", "--output", str(twin_file)]) == 2
    assert "exists" in capsys.readouterr().err
    assert main(["twin", *SEED, "--model", "sgn", "--ny", "3", "--losses", "none", "--force", "--json",
                 "--output", str(twin_file)]) == 0
    s = _json(capsys)
    assert s["model"] == "sgn" and s["wall_s"] > 0 and s["steps"] > 0


def test_compare_table_and_figure(twin_file, tmp_path, capsys):
    png, csv = tmp_path / "cmp.png", tmp_path / "cmp.csv"
    assert main(["compare", str(twin_file), str(twin_file), "--theory", "rayleigh",
                 "--output", str(png), "--table", str(csv)]) == 0
    assert png.stat().st_size > 10_000
    table = pd.read_csv(csv)
    assert list(table.source) == ["sgn (twin.nc) #1", "sgn (twin.nc) #2"]
    row = table.iloc[0]
    # GM-Rayleigh in SGN is Rayleigh's exact wave: it travels at c_R = √(g(d + A)), which is
    # faster than the exact (Euler) solitary wave by (c_R/c_exact − 1); δ must say so
    c_r = get_theory("rayleigh").from_epsilon(0.3, 0.3).celerity
    c_ex = get_theory("fenton").from_epsilon(0.3, 0.3).celerity
    assert row.delta_percent == pytest.approx(100 * (c_r / c_ex - 1), abs=0.03)
    assert row.celerity_m_s == pytest.approx(c_r, rel=3e-4)
    assert row.A_last_over_target == pytest.approx(1.0, abs=0.005)
    assert abs(row.A_R_percent) < 0.5
    # refuses to overwrite
    assert main(["compare", str(twin_file), "--output", str(png)]) == 2


def test_compare_with_a_synthetic_lab_recording(twin_file, tmp_path, capsys):
    synthetic = pytest.importorskip("labwave.gauges.synthetic")
    lab_txt = tmp_path / "lab.txt"
    truth = synthetic.write_synthetic_recording(lab_txt, epsilon=0.3, trailing_ratio=0.05, seed=3)
    lab_nc = tmp_path / "lab.nc"
    assert main(["ingest", str(lab_txt), "--flume", "iitb_hr_wallingford", "--output", str(lab_nc)]) == 0
    capsys.readouterr()
    csv = tmp_path / "t.csv"
    assert main(["compare", str(lab_nc), str(twin_file), "--theory", "rayleigh",
                 "--output", str(tmp_path / "c.png"), "--table", str(csv)]) == 0
    table = pd.read_csv(csv)
    lab = table.iloc[0]
    assert lab.source == "lab" or lab.source.startswith("synthetic")
    # the lab row measures what the synthetic recording was built with
    assert lab.A_last_m == pytest.approx(truth.amplitude[-1], rel=0.02)
    assert lab.trailing_ratio == pytest.approx(truth.trailing_ratio[-1], abs=0.01)


def _beach_profile(tmp_path, bed):
    from labwave.flume import profiles_dir

    text = (profiles_dir() / "iitb_hr_wallingford.toml").read_text()
    path = tmp_path / "beach.toml"
    path.write_text(text.replace('default_depth = "0.3 m"\n', f'default_depth = "0.3 m"\nbed = {bed}\n'))
    return path


def test_dry_run_over_a_beach_takes_the_potential_model_and_says_how_the_bed_sized_it(tmp_path, capsys):
    path = _beach_profile(tmp_path, '[["0 m", "0 m"], ["16 m", "0 m"], ["40 m", "0.2 m"]]')
    assert main(["twin", "--flume", str(path), "--epsilon", "0.1", "--dry-run", "--json"]) == 0
    s = _json(capsys)
    assert s["model"] == "potential" and "variable bed, which sgn, potential and sph do" in s["reason"]
    assert "the flat law read at the shallowest still depth on the wave's path" in s["sizing"]
    assert "measured to bound the grid error over two shelves" in s["sizing"] and "bed_sizing.py" in s["sizing"]
    # SPH holds a bed, but its sized ny leaves under 4 particles over the shelf: listed as refusing it
    assert main(["twin", "--flume", str(path), "--epsilon", "0.1", "--dry-run"]) == 0
    assert ("instead: sph refuses it at its sized resolution: " in capsys.readouterr().out)


@pytest.mark.parametrize("bed, depth, match", [
    ('[["0 m", "0 m"], ["16 m", "0 m"], ["40 m", "0.2 m"]]', "0.15",
     r"beach\.toml: key 'tank\.bed': the bed at x = 40 m is 0\.2 m high, at or above the still water"),
    ('[["0 m", "0 m"], ["10 m", "0 m"], ["20 m", "0.3 m"], ["50 m", "0.3 m"]]', "0.3",
     r"beach\.toml: gauge WG4 at x = 24 m stands on dry bed \(the bed is 0\.3 m high there"),
    ('[["0 m", "0 m"], ["20 m", "0 m"], ["10 m", "0.1 m"]]', "0.3",
     r"beach\.toml.*tank\.bed\[2\]': x = 10 m does not follow the previous point's x = 20 m"),
])
def test_a_bad_bed_is_one_line_naming_the_file_and_nothing_is_written(tmp_path, capsys, bed, depth, match):
    import re

    path = _beach_profile(tmp_path, bed)
    out = tmp_path / "twin.nc"
    assert main(["twin", "--flume", str(path), "--epsilon", "0.1", "--depth", depth, "--model", "sgn",
                 "--output", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and re.search(match, err), err
    assert not out.exists()
