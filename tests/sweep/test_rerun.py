"""Re-running a case (labwave.sweep.run, labwave.sweep.store): the newest outcome is the one reported.

A case that succeeded and then fails on a re-run must show ``failed`` with the
new error, not ``done`` with the old run's numbers; a case that failed and then
succeeds must show ``done`` with the new numbers. The cases are drive jobs
(seconds); the failure is the stroke limit of a copy of the IITB profile with a
100 mm piston, which cannot drive Rayleigh's ε = 0.3 at d = 0.3 m (stroke
S ≈ 0.43 m).
"""

from __future__ import annotations

import json
import math

import pandas as pd
import pytest
import xarray as xr

from labwave.cli import main
from labwave.sweep import Case, case_hash, run_sweep, summarise

NAME = "rayleigh_gm_d0.3_e0.3"
CASE_ARGS = ["sweep", "--theory", "rayleigh", "--epsilon", "0.3", "--job", "drive", "--workers", "1", "--quiet"]


@pytest.fixture
def tiny_stroke_profile(tmp_path, iitb_profile):
    """The IITB profile with a 100 mm piston (±50 mm about mid-stroke)."""
    text = iitb_profile.read_text(encoding="utf-8")
    assert 'total_stroke = "800 mm"' in text
    path = tmp_path / "tiny_stroke.toml"
    path.write_text(text.replace('total_stroke = "800 mm"', 'total_stroke = "100 mm"'), encoding="utf-8")
    return path


def _csv_row(out) -> pd.Series:
    frame = pd.read_csv(out / "summary.csv", index_col="case", keep_default_na=False, na_values=[""])
    return frame.loc[NAME]


def test_a_case_that_fails_on_a_forced_rerun_is_reported_failed_with_its_error(tmp_path, capsys,
                                                                                 tiny_stroke_profile):
    out = tmp_path / "out"
    assert main([*CASE_ARGS, "--output", str(out), "--json"]) == 0
    first = json.loads(capsys.readouterr().out)["cases"][0]
    assert first["status"] == "done" and first["stroke"] > 0.4

    rc = main([*CASE_ARGS, "--output", str(out), "--flume", str(tiny_stroke_profile), "--force"])
    assert rc == 1
    stderr = capsys.readouterr().err
    record = json.loads((out / f"{NAME}.error.json").read_text(encoding="utf-8"))
    assert record["error_type"] == "LimitError" and "stroke limit" in record["error"]
    # the printed failure carries the error's type and message
    assert f"case {NAME} failed: LimitError: {record['error']}" in stderr
    # the summary says failed, with that error and none of the first run's numbers
    row = _csv_row(out)
    assert row["status"] == "failed"
    assert row["error"] == f"LimitError: {record['error']}"
    assert math.isnan(row.get("stroke", math.nan))
    # and no result file is left that could pass for this run's
    assert not (out / f"{NAME}.nc").exists()


