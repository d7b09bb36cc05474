"""The twin's convergence laws, fitted from the runs the refinement studies keep: the one writer of labwave/twin/data/convergence.json.

Each law is the relative error of the amplitude at the last gauge against the
converged answer, ε_A = C (βΔx)^p, with Δx = d / resolution and β the decay of the
target wave (labwave.twin sizes its runs with it). Both come from the seed's scene
(Rayleigh by GM, d = 0.3 m, ε = 0.3, last gauge at 80 d):

* sgn — docs/validation/sgn_scene_refinement.csv (benchmarks/studies/sgn_refinement.py):
  2 … 24 cells per depth against the 24-cells run, fitted over 2 … 12 cells per depth;
  also the order of the celerity error over the same runs;
* potential — docs/validation/potential_refinement.csv
  (benchmarks/studies/potential_refinement.py): 2 … 8 grid intervals per depth against
  the finest run, fitted over all but the finest;
* potential per ε — the seed's runs above and docs/validation/potential_refinement_scenes.csv
  (benchmarks/studies/potential_refinement_scenes.py: ε = 0.1 and 0.6 at d = 0.3 m, ε = 0.3 at
  d = 0.25 m): at each ε the slope p of all but each scene's finest run and the smallest C that
  puts all of them under C (βΔx)^p, times the largest excess of a run over the log-log line through
  its neighbours, each run against its scene's converged answer (the sizing interpolates them in ε);
* potential's levels — docs/validation/potential_levels.csv
  (benchmarks/studies/potential_levels.py): per level count, the largest change of a gauge's
  amplitude against 12 levels on the same grid (ε = 0.1, 0.3, 0.6; the grids sized for 1 % and 1e-3),
  over all the runs and, per ε, over that ε's grids (``by_epsilon``, which the sizing reads);
* potential's levels' cost — the same runs: per level count, the median over the grids of the wall
  time per node and step over that of the fewest levels (``relative_cost``, the sizing's cost model);
* potential's time step — docs/validation/potential_time_step.csv
  (benchmarks/studies/potential_time_step.py): per ε, the change of the amplitude at the last gauge
  against CFL 0.5 on the same grid, fitted as C (βΔx)^r (CFL^q − 0.5^q) (q, r by least squares in
  logs over the runs that did not diverge, C the smallest that puts all of them under the law), and
  the longest CFL the sizing takes, :data:`STABILITY_MARGIN` of the shortest that diverged;
* sgn's model error — docs/validation/potential_seed_tables.csv
  (benchmarks/studies/potential_seed_tables.py, which carries SGN's runs of
  sgn_seed_tables.csv beside the potential model's): at each ε, the largest over the
  eight theory/method drives of |A_80(SGN)/A_80(potential) − 1| (and, for reading, of
  the celerity's and a′/A's differences), the error against the inviscid truth that
  the chooser compares with the tolerance;
* sph — the SPH rows of docs/validation/speed_accuracy.csv
  (benchmarks/studies/speed_accuracy.py --sph-ny 6,8,10,12,16), against the finest
  potential-flow run of the same file (the converged inviscid answer, the limit SPH
  tends to as its particle spacing and artificial viscosity go to zero): one law that
  both sizes SPH and is its model error, so SPH has no separate convergence against its
  own finest run (which is 8 % off the inviscid answer at ny = 16). Fitted only when at
  least three SPH resolutions converge monotonically against a potential-flow reference,
  otherwise the stored SPH law is kept as it is. Its ``model_error`` lists, per SPH
  resolution, the amplitude, celerity and a′/A against the same reference (one drive,
  R GM, at ε = 0.3: all the file holds); the fit against the finest SGN run
  (``amplitude_error_sgn``) is printed for reading and not stored.

Without --write: prints the fitted laws beside the stored ones (relative difference
of C, p and the points) and writes nothing. With --write: writes
labwave/twin/data/convergence.json (atomically). Date and machine are those of the
runs (the CSV's date and machine columns; a CSV without them keeps the stored
law's). Takes a few seconds.

    python -m benchmarks.studies.convergence_laws            # compare with the stored laws
    python -m benchmarks.studies.convergence_laws --write    # store the fitted laws
"""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd

