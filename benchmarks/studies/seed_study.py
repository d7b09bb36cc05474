"""The seed's study reproduced from labwave's twin (Francis et al. 2020, §6: Tables 1–2, Figs. 12, 14, 15, 17).

The seed ran 4 theories (B, R, G, F) × 2 generation methods (GM, MMTM) × ε = 0.1,
0.3, 0.6 at d = 0.3 m, in its flume and in a 2-D SPH model (ny = 64 particles
over the depth), gauges at 10 d … 80 d. This script runs the same 24 cases as a
labwave sweep (drive → twin → analysis) with the SGN twin on the IITB profile
(gauges at 10, 30, 50, 80 d), plus the second depth of the seed's Fig. 15b
(Rayleigh, ε = 0.6, d = 0.2 m, gauges moved to 10 … 80 d of that depth) and a
resolution check (the ε = 0.3 cases again at twice the resolution).

It writes, in docs/validation/:

* ``seed_study_table1.csv`` — a′/A at 80 d: seed experiment, seed SPH, labwave SGN;
* ``seed_study_table2.csv`` — δ % (10 d → 80 d celerity against the exact
  solitary wave's, from tests/data/reference/exact_solitary_wave.csv): seed
  experiment, seed SPH, labwave SGN (at the target ε, as the seed, and at the
  measured ε);
* ``seed_study_summary.csv`` — every measure of every case (the sweep's summary);
* ``seed_study_results.md`` — the two tables side by side, the resolution check,
  the smallest trailing waves per ε, the wall time;
* ``seed_study_fig12.png``, ``_fig14.png``, ``_fig15.png``, ``_fig17.png``.

The seed's numbers come from docs/validation/seed_tables.csv (typed from the
paper's text; see its header). The sweep's own files (one netCDF per case)
go to ``out/seed_study/`` (not committed); a second run reuses them.

Usage::

    nice python -m benchmarks.studies.seed_study [--resolution 8] [--workers 2] [--scheduler local|tcp://…]

≈ 11 min on 2 cores for the 34 cases (docs/validation/seed_study_results.md); a second run reuses the sweep's files and
takes seconds. Wall times are those of the machine that runs it (noisy on a shared one).
"""

from __future__ import annotations

import math
import platform
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from scipy.interpolate import CubicSpline

from benchmarks._common import REFERENCE, REPO, VALIDATION as DOCS, parser as _parser, save_png, write_csv, \
    write_text
from labwave import __version__
from labwave.constants import GRAVITY
from labwave.errors import IngestError
from labwave.gauges.netcdf import open_netcdf
from labwave.sweep import Case, grid_cases, run_sweep, summary_frame

SEED_TABLES = DOCS / "seed_tables.csv"
EXACT = REFERENCE / "exact_solitary_wave.csv"
PROFILE = REPO / "hardware_profiles" / "iitb_hr_wallingford.toml"

THEORIES = ["boussinesq", "rayleigh", "grimshaw", "fenton"]
LETTER = {"boussinesq": "B", "rayleigh": "R", "grimshaw": "G", "fenton": "F"}
COLOURS = {"boussinesq": "tab:blue", "rayleigh": "tab:red", "grimshaw": "tab:green", "fenton": "tab:purple"}
METHODS = ["gm", "mmtm"]
EPSILONS = [0.1, 0.3, 0.6]
DEPTH = 0.3
GAUGES_OVER_D = (10, 30, 50, 80)
CHECK_EPSILON = 0.6  # the resolution check runs the steepest cases again at twice the resolution
NONE_FOUND = 0.002   # a'/A below which labwave.analysis.trailing_wave reports no trailing wave (0.2 % of A)


def exact_froude():
    """F(ε) of the exact solitary wave: a cubic spline through the reference rows and (0, 1)."""
    table = pd.read_csv(EXACT, comment="#")
    eps = np.concatenate([[0.0], table["epsilon"].to_numpy()])
    fr = np.concatenate([[1.0], table["froude"].to_numpy()])
    return CubicSpline(eps, fr)


