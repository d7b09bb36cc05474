"""Size of the run report and the time to write it, for the four data samples plus a twin.

The four files of data_samples/ (Rayleigh GM ε = 0.1, 0.3, 0.6 and Fenton MMTM ε = 0.3) are ingested
into one stacked GaugeDataset; the SGN twin of the seed's scene (Rayleigh GM, d = 0.3 m, ε = 0.3, at
the resolution that meets a 1 % tolerance) and its drive file are made; then the report of all of them
(``labwave report all4.nc twin.nc --drive drive.csv --theory rayleigh``) is written:

* in this process, the first time (imports of the report's modules, matplotlib's first figure) and the
  best of three further writes;
* by the command itself in a fresh process (``python -m labwave.cli report ...``: Python's start and
  every import included), the time a person waits; with its CPU time and the machine's load average,
  since wall times on a shared machine grow with its load.

Targets: under 3 MB, written in under 10 s. Prints the figures, writes
docs/benchmarks/report_size.csv and, through Debian's Chromium (Playwright), the screenshots of
docs/report.md: docs/images/report_top.png (the head of the page: overview, programme and limits,
the first gauges) and docs/images/report_tables.png (the analysis tables). Takes about half a minute.

    python -m benchmarks.report_size [--no-screenshots] [--keep FOLDER]
"""

from __future__ import annotations

import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import pandas as pd

from benchmarks._common import DOCS, REPO, SEED_FLUME, TIMINGS, machine, parser, shown, today, write_csv

SAMPLES = sorted((REPO / "data_samples").glob("*.txt"))
SIZE_TARGET_BYTES = 3_000_000
TIME_TARGET_S = 10.0
IMAGES = DOCS / "images"
CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"


def make_inputs(folder: Path):
    """all4.nc (the four samples stacked), twin.nc (SGN of the seed's scene), drive.csv; paths."""
    from labwave.errors import LabwaveWarning
    from labwave.flume import load_flume
    from labwave.gauges.ingest import ingest_files, write_gauge_dataset
    from labwave.twin.run import run_twin
    from labwave.twin.scene import make_scene
    from labwave.wavemaker import build_programme, write_drive_file

    flume = load_flume(SEED_FLUME)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", LabwaveWarning)  # the samples' dropouts: flagged, shown in the report
        lab = write_gauge_dataset(ingest_files(SAMPLES, flume), folder / "all4.nc", force=True)
    scene = make_scene(flume, "rayleigh", "gm", 0.3, 0.3, tolerance=0.01)
    twin = write_gauge_dataset(run_twin(scene, "sgn", progress=False), folder / "twin.nc", force=True)
    drive = write_drive_file(build_programme(flume, scene.wave, "gm"), folder / "drive.csv", force=True)
    return lab, twin, drive


def screenshots(report: Path) -> list[Path]:
    """The head of the page and its analysis section, as PNGs under docs/images/ (needs Chromium)."""
    from playwright.sync_api import sync_playwright

    from labwave._io import atomic_write

    IMAGES.mkdir(parents=True, exist_ok=True)
    out = []
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox"])
        page = browser.new_page(viewport={"width": 1000, "height": 900})
        page.goto(report.resolve().as_uri(), wait_until="load")
        height = page.evaluate("document.querySelector('#gauges figure').getBoundingClientRect().bottom"
                               " + window.scrollY")
        shots = {"report_top.png": page.screenshot(clip={"x": 0, "y": 0, "width": 1000, "height": height + 10},
                                                   full_page=True),
                 "report_tables.png": page.locator("#analysis").screenshot()}
        browser.close()
    for name, png in shots.items():
        out.append(atomic_write(IMAGES / name, lambda tmp, png=png: tmp.write_bytes(png), force=True))
        print(f"wrote {shown(IMAGES / name)}")
    return out


def main(argv=None):
    ap = parser(__doc__)
    ap.add_argument("--no-screenshots", action="store_true", help="do not write docs/images/*.png")
    ap.add_argument("--keep", help="make the inputs and reports in this folder (default: a temporary one)")
    args = ap.parse_args(argv)
    folder = Path(args.keep) if args.keep else Path(tempfile.mkdtemp(prefix="labwave-report-"))
    folder.mkdir(parents=True, exist_ok=True)
    lab, twin, drive = make_inputs(folder)
    report = folder / "report.html"

    from labwave.report import write_report  # the first write below pays this import too

    t0 = time.perf_counter()
    first = write_report(report, lab, [twin], drive=drive, theory="rayleigh", force=True)
    first_s = time.perf_counter() - t0
    warm = [write_report(report, lab, [twin], drive=drive, theory="rayleigh", force=True) for _ in range(3)]
    warm_s = min(w.wall_s for w in warm)
    cli = [sys.executable, "-m", "labwave.cli", "report", str(lab), str(twin), "--drive", str(drive),
           "--theory", "rayleigh", "--output", str(folder / "cli.html"), "--force"]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(cli, check=True, capture_output=True)
    cli_s = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cli_cpu_s = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    load = os.getloadavg()[0]
    size = warm[-1].size_bytes
    cli_size = (folder / "cli.html").stat().st_size

    print(f"report of the 4 data samples (stacked, {len(SAMPLES)} runs) + an SGN twin + the drive file:")
    print(f"  {warm[-1].figures} figures, {warm[-1].tables} tables, {warm[-1].warnings} warnings")
    print(f"  size {size / 1e6:.2f} MB ({size} bytes; the command's file {cli_size} bytes) - target < 3 MB: "
          f"{'met' if size < SIZE_TARGET_BYTES else 'NOT MET'}")
    print(f"  written in {first_s:.2f} s (first in this process), {warm_s:.2f} s (best of 3 more), "
          f"{cli_s:.2f} s by `labwave report` in a fresh process ({cli_cpu_s:.2f} s of CPU; load average "
          f"{load:.1f} on {os.cpu_count()} cores) - target < 10 s: "
          f"{'met' if max(first_s, cli_s) < TIME_TARGET_S else 'NOT MET'}")
    frame = pd.DataFrame([{
        "report": "4 data samples stacked + SGN twin + drive", "runs": len(SAMPLES), "twins": 1,
        "figures": warm[-1].figures, "tables": warm[-1].tables, "size_bytes": size,
        "size_target_bytes": SIZE_TARGET_BYTES, "first_write_s": round(first_s, 3),
        "warm_write_s": round(warm_s, 3), "cli_wall_s": round(cli_s, 3), "cli_cpu_s": round(cli_cpu_s, 3),
        "time_target_s": TIME_TARGET_S, "load_average": round(load, 2), "cores": os.cpu_count(),
        "date": today(), "machine": machine()}])
    write_csv(frame, TIMINGS / "report_size.csv")
    if not args.no_screenshots:
        if Path(CHROMIUM).is_file():
            screenshots(report)
        else:
            print(f"no Chromium at {CHROMIUM}: screenshots not written")
    print(f"inputs and report in {folder}")


if __name__ == "__main__":
    main()