from benchmarks._common import CONVERGENCE, VALIDATION, fit_law, parser, scene_label, seed_scene, shown, \
    write_text

SGN_RUNS = VALIDATION / "sgn_scene_refinement.csv"
POTENTIAL_RUNS = VALIDATION / "potential_refinement.csv"
POTENTIAL_SCENE_RUNS = VALIDATION / "potential_refinement_scenes.csv"
MODEL_ERROR_RUNS = VALIDATION / "potential_seed_tables.csv"
LEVEL_RUNS = VALIDATION / "potential_levels.csv"
TIME_STEP_RUNS = VALIDATION / "potential_time_step.csv"
STABILITY_MARGIN = 0.8
"""The longest CFL the potential sizing takes, as a share of the shortest CFL seen to diverge [-]."""
SPH_RUNS = VALIDATION / "speed_accuracy.csv"
SGN_FIT_FINEST = 12
"""Finest SGN resolution [cells per depth] inside the fit; finer runs are stored as points only."""


def _provenance(frame: pd.DataFrame, stored: dict | None) -> dict:
    """Date and machine of the runs: the CSV's columns, else the stored law's."""
    if "date" in frame.columns and "machine" in frame.columns:
        return {"date": str(frame["date"].iloc[-1]), "machine": str(frame["machine"].iloc[-1])}
    stored = stored or {}
    return {"date": stored.get("date", ""), "machine": stored.get("machine", "")}


def sgn_law(frame: pd.DataFrame, beta_d: float) -> dict:
    """The SGN law (C, p, points, celerity order) from the refinement runs of the seed's scene.

    Parameters
    ----------
    frame : pandas.DataFrame
        One row per run: ``cells_per_depth``, ``amplitude_error`` and
        ``celerity_error`` against the finest run (its own row, error 0).
    beta_d : float
        Decay of the target wave times the depth, β d [-].
    """
    df = frame.sort_values("cells_per_depth")
    n = df.cells_per_depth.to_numpy(float)
    bdx = beta_d / n
    fit = n <= SGN_FIT_FINEST
    c, p = fit_law(bdx[fit], df.amplitude_error.to_numpy()[fit])
    _, pc = fit_law(n[fit], df.celerity_error.to_numpy()[fit])
    return {
        "metric": "relative error of the amplitude at the last gauge against the finest run",
        "variable": "beta_dx (decay β of the target wave times the grid spacing Δx)",
        "C": round(c, 6), "p": round(p, 4), "beta_d": beta_d,
        "beta_dx_max": float(bdx.max()), "beta_dx_min_fitted": float(bdx[fit].min()),
        "points": [[float(b), float(e)] for b, e in zip(bdx[:-1], df.amplitude_error.to_numpy()[:-1])],
        "celerity_order": round(-pc, 4),
    }


def potential_law(frame: pd.DataFrame) -> dict:
    """The potential model's law from its refinement runs of the seed's scene.

    Parameters
    ----------
    frame : pandas.DataFrame
        One row per run: ``points_per_depth``, ``beta_dx`` and ``amplitude_error``
        against the finest run (its own row, error 0).
    """
    df = frame.sort_values("points_per_depth")
    bdx = df.beta_dx.to_numpy(float)
    err = df.amplitude_error.to_numpy(float)
    c, p = fit_law(bdx[:-1], err[:-1])
    beta_d = float(bdx[0] * df.points_per_depth.iloc[0])
    return {
        "metric": "relative error of the amplitude at the last gauge against the finest run",
        "variable": "beta_dx (decay β of the target wave times the grid spacing Δx)",
        "C": round(c, 6), "p": round(p, 4), "beta_d": beta_d,
        "beta_dx_max": float(bdx.max()), "beta_dx_min_fitted": float(bdx[:-1].min()),
        "points": [[float(b), float(e)] for b, e in zip(bdx[:-1], err[:-1])],
    }


