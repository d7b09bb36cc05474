"""Speed against accuracy: the seed's scene in every twin model at several resolutions, on one chart.

    nice python -m benchmarks.studies.speed_accuracy                  # SGN, potential, SPH ny = 6, 8 (≈ 10 min)
    nice python -m benchmarks.studies.speed_accuracy --sph-ny 6,8,10,12,16 --keep DIR  # the stored SPH law (≈ 35 min)
    nice python -m benchmarks.studies.speed_accuracy --sph-ny ""      # SGN and potential only
    nice python -m benchmarks.studies.speed_accuracy --keep-stored sgn,sph   # rerun the potential only

The scene: the bundled flume iitb_hr_wallingford, Rayleigh by GM, d = 0.3 m,
ε = 0.3, gauges at 10 d, 30 d, 50 d, 80 d, run until the pulse and its tail
have passed 80 d. Every run is measured in this one process, so the wall times
compare with each other (on a shared machine they are noisy, ±30 %).

For each run (metrics by :mod:`labwave.analysis.pulse`, as for lab data):

* amplitude error: |A(80 d)/A_ref − 1|, A_ref the reference potential-flow run's
  amplitude at 80 d (``--reference``: by default 8 points per depth, 8 levels and
  CFL 0.5, the converged run of the potential's sizing laws; the converged inviscid
  truth, for every model: for SGN and SPH this includes their model error, and SPH's
  law is fitted from it; ``amplitude_error_sgn`` is the same against the finest SGN
  run, for reading). The other potential-flow runs take the levels and time step
  the sizing gives their grid at the scene's tolerance, as a user's run does;
* celerity deviation: |δ| = |c(10 d → 80 d)/c_exact − 1| (seed Table 2; c_exact
  of the exact solitary wave at the target ε);
* trailing ratio a′/A at 80 d (seed Table 1); where labwave.analysis detects
  none (below 0.2 % of A) the chart shows max|η| behind the pulse / A, hollow.

Writes docs/validation/speed_accuracy.csv and docs/validation/speed_accuracy.png.
When at least three SPH runs converge monotonically against the potential-flow
reference it prints their error law (in β Δx, as the SGN one); ``python -m benchmarks.studies.convergence_laws --write``
stores it from the CSV in labwave/twin/data/convergence.json (this study does
not write it).
"""

from __future__ import annotations

import time
from datetime import date
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from benchmarks._common import SEED_DEPTH as DEPTH, SEED_EPSILON as EPS, VALIDATION as OUT, machine, parser, \
    save_png, seed_scene, today, write_csv
from benchmarks.studies.convergence_laws import sph_law
from labwave.analysis.compare import compare_table
from labwave.analysis.pulse import tail_ratio
from labwave.errors import SimulationError
from labwave.twin.potential import run_potential
from labwave.twin.sgn import run_sgn


def measure(model, resolution, ds, wall, wave):
    row = compare_table([ds]).iloc[0]
    return dict(model=model, resolution=resolution, wall_s=wall,
                levels=int(ds.attrs.get("levels", -1)), cfl=float(ds.attrs.get("cfl", np.nan)),
                size=int(ds.attrs.get("cells", ds.attrs.get("particles", ds.attrs.get("nodes", -1)))),
                steps=int(ds.attrs.get("steps", -1)),
                A_10d=row.A_first_m, A_80d=row.A_last_m, celerity=row.celerity_m_s,
                delta_percent=row.delta_percent, trailing_ratio=row.trailing_ratio,
                tail_bound=tail_ratio(ds.time.values, ds.eta.values[-1], wave))


def keep(folder, ds, name):
    """Write ``ds`` to ``folder/name.nc`` when a folder was given."""
    if folder:
        from labwave.gauges.ingest import write_gauge_dataset
        write_gauge_dataset(ds, Path(folder) / f"{name}.nc", force=True)


