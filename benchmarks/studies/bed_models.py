"""The twin's models on a sloping bed: every model whose registry entry holds "bed", on one scene.

    nice python -m benchmarks.studies.bed_models                 # all models, ≈ 10 min on 2 shared cores
    nice python -m benchmarks.studies.bed_models --models sph --ny 32 --no-flat --still-ny   # add a run

The scene (:func:`slope_scene`): the bundled flume cut to 7.5 m, still water d = 0.3 m at the
paddle, flat to 1.5 m (5 d), then 1:20 up to a shelf 0.1125 m high at 3.75 m (water 0.1875 m
= 0.625 d over it) to the wall at 7.5 m; a Rayleigh wave by GM at ε = 0.1; gauges G1 at 1.0 m
(before the slope), G2 at 2.6 m (on it), G3 at 4.5 m and G4 at 5.5 m (on the shelf). The same
scene over a flat bed shows the bed's effect.

Each model in :data:`labwave.twin.models.MODELS` that holds "bed" runs it (a model that holds a
bed later joins without an edit here): a grid model at its sized resolution (the scene's 1 %
tolerance) and at four times it (its grid difference), a particle model at each ``--ny``; each also on
the flat bed (its first resolution). Per gauge: the incident crest — the largest η before the
time halfway between the incident crest and the wave reflected by the far wall, by long-wave
travel times over the bed — and its arrival (a parabola through the largest sample).

Written: docs/validation/bed_models.csv (one row per model, resolution, bed and gauge; a run
replaces only the rows of the models, resolutions and beds it ran), bed_models_still.csv (SPH's still water over
the slope and the flat bed), bed_models.md and bed_models.png, both made from the CSVs.

Bounds of the verdicts: between two resolutions of one model, nothing (they are its grid
difference); a grid model against SGN's finer run: SGN's grid difference plus the model's
measured model error against the potential model at ε = 0.1 (``model_error``); SPH against
SGN's finer run: the error SPH's sizing law predicts at that ny (labwave.twin.sizing.predicted_error:
measured at 80 d on a flat bed, against the potential model) plus SGN's measured model error.
Green's law, (h_toe/h_shelf)^(1/4), is the independent reference for the shelf's gain. Where the
potential model ran (it holds a bed), SGN's finer run against the potential's finer run per gauge, with
SGN's measured model error (flat bed, against the potential model) at each gauge's own ε = A_max/h as
the bound: the model difference over the bed.

    nice python -m benchmarks.studies.bed_models --models potential --still-ny   # the potential's rows only
    nice python -m benchmarks.studies.bed_models --models --still-ny             # the report from the CSVs
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from benchmarks._common import VALIDATION as OUT, machine, parser, save_png, today, write_csv, write_text
from labwave.constants import GRAVITY
from labwave.flume import load_flume
from labwave.twin.models import MODELS
from labwave.twin.scene import make_scene
from labwave.twin.sizing import model_error, predicted_error, sized_resolution

DEPTH = 0.3
EPSILON = 0.1
LENGTH = 7.5
BED = ((0.0, 0.0), (1.5, 0.0), (3.75, 0.1125))
GAUGES = (("G1", 1.0), ("G2", 2.6), ("G3", 4.5), ("G4", 5.5))
SHELF_GAUGES = ("G3", "G4")
GREEN_GAIN = (DEPTH / (DEPTH - BED[-1][1])) ** 0.25
"""Green's law on the shelf: A_shelf / A_toe = (h_toe / h_shelf)^(1/4) [-]."""


def slope_scene(flat: bool = False):
    """The study's scene (module docstring); ``flat``: the same without the bed."""
    flume = dataclasses.replace(load_flume("iitb_hr_wallingford"), length=LENGTH, bed=() if flat else BED)
    return make_scene(flume, "rayleigh", "gm", DEPTH, EPSILON, gauges=GAUGES)


def travel_time(scene, x0, x1, n=2001) -> float:
    """Long-wave travel time from x0 to x1 over the scene's bed [s]: ∫ dx / √(g h(x))."""
    x = np.linspace(min(x0, x1), max(x0, x1), n)
    inv_c = 1.0 / np.sqrt(GRAVITY * (scene.depth - scene.flume.bed_height(x)))
    return float(np.sum(0.5 * (inv_c[1:] + inv_c[:-1]) * np.diff(x)))