def extrapolated(ppd, amplitude) -> tuple[float, float]:
    """The converged amplitude and the order of a refinement ladder, from its three finest runs.

    The order p solves (h₂ᵖ − h₃ᵖ)/(h₁ᵖ − h₂ᵖ) = (A₃ − A₂)/(A₂ − A₁) for the three finest spacings
    h = 1/ppd (by bisection over 0.5 … 8), and A∞ = A₃ + (A₃ − A₂) h₃ᵖ/(h₂ᵖ − h₃ᵖ) (Richardson).
    Where the last two changes differ in sign or fewer than three runs are given, the finest run's
    amplitude and NaN are returned (no estimate: the finest run stands for the converged answer).

    Parameters
    ----------
    ppd : array_like
        Grid intervals per depth of the runs, ascending [-].
    amplitude : array_like
        The sized quantity of each run (the last gauge's amplitude over the target) [-].

    Returns
    -------
    (float, float)
        A∞ in the unit of ``amplitude``, the order p [-].
    """
    h = 1.0 / np.asarray(ppd, dtype=float)
    a = np.asarray(amplitude, dtype=float)
    if len(a) < 3 or (a[-1] - a[-2]) * (a[-2] - a[-3]) <= 0:
        return float(a[-1]), float("nan")
    h1, h2, h3 = h[-3:]
    ratio = (a[-1] - a[-2]) / (a[-2] - a[-3])

    def excess(p):
        return (h2 ** p - h3 ** p) / (h1 ** p - h2 ** p) - ratio

    lo, hi = 0.5, 8.0
    if excess(lo) * excess(hi) > 0:
        return float(a[-1]), float("nan")
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if excess(lo) * excess(mid) > 0 else (lo, mid)
    p = 0.5 * (lo + hi)
    return float(a[-1] + (a[-1] - a[-2]) * h3 ** p / (h2 ** p - h3 ** p)), float(p)


