"""Sweeps (labwave.sweep): case tables, hashing, the local pool, a two-worker Dask LocalCluster, kill and resume.

The cases are real but tiny: the SGN twin at 2 cells per depth on a short copy
of the IITB profile (two gauges, at 5 d and 15 d), or the drive job alone.
Independent checks: Goring's stroke S = √(16Ad/3) for Boussinesq GM (reference
README), the SGN celerity of Rayleigh's wave √(g(d + A)) (an exact SGN
solution), and the summary of an interrupted + resumed sweep against an
uninterrupted one.
"""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from labwave import __version__
from labwave.constants import GRAVITY
from labwave.errors import ConfigError
from labwave.flume import load_flume
from labwave.sweep import (Case, case_hash, grid_cases, load_summary, read_cases, run_sweep,
                           summary_frame)

REPO = Path(__file__).resolve().parents[1]
PROFILE = REPO / "hardware_profiles" / "iitb_hr_wallingford.toml"
THEORIES4 = ["boussinesq", "rayleigh", "grimshaw", "fenton"]


def _short_profile(tmp_path: Path) -> Path:
    """The IITB profile with its gauges replaced by two near the paddle (short, cheap twin runs)."""
    text = PROFILE.read_text(encoding="utf-8")
    head = text[: text.index("[[gauges]]")].replace('name = "iitb_hr_wallingford"', 'name = "short_test"')
    gauge = ('[[gauges]]\nname = "{0}"\nposition = "{1} m"\nrange = "600 mm"\nresolution = "0.1 mm"\n'
             'gain = "1 mm/mm"\noffset = "0 mm"\n\n')
    path = tmp_path / "short_test.toml"
    path.write_text(head + gauge.format("G1", 1.5) + gauge.format("G2", 4.5), encoding="utf-8")
    return path


def _comparable(summary: xr.Dataset) -> xr.Dataset:
    """The summary without what legitimately differs between two runs of the same sweep (timings, attrs)."""
    out = summary.drop_vars([v for v in ("wall_s",) if v in summary])
    out.attrs = {}
    return out


# ---- case tables ---------------------------------------------------------------------

def test_csv_missing_columns_take_defaults(tmp_path):
    path = tmp_path / "cases.csv"
    path.write_text("# a comment\ntheory,epsilon,resolution\nRayleigh,0.1,\nfenton,0.6,4\n", encoding="utf-8")
    cases, settings = read_cases(path, default_depth=0.25)
    assert settings == {}
    assert cases == [Case("rayleigh", "gm", 0.25, 0.1, 0.0, "auto", None),
                     Case("fenton", "gm", 0.25, 0.6, 0.0, "auto", 4.0)]


def test_toml_grid_is_a_cross_product_plus_explicit_cases(tmp_path):
    path = tmp_path / "cases.toml"
    path.write_text(textwrap.dedent("""\
        flume = "iitb_hr_wallingford"
        job = "drive"
        [grid]
        theory = ["boussinesq", "rayleigh", "grimshaw", "fenton"]
        method = ["gm", "mmtm"]
        epsilon = [0.1, 0.3, 0.6]
        [[case]]
        theory = "rayleigh"
        epsilon = 0.6
        depth = 0.2
        """), encoding="utf-8")
    cases, settings = read_cases(path)
    assert settings == {"flume": "iitb_hr_wallingford", "job": "drive"}
    assert len(cases) == 4 * 2 * 3 + 1
    assert {(c.theory, c.method, c.epsilon) for c in cases[:-1]} == {
        (t, m, e) for t in THEORIES4 for m in ("gm", "mmtm") for e in (0.1, 0.3, 0.6)}
    assert all(c.depth == load_flume("iitb_hr_wallingford").default_depth for c in cases[:-1])
    assert cases[-1] == Case("rayleigh", "gm", 0.2, 0.6)


@pytest.mark.parametrize("text, needle", [
    ("theory\nairy\n", "valid theories"),
    ("method\npaddle\n", "valid methods"),
    ("colour\nred\n", "unknown column"),
    ("epsilon\n-0.3\n", "epsilon"),
    ("depth,gap\n0.3,0.5\n", "gap"),
])
def test_bad_rows_name_the_file_and_row(tmp_path, text, needle):
    path = tmp_path / "bad.csv"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(ConfigError, match=needle) as info:
        read_cases(path)
    assert "bad.csv, row 2" in str(info.value)


def test_duplicate_cases_are_refused(tmp_path):
    cases = grid_cases(theory=["rayleigh", "rayleigh"], epsilon=0.3)
    with pytest.raises(ConfigError, match="repeats case 1"):
        run_sweep(cases, tmp_path / "out", job="drive", progress=False)