def incident_cut(scene, wall: float) -> np.ndarray:
    """Per gauge, the time halfway between the incident crest and the wall's reflection [s]."""
    t0 = float(scene.trajectory.crest_time)
    return np.array([t0 + travel_time(scene, 0.0, x) + travel_time(scene, x, wall) for x in scene.gauge_x])


def crests(ds, cut) -> tuple[np.ndarray, np.ndarray]:
    """Incident crest η_max [m] and its time [s] (a parabola through the largest sample) per gauge."""
    t = ds["time"].values
    eta = ds["eta"].values
    amp, arrival = np.full(len(cut), np.nan), np.full(len(cut), np.nan)
    for g, t_cut in enumerate(cut):
        inside = np.flatnonzero((t <= t_cut) & np.isfinite(eta[g]))
        if inside.size < 3:
            continue
        k = inside[np.argmax(eta[g, inside])]
        k = min(max(k, inside[0] + 1), inside[-1] - 1)
        a, b, c = eta[g, k - 1], eta[g, k], eta[g, k + 1]
        den = a - 2.0 * b + c
        shift = 0.5 * (a - c) / den if den != 0.0 else 0.0
        amp[g] = b - 0.25 * (a - c) * shift
        arrival[g] = t[k] + shift * (t[1] - t[0])
    return amp, arrival


def resolutions(spec, scene, ny) -> list:
    """The resolutions a model runs at: a particle model each ``ny``; a grid model its sized one and twice it."""
    if spec.integer_resolution:
        return [float(n) for n in ny]
    res, _, _ = sized_resolution(spec.name, scene.tolerance, scene)
    return [float(res), 4.0 * float(res)]


def run_model(spec, scene, resolution) -> tuple:
    """(dataset, wall seconds, far wall [m]) of one run, SPH stopped once the last gauge's window has closed."""
    wall = float(spec.size(scene, resolution).domain_length)
    cut = incident_cut(scene, wall)
    options = {}
    if spec.options is None:           # SPH: run only as long as the windows need, on the CPU
        options = dict(until=float(np.max(cut)) + 0.5, device="cpu")
    t0 = time.perf_counter()
    ds = spec.run(scene, resolution, progress=False, **options)
    return ds, time.perf_counter() - t0, wall, cut


def model_rows(names, ny, flat=True) -> list:
    rows = []
    for name in names:
        spec = MODELS[name]
        for bed in ("slope", "flat") if flat else ("slope",):
            scene = slope_scene(flat=bed == "flat")
            todo = resolutions(spec, scene, ny)
            if bed == "flat":
                todo = todo[:1]
            for res in todo:
                ds, wall_s, wall, cut = run_model(spec, scene, res)
                amp, arrival = crests(ds, cut)
                for (gname, x), a, t, tc in zip(GAUGES, amp, arrival, cut):
                    rows.append(dict(model=name, resolution=res, bed=bed, gauge=gname, x_m=x,
                                     amplitude_over_A=a / (EPSILON * DEPTH), arrival_s=t, window_end_s=tc,
                                     far_wall_m=wall, wall_s=round(wall_s, 2)))
                print(f"{name} {spec.resolution_unit} {res:g} {bed}: {wall_s:.1f} s; A/A_target "
                      + ", ".join(f"{g[0]} {a / (EPSILON * DEPTH):.4f} at {t:.3f} s"
                                  for g, a, t in zip(GAUGES, amp, arrival)), flush=True)
    return rows


def still_water(ny: int, flat: bool, seconds: float = 4.0, settle: float = 1.0) -> dict:
    """SPH's still water over the slope (or the flat bed) of the study's tank at ny, no piston motion
    (:func:`labwave.twin.verification.still_water.sph_still_water`): the largest fluid speed after
    ``settle`` over √(g d), the gauges' largest |η| then over λ, and the particles kept and the fluid
    volume Σ m/ρ's change."""
    from labwave.twin.sph import SPHOptions
    from labwave.twin.sph.geometry import flume_layout, wall_layers
    from labwave.twin.verification.still_water import sph_still_water

    options = SPHOptions()
    c_s = options.cs_floor * math.sqrt(GRAVITY * DEPTH)
    # the piston's face at x = 0, where a Simulation without a trajectory keeps it
    lay = flume_layout(0.0, LENGTH, DEPTH, ny, stroke=0.24, c_s=c_s, layers=wall_layers(options.h_factor),
                       bed=None if flat else BED)
    result = sph_still_water(lay, options, c_s, [x for _, x in GAUGES], DEPTH, seconds, settle)
    return dict(ny=ny, bed="flat" if flat else "slope", seconds=seconds, settle_s=settle, **result)


