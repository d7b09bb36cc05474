"""Ingest speed: one hour of 16 channels at 80 Hz, labwave's reader against pandas.read_csv.

Writes a lab text file (header block, time column, 16 channels in mm with four
decimals: 288 000 rows, about 35 MB) to a temporary folder, then times, in the
same process and on the same file, alternately:

* ``pandas.read_csv`` alone (the baseline: the faster of ``comment="#"`` and
  ``skiprows=<header lines>``),
* ``labwave.gauges.read_gauge_file`` (parse with pandas' C parser, calibrate,
  flag, still water, build and validate the GaugeDataset), and, to show where
  its time goes, two parts of it: labwave's reader alone (the header, pandas'
  parse, the checks of the end of the file) and the reader followed by one
  write of an eta array (what any ingest that keeps the raw values beside eta
  must at least do),

the order rotated from round to round (the same read_csv call was measured about
10 % slower in CPU time when it came third, after two others, than second; a
fixed order would charge that to the same variant every time).

It prints the best and the median of N runs of each, in wall-clock and in CPU
time (all threads: pandas' parser and labwave's channel passes use both cores),
and two speed ratios pandas_time / labwave_time (the target is ≥ 0.8), each
against the faster pandas call: best against best, and the median of the
rounds' own ratios (each round's reads ran back to back, so the load
they met was about the same). On the shared 2-core machine the wall-clock
figures swing by up to a factor of two between runs; the ratios much less.
The figures of the default run go to ``docs/benchmarks/ingest_speed.csv``.

After the timed rounds (and apart from them) it prints a per-stage breakdown
of labwave's read, in one thread (``threads=1``): the CPU time of each step of
the pipeline (the reader's parse, the calibration, the time axis, the channel
passes, the dataset), best of N, from wrappers put around those public step
functions, where the pipeline looks them up, for that part only.

``--dropout 0.005`` leaves that fraction of the cells blank (a recording with dropouts).

Usage: ``python benchmarks/ingest_speed.py [--repeat 21] [--hours 1] [--dropout F] [--threads N] [--csv PATH]``
"""

from __future__ import annotations

import argparse
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np
import pandas as pd

from labwave._io import atomic_write_text
from labwave.errors import LabwaveWarning
from labwave.gauges import channels, ingest
from labwave.gauges.channels import each_channel, threads_for
from labwave.gauges.ingest import read_gauge_file
from labwave.gauges.readers import READERS, labtext, table
from labwave.gauges.schema import ETA_DTYPE

CHANNELS = 16
RATE = 80.0


def write_file(path: Path, hours: float, dropout: float = 0.0, seed: int = 0) -> int:
    n = int(hours * 3600 * RATE)
    rng = np.random.default_rng(seed)
    t = np.arange(n) / RATE
    names = [f"WG{i + 1}" for i in range(CHANNELS)]
    values = 5.0 + rng.normal(0.0, 1.0, size=(n, CHANNELS))
    # a 90 mm pulse every 10 minutes passing each gauge, so the still-water search has work to do
    for k in range(CHANNELS):
        for start in np.arange(300.0, hours * 3600, 600.0):
            near = np.abs(t - start - 0.5 * k) < 20.0
            values[near, k] += 90.0 / np.cosh(1.5 * (t[near] - start - 0.5 * k)) ** 2
    values[rng.random(values.shape) < dropout] = np.nan  # written as blank cells
    header = "\n".join([
        "# run: benchmark", "# start: 2026-01-01T09:00:00", f"# sample_rate_hz: {RATE:g}", "# units: mm",
        f"# channels: {', '.join(names)}",
        f"# positions_m: {', '.join(f'{1.5 * (i + 1):g}' for i in range(CHANNELS))}",
        "# trigger_s: 0", "# depth_m: 0.3"]) + "\n"
    df = pd.DataFrame(values, columns=names)
    df.insert(0, "time", t)
    with open(path, "w") as fh:
        fh.write(header)
        df.to_csv(fh, index=False, float_format="%.4f", lineterminator="\n")
    return n, header.count("\n"), path.stat().st_size