def potential_laws_by_epsilon(seed: pd.DataFrame, scenes: pd.DataFrame, seed_depth: float,
                              seed_epsilon: float) -> list[dict]:
    """The potential model's grid law per ε, from the seed's refinement runs and the other scenes'.

    At each ε, over every scene run at it (each scene's errors against its own finest run), p is the
    least-squares slope in log-log of all but each scene's finest run, and C the smallest constant
    that puts every one of those points on or under C (βΔx)^p (an upper envelope: a scene whose
    convergence is slower than the fit is not predicted better than measured), times the largest
    excess of a run's error over the log-log line through its two neighbours' (``between_runs``: the
    error between two runs may lie above the line through them). A run's error is
    against the scene's converged answer: its finest run's amplitude, moved by the Richardson
    estimate of that run's own error (:func:`extrapolated`) where that is larger than 1e-4 of it
    (at ε = 0.6, whose finest run is not converged to the tolerances), else the finest run itself.

    Parameters
    ----------
    seed : pandas.DataFrame
        potential_refinement.csv's rows (the seed's scene: ``seed_depth``, ``seed_epsilon``).
    scenes : pandas.DataFrame
        potential_refinement_scenes.csv's rows (``depth``, ``epsilon``, ``points_per_depth``,
        ``beta_dx``, ``amplitude_error``).
    seed_depth, seed_epsilon : float
        The seed scene's depth [m] and ε [-].

    Returns
    -------
    list of dict
        One law per ε: ``epsilon``, ``C``, ``p``, ``beta_dx_max``, ``beta_dx_min_fitted``, ``points``
        ([depth, points per depth, βΔx, error]), ``references`` ([depth, finest points per depth]).
    """
    last = [c for c in seed.columns if c.endswith("d_over_target")][-1]
    seed = seed.assign(depth=seed_depth, epsilon=seed_epsilon, A_last_over_target=seed[last])
    cols = ["depth", "epsilon", "points_per_depth", "beta_dx", "A_last_over_target"]
    runs = pd.concat([seed[cols], scenes[cols]], ignore_index=True)
    laws = []
    for eps, at_eps in runs.groupby("epsilon"):
        fitted, refs = [], []
        for depth, scene in at_eps.groupby("depth"):
            scene = scene.sort_values("points_per_depth")
            a = scene.A_last_over_target.to_numpy(float)
            a_inf, order = extrapolated(scene.points_per_depth, a)
            if abs(a_inf / a[-1] - 1.0) <= 1e-4:
                a_inf = a[-1]
            fitted.append(scene.iloc[:-1].assign(amplitude_error=np.abs(a[:-1] / a_inf - 1.0)))
            refs.append([float(depth), float(scene.points_per_depth.iloc[-1]), float(a_inf / a[-1] - 1.0),
                         round(order, 3)])
        fit = pd.concat(fitted)
        bdx, err = fit.beta_dx.to_numpy(float), fit.amplitude_error.to_numpy(float)
        _, p = fit_law(bdx, err)
        c = float(np.max(err / bdx ** p))
        # between two runs the error may lie above the line through them in log-log (it does where the
        # order rises with refinement, as at ε = 0.6): the bound takes the largest such excess measured,
        # a run's error over the line through its two neighbours
        between = 1.0
        for scene in fitted:
            b, e = scene.beta_dx.to_numpy(float), scene.amplitude_error.to_numpy(float)
            for i in range(1, len(e) - 1):
                slope = math.log(e[i + 1] / e[i - 1]) / math.log(b[i + 1] / b[i - 1])
                between = max(between, e[i] / (e[i - 1] * (b[i] / b[i - 1]) ** slope))
        c *= between
        laws.append({"epsilon": float(eps), "C": round(c * (1 + 1e-6), 6), "p": round(p, 4),
                     "between_runs": round(between, 4),
                     "beta_dx_max": float(at_eps.beta_dx.max()), "beta_dx_min_fitted": float(bdx.min()),
                     "points": [[float(d), float(n), float(b), float(e)] for d, n, b, e in
                                zip(fit.depth, fit.points_per_depth, bdx, err)],
                     "references": refs,
                     "references_are": "[depth m, finest points per depth, its estimated own error (the "
                                       "converged answer over it, less 1; 0 where within 1e-4), the "
                                       "ladder's order from its three finest runs]"})
    return laws


def potential_levels_law(frame: pd.DataFrame) -> dict:
    """The potential model's level error per level count, from its runs against the reference levels.

    Parameters
    ----------
    frame : pandas.DataFrame
        One row per run: ``levels``, ``level_error`` (largest over the gauges against the run
        with the most levels on the same grid), ``epsilon``, ``beta_d``, ``points_per_depth``.
    """
    reference = int(frame.levels.max())
    worst = frame[frame.levels < reference].groupby("levels").level_error.max()
    per_eps = frame[frame.levels < reference].groupby(["epsilon", "levels"]).level_error.max()
    return {
        "metric": "largest over the gauges, scenes and grids run of the relative change of the main pulse's "
                  "amplitude against the run with the reference levels on the same grid",
        "reference": reference,
        "error": {str(int(n)): float(f"{e:.6g}") for n, e in worst.items()},
        "by_epsilon": [{"epsilon": float(eps), "error": {str(int(n)): float(f"{per_eps[(eps, n)]:.6g}")
                                                         for n in worst.index}}
                       for eps in sorted(frame.epsilon.unique())],
        "epsilon": sorted(float(e) for e in frame.epsilon.unique()),
        "beta_d": [round(float(frame.beta_d.min()), 4), round(float(frame.beta_d.max()), 4)],
        "points_per_depth": sorted(float(p) for p in frame.points_per_depth.unique()),
        "measured_by": "benchmarks/studies/potential_levels.py",
    }