def main(argv=None):
    ap = parser(__doc__)
    ap.add_argument("--sgn", default="2,3,4,6,8,12,16,24", help="SGN cells per depth")
    ap.add_argument("--potential", default="2,3,4,6", help="potential-flow points per depth, each with the levels and CFL the sizing "
                                                           "gives it ('' for none)")
    ap.add_argument("--reference", default="8:8:0.5",
                    help="the reference potential-flow run, points per depth:levels:CFL (default 8:8:0.5, the "
                         "converged run of the sizing laws); '' for none: then the finest potential run is, "
                         "or without one the finest SGN run")
    ap.add_argument("--keep", default=None, help="folder to keep every run's GaugeDataset in (netCDF)")
    ap.add_argument("--sph-ny", default="6,8", help="SPH particles over the depth ('' for none)")
    ap.add_argument("--keep-stored", default="",
                    help="models (comma-separated) whose rows are kept from the stored CSV, with their wall times "
                         "and dates, instead of being run again (e.g. sgn,sph after a change of the potential model)")
    ap.add_argument("--from-kept", default=None,
                    help="re-measure the runs kept by an earlier --keep (wall times from their attrs, "
                         "dates from the files' modification times)")
    args = ap.parse_args(argv)
    scene = seed_scene()
    rows = []
    stored = [m.strip() for m in args.keep_stored.split(",") if m.strip()]
    if stored:
        old = pd.read_csv(OUT / "speed_accuracy.csv")
        base = ["model", "resolution", "wall_s", "levels", "cfl", "size", "steps", "A_10d", "A_80d", "celerity",
                "delta_percent", "trailing_ratio", "tail_bound", "date"]
        rows += [{k: r[k] for k in base if k in r} for r in old[old.model.isin(stored)].to_dict("records")]
        if "sgn" in stored:
            args.sgn = ""
        if "potential" in stored:
            args.potential, args.reference = "", ""
        if "sph" in stored:
            args.sph_ny = ""
    if args.from_kept:
        from labwave.gauges.ingest import open_gauge_dataset
        for path in sorted(Path(args.from_kept).glob("s*.nc")):
            ds = open_gauge_dataset(path)
            model = ds.attrs["source"]
            res = float(ds.attrs[{"sgn": "cells_per_depth", "potential": "points_per_depth", "sph": "ny"}[model]])
            rows.append(measure(model, res, ds, float(ds.attrs["wall_s"]), scene.wave))
            rows[-1]["date"] = date.fromtimestamp(path.stat().st_mtime).isoformat()
        finish(rows, scene, "")
        return
    for n in [float(v) for v in args.sgn.split(",") if v.strip()]:
        t0 = time.perf_counter()
        ds = run_sgn(scene, resolution=n, progress=False)
        rows.append(measure("sgn", n, ds, time.perf_counter() - t0, scene.wave))
        keep(args.keep, ds, f"sgn_n{n:g}")
        print(f"sgn {n:4g} cells/d: {rows[-1]['wall_s']:7.2f} s, A(80d)/A = {rows[-1]['A_80d'] / (EPS * DEPTH):.5f}")
    potential_runs = [(float(v), None, None) for v in args.potential.split(",") if v.strip()]
    if args.reference.strip():
        n, levels, cfl = args.reference.split(":")
        potential_runs.append((float(n), int(levels), float(cfl)))
    for n, levels, cfl in potential_runs:
        t0 = time.perf_counter()
        ds = run_potential(scene, resolution=n, levels=levels, cfl=cfl, progress=False)
        rows.append(measure("potential", n, ds, time.perf_counter() - t0, scene.wave))
        rows[-1]["is_reference"] = levels is not None
        keep(args.keep, ds, f"potential_n{n:g}" + ("_reference" if levels is not None else ""))
        print(f"potential {n:4g} per depth ({rows[-1]['levels']} levels, CFL {rows[-1]['cfl']:.2f}): "
              f"{rows[-1]['wall_s']:7.2f} s, "
              f"A(80d)/A = {rows[-1]['A_80d'] / (EPS * DEPTH):.5f}", flush=True)
    sph_note = ""
    ny_list = [int(v) for v in args.sph_ny.split(",") if v.strip()]
    try:
        from labwave.twin.sph import run_sph
    except ImportError as exc:  # pragma: no cover
        run_sph, sph_note = None, f"SPH not available ({exc}): SGN only"
        print(sph_note)
    if run_sph is not None:
        for ny in ny_list:
            t0 = time.perf_counter()
            try:
                ds = run_sph(seed_scene(resolution=ny), progress=False)
            except SimulationError as exc:
                print(f"sph ny = {ny}: failed: {exc}")
                continue
            rows.append(measure("sph", ny, ds, time.perf_counter() - t0, scene.wave))
            keep(args.keep, ds, f"sph_ny{ny}")
            print(f"sph ny = {ny:3d}: {rows[-1]['wall_s']:7.1f} s, {rows[-1]['size']} particles, "
                  f"A(80d)/A = {rows[-1]['A_80d'] / (EPS * DEPTH):.4f}, a'/A = {rows[-1]['trailing_ratio']:.4f}")
    finish(rows, scene, sph_note)