#: (module that calls it, public step function, stage) wrapped for the breakdown; the stages after
#: "channel passes" run inside it (listed as parts of it, left out of the sum)
STAGES = [
    (labtext, "parse_lab_header", "header block"), (labtext, "read_table", "parse (pandas read_csv)"),
    (table, "tail_info", "end of file"), (table, "numeric_columns", "frame -> matrix"),
    (ingest, "calibrate", "calibration table"), (ingest, "time_axis", "time axis"),
    (ingest, "channel_passes", "channel passes"),
    (ingest, "make_gauge_dataset", "dataset"),
]
PARTS = [
    (channels, "head_statistics", "  of which head statistics"), (channels, "windows", "  of which quiet windows"),
    (channels, "still_water", "  of which still-water levels"),
]


def stage_breakdown(path, repeat):
    """CPU time per stage of read_gauge_file [s] in one thread, best of ``repeat``, and the total."""
    spent = {}
    originals = []
    for module, name, label in STAGES + PARTS:
        fn = getattr(module, name)  # an AttributeError names a step this list has not followed

        def wrapper(*args, _fn=fn, _label=label, **kwargs):
            c = time.process_time()
            try:
                return _fn(*args, **kwargs)
            finally:
                spent[_label] = spent.get(_label, 0.0) + time.process_time() - c

        originals.append((module, name, fn))
        setattr(module, name, wrapper)
    best = {}
    try:
        for _ in range(repeat):
            spent.clear()
            c = time.process_time()
            read_gauge_file(path, None, threads=1)  # one thread: CPU time is the process's, all threads together
            spent["TOTAL"] = time.process_time() - c
            for key, value in spent.items():
                best[key] = min(best.get(key, np.inf), value)
    finally:
        for module, name, fn in originals:
            setattr(module, name, fn)
    return best


def reader_and_eta(path, threads=None):
    """The floor of any ingest that keeps the raw values and writes eta beside them: labwave's reader,
    then one array of eta written (float32, as the dataset's; a gain only, channel by channel in the
    ingest's threads)."""
    rec = READERS["labtext"].read(path, None)
    values = rec.values
    eta = np.empty(values.shape, dtype=ETA_DTYPE)
    quality = np.zeros(values.shape, dtype=np.int16)

    def one(j):
        np.multiply(values[j], 1e-3, out=eta[j])

    each_channel(one, values.shape[0], threads_for(*values.shape, threads))
    return eta, quality