def potential_level_cost(frame: pd.DataFrame) -> dict:
    """Wall time per node and step of each level count over that of the fewest levels [-], the median
    over the grids of the runs (``wall_s``, ``nodes``, ``steps``, ``levels``, ``epsilon``, ``points_per_depth``)."""
    runs = frame.assign(per=frame.wall_s / (frame.nodes * frame.steps))
    fewest = runs[runs.levels == runs.levels.min()].set_index(["epsilon", "points_per_depth"]).per
    ratio = runs.per / fewest.loc[list(zip(runs.epsilon, runs.points_per_depth))].to_numpy()
    return {str(int(n)): round(float(r), 3) for n, r in ratio.groupby(runs.levels).median().items()}


def potential_time_law(frame: pd.DataFrame, reference_cfl: float = 0.5) -> dict:
    """The potential model's time error per ε: C (βΔx)^r (CFL^q − CFL_ref^q), from its runs at several CFL.

    Parameters
    ----------
    frame : pandas.DataFrame
        One row per run: ``depth``, ``epsilon``, ``points_per_depth``, ``beta_dx``, ``cfl``,
        ``diverged``, ``time_error`` (the change of the amplitude at the last gauge against the run at
        ``reference_cfl`` on the same grid).
    reference_cfl : float
        The CFL the grid law was measured at [-].
    """
    diverged = frame[frame.diverged.astype(bool)]
    ran = frame[~frame.diverged.astype(bool) & (frame.cfl > reference_cfl)]
    by_eps = []
    for eps, runs in ran.groupby("epsilon"):
        change = np.abs(runs.time_error.to_numpy())
        design = np.c_[np.ones(len(runs)), np.log(runs.beta_dx.to_numpy())]
        best = None
        for q in np.arange(3.0, 5.0 + 1e-9, 0.01):                  # q by least squares, then C and r
            y = np.log(change / (runs.cfl.to_numpy() ** q - reference_cfl ** q))
            coef = np.linalg.lstsq(design, y, rcond=None)[0]
            resid = y - design @ coef
            if best is None or resid @ resid < best[0]:
                best = (resid @ resid, q, coef, resid.max())
        _, q, (log_c, r), excess = best
        by_eps.append({"epsilon": float(eps), "C": round(float(np.exp(log_c + excess)), 4), "r": round(float(r), 3),
                       "q": round(float(q), 2), "beta_dx": [round(float(runs.beta_dx.min()), 4),
                                                            round(float(runs.beta_dx.max()), 4)],
                       "points": [[float(d), float(n), float(c), float(e)] for d, n, c, e in
                                  zip(runs.depth, runs.points_per_depth, runs.cfl, runs.time_error)]})
    shortest = float(diverged.cfl.min()) if len(diverged) else float(frame.cfl.max()) / STABILITY_MARGIN
    return {"metric": f"bound on the relative change of the amplitude at the last gauge against CFL {reference_cfl:g} "
                      "on the same grid and levels",
            "law": "C (beta_dx)^r (CFL^q - reference_cfl^q)", "reference_cfl": reference_cfl,
            "max_cfl": round(STABILITY_MARGIN * shortest, 3),
            "diverged": [[float(d), float(e), float(n), float(c)] for d, e, n, c in
                         zip(diverged.depth, diverged.epsilon, diverged.points_per_depth, diverged.cfl)],
            "diverged_are": "[depth m, epsilon, points per depth, CFL] of the runs that diverged",
            "by_epsilon": by_eps, "measured_by": "benchmarks/studies/potential_time_step.py"}