def test_a_case_that_fails_then_succeeds_is_reported_done_with_the_new_numbers(tmp_path, capsys,
                                                                                 tiny_stroke_profile):
    out = tmp_path / "out"
    assert main([*CASE_ARGS, "--output", str(out), "--flume", str(tiny_stroke_profile)]) == 1
    assert _csv_row(out)["status"] == "failed"
    capsys.readouterr()

    assert main([*CASE_ARGS, "--output", str(out), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["ran"] == [NAME] and report["failed"] == []
    row = _csv_row(out)
    assert row["status"] == "done" and pd.isna(row["error"])
    # the numbers are this run's: the same as a fresh sweep of the case in an empty folder
    fresh = run_sweep([Case("rayleigh", "gm", 0.3, 0.3)], tmp_path / "fresh", job="drive", workers=1,
                      progress=False)
    assert row["stroke"] == pytest.approx(fresh.summary.stroke.sel(case=NAME).item(), rel=1e-12)
    assert not (out / f"{NAME}.error.json").exists()


def test_the_newest_record_of_the_current_hash_is_the_one_reported(tmp_path):
    case = Case("rayleigh", "gm", 0.3, 0.3)
    out = tmp_path / "out"
    done = run_sweep([case], out, job="drive", workers=1, progress=False)
    assert done.summary.status.item() == "done"
    settings = {"flume": "iitb_hr_wallingford", "tolerance": 0.01, "job": "drive", "losses": "walls", "leak": None}
    digest = case_hash(case, settings)
    assert digest == done.summary.case_hash.item()
    # a failure record of the same hash, written after the result (a re-run stopped before it
    # could remove the old result): the failure is the newer outcome
    record = {"error_type": "SimulationError", "error": "diverged at step 7", "traceback": "", "wall_s": 0.1,
              "case": case.as_dict(), "case_name": case.name, "case_hash": digest,
              "finished_utc": "9999-01-01T00:00:00.000000Z"}
    (out / f"{case.name}.error.json").write_text(json.dumps(record), encoding="utf-8")
    summary = summarise([case], out, settings=settings, digests={case.name: digest})
    assert summary.status.item() == "failed"
    assert summary.error.item() == "SimulationError: diverged at step 7"
    kept = run_sweep([case], out, job="drive", workers=1, progress=False, retry_failed=False)
    assert kept.skipped == [] and kept.failed == [case.name]
    # the same record, older than the result: the result stands
    record["finished_utc"] = "2000-01-01T00:00:00.000000Z"
    (out / f"{case.name}.error.json").write_text(json.dumps(record), encoding="utf-8")
    again = run_sweep([case], out, job="drive", workers=1, progress=False, retry_failed=False)
    assert again.skipped == [case.name] and again.summary.status.item() == "done"
    # a record of another hash (another profile, version or setting) is not this case's outcome
    record.update(finished_utc="9999-01-01T00:00:00.000000Z", case_hash="0" * 64)
    (out / f"{case.name}.error.json").write_text(json.dumps(record), encoding="utf-8")
    assert summarise([case], out, digests={case.name: digest}).status.item() == "done"


def test_a_sweep_resumed_with_other_losses_runs_its_cases_again(tmp_path, capsys, short_profile):
    """The losses and the leak choice are in each case's hash: a sweep resumed with
    another --losses must not report the old runs, and the summary says which losses each case had."""
    name = "rayleigh_gm_d0.3_e0.3_sgn_r2"
    args = ["sweep", "--theory", "rayleigh", "--epsilon", "0.3", "--model", "sgn", "--resolution", "2",
            "--flume", str(short_profile), "--workers", "1", "--quiet", "--json", "--output", str(tmp_path / "out")]
    assert main([*args, "--losses", "none"]) == 0
    first = json.loads(capsys.readouterr().out)
    assert first["ran"] == [name]
    row0 = _csv_row_of(tmp_path / "out", name)
    assert row0["losses_used"] == "none"
    # resumed with the boundary layers: run again (not skipped), and its numbers are the walls run's
    assert main([*args, "--losses", "walls"]) == 0
    second = json.loads(capsys.readouterr().out)
    assert second["ran"] == [name] and second["skipped"] == []
    row1 = _csv_row_of(tmp_path / "out", name)
    assert row1["losses_used"] == "walls"
    assert row1["case_hash"] != row0["case_hash"]
    # the layers take amplitude: the walls run's crest at the farther gauge is lower
    assert row1["amplitude_m_G2"] < row0["amplitude_m_G2"] * (1 - 1e-4)
    # the default is walls on a profile with a width: the same hash, so resuming skips
    assert main(args) == 0
    third = json.loads(capsys.readouterr().out)
    assert third["skipped"] == [name] and third["ran"] == []
    with xr.open_dataset(tmp_path / "out" / f"{name}.nc") as ds:
        assert ds.attrs["sweep_losses"] == "walls" and ds.attrs["sweep_leak"] == "auto"
        assert ds.attrs["case_hash"] == row1["case_hash"]
    # the leak choice is in the hash too
    base = {"flume": str(short_profile), "tolerance": 0.01, "job": "twin", "losses": "walls"}
    case = Case("rayleigh", "gm", 0.3, 0.3, model="sgn", resolution=2.0)
    assert case_hash(case, {**base, "leak": None}) == row1["case_hash"]
    assert len({case_hash(case, {**base, "leak": v}) for v in (None, True, False)}) == 3


def _csv_row_of(out, name) -> pd.Series:
    frame = pd.read_csv(out / "summary.csv", index_col="case", keep_default_na=False, na_values=[""])
    return frame.loc[name]


def test_an_explicit_default_losses_reaches_the_workers_as_each_models_default(tmp_path, monkeypatch, short_profile):
    """``--losses walls`` on a profile with a width is the default: the workers get None, so an SPH case
    (no layers) still runs rather than being refused; ``none`` reaches them as asked."""
    from labwave.sweep import engines

    seen = []
    submit = engines.Engine.submit

    def spy(self, case, settings, key):
        seen.append(settings["losses"])
        return submit(self, case, settings, key)

    monkeypatch.setattr(engines.Engine, "submit", spy)
    case = Case("rayleigh", "gm", 0.3, 0.3, model="sph", resolution=4.0)
    hashes = []
    for losses, folder in ((None, "a"), ("walls", "b"), ("none", "c")):
        result = run_sweep([case], tmp_path / folder, flume=str(short_profile), job="drive", workers=1,
                           progress=False, losses=losses)
        assert result.ran == [case.name]
        hashes.append(_csv_row_of(tmp_path / folder, case.name)["case_hash"])
    assert seen == [None, None, "none"]
    assert hashes[0] == hashes[1] == hashes[2]      # the drive job runs no twin: losses are not in its hash
    twin = {"flume": str(short_profile), "tolerance": 0.01, "job": "twin", "leak": None}
    assert case_hash(case, {**twin, "losses": "walls"}) != case_hash(case, {**twin, "losses": "none"})