# ---- the report ------------------------------------------------------------------------------
def _merge(path, rows, keys) -> pd.DataFrame:
    """The CSV at ``path`` with the rows whose ``keys`` the new ``rows`` have replaced by them."""
    new = pd.DataFrame(rows)
    if path.exists() and not new.empty:
        old = pd.read_csv(path)
        redone = old.set_index(keys).index.isin(new.set_index(keys).index)
        new = pd.concat([old[~redone], new], ignore_index=True)
    elif path.exists():
        new = pd.read_csv(path)
    return new


def _bound(name, res, scene) -> tuple[float, str]:
    """The bound a run of ``name`` at ``res`` should meet against SGN's finer run [-], and what it is."""
    sgn_model = model_error("sgn", scene) or 0.0
    if name == "sph":
        law = predicted_error("sph", res, scene) or float("nan")
        return law + sgn_model, (f"SPH law at ny {res:g}: {law:.1%} + SGN model error {sgn_model:.1%}")
    own = model_error(name, scene) or 0.0
    return own + sgn_model, f"model errors {own:.1%} + {sgn_model:.1%}"


def report(frame: pd.DataFrame, still: pd.DataFrame) -> str:
    scene = slope_scene()
    slope = frame[frame.bed == "slope"]
    sgn = slope[slope.model == "sgn"]
    sgn_res = sorted(sgn.resolution.unique())
    sgn_fine = sgn[sgn.resolution == sgn_res[-1]].set_index("gauge")
    sgn_coarse = sgn[sgn.resolution == sgn_res[0]].set_index("gauge")
    sgn_grid = (sgn_coarse.amplitude_over_A / sgn_fine.amplitude_over_A - 1.0).abs()
    names = [g for g, _ in GAUGES]
    lines = ["# The models on a sloping bed", "",
             "Measured by `nice python -m benchmarks.studies.bed_models` "
             f"({today()}, {machine()}); the CSVs beside this file hold every number.", "",
             f"Scene: d = {DEPTH} m at the paddle, flat to 1.5 m, 1:20 up to a shelf 0.1125 m high at 3.75 m "
             f"(water 0.1875 m = 0.625 d), wall at {LENGTH} m; Rayleigh by GM, ε = {EPSILON}; gauges "
             + ", ".join(f"{g} {x:g} m" for g, x in GAUGES) + " (G1 before the slope, G2 on it, G3 and G4 on "
             "the shelf). Each gauge's incident crest: the largest η before halfway to the wall's "
             "reflection (long-wave travel times); A = the target amplitude, 30 mm.", "",
             "## Crest amplitude A_max/A and arrival per gauge", "",
             "| model | resolution | bed | wall s | " + " | ".join(f"{g} A_max/A | {g} t [s]" for g in names) + " |",
             "|---|---|---|---|" + "---|---|" * len(names)]
    for (model, res, bed), grp in frame.groupby(["model", "resolution", "bed"], sort=False):
        g = grp.set_index("gauge")
        lines.append(f"| {model} | {res:g} | {bed} | {g.wall_s.iloc[0]:.1f} | "
                     + " | ".join(f"{g.amplitude_over_A[n]:.4f} | {g.arrival_s[n]:.3f}" for n in names) + " |")
    lines += ["", f"SGN's grid difference ({sgn_res[0]:g} against {sgn_res[-1]:g} cells per depth): "
              + ", ".join(f"{n} {sgn_grid[n]:.2e}" for n in names) + ".", "",
              f"## Each run against SGN at {sgn_res[-1]:g} cells per depth, on the slope", "",
              "ΔA: the crest's relative difference; Δt: the arrival's difference; Δc: the relative "
              "difference of the mean celerity from G1 to G4 (positive: faster).", "",
              "| model | resolution | " + " | ".join(f"{n} ΔA | {n} Δt [s]" for n in names)
              + " | Δc G1→G4 | bound on ΔA | verdict |", "|---|---|" + "---|---|" * len(names) + "---|---|---|"]
    for (model, res), grp in slope.groupby(["model", "resolution"], sort=False):
        if model == "sgn" and res == sgn_res[-1]:
            continue
        g = grp.set_index("gauge")
        da = g.amplitude_over_A[names] / sgn_fine.amplitude_over_A[names] - 1.0
        dt = g.arrival_s[names] - sgn_fine.arrival_s[names]
        first, last = names[0], names[-1]
        dc = ((sgn_fine.arrival_s[last] - sgn_fine.arrival_s[first])
              / (g.arrival_s[last] - g.arrival_s[first]) - 1.0)
        worst = float(np.max(np.abs(da)))
        if model == "sgn":
            bound, verdict = float(sgn_grid.max()), "SGN's grid difference (the bound it adds to the others)"
        else:
            bound, what = _bound(model, res, scene)
            verdict = (f"agree within {what} ({worst:.1%} ≤ {bound:.1%})" if worst <= bound
                       else f"differ by more than {what} ({worst:.1%} > {bound:.1%})")
        lines.append(f"| {model} | {res:g} | " + " | ".join(f"{da[n]:+.2%} | {dt[n]:+.3f}" for n in names)
                     + f" | {dc:+.2%} | {bound:.1%} | {verdict} |")
    law = MODELS["sgn"].error_laws().get("model_error", {})
    if law:
        h_shelf = DEPTH - BED[-1][1]
        eps_shelf = float(sgn_fine.amplitude_over_A[names[-1]]) * EPSILON * DEPTH / h_shelf
        shelf_error = float(np.interp(eps_shelf, law["epsilon"], law["amplitude"]))
        lines += ["", f"On the shelf the wave's own ε is A_max/h = {eps_shelf:.3f} (SGN's crest at {names[-1]} over "
                  f"{h_shelf:g} m of water): SGN's measured model error at that ε (flat bed, interpolated in "
                  f"ε between {', '.join(f'{e:g}' for e in law['epsilon'])}) is {shelf_error:.1%}, against the "
                  f"{model_error('sgn', scene):.1%} at the scene's ε = {EPSILON} that the bounds above use."]
        pot = slope[slope.model == "potential"]
        if not pot.empty:
            pot_res = sorted(pot.resolution.unique())
            pot_fine = pot[pot.resolution == pot_res[-1]].set_index("gauge")
            pot_coarse = pot[pot.resolution == pot_res[0]].set_index("gauge")
            pot_grid = (pot_coarse.amplitude_over_A / pot_fine.amplitude_over_A - 1.0).abs()
            sgn_vs = sgn_fine.amplitude_over_A[names] / pot_fine.amplitude_over_A[names] - 1.0
            eps_local = [float(pot_fine.amplitude_over_A[n]) * EPSILON * DEPTH
                         / (DEPTH - float(scene.flume.bed_height(x))) for n, x in GAUGES]
            law_local = [float(np.interp(e, law["epsilon"], law["amplitude"])) for e in eps_local]
            lines += ["", "## SGN against the potential model over the bed", "",
                      f"The potential model (inviscid, irrotational, nothing approximated but the discretisation) "
                      f"is the reference SGN's model error is measured against on a flat bed; here over the bed. "
                      f"SGN at {sgn_res[-1]:g} cells per depth against the potential model at {pot_res[-1]:g} points "
                      f"per depth; the potential's own grid difference ({pot_res[0]:g} against {pot_res[-1]:g}): "
                      + ", ".join(f"{n} {pot_grid[n]:.1e}" for n in names) + ". SGN's measured model error "
                      "(flat bed, against the potential model) at each gauge's own ε = A_max/h (h the still depth "
                      "there) is the bound.", "",
                      "| gauge | h [m] | ε = A_max/h | SGN − potential ΔA | SGN's model error at that ε | Δt [s] |",
                      "|---|---|---|---|---|---|"]
            for (n, x), e, bound in zip(GAUGES, eps_local, law_local):
                lines.append(f"| {n} | {DEPTH - float(scene.flume.bed_height(x)):.4f} | {e:.3f} | {sgn_vs[n]:+.2%} | "
                             f"{bound:.1%} | {sgn_fine.arrival_s[n] - pot_fine.arrival_s[n]:+.3f} |")
            worst = float(np.max(np.abs(sgn_vs)))
            lines += ["", f"SGN and the potential model differ by at most {worst:.2%} over the bed, within SGN's "
                      f"measured model error at the scene's ε ({model_error('sgn', scene):.1%}) "
                      + ("and at every gauge's own ε." if all(abs(sgn_vs[n]) <= b for n, b in zip(names, law_local))
                         else "but not within it at every gauge's own ε.")]
    flat = frame[frame.bed == "flat"]
    sgn_flat = flat[flat.model == "sgn"]
    if not sgn_flat.empty:
        ref = sgn_flat[sgn_flat.resolution == sgn_flat.resolution.max()].set_index("gauge")
        span = ref.arrival_s[names[-1]] - ref.arrival_s[names[0]]
        notes = []
        for (model, res), grp in flat[flat.model != "sgn"].groupby(["model", "resolution"], sort=False):
            g = grp.set_index("gauge")
            notes.append(f"{model} {res:g}: ΔA at {names[-1]} "
                         f"{g.amplitude_over_A[names[-1]] / ref.amplitude_over_A[names[-1]] - 1:+.2%}, Δc G1→G4 "
                         f"{span / (g.arrival_s[names[-1]] - g.arrival_s[names[0]]) - 1:+.2%}")
        if notes:
            lines += ["", "The same on the flat bed, against SGN's flat run: " + "; ".join(notes) + "."]
    lines += ["", "## The shelf's gain against Green's law and the bed's effect", "",
              f"Green's law: A_shelf/A_toe = (0.3/0.1875)^(1/4) = {GREEN_GAIN:.4f} (linear, long waves on a "
              "slope long against the wave: here the slope is 2.25 m, shorter than the wave, and ε = 0.1 "
              "is not small, so it is a reference for the sign and size of the gain, not a bound).", "",
              "Two measures of the gain: the shelf's crest over the same run's G1 (it carries the model's "
              "own growth or damping from G1 on), and over the same model's flat-bed run at the same x "
              "(it cancels them: the bed's effect alone).", "",
              "| model | resolution | " + " | ".join(f"{n}/G1" for n in SHELF_GAUGES)
              + " | against Green | " + " | ".join(f"{n} slope/flat" for n in SHELF_GAUGES)
              + " | against Green | " + " | ".join(f"{n} slope − flat [A]" for n in SHELF_GAUGES) + " |",
              "|---|---|" + "---|" * len(SHELF_GAUGES) + "---|" + "---|" * len(SHELF_GAUGES) + "---|"
              + "---|" * len(SHELF_GAUGES)]
    for (model, res), grp in slope.groupby(["model", "resolution"], sort=False):
        g = grp.set_index("gauge")
        gain = [g.amplitude_over_A[n] / g.amplitude_over_A["G1"] for n in SHELF_GAUGES]
        f = flat[flat.model == model]
        fr = f[f.resolution == res].set_index("gauge") if res in f.resolution.values else None
        if fr is not None:
            ratio = [g.amplitude_over_A[n] / fr.amplitude_over_A[n] for n in SHELF_GAUGES]
            cells = ([f"{v:.4f}" for v in ratio] + [", ".join(f"{v / GREEN_GAIN - 1:+.1%}" for v in ratio)]
                     + [f"{g.amplitude_over_A[n] - fr.amplitude_over_A[n]:+.4f}" for n in SHELF_GAUGES])
        else:
            cells = ["–"] * (2 * len(SHELF_GAUGES) + 1)
        lines.append(f"| {model} | {res:g} | " + " | ".join(f"{v:.4f}" for v in gain) + " | "
                     + ", ".join(f"{v / GREEN_GAIN - 1:+.1%}" for v in gain) + " | " + " | ".join(cells) + " |")
    if not still.empty:
        lines += ["", "## SPH's still water over the slope and the flat bed", "",
                  "The tank of the scene, no piston motion; after the first second of settling: the largest "
                  "fluid speed over √(g d), the gauges' largest |η| over λ, the fluid particles kept above "
                  "the bed and inside the box, and the fluid volume Σ m/ρ's change.", "",
                  "| ny | bed | s | particles | kept | max |v|/√(gd) | max |η|/λ | volume change | wall s |",
                  "|---|---|---|---|---|---|---|---|---|"]
        for r in still.itertuples():
            lines.append(f"| {r.ny} | {r.bed} | {r.seconds:g} | {r.particles} | {r.kept} | "
                         f"{r.vmax_over_sqrt_gd:.4f} | {r.eta_max_over_dp:.3f} | {r.volume_change:+.1e} | "
                         f"{r.wall_s:.0f} |")
    return "\n".join(lines) + "\n"