def test_case_hash_follows_case_settings_profile_and_version(tmp_path, monkeypatch):
    settings = {"flume": "iitb_hr_wallingford", "tolerance": 0.01, "job": "twin"}
    base = case_hash(Case(), settings)
    assert base == case_hash(Case(), dict(settings))
    assert base != case_hash(Case(epsilon=0.31), settings)
    assert base != case_hash(Case(), {**settings, "tolerance": 0.02})
    edited = tmp_path / "edited.toml"
    edited.write_text(PROFILE.read_text(encoding="utf-8").replace('max_velocity = "1.0 m/s"',
                                                                   'max_velocity = "1.2 m/s"'), encoding="utf-8")
    assert base != case_hash(Case(), {**settings, "flume": str(edited)})
    import labwave.sweep.store as store
    monkeypatch.setattr(store, "__version__", __version__ + ".post1")
    assert base != case_hash(Case(), settings)


# ---- the local process pool: the drive job, a failed case ------------------------------

def test_local_pool_drive_sweep_records_failures_and_skips_on_rerun(tmp_path):
    cases = grid_cases(theory=["boussinesq", "rayleigh"], method=["gm", "mmtm"], epsilon=[0.3, 0.9])
    out = tmp_path / "drive"
    first = run_sweep(cases, out, job="drive", workers=2, progress=False)
    assert "process pool of 2 workers" in first.engine
    s = first.summary
    infeasible = s.epsilon.values == 0.9
    # ε = 0.9 breaks the stroke or velocity limit of the IITB piston: recorded, and the others still ran
    assert list(s.status.values[infeasible]) == ["failed"] * 4
    assert all(e.startswith("LimitError:") for e in s.error.values[infeasible])
    assert list(s.status.values[~infeasible]) == ["done"] * 4
    for name in s.case.values[infeasible]:
        assert (out / f"{name}.error.json").exists()
    # Goring's stroke for Boussinesq GM: S = √(16 A d / 3) (reference README)
    sel = s.where((s.theory == "boussinesq") & (s.epsilon == 0.3), drop=True)
    assert np.allclose(sel.stroke.values, math.sqrt(16 * 0.3 * 0.3 * 0.3 / 3), rtol=2e-3)
    # the summary on disk is the one returned; the CSV has a row per case
    xr.testing.assert_identical(load_summary(out), s)
    frame = summary_frame(s)
    assert len(frame) == len(cases) and set(frame.status) == {"done", "failed"}
    # a re-run runs only the failed cases (retried by default), the rest are up to date
    again = run_sweep(cases, out, job="drive", workers=2, progress=False)
    assert sorted(again.skipped) == sorted(s.case.values[~infeasible])
    assert sorted(again.ran) == sorted(s.case.values[infeasible])
    kept = run_sweep(cases, out, job="drive", workers=2, progress=False, retry_failed=False)
    assert kept.ran == [] and len(kept.failed) == 4


def test_stale_result_is_run_again(tmp_path):
    cases = [Case("rayleigh", "gm", 0.3, 0.3)]
    out = tmp_path / "stale"
    run_sweep(cases, out, job="drive", workers=1, progress=False)
    path = out / f"{cases[0].name}.nc"
    with xr.open_dataset(path) as ds:
        ds = ds.load()
    ds.attrs["case_hash"] = "0" * 64  # as if written by another labwave version
    ds.to_netcdf(path)
    with pytest.warns(UserWarning, match="do not match their case"):
        again = run_sweep(cases, out, job="drive", workers=1, progress=False)
    assert again.ran == [cases[0].name]
    with xr.open_dataset(path) as ds:
        assert ds.attrs["case_hash"] == case_hash(cases[0], {"flume": "iitb_hr_wallingford",
                                                             "tolerance": 0.01, "job": "drive"})


# ---- a two-worker LocalCluster: twin sweep, kill, resume -----------------------------------

@pytest.fixture(scope="module")
def client():
    distributed = pytest.importorskip("distributed")
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                       dashboard_address=None)
    c = distributed.Client(cluster)
    yield c
    c.close()
    cluster.close()


def _case_files(folder: Path) -> list:
    """Names of the whole case files in ``folder`` (not the temporary files of a write in progress)."""
    return [p.stem for p in folder.glob("*_r2.nc") if not p.name.startswith(".")]


def _twin_cases():
    """8 twin cases (4 theories × 2 methods, ε = 0.3, SGN at 2 cells per depth) and one infeasible case."""
    cases = grid_cases(theory=THEORIES4, method=["gm", "mmtm"], epsilon=0.3, model="sgn", resolution=2)
    return cases + [Case("rayleigh", "mmtm", 0.3, 0.7, model="sgn", resolution=2)]