def profile_at_depth(path: Path, depth: float) -> Path:
    """The IITB profile with its still-water depth set to ``depth`` and its gauges at 10, 30, 50, 80 d."""
    text = PROFILE.read_text(encoding="utf-8")
    head = text[: text.index("[[gauges]]")]
    head = head.replace('default_depth = "0.3 m"', f'default_depth = "{depth:g} m"')
    head = head.replace('name = "iitb_hr_wallingford"', f'name = "iitb_hr_wallingford_d{depth:g}"')
    gauges = "".join(
        f'[[gauges]]\nname = "WG{i + 1}"\nposition = "{k * depth:g} m"\nrange = "600 mm"\n'
        f'resolution = "0.1 mm"\ngain = "1 mm/mm"\noffset = "0 mm"\n\n' for i, k in enumerate(GAUGES_OVER_D))
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(f"# written by benchmarks/studies/seed_study.py: {PROFILE.name} at d = {depth:g} m\n" + head + gauges,
                    encoding="utf-8")
    return path


def delta_pct(frame: pd.DataFrame, froude) -> pd.DataFrame:
    """δ % of the 10 d → 80 d celerity from the exact wave's, at the target ε and at the measured ε."""
    c = frame["celerity_10d_80d_m_s"]
    root = np.sqrt(GRAVITY * frame["depth"])
    eps_meas = 0.5 * (frame["amplitude_m_WG1"] + frame["amplitude_m_WG4"]) / frame["depth"]
    out = frame.copy()
    out["delta_target_pct"] = 100.0 * (c / (froude(frame["epsilon"]) * root) - 1.0)
    out["epsilon_measured_mean"] = eps_meas
    out["delta_measured_pct"] = 100.0 * (c / (froude(eps_meas) * root) - 1.0)
    return out


def seed_side_by_side(frame: pd.DataFrame, seed: pd.DataFrame):
    """Tables 1 and 2: the seed's experiment and SPH columns next to labwave's SGN values."""
    lab = frame.assign(case_label=[f"{LETTER[t]} {m.upper()}" for t, m in zip(frame.theory, frame.method)])
    lab = lab.set_index(["epsilon", "case_label"])
    t1 = seed[seed.table == 1].set_index(["epsilon", "case"])
    t2 = seed[seed.table == 2].set_index(["epsilon", "case"])
    table1 = pd.DataFrame({
        "seed_experiment": t1["experiment"], "seed_sph": t1["sph"],
        "labwave_sgn": lab["trailing_ratio_farthest"].reindex(t1.index),
        "labwave_sgn_kind": lab["trailing_kind_WG4"].reindex(t1.index),
    })
    table2 = pd.DataFrame({
        "seed_experiment": t2["experiment"], "seed_sph": t2["sph"],
        "labwave_sgn": lab["delta_target_pct"].reindex(t2.index),
        "labwave_sgn_at_measured_eps": lab["delta_measured_pct"].reindex(t2.index),
        "labwave_eps_measured": lab["epsilon_measured_mean"].reindex(t2.index),
    })
    for t in (table1, table2):
        t.index.names = ["epsilon", "case"]
    return table1, table2


def _eta_at(out: Path, case: Case, gauge: str = "WG4"):
    """Time from the crest [s] and η [m] at ``gauge`` of a case file."""
    ds = open_netcdf(out / f"{case.name}.nc")
    eta = ds["eta"].sel(gauge=gauge).values
    t = ds["time"].values
    crest = float(ds["arrival_s"].sel(gauge=gauge)) if "arrival_s" in ds else float(t[np.nanargmax(eta)])
    return t - crest, eta