def finish(rows, scene, sph_note):
    df = pd.DataFrame(rows).sort_values(["model", "resolution"])
    finest_sgn = df[df.model == "sgn"].sort_values("resolution").iloc[-1]
    flagged = df[df.is_reference.fillna(False).astype(bool)] if "is_reference" in df else df.iloc[:0]
    reference = df[df.model == "potential"] if (df.model == "potential").any() else df[df.model == "sgn"]
    ref = flagged.iloc[0] if len(flagged) else reference.sort_values("resolution").iloc[-1]
    df["amplitude_error"] = (df.A_80d / ref.A_80d - 1.0).abs()
    df["reference"] = f"{ref.model} {ref.resolution:g}"
    df["reference_A_80d"] = ref.A_80d
    df["amplitude_error_sgn"] = (df.A_80d / finest_sgn.A_80d - 1.0).abs()
    df["date"] = df["date"].fillna(today()) if "date" in df else today()
    df["machine"] = machine()
    write_csv(df, OUT / "speed_accuracy.csv", float_format="%.10g")
    with pd.option_context("display.width", 200, "display.max_columns", 20):
        print(df.drop(columns=["date", "machine"]).to_string(index=False, float_format=lambda v: f"{v:.4g}"))
    plot(df, scene, sph_note)
    law = sph_law(df, scene.wave.decay * scene.depth)
    if law is None:
        print(f"SPH: {int((df.model == 'sph').sum())} runs, not ≥ 3 converging monotonically against a "
              f"potential-flow reference: no SPH law")
    else:
        print(f"SPH law: error ≈ {law['C']:.3g} (βΔx)^{law['p']:.2f} "
              f"(stored by python -m benchmarks.studies.convergence_laws --write)")


def plot(df, scene, note):
    fig = Figure(figsize=(13.5, 4.6))
    axes = fig.subplots(1, 3, gridspec_kw={"wspace": 0.38})
    style = {"sgn": ("tab:blue", "o", "SGN (label: cells per depth)"),
             "potential": ("tab:purple", "D", "potential flow (label: points per depth)"),
             "sph": ("tab:red", "s", "SPH (label: particles over the depth)")}
    reference = str(df.reference.iloc[0]).split()[0]
    for model, sub in df.groupby("model"):
        colour, mk, lab = style[model]
        sub = sub.sort_values("resolution")
        amp = np.maximum(sub.amplitude_error.to_numpy(), 1e-9)
        amp = np.where(sub.amplitude_error.to_numpy() == 0.0, np.nan, amp) if model == reference else amp
        series = [(axes[0], amp), (axes[1], sub.delta_percent.abs().to_numpy() / 100.0)]
        for ax, y in series:
            ax.loglog(sub.wall_s, y, mk + "-", color=colour, label=lab)
            for w, v, r in zip(sub.wall_s, y, sub.resolution):
                if np.isfinite(v):
                    ax.annotate(f"{r:g}", (w, v), textcoords="offset points", xytext=(4, 4), fontsize=7,
                                color=colour)
        tr = sub.trailing_ratio.to_numpy()
        found = np.isfinite(tr)
        if found.any():
            axes[2].loglog(sub.wall_s[found], tr[found], mk, color=colour, label=f"{model}: a′/A")
        if (~found).any():
            axes[2].loglog(sub.wall_s[~found], sub.tail_bound[~found], mk, mfc="none", color=colour,
                           label=f"{model}: no a′/A found (none above 0.2 % A, or it was the pulse itself): "
                                 f"max|η| behind the pulse / A")
        for w, v, r in zip(sub.wall_s, np.where(found, tr, sub.tail_bound), sub.resolution):
            if np.isfinite(v):
                axes[2].annotate(f"{r:g}", (w, v), textcoords="offset points", xytext=(4, 4), fontsize=7,
                                 color=colour)
    axes[0].axhline(scene.tolerance, color="k", ls=":", lw=0.8)
    axes[0].text(axes[0].get_xlim()[0], scene.tolerance * 1.15, f" tolerance {scene.tolerance:g}", fontsize=7)
    axes[0].set_title(f"amplitude at 80 d vs converged ({df.reference.iloc[0]})", fontsize=9)
    axes[0].set_ylabel("|A/A_ref − 1|")
    axes[1].set_title("celerity 10 d → 80 d vs exact solitary wave: |δ|", fontsize=9)
    axes[1].axhline(0.0015, color="tab:red", ls="--", lw=0.8)
    axes[1].text(axes[1].get_xlim()[0], 0.0016, " seed SPH δ = 0.15 %", fontsize=7, color="tab:red")
    axes[2].set_title("trailing wave at 80 d: a′/A", fontsize=9)
    axes[2].axhline(0.0243, color="tab:red", ls="--", lw=0.8)
    axes[2].text(axes[2].get_xlim()[0], 0.026, " seed SPH a′/A = 0.0243", fontsize=7, color="tab:red")
    for ax in axes:
        ax.set_xlabel("wall time on this machine [s]")
        ax.grid(True, which="major", alpha=0.3)
    axes[1].set_ylabel("|δ| = |c/c_exact − 1|")
    axes[2].set_ylabel("a′/A")
    axes[0].legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=2, frameon=False)
    axes[2].legend(fontsize=6, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=1, frameon=False)
    fig.suptitle("Seed scene (Rayleigh GM, d = 0.3 m, ε = 0.3, gauges to 80 d): speed against accuracy"
                 + (f" — {note}" if note else ""), fontsize=10)
    save_png(fig, OUT / "speed_accuracy.png")


if __name__ == "__main__":
    main()