def plot(frame: pd.DataFrame):
    fig = Figure(figsize=(8, 4.5))
    ax = fig.subplots()
    for (model, res, bed), grp in frame.groupby(["model", "resolution", "bed"], sort=False):
        ax.plot(grp.x_m, grp.amplitude_over_A, marker="o" if bed == "slope" else "x",
                ls="-" if bed == "slope" else ":", label=f"{model} {res:g} ({bed})")
    x = np.linspace(0.0, LENGTH, 200)
    ax2 = ax.twinx()
    ax2.fill_between(x, 0.0, np.interp(x, *zip(*BED)), color="0.85")
    ax2.set_ylim(0.0, 0.6)
    ax2.set_ylabel("bed [m]")
    ax.set_zorder(ax2.get_zorder() + 1)
    ax.patch.set_visible(False)
    ax.axhline(GREEN_GAIN * float(frame[(frame.bed == "slope") & (frame.gauge == "G1")].amplitude_over_A.mean()),
               color="k", lw=0.8, ls="--", label="Green's law on the shelf (× the mean G1 on the slope)")
    ax.set_xlabel("x [m from mid-stroke]")
    ax.set_ylabel("incident crest A_max / A")
    ax.legend(fontsize=7, ncol=2)
    return fig


def main(argv=None):
    ap = parser(__doc__)
    bed_models = [name for name, spec in MODELS.items() if "bed" in spec.holds]
    ap.add_argument("--models", nargs="*", default=bed_models, choices=bed_models,
                    help=f"models to run (default: those holding a bed, {', '.join(bed_models)})")
    ap.add_argument("--ny", nargs="*", type=int, default=[8, 16, 24], help="SPH's particles over the depth")
    ap.add_argument("--still-ny", nargs="*", type=int, default=[8, 16],
                    help="SPH's still-water check at these ny (none: skip it)")
    ap.add_argument("--no-flat", action="store_true", help="skip the flat-bed runs (kept from the CSV)")
    args = ap.parse_args(argv)
    csv, still_csv = OUT / "bed_models.csv", OUT / "bed_models_still.csv"
    frame = _merge(csv, model_rows(args.models, args.ny, flat=not args.no_flat), ["model", "resolution", "bed"])
    still_rows = []
    for ny in args.still_ny:
        for flat in (False, True):
            r = still_water(ny, flat)
            print(f"still water ny {ny} {r['bed']}: max |v| {r['vmax_over_sqrt_gd']:.4f} sqrt(gd), max |eta| "
                  f"{r['eta_max_over_dp']:.3f} dp, kept {r['kept']}/{r['particles']}, volume {r['volume_change']:+.1e}",
                  flush=True)
            still_rows.append(r)
    still = _merge(still_csv, still_rows, ["ny", "bed"]) if (still_rows or still_csv.exists()) else pd.DataFrame()
    if still_rows:
        write_csv(still, still_csv)
    order = {name: k for k, name in enumerate(MODELS)}
    frame = (frame.assign(_m=frame.model.map(order), _f=frame.bed.eq("flat"))
             .sort_values(["_m", "_f", "resolution"], kind="stable").drop(columns=["_m", "_f"]))
    write_csv(frame, csv)
    text = report(frame, still)
    write_text(OUT / "bed_models.md", text)
    save_png(plot(frame), OUT / "bed_models.png")
    print(text)


if __name__ == "__main__":
    main()