def test_localcluster_twin_sweep_killed_and_resumed(tmp_path, client):
    flume = _short_profile(tmp_path)
    cases = _twin_cases()
    names = [c.name for c in cases]

    # 1. uninterrupted, on the two-worker cluster
    full = run_sweep(cases, tmp_path / "full", flume=flume, scheduler=client, progress=False)
    assert "2 workers" in full.engine and sorted(full.ran) == sorted(names)
    s = full.summary
    assert list(s.status.values) == ["done"] * 8 + ["failed"]
    assert "LimitError" in str(s.error.values[-1]) and (tmp_path / "full" / f"{names[-1]}.error.json").exists()
    done = s.isel(case=slice(0, 8))
    assert (done.model == "sgn").all() and np.all(done.resolution_used == 2)
    # each case's own numba threads: the host's cores over its two task slots
    with xr.open_dataset(tmp_path / "full" / f"{names[0]}.nc") as ds:
        cores = os.cpu_count() or 1
        assert ds.attrs["numba_threads"] == max(1, min(cores // 2, int(os.environ.get("NUMBA_NUM_THREADS", cores))))
        assert ds.attrs["case_hash"] == s.case_hash.values[0]
        assert ds.eta.dims == ("gauge", "time")
    # the twin keeps the wave: measured amplitude near the target, Rayleigh's celerity near √(g(d + A))
    assert np.all(np.abs(done.epsilon_measured.values / 0.3 - 1) < 0.2)
    ray = s.sel(case="rayleigh_gm_d0.3_e0.3_sgn_r2")
    assert ray.celerity_m_s.item() == pytest.approx(math.sqrt(GRAVITY * 0.3 * 1.3), rel=0.01)
    assert np.isfinite(done.trailing_ratio_farthest.values).sum() >= 4

    # 2. the same sweep from the command line in its own process group, killed once a case file exists
    table = tmp_path / "cases.csv"
    table.write_text("theory,method,depth,epsilon,gap,model,resolution\n" + "".join(
        f"{c.theory},{c.method},{c.depth},{c.epsilon},{c.gap},{c.model},{c.resolution:g}\n" for c in cases),
        encoding="utf-8")
    out = tmp_path / "killed"
    cmd = [sys.executable, "-m", "labwave.cli", "sweep", str(table), "--output", str(out), "--flume", str(flume),
           "--scheduler", "local", "--workers", "2", "--quiet"]
    proc = subprocess.Popen(cmd, cwd=tmp_path, start_new_session=True, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 180
    try:
        while not _case_files(out) and time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.02)
    finally:
        try:
            os.killpg(proc.pid, signal.SIGKILL)  # the CLI and its Dask workers (same group)
        except ProcessLookupError:
            pass
        proc.wait(timeout=30)
    existing = sorted(_case_files(out))
    assert existing, "the killed sweep wrote no case file within its time"
    assert len(existing) < 8, "the sweep finished before it could be killed"
    assert not (out / "summary.nc").exists()
    stamps = {n: (out / f"{n}.nc").stat().st_mtime_ns for n in existing}

    # 3. resume: only what is missing runs; the summary equals the uninterrupted one
    resumed = run_sweep(cases, out, flume=flume, scheduler=client, progress=False)
    assert sorted(resumed.skipped) == existing
    assert sorted(resumed.ran) == sorted(set(names) - set(existing))
    assert {n: (out / f"{n}.nc").stat().st_mtime_ns for n in existing} == stamps
    assert not list(out.glob(".tmp-*"))
    xr.testing.assert_identical(_comparable(resumed.summary), _comparable(full.summary))
    assert summary_frame(_comparable(load_summary(out))).equals(summary_frame(_comparable(full.summary)))


# ---- the command line -----------------------------------------------------------------

def test_cli_cross_product_and_toml(tmp_path, capsys):
    import json

    from labwave.cli import main

    out = tmp_path / "cli"
    rc = main(["sweep", "--theory", "boussinesq", "rayleigh", "--epsilon", "0.2", "0.4", "--job", "drive",
               "--output", str(out), "--workers", "1", "--quiet", "--json"])
    assert rc == 0
    report = json.loads(capsys.readouterr().out)
    assert sorted(report["ran"]) == sorted(f"{t}_gm_d0.3_e{e}" for t in ("boussinesq", "rayleigh")
                                           for e in ("0.2", "0.4"))
    rows = {r["case"]: r for r in report["cases"]}
    a = 0.2 * 0.3
    assert rows["boussinesq_gm_d0.3_e0.2"]["stroke"] == pytest.approx(math.sqrt(16 * a * 0.3 / 3), rel=2e-3)
    # the same cases from a TOML table: all up to date; a bad case file is a one-line error (status 2)
    table = tmp_path / "cases.toml"
    table.write_text('job = "drive"\n[grid]\ntheory = ["boussinesq", "rayleigh"]\nepsilon = [0.2, 0.4]\n',
                     encoding="utf-8")
    assert main(["sweep", str(table), "--output", str(out), "--quiet", "--json"]) == 0
    again = json.loads(capsys.readouterr().out)
    assert again["ran"] == [] and len(again["skipped"]) == 4
    (tmp_path / "bad.toml").write_text('[grid]\ntheory = "airy"\n', encoding="utf-8")
    assert main(["sweep", str(tmp_path / "bad.toml"), "--output", str(out)]) == 2
    assert "valid theories" in capsys.readouterr().err