def fig12(out: Path, cases) -> Figure:
    """ε = 0.1 at 80 d: every theory, GM solid, MMTM dashed, target dotted."""
    fig = Figure(figsize=(7, 4))
    ax = fig.add_subplot()
    for c in cases:
        if c.epsilon != 0.1:
            continue
        t, eta = _eta_at(out, c)
        ax.plot(t, eta / c.depth, color=COLOURS[c.theory], ls="-" if c.method == "gm" else "--", lw=1.2,
                label=f"{LETTER[c.theory]} {c.method.upper()}")
    ax.axhline(0.1, color="k", ls=":", lw=1, label="target ε")
    ax.set(xlim=(-6, 12), xlabel="time from the crest [s]", ylabel="η / d [-]",
           title="Seed Fig. 12 (simulations), labwave SGN: ε = 0.1 at x = 80 d")
    ax.legend(ncol=3, fontsize=8)
    ax.grid(alpha=0.3)
    return fig


def _rayleigh_gm_mmtm(ax, out: Path, cases, epsilon: float, xlim, title: str) -> None:
    """Rayleigh at ``epsilon``, 80 d: GM (black) against MMTM (red), η/d against time from the crest."""
    for c in cases:
        if c.theory == "rayleigh" and c.epsilon == epsilon:
            t, eta = _eta_at(out, c)
            ax.plot(t, eta / c.depth, color="k" if c.method == "gm" else "tab:red", lw=1.2, label=c.method.upper())
    ax.axhline(epsilon, color="k", ls=":", lw=1, label="target ε")
    ax.set(xlim=xlim, xlabel="time from the crest [s]", ylabel="η / d [-]", title=title)
    ax.legend()


def fig14(out: Path, cases) -> Figure:
    """Rayleigh, ε = 0.3, at 80 d: GM against MMTM."""
    fig = Figure(figsize=(7, 4))
    ax = fig.add_subplot()
    _rayleigh_gm_mmtm(ax, out, cases, 0.3, (-4, 8), "Seed Fig. 14b, labwave SGN: Rayleigh, ε = 0.3 at x = 80 d")
    ax.grid(alpha=0.3)
    return fig


def fig15(out: Path, out02: Path, cases, cases02) -> Figure:
    """Rayleigh, ε = 0.6, at 80 d: (a) GM against MMTM; (b) GM at d = 0.3 m and 0.2 m (η/d against t √(g/d))."""
    fig = Figure(figsize=(11, 4))
    ax1, ax2 = fig.subplots(1, 2)
    _rayleigh_gm_mmtm(ax1, out, cases, 0.6, (-3, 8), "(a) Rayleigh, ε = 0.6, x = 80 d, d = 0.3 m")
    for c, folder, colour in [(cc, out, "k") for cc in cases if cc.theory == "rayleigh" and cc.epsilon == 0.6
                              and cc.method == "gm"] + [(cc, out02, "tab:blue") for cc in cases02
                                                        if cc.method == "gm"]:
        t, eta = _eta_at(folder, c)
        ax2.plot(t * math.sqrt(GRAVITY / c.depth), eta / c.depth, color=colour, lw=1.2, label=f"d = {c.depth:g} m")
    ax2.axhline(0.6, color="k", ls=":", lw=1, label="target ε")
    ax2.set(xlim=(-15, 30), xlabel="t √(g/d) from the crest [-]", ylabel="η / d [-]",
            title="(b) Rayleigh GM, ε = 0.6, x = 80 d, two depths")
    ax2.legend()
    for ax in (ax1, ax2):
        ax.grid(alpha=0.3)
    fig.suptitle("Seed Fig. 15, labwave SGN")
    return fig


def fig17(frame: pd.DataFrame) -> Figure:
    """ε = 0.3: A_R = (A_x − A_10d)/A_10d against x/d, GM solid, MMTM dashed."""
    fig = Figure(figsize=(7, 4))
    ax = fig.add_subplot()
    xd = np.array(GAUGES_OVER_D, dtype=float)
    sel = frame[frame.epsilon == 0.3]
    for _, row in sel.iterrows():
        ar = [row[f"stability_pct_WG{i + 1}"] for i in range(len(GAUGES_OVER_D))]
        ax.plot(xd, ar, color=COLOURS[row.theory], ls="-" if row.method == "gm" else "--", marker="o", ms=3,
                label=f"{LETTER[row.theory]} {row.method.upper()}")
    ax.axhline(0.0, color="k", ls=":", lw=1)
    ax.set(xlabel="x / d [-]", ylabel="A_R [%] (reference: the gauge at 10 d)",
           title="Seed Fig. 17b, labwave SGN: loss of amplitude over 10 d … 80 d, ε = 0.3")
    ax.legend(ncol=2, fontsize=8)
    ax.grid(alpha=0.3)
    return fig


