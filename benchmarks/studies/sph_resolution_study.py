"""The seed's resolution study (Fig. 10) and gap study (Fig. 16) on the WCSPH twin, over a shortened scene.

Scene: Rayleigh solitary wave by Goring's method, d = 0.3 m, ε = 0.3, on the
IIT Bombay flume; gauges at the distances asked (default 10d, 20d, 30d — the
peer DualSPHysics run's stations; the seed went to 80d). Each run stops once
the crest has passed the last gauge (crest time + x/c + 1 s), so the far
tail is not simulated. For each ny (and gap) prints the crest height at each
gauge as a fraction of the target A, the crest celerity between the first and
last gauge, particles, steps and wall time.

Seed (ny = 64 production, Fig. 10): amplitude lost by 80d: 26.7 %, 25 %, 9.7 %,
7.1 % at ny = 25, 32, 50, 64. Peer DualSPHysics (tests/data/reference/README.md):
d/16 kept 93 %, 77 %, 65 % at 10d, 20d, 30d in 213 s; d/32 103 %, 95 %, 86 % in 1709 s.
Seed Fig. 16: a 0.5 cm gap under the paddle cost about 14 % of the amplitude.

Writes docs/validation/sph_resolution_study.{csv,png} (or sph_gap_study.* with --gaps).

Usage:
  python -m benchmarks.studies.sph_resolution_study --ny 12 16 24
  python -m benchmarks.studies.sph_resolution_study --from-kept DIR --tag _80d   # runs kept by speed_accuracy.py --keep DIR
  python -m benchmarks.studies.sph_resolution_study --gaps 0 0.005 0.01 --ny 16 --gauges 3
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from benchmarks._common import VALIDATION as OUT, parser, save_png, seed_scene, write_csv
from labwave.analysis.pulse import crest
from labwave.errors import SimulationError
from labwave.twin.sph import run_sph


def one_run(ny, gauges, gap, **options):
    scene = seed_scene(gap=gap, gauges=[(f"x{g / 0.3:.0f}d", g) for g in gauges])
    until = scene.trajectory.crest_time + max(gauges) / scene.wave.celerity + 1.0
    t0 = time.perf_counter()
    failed = ""
    try:
        ds = run_sph(scene, progress=True, ny=ny, until=until, **options)
    except SimulationError as err:
        ds, failed = err.partial, str(err)
    return measure(ds, scene.wave, time.perf_counter() - t0, failed)


def measure(ds, wave, wall, failed=""):
    """Crest kept at each gauge [fraction of the target A] and the crest celerity (dict)."""
    A = wave.amplitude
    gauges = [float(v) for v in ds["x"].values]
    amps, tcs = [], []
    for g in ds["gauge"].values:
        when, height = crest(ds["time"].values, ds["eta"].sel(gauge=g).values)
        amps.append(height / A)
        tcs.append(when)
    cel = (gauges[-1] - gauges[0]) / (tcs[-1] - tcs[0]) if len(gauges) > 1 else float("nan")
    s = ds.attrs
    return dict(ny=int(s["ny"]), gap_m=float(s.get("gap", 0.0)), alpha=s["alpha"], particles=s["particles"],
                steps=s["steps"], wall_s=round(wall, 1), celerity=cel, exact_celerity=wave.celerity,
                failed=failed, **{f"A_{g:.2f}m": a for g, a in zip(gauges, amps)})


def main(argv=None):
    ap = parser(__doc__)
    ap.add_argument("--ny", type=int, nargs="+", default=[12, 16], help="particles over the depth")
    ap.add_argument("--gauges", type=float, nargs="+", default=[3.0, 6.0, 9.0], help="gauge positions [m]")
    ap.add_argument("--gaps", type=float, nargs="+", default=None, help="gaps under the paddle [m] (gap study)")
    ap.add_argument("--tag", default="", help="suffix of the output file names")
    ap.add_argument("--alpha", type=float, default=None, help="α of eq. 26 (default: the solver's)")
    ap.add_argument("--from-kept", default=None,
                    help="measure the sph_ny*.nc runs kept by `speed_accuracy.py --keep DIR` (full runs to "
                         "80d) instead of running; the gauges are theirs")
    args = ap.parse_args(argv)
    gaps = args.gaps if args.gaps is not None else [0.0]
    name = ("sph_gap_study" if args.gaps is not None else "sph_resolution_study") + args.tag
    rows = []
    if args.from_kept:
        from labwave.gauges.ingest import open_gauge_dataset
        from labwave.theory import get_theory

        runs = []
        for path in Path(args.from_kept).glob("sph_ny*.nc"):
            ds = open_gauge_dataset(path)
            wave = get_theory(ds.attrs["theory"]).from_epsilon(ds.attrs["depth"], ds.attrs["epsilon"])
            runs.append(measure(ds, wave, float(ds.attrs["wall_s"])))
        todo = sorted(runs, key=lambda r: r["ny"])
        args.gauges = [float(k[2:-1]) for k in todo[0] if k.startswith("A_")]
    else:
        todo = ((ny, gap) for ny in args.ny for gap in gaps)
    for item in todo:
        if args.from_kept:
            r = item
        else:
            ny, gap = item
            r = one_run(ny, args.gauges, gap, **({} if args.alpha is None else {"alpha": args.alpha}))
        rows.append(r)
        amps = "  ".join(f"{k[2:]}: {100 * v:.1f} %" for k, v in r.items() if k.startswith("A_"))
        print(f"ny = {r['ny']:3d} gap = {1000 * r['gap_m']:4.1f} mm α = {r['alpha']:g}  {r['particles']} particles, "
              f"{r['steps']} steps, {r['wall_s']} s wall   kept {amps}   celerity {r['celerity']:.3f} m/s "
              f"(target {r['exact_celerity']:.3f}) {('FAILED: ' + r['failed']) if r['failed'] else ''}",
              flush=True)
    write_csv(pd.DataFrame(rows), OUT / f"{name}.csv")
    fig = Figure(figsize=(8, 4))
    ax = fig.subplots()
    xd = np.array(args.gauges) / 0.3
    for r in rows:
        ax.plot(xd, [100 * r[f"A_{g:.2f}m"] for g in args.gauges], "o-",
                label=f"ny = {r['ny']}" + (f", gap {1000 * r['gap_m']:.1f} mm" if args.gaps else "")
                + f" ({r['wall_s']:.0f} s)")
    if not args.gaps:
        ax.plot([10, 20, 30], [93, 77, 65], "k:", label="DualSPHysics d/16 (peer)")
        ax.plot([10, 20, 30], [103, 95, 86], "k--", label="DualSPHysics d/32 (peer)")
    if max(xd) > 79:
        # the seed's Fig. 10: amplitude lost by 80d at ny = 25, 32, 50, 64
        for ny_seed, lost, mark in ((25, 26.7, "v"), (32, 25.0, "^"), (50, 9.7, "s"), (64, 7.1, "D")):
            ax.plot([80], [100 - lost], mark, color="k", mfc="none", label=f"seed ny = {ny_seed} at 80d")
    ax.set_xlabel("x / d")
    ax.set_ylabel("crest height / target A [%]")
    ax.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.01, 0.5))
    ax.set_title("WCSPH twin: Rayleigh GM, d = 0.3 m, ε = 0.3")
    fig.tight_layout()
    save_png(fig, OUT / f"{name}.png", dpi=100)


if __name__ == "__main__":
    main()