def sgn_model_error(frame: pd.DataFrame) -> dict:
    """SGN's error against the potential model, per ε, from the seed's tables run in both.

    Parameters
    ----------
    frame : pandas.DataFrame
        One row per drive and ε: ``A80_over_target`` and ``sgn_A80_over_target``,
        ``delta_percent`` and ``sgn_delta_percent``, ``trailing_ratio`` and
        ``sgn_trailing_ratio`` (NaN where none was found, counted as 0).
    """
    ok = frame.dropna(subset=["A80_over_target", "sgn_A80_over_target"])
    rows = []
    for eps, sub in ok.groupby("epsilon"):
        amplitude = (sub.sgn_A80_over_target / sub.A80_over_target - 1.0).abs().max()
        celerity = (sub.sgn_delta_percent - sub.delta_percent).abs().max() / 100.0
        trailing = (sub.sgn_trailing_ratio.fillna(0.0) - sub.trailing_ratio.fillna(0.0)).abs().max()
        rows.append((float(eps), float(amplitude), float(celerity), float(trailing), len(sub)))
    eps, amplitude, celerity, trailing, drives = zip(*rows)
    return {
        "reference": "potential",
        "metric": "largest over the drives measured of the relative error of the amplitude at the last gauge "
                  "against the potential model (celerity: relative; trailing_ratio: a'/A difference)",
        "epsilon": list(eps), "amplitude": [round(a, 6) for a in amplitude],
        "celerity": [round(c, 6) for c in celerity], "trailing_ratio": [round(t, 6) for t in trailing],
        "drives": list(drives), "measured_by": "benchmarks/studies/potential_seed_tables.py",
    }


def _sph_rows(frame: pd.DataFrame) -> pd.DataFrame:
    return frame[frame.model == "sph"].sort_values("resolution")


def _against_potential(frame: pd.DataFrame) -> bool:
    """Whether the file's ``amplitude_error`` is against a potential-flow run (its ``reference`` column)."""
    return "reference" in frame and str(frame.reference.iloc[0]).split()[0] == "potential"


def sph_law(frame: pd.DataFrame, beta_d: float, column: str = "amplitude_error") -> dict | None:
    """The SPH law from the SPH rows of the speed-accuracy runs, or None when they do not converge.

    Parameters
    ----------
    frame : pandas.DataFrame
        One row per run: ``model``, ``resolution`` (particles over the depth for SPH),
        ``reference`` (the run every error is against, e.g. ``potential 6``) and the error
        ``column``.
    beta_d : float
        Decay of the target wave times the depth, β d [-].
    column : str
        ``amplitude_error`` (against the file's reference: the stored law, which needs a
        potential-flow reference) or ``amplitude_error_sgn`` (against the finest SGN run:
        for reading).

    Returns
    -------
    dict or None
        None unless at least three SPH runs have errors falling with resolution (and, for
        ``amplitude_error``, the reference is a potential-flow run).
    """
    sph = _sph_rows(frame)
    if column not in sph or (column == "amplitude_error" and not _against_potential(frame)):
        return None
    err = sph[column].to_numpy(float)
    if len(sph) < 3 or not np.all(np.diff(err) < 0):
        return None
    bdx = beta_d / sph.resolution.to_numpy(float)
    c, p = fit_law(bdx, err)
    against = ("the converged potential-flow model" if column == "amplitude_error"
               else "the converged SGN answer")
    return {
        "metric": f"relative error of the amplitude at the last gauge against {against}",
        "variable": "beta_dx (decay β of the target wave times the particle spacing d/ny)",
        "C": round(c, 6), "p": round(p, 4), "beta_d": beta_d,
        "beta_dx_max": float(bdx.max()), "beta_dx_min_fitted": float(bdx.min()),
        "points": [[float(b), float(e)] for b, e in zip(bdx, err)],
    }


