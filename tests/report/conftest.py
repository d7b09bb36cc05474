"""A small run for the report: two synthetic recordings stacked (ε = 0.3 and 0.2, Rayleigh GM, with
noise and dropouts), an SGN twin of the ε = 0.3 one, its drive file, and the report of them, built once."""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path

import pytest

from labwave.errors import LabwaveWarning
from labwave.flume import load_flume
from labwave.gauges.ingest import ingest_files, write_gauge_dataset
from labwave.gauges.synthetic import write_synthetic_recording

EPSILONS = (0.3, 0.2)
#: a fixed time stamp, so that two builds of the report are the same page
STAMP = datetime(2026, 12, 20, 12, 0, tzinfo=timezone.utc)


@dataclass(frozen=True)
class ReportCase:
    folder: Path
    lab: Path            # netCDF of the two stacked runs
    twin: Path           # netCDF of the SGN twin of the ε = 0.3 run
    drive: Path          # drive file of the ε = 0.3 run
    report: Path         # the report of lab + twin + drive, theory rayleigh
    truths: dict         # run name -> SyntheticTruth
    written: object      # WrittenReport


@pytest.fixture(scope="session")
def report_case(tmp_path_factory) -> ReportCase:
    from labwave.report import write_report
    from labwave.theory import get_theory
    from labwave.twin.run import run_twin
    from labwave.twin.scene import make_scene
    from labwave.wavemaker import build_programme, write_drive_file

    folder = tmp_path_factory.mktemp("report")
    flume = load_flume("iitb_hr_wallingford")
    truths, files = {}, []
    for k, eps in enumerate(EPSILONS):
        name = f"rayleigh_gm_eps{eps:g}"
        path = folder / f"{name}.txt"
        truths[name] = write_synthetic_recording(path, epsilon=eps, theory="rayleigh", method="gm", seed=11 + k,
                                                 run=name, record_after=8.0)
        files.append(path)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", LabwaveWarning)  # the dropouts are flagged, as they should be
        lab = write_gauge_dataset(ingest_files(files, flume), folder / "lab.nc")
    twin = write_gauge_dataset(run_twin(make_scene(flume, "rayleigh", "gm", 0.3, 0.3, tolerance=0.05), "sgn",
                                        progress=False), folder / "twin.nc")
    drive = write_drive_file(build_programme(flume, get_theory("rayleigh").from_epsilon(0.3, 0.3), "gm"),
                             folder / "drive.csv")
    report = folder / "report.html"
    written = write_report(report, lab, [twin], drive=drive, theory="rayleigh", now=STAMP)
    return ReportCase(folder=folder, lab=lab, twin=twin, drive=drive, report=report, truths=truths,
                      written=written)


def numbers(cells) -> list:
    """Table cells as floats (the report's '–' as NaN); text cells stay text."""
    out = []
    for c in cells:
        c = c.strip()
        if c == "–":
            out.append(float("nan"))
            continue
        try:
            out.append(float(c))
        except ValueError:
            out.append(c)
    return out


def find_table(tables, caption_start: str):
    """The (caption, header, rows) table whose caption starts with ``caption_start``."""
    hits = [t for t in tables if t[0].startswith(caption_start)]
    assert len(hits) == 1, f"{len(hits)} tables captioned {caption_start!r}: {[t[0] for t in tables]}"
    return hits[0]


@pytest.fixture(scope="session")
def expected(report_case):
    """What the tables must hold, computed here from the files with labwave.analysis (not from the
    report's code): per source, the seed table's rows and the per-gauge frame."""
    from labwave.analysis import analyse
    from labwave.gauges.ingest import open_gauge_dataset

    lab = analyse(open_gauge_dataset(report_case.lab), theory="rayleigh")
    twin = analyse(open_gauge_dataset(report_case.twin), theory="rayleigh")
    return {"lab.nc": lab, "twin.nc": twin}


def close(a, b, rel=1e-4) -> bool:
    """Equal to the report's 5 significant figures (NaN equals NaN)."""
    import math

    if isinstance(a, str) or isinstance(b, str):
        return a == b
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    return abs(a - b) <= rel * abs(b) + 1e-12


@pytest.fixture(scope="session")
def tools():
    """The helpers above, for the test modules (which cannot import conftest under importlib mode)."""
    from types import SimpleNamespace

    return SimpleNamespace(numbers=numbers, find_table=find_table, close=close, EPSILONS=EPSILONS)
