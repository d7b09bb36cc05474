"""Every kind of netCDF file labwave writes passes the IOOS compliance checker's ``cf:1.10`` test
with no errors (its high-priority findings) and no warnings (its medium ones), and the checker
raises no exception on it.

The files: an ingested lab run and a stack of two (``labwave ingest``), a run of each twin model
(``labwave twin --model sgn``; potential flow and SPH through :func:`labwave.twin.run.run_twin` on
short scenes), and a sweep's case file and summary. The checker is a dev dependency: without it
this module fails (an import error), it does not skip. It runs offline: the files name no
``standard_name_vocabulary``, so the checker uses the standard-name table in its own package, and
any network request fails the test.
"""

from __future__ import annotations

from pathlib import Path

import netCDF4
import numpy as np
import pytest
from compliance_checker.base import BaseCheck
from compliance_checker.runner import CheckSuite

from labwave import __version__
from labwave.cli import main

REPO = Path(__file__).resolve().parents[2]
SAMPLE = REPO / "data_samples" / "rayleigh_gm_eps0.3.txt"
SEED = ["--flume", "iitb_hr_wallingford", "--theory", "rayleigh", "--method", "gm",
        "--depth", "0.3", "--epsilon", "0.3"]
KINDS = ("lab", "stacked", "sgn", "potential", "sph", "sweep_case", "sweep_summary")


def cf_findings(path: Path) -> dict:
    """The checker's ``cf:1.10`` findings on ``path``: failed checks by priority, and its exceptions.

    Returns
    -------
    dict
        ``errors`` and ``warnings``: ``(check, messages)`` of each failed check of high and of medium
        priority (the CLI's "Errors" and "Warnings"); ``exceptions``: check name -> the exception's text.
    """
    suite = CheckSuite()
    suite.load_all_available_checkers()
    ds = suite.load_dataset(str(path))
    try:
        groups, crashed = suite.run_all(ds, ["cf:1.10"])["cf:1.10"]
    finally:
        ds.close()
    failed = [r for r in groups if r.value[1] and r.value[0] < r.value[1]]

    def messages(result):
        return list(result.msgs) + [m for child in result.children for m in child.msgs]

    return {"errors": [(r.name, messages(r)) for r in failed if r.weight == BaseCheck.HIGH],
            "warnings": [(r.name, messages(r)) for r in failed if r.weight == BaseCheck.MEDIUM],
            "exceptions": {name: str(exc) for name, (exc, _) in crashed.items()}}


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """One file of each kind, from tiny runs."""
    from labwave.flume import load_flume
    from labwave.gauges.netcdf import write_gauge_dataset
    from labwave.sweep.cases import Case
    from labwave.sweep.one_case import run_case
    from labwave.sweep.store import case_hash, write_case
    from labwave.sweep.summary import summarise, write_summary
    from labwave.twin.run import run_twin
    from labwave.twin.scene import make_scene

    folder = tmp_path_factory.mktemp("cf")
    out = {kind: folder / f"{kind}.nc" for kind in KINDS}
    second = folder / "second.txt"
    second.write_text(SAMPLE.read_text(encoding="utf-8").replace("# run: ", "# run: second_", 1), encoding="utf-8")
    assert main(["ingest", str(SAMPLE), "--flume", "iitb_hr_wallingford", "--output", str(out["lab"])]) == 0
    assert main(["ingest", str(SAMPLE), str(second), "--flume", "iitb_hr_wallingford",
                 "--output", str(out["stacked"])]) == 0
    assert main(["twin", *SEED, "--model", "sgn", "--ny", "3", "--losses", "none", "--json",
                 "--output", str(out["sgn"])]) == 0
    flume = load_flume("iitb_hr_wallingford")
    short = make_scene(flume, "rayleigh", "gm", 0.3, 0.3, gauges=[("WG1", 3.0)])  # a 10 s run
    write_gauge_dataset(run_twin(short, "potential", resolution=2, progress=False, losses="none"),
                        out["potential"])
    write_gauge_dataset(run_twin(make_scene(flume, "rayleigh", "gm", 0.3, 0.3, resolution=6), "sph",
                                 progress=False, until=0.05), out["sph"])
    # a sweep's outcome and summary, as the sweep writes them (in this process: no pool)
    sweep = folder / "sweep"
    sweep.mkdir()
    case = Case("rayleigh", "gm", 0.3, 0.3, model="sgn", resolution=2.0)
    settings = {"flume": "iitb_hr_wallingford", "tolerance": 0.01, "job": "twin", "losses": "none"}
    digest = case_hash(case, settings)
    write_case(sweep, case, digest, {"status": "done", "dataset": run_case(case, **settings)})
    write_summary(summarise([case], sweep, settings=settings, digests={case.name: digest}), sweep)
    (sweep / f"{case.name}.nc").rename(out["sweep_case"])
    (sweep / "summary.nc").rename(out["sweep_summary"])
    return out


@pytest.fixture
def offline(monkeypatch):
    """Any HTTP request the checker makes fails (CI and this machine have no network)."""
    import requests

    def refuse(*args, **kwargs):
        raise RuntimeError("the compliance check tried the network")

    monkeypatch.setattr(requests.sessions.Session, "request", refuse)


@pytest.mark.parametrize("kind", KINDS)
def test_file_is_cf_clean(files, kind, offline):
    found = cf_findings(files[kind])
    assert found == {"errors": [], "warnings": [], "exceptions": {}}, found


def test_the_checker_counts_what_the_files_used_to_have(old_layout_file, offline):
    """The check above can fail: the file layout before CF time (time in s with a _FillValue, a
    string dimension coordinate, no history) gives the checker's 3 errors and 1 warning, and its
    monotonicity check's exception on the string coordinate."""
    path = old_layout_file
    found = cf_findings(path)
    assert len(found["errors"]) == 3 and len(found["warnings"]) == 1, found
    assert "history" in str(found["warnings"]) and "_FillValue" in str(found["errors"])
    assert list(found["exceptions"]) == ["check_coordinate_variables_strict_monotonicity"]


def test_lab_file_time_is_seconds_since_its_trigger(files):
    """The sample's header: start 2026-01-01T09:00:00, trigger_s 4.5301 s; the history names the command."""
    with netCDF4.Dataset(files["lab"]) as nc:
        assert nc["time"].units == "seconds since 2026-01-01T09:00:04.530100"
        assert nc.history.endswith(f"labwave {__version__} ingest {SAMPLE} --flume iitb_hr_wallingford "
                                   f"--output {files['lab']}")
    with netCDF4.Dataset(files["sgn"]) as nc:
        assert nc["time"].units == "seconds since 1970-01-01T00:00:00Z" and "not known" in nc["time"].comment