def sph_model_error(frame: pd.DataFrame, epsilon: float) -> dict:
    """SPH's error against the file's potential-flow reference, per SPH resolution.

    Parameters
    ----------
    frame : pandas.DataFrame
        The speed-accuracy runs (``model``, ``resolution``, ``A_80d``, ``celerity``,
        ``trailing_ratio``, ``reference``); the reference is the finest potential run.
    epsilon : float
        The scene's target ε [-].
    """
    pot = frame[frame.model == "potential"].sort_values("resolution").iloc[-1]
    sph = _sph_rows(frame)
    return {
        "reference": "potential",
        "metric": "per SPH resolution, against the finest potential-flow run of the same file: relative error "
                  "of the amplitude at the last gauge (the law's points), relative difference of the celerity "
                  "10 d -> 80 d (signed), difference of a'/A at 80 d (signed; NaN where none was found)",
        "epsilon": [float(epsilon)], "drives": [1], "drive": "Rayleigh GM",
        "resolution": [float(r) for r in sph.resolution],
        "amplitude": [round(float(a), 6) for a in (sph.A_80d / pot.A_80d - 1.0).abs()],
        "celerity": [round(float(c), 6) for c in sph.celerity / pot.celerity - 1.0],
        "trailing_ratio": [round(float(t), 6) for t in sph.trailing_ratio - pot.trailing_ratio],
        "law": "the model's own C, p: SPH is sized by its error against the potential model, so its model "
               "error at a resolution is the law's prediction there",
        "not_measured": "SPH against the potential model at eps = 0.1 and 0.6 and for the other seven "
                        "theory/method drives (no such SPH runs are kept: the law is carried to them in beta_dx "
                        "as every convergence law is); no law in ny for the celerity (+0.20 ... +0.31 %, not "
                        "falling with ny) or for a'/A (not monotone in ny)",
        "measured_by": "benchmarks/studies/speed_accuracy.py",
    }


def fitted_laws(stored: dict) -> dict:
    """Every law the kept runs support, in the file's shape; a model without one keeps its stored law."""
    scene = seed_scene()
    beta_d = scene.wave.decay * scene.depth
    laws = dict(stored)
    sgn_runs = pd.read_csv(SGN_RUNS)
    n_ref = sgn_runs.cells_per_depth.max()
    laws["sgn"] = {**sgn_law(sgn_runs, beta_d), "scene": scene_label(scene),
                   "reference": f"finest run, {n_ref:g} cells per depth",
                   "measured_by": "benchmarks/studies/sgn_refinement.py",
                   **_provenance(sgn_runs, stored.get("sgn"))}
    if MODEL_ERROR_RUNS.exists():
        runs = pd.read_csv(MODEL_ERROR_RUNS)
        laws["sgn"]["model_error"] = {**sgn_model_error(runs), **_provenance(runs, None)}
    if POTENTIAL_RUNS.exists():
        runs = pd.read_csv(POTENTIAL_RUNS)
        n_ref = runs.points_per_depth.max()
        laws["potential"] = {**potential_law(runs), "scene": scene_label(scene),
                             "reference": f"finest run, {n_ref:g} points per depth",
                             "measured_by": "benchmarks/studies/potential_refinement.py",
                             **_provenance(runs, stored.get("potential"))}
    if POTENTIAL_RUNS.exists() and POTENTIAL_SCENE_RUNS.exists():
        scenes = pd.read_csv(POTENTIAL_SCENE_RUNS)
        by_eps = potential_laws_by_epsilon(pd.read_csv(POTENTIAL_RUNS), scenes, scene.depth, scene.wave.epsilon)
        laws["potential"] = {**laws["potential"], "by_epsilon": by_eps,
                             "by_epsilon_metric": "bound on the relative error of the amplitude at the last "
                                                  "gauge against the converged answer",
                             "by_epsilon_measured_by": "benchmarks/studies/potential_refinement.py and "
                                                       "benchmarks/studies/potential_refinement_scenes.py",
                             "by_epsilon_date": str(scenes.date.iloc[0])}
        for law in by_eps:
            print(f"potential at eps {law['epsilon']:g}: error ≤ {law['C']:.4g} (βΔx)^{law['p']:.3f} over βΔx "
                  f"{law['beta_dx_min_fitted']:.3f} … {law['beta_dx_max']:.3f} (references: "
                  + ", ".join(f"d {d:g} m: {n:g} points per depth, its own error {e:+.1e}, order {o:.2f}"
                              for d, n, e, o in law["references"]) + ")")
    if LEVEL_RUNS.exists() and "potential" in laws:
        runs = pd.read_csv(LEVEL_RUNS)
        laws["potential"] = {**laws["potential"],
                             "levels": {**potential_levels_law(runs), **_provenance(runs, None)}}
        if "nodes" in runs:
            laws["potential"]["levels"]["relative_cost"] = potential_level_cost(runs)
    if TIME_STEP_RUNS.exists() and "potential" in laws:
        runs = pd.read_csv(TIME_STEP_RUNS)
        law = potential_time_law(runs)
        laws["potential"]["time_step"] = {**law, **_provenance(runs, None)}
        for entry in law["by_epsilon"]:
            print(f"potential's time step at eps {entry['epsilon']:g}: change ≤ {entry['C']:.4g} (βΔx)^{entry['r']:.2f} "
                  f"(CFL^{entry['q']:.2f} − 0.5^{entry['q']:.2f}) over βΔx {entry['beta_dx'][0]:g} … "
                  f"{entry['beta_dx'][1]:g}")
        print(f"potential's longest CFL: {law['max_cfl']:g} ({STABILITY_MARGIN:g} of the shortest that diverged)")
    sph_runs = pd.read_csv(SPH_RUNS)
    law = sph_law(sph_runs, beta_d)
    if law is None:
        n = int((sph_runs.model == "sph").sum())
        print(f"sph: {n} SPH runs in {shown(SPH_RUNS)}, not ≥ 3 converging monotonically against a "
              f"potential-flow reference: " + ("the stored SPH law is kept" if "sph" in stored else "no SPH law"))
    else:
        rows = sph_runs[sph_runs.model == "sph"]
        laws["sph"] = {**law, "scene": scene_label(scene),
                       "reference": f"finest potential-flow run, {sph_runs.reference.iloc[0].split()[-1]} points "
                                    f"per depth",
                       "measured_by": "benchmarks/studies/speed_accuracy.py", **_provenance(rows, stored.get("sph")),
                       "model_error": {**sph_model_error(sph_runs, scene.wave.epsilon), **_provenance(rows, None)}}
    against_sgn = sph_law(sph_runs, beta_d, "amplitude_error_sgn")
    if against_sgn is not None:
        print(f"sph against the finest SGN run (for reading, not stored): error ≈ {against_sgn['C']:.3g} "
              f"(βΔx)^{against_sgn['p']:.2f}")
    return laws