def stroke_volumes() -> pd.DataFrame:
    """Volume per unit width of each theory's target wave (= d × Goring's stroke) against the exact wave's mass.

    In a depth-averaged model (SGN) Rayleigh's wave is the exact solitary wave; in the Euler
    equations (the seed's SPH) the exact wave is the reference one. A GM stroke pushes the
    target's volume; what does not fit the model's solitary wave of that amplitude goes into
    a different amplitude and a tail.
    """
    from labwave.theory import get_theory

    exact = pd.read_csv(EXACT, comment="#").set_index("epsilon")
    rows = []
    for eps in EPSILONS:
        row = {"epsilon": eps, "exact (Euler) mass / d²": float(exact.loc[eps, "mass"])}
        for t in THEORIES:
            row[f"{LETTER[t]} volume / d²"] = float(get_theory(t).from_epsilon(1.0, eps).volume)
        rows.append(row)
    return pd.DataFrame(rows).set_index("epsilon")


def _md(frame: pd.DataFrame, fmt: str) -> str:
    """A DataFrame as a markdown table (no extra dependency)."""
    frame = frame.reset_index()
    if "epsilon" in frame.columns:
        frame["epsilon"] = [f"{v:g}" for v in frame["epsilon"]]
    head = "| " + " | ".join(str(c) for c in frame.columns) + " |"
    rule = "|" + "|".join("---" for _ in frame.columns) + "|"
    rows = []
    for _, r in frame.iterrows():
        rows.append("| " + " | ".join(
            (fmt.format(v) if isinstance(v, (float, np.floating)) and math.isfinite(v) else
             ("–" if isinstance(v, (float, np.floating)) else str(v))) for v in r) + " |")
    return "\n".join([head, rule, *rows])