def timed(fn):
    """(wall-clock, CPU) seconds of one call."""
    w, c = time.perf_counter(), time.process_time()
    fn()
    return time.perf_counter() - w, time.process_time() - c


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=21,
                        help="rounds (default 21: on a shared machine best-of-5 swings by a tenth from run to run)")
    parser.add_argument("--hours", type=float, default=1.0)
    parser.add_argument("--dropout", type=float, default=0.0, help="fraction of the cells left blank")
    parser.add_argument("--threads", type=int, default=None,
                        help="read_gauge_file(..., threads=N) for the run (default: one per CPU)")
    parser.add_argument("--csv", type=Path, default=None,
                        help="where to write the figures (default: docs/benchmarks/ingest_speed.csv for the "
                             "one-hour run with the default threads and no dropout, nowhere otherwise)")
    args = parser.parse_args(argv)
    if args.csv is None and args.hours == 1.0 and args.threads is None and args.dropout == 0.0:
        args.csv = Path(__file__).resolve().parent.parent / "docs" / "benchmarks" / "ingest_speed.csv"
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "hour.txt"
        rows, header_lines, size = write_file(path, args.hours, args.dropout)
        print(f"file: {rows} rows x {CHANNELS} channels (+ time), {size / 1e6:.1f} MB")
        warnings.simplefilter("ignore", LabwaveWarning)
        pd_comment = lambda: pd.read_csv(path, comment="#")  # noqa: E731
        pd_skip = lambda: pd.read_csv(path, skiprows=header_lines)  # noqa: E731
        ours = lambda: read_gauge_file(path, None, threads=args.threads)  # noqa: E731
        ds = ours()
        assert ds.sizes["time"] == rows and ds.sizes["gauge"] == CHANNELS
        variants = [("pandas comment='#'", pd_comment), ("pandas skiprows", pd_skip), ("labwave", ours),
                    ("  reader only", lambda: READERS["labtext"].read(path, None)),
                    ("  reader + eta write", lambda: reader_and_eta(path, args.threads))]
        results = {name: [] for name, _ in variants}
        for r in range(args.repeat):
            # interleaved so that machine load hits all alike, and the order rotated each round
            # so that no variant always takes the slower place after the others
            for name, fn in variants[r % len(variants):] + variants[: r % len(variants)]:
                results[name].append(timed(fn))
        for name, times in results.items():
            wall = [w for w, _ in times]
            cpu = [c for _, c in times]
            print(f"{name:20s} wall best {min(wall):.3f} s (median {np.median(wall):.3f}), "
                  f"CPU best {min(cpu):.3f} s (median {np.median(cpu):.3f}), of {len(times)}")
        ratios = {}
        # per round, (wall, CPU) of the faster pandas call
        pandas_t = np.minimum(np.array(results["pandas comment='#'"]), np.array(results["pandas skiprows"]))
        ours_t = np.array(results["labwave"])
        for k, label in ((0, "wall"), (1, "CPU")):
            ratios[f"{label}_best"] = pandas_t[:, k].min() / ours_t[:, k].min()
            ratios[f"{label}_median"] = float(np.median(pandas_t[:, k] / ours_t[:, k]))
        print(f"speed ratio pandas/labwave (target >= 0.8; 1.0 = as fast as pandas alone):\n"
              f"  best of {args.repeat} against best: wall {ratios['wall_best']:.2f}, CPU {ratios['CPU_best']:.2f}\n"
              f"  median of the rounds' ratios:     wall {ratios['wall_median']:.2f}, CPU {ratios['CPU_median']:.2f}")
        for name in ("  reader only", "  reader + eta write"):
            part = np.array(results[name])[:, 0]
            print(f"  {name.strip()}, for comparison: wall {pandas_t[:, 0].min() / part.min():.2f} (best), "
                  f"{np.median(pandas_t[:, 0] / part):.2f} (median)")
        if args.csv is not None:
            rows_out = []
            for name, times in results.items():
                t = np.array(times)
                rows_out.append({"quantity": f"{name.strip()} best [s]", "wall": t[:, 0].min(), "cpu": t[:, 1].min()})
                rows_out.append({"quantity": f"{name.strip()} median [s]", "wall": np.median(t[:, 0]),
                                 "cpu": np.median(t[:, 1])})
            rows_out.append({"quantity": "ratio pandas/labwave, best against best", "wall": ratios["wall_best"],
                             "cpu": ratios["CPU_best"]})
            rows_out.append({"quantity": "ratio pandas/labwave, median of the rounds",
                             "wall": ratios["wall_median"], "cpu": ratios["CPU_median"]})
            atomic_write_text(args.csv, pd.DataFrame(rows_out).to_csv(index=False, float_format="%.4g"), force=True)
            print(f"wrote {args.csv}")
        best = stage_breakdown(path, args.repeat)
        total = best.pop("TOTAL")
        print(f"labwave stages in one thread, CPU best of {args.repeat} (untimed above; each stage's best, "
              f"so they need not add up):")
        parts = {label for _, _, label in PARTS}
        order = [label for _, _, label in STAGES]
        order[order.index("channel passes") + 1: order.index("channel passes") + 1] = [p for _, _, p in PARTS]
        for label in order:
            print(f"  {label:30s} {best[label] * 1e3:7.1f} ms")
        stages = sum(value for label, value in best.items() if label not in parts)
        print(f"  {'rest (total - stages)':30s} {(total - stages) * 1e3:7.1f} ms")
        print(f"  {'total':30s} {total * 1e3:7.1f} ms")
        return ratios


if __name__ == "__main__":
    main()