def _rel(a, b) -> float:
    return abs(a / b - 1.0) if b else math.inf


def compare(fitted: dict, stored: dict) -> None:
    """Print each fitted law beside the stored one."""
    for model, law in fitted.items():
        old = stored.get(model)
        print(f"{model}: error ≈ {law['C']:.6g} (βΔx)^{law['p']:.4f} over βΔx {law['beta_dx_min_fitted']:.4g} … "
              f"{law['beta_dx_max']:.4g} ({len(law['points'])} points), measured by {law['measured_by']} "
              f"({law['date']}, {law['machine']})")
        if old is None:
            print("  none stored")
            continue
        diffs = {key: _rel(law[key], old[key]) for key in ("C", "p", "beta_d", "beta_dx_max", "beta_dx_min_fitted")}
        if len(law["points"]) == len(old["points"]):
            pts = np.array(law["points"]) / np.array(old["points"]) - 1.0
            diffs["points"] = float(np.max(np.abs(pts)))
        else:
            diffs["points"] = math.inf
        print(f"  stored: {old['C']:.6g} (βΔx)^{old['p']:.4f}; relative differences "
              + ", ".join(f"{k} {v:.1e}" for k, v in diffs.items()))
        same = all(v < 1e-4 for v in diffs.values())
        print("  agrees with the stored law to 1e-4" if same else "  DIFFERS from the stored law (more than 1e-4)")


def main(argv=None) -> None:
    ap = parser(__doc__)
    ap.add_argument("--write", action="store_true", help=f"write {shown(CONVERGENCE)}")
    args = ap.parse_args(argv)
    stored = json.loads(CONVERGENCE.read_text(encoding="utf-8")) if CONVERGENCE.exists() else {}
    laws = fitted_laws(stored)
    compare(laws, stored)
    if args.write:
        write_text(CONVERGENCE, json.dumps(laws, indent=2) + "\n")


if __name__ == "__main__":
    main()