def main(argv=None) -> int:
    parser = _parser(__doc__)
    parser.add_argument("--resolution", type=float, default=8.0, help="SGN cells per depth (default 8)")
    parser.add_argument("--workers", type=int, default=None, help="local workers (default: the cores)")
    parser.add_argument("--scheduler", default=None, help="'local' or tcp://host:port (default: process pool)")
    parser.add_argument("--output", default=str(REPO / "out" / "seed_study"), help="sweep folder")
    parser.add_argument("--tail", type=float, default=7.0,
                        help="record length after the crest at 80 d, in wave half-lengths (default 7: the "
                             "trailing trough of a steep wave falls 9 pulse widths behind by 80 d, and at "
                             "eps = 0.1 the 50 m flume's far wall sends the wave back to 80 d after 8)")
    parser.add_argument("--no-check", action="store_true", help="skip the resolution check")
    parser.add_argument("--force", action="store_true", help="run every case again (time the whole study)")
    args = parser.parse_args(argv)
    out = Path(args.output)
    res = float(args.resolution)
    common = dict(scheduler=args.scheduler, workers=args.workers, tail_lengths=args.tail, force=args.force,
                  progress=True)
    froude = exact_froude()

    start = time.perf_counter()
    cases = grid_cases(theory=THEORIES, method=METHODS, epsilon=EPSILONS, depth=DEPTH, model="sgn", resolution=res)
    main_run = run_sweep(cases, out / "d0.3", **common)
    prof02 = profile_at_depth(out / "iitb_d0.2.toml", 0.2)
    cases02 = grid_cases(theory="rayleigh", method=METHODS, epsilon=0.6, depth=0.2, model="sgn", resolution=res)
    run02 = run_sweep(cases02, out / "d0.2", flume=prof02, **common)
    check = None
    if not args.no_check:
        fine = grid_cases(theory=THEORIES, method=METHODS, epsilon=CHECK_EPSILON, depth=DEPTH, model="sgn",
                          resolution=2 * res)
        check = run_sweep(fine, out / "check", **common)
    wall = time.perf_counter() - start
    runs = [r for r in (main_run, run02, check) if r is not None]
    case_wall = sum(float(np.nansum(r.summary["wall_s"].values)) for r in runs)
    n_ran = sum(len(r.ran) for r in runs)
    n_reused = sum(len(r.skipped) for r in runs)
    for r in (main_run, run02, check):
        if r is not None and r.failed:
            print("failed cases:", r.failed, file=sys.stderr)

    frame = delta_pct(summary_frame(main_run.summary).reset_index(), froude)
    # trailing-wave kind (peak/trough) at 80 d, from the case files (a string: not in the numeric summary)
    kinds = []
    for c in cases:
        try:
            kinds.append(str(open_netcdf(out / "d0.3" / f"{c.name}.nc")["trailing_kind"].sel(gauge="WG4").values))
        except (IngestError, KeyError):
            kinds.append("")
    frame["trailing_kind_WG4"] = pd.Series(kinds, index=[c.name for c in cases]).reindex(frame["case"]).values
    seed = pd.read_csv(SEED_TABLES, comment="#")
    table1, table2 = seed_side_by_side(frame, seed)
    write_csv(table1.round(4), DOCS / "seed_study_table1.csv", index=True)
    write_csv(table2.round(3), DOCS / "seed_study_table2.csv", index=True)
    keep = [c for c in frame.columns if not c.startswith("case_hash") and c != "error"]
    write_csv(frame[keep], DOCS / "seed_study_summary.csv", float_format="%.6g")

    figs = {
        "seed_study_fig12.png": fig12(out / "d0.3", cases),
        "seed_study_fig14.png": fig14(out / "d0.3", cases),
        "seed_study_fig15.png": fig15(out / "d0.3", out / "d0.2", cases, cases02),
        "seed_study_fig17.png": fig17(frame),
    }
    for name, fig in figs.items():
        save_png(fig, DOCS / name)

    # the seed's conclusion: Rayleigh + GM gives the smallest trailing waves
    lines = []
    for eps in EPSILONS:
        t = table1.loc[eps]
        lab = t["labwave_sgn"].fillna(0.0)  # NaN: no trailing wave above 0.2 % of A within the record
        best_lab = lab.idxmin()
        best_sph = t["seed_sph"].idxmin()
        r_gm = t.loc["R GM", "labwave_sgn"]
        r_text = f"{r_gm:.4f}" if math.isfinite(r_gm) else f"none found (< {NONE_FOUND:g})"
        best_text = (f"{lab[best_lab]:.4f}" if math.isfinite(t.loc[best_lab, "labwave_sgn"])
                     else f"none found (< {NONE_FOUND:g})")
        ties = [c for c in lab.index if lab[c] == lab[best_lab]]
        lines.append(f"| {eps:g} | {best_sph} ({t.loc[best_sph, 'seed_sph']:.4f}) | "
                     f"{', '.join(ties)} ({best_text}) | {r_text} | "
                     f"{int((lab < lab['R GM']).sum())} of 7 |")
    smallest = "\n".join(["| ε | seed SPH: smallest a′/A | labwave SGN: smallest a′/A | labwave R GM | "
                          "cases below R GM (labwave) |", "|---|---|---|---|---|", *lines])
    check_md = ""
    if check is not None:
        a = summary_frame(main_run.summary).reset_index()
        b = summary_frame(check.summary).reset_index()
        a = a[a.epsilon == CHECK_EPSILON].set_index(["theory", "method"])
        b = b.set_index(["theory", "method"])
        comp = pd.DataFrame({
            f"a'/A at {res:g} cells/d": a["trailing_ratio_farthest"],
            f"a'/A at {2 * res:g} cells/d": b["trailing_ratio_farthest"],
            f"A(80d)/d at {res:g}": a["amplitude_m_WG4"] / DEPTH,
            f"A(80d)/d at {2 * res:g}": b["amplitude_m_WG4"] / DEPTH,
            f"c(10d-80d) at {res:g} [m/s]": a["celerity_10d_80d_m_s"],
            f"c(10d-80d) at {2 * res:g} [m/s]": b["celerity_10d_80d_m_s"],
        })
        write_csv(comp, DOCS / "seed_study_resolution_check.csv", index=True, float_format="%.6g")
        check_md = (f"\n## Resolution check (ε = {CHECK_EPSILON:g}, twice the resolution)\n\n" + _md(comp, "{:.5f}") +
                    f"\n\nLargest change of a′/A: "
                    f"{np.nanmax(np.abs(comp.iloc[:, 1] - comp.iloc[:, 0])):.2e}; of A(80 d)/d: "
                    f"{np.nanmax(np.abs(comp.iloc[:, 3] - comp.iloc[:, 2])):.2e}; of the celerity: "
                    f"{np.nanmax(np.abs(comp.iloc[:, 5] - comp.iloc[:, 4])):.2e} m/s.\n")
    cells = summary_frame(main_run.summary)
    md = f"""# The seed's study from labwave's twin — generated results

Written by `benchmarks/studies/seed_study.py` (labwave {__version__}); the discussion is in
[seed_study.md](seed_study.md). Twin: SGN (1-D Serre–Green–Naghdi), {res:g} cells per depth,
on the IITB profile (gauges at 10, 30, 50, 80 d, d = {DEPTH} m); drive: labwave's own GM/MMTM
programmes. Seed: experiment and 2-D SPH (ny = 64), from [seed_tables.csv](seed_tables.csv).
δ %: 10 d → 80 d crest celerity against the exact solitary wave's
(`tests/data/reference/exact_solitary_wave.csv`, spline in ε) at the target ε, as the seed does; the
last columns give it at the ε the twin's wave actually has (mean of 10 d and 80 d).

Wall time of this run of the study: {wall:.0f} s on {platform.machine()} ({platform.python_implementation()}
{platform.python_version()}), {n_ran} cases run and {n_reused} reused from an earlier run (their files were up to
date), on {main_run.engine if main_run.ran else 'the files of an earlier run'}. The cases' own wall
times, summed over all {n_ran + n_reused} cases (24 + Fig. 15b's 2 + the resolution check's 8, as stored in
their files): {case_wall:.0f} s. Timings on a shared machine are noisy.
Failed cases: {', '.join(main_run.failed + run02.failed + (check.failed if check else [])) or 'none'}.

## Table 1 — a′/A at x = 80 d

{_md(table1, '{:.4f}')}

## Table 2 — δ % from the exact celerity

{_md(table2, '{:.3f}')}

## Volume pushed by a GM stroke (volume of the target wave, per unit width) against the exact wave's

Rayleigh's wave is the SGN model's exact solitary wave, so in SGN a Rayleigh GM stroke pushes exactly
the volume of the wave it asks for; in the Euler equations (the seed's SPH) the exact wave's mass is
the reference, and Rayleigh's stroke pushes more water than an exact wave of the target ε holds.

{_md(stroke_volumes(), '{:.4f}')}

## Smallest trailing waves (seed §6.2: "the Rayleigh solution gives the smallest trailing waves, GM outperforming MMTM")

{smallest}
{check_md}
## Figures

![Fig. 12](seed_study_fig12.png)
![Fig. 14](seed_study_fig14.png)
![Fig. 15](seed_study_fig15.png)
![Fig. 17](seed_study_fig17.png)
"""
    write_text(DOCS / "seed_study_results.md", md)
    pd.set_option("display.width", 200)
    print(table1.round(4).to_string())
    print(table2.round(3).to_string())
    print(smallest)
    if check_md:
        print(check_md)
    print(f"cells at 80 d resolution {res:g}: model {set(cells['model'])}; wall {wall:.1f} s "
          f"({main_run.engine})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
