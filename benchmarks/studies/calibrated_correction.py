"""One step of ``labwave correct`` with a calibrated profile, on a plant whose model is not the twin's.

    nice python -m benchmarks.studies.calibrated_correction     # ≈ 6 min on 2 shared cores at load 3-4
    nice python -m benchmarks.studies.calibrated_correction --twin potential --plant sgn \
        --output calibrated_correction_potential_twin   # the chooser's twin, an SGN plant (≈ 3 min)

The plant (the lab's water) is the potential model with a servo gain of 0.94 (``--plant-gain``),
the bundled flume's gauges (10, 30, 50, 80 d), 0.5 mm gauge noise and 0.1 mm quantisation, as
``calibration_study`` makes its labs (its :func:`~benchmarks.studies.calibration_study.lab_runs`);
its walls are laminar, it has no gap and no trigger delay. The twin is SGN (not the plant's model);
``--twin potential --plant sgn`` swaps them: the twin is then the potential model, the one the
chooser takes for these scenes at 1 % (checked and printed), and the plant SGN.

1. **Calibrate** the twin's servo gain (``--fit``, default ``gain``) from the plant's runs of Rayleigh
   by GM at ε = 0.1 and 0.3 (``--fit-epsilons``), d = 0.3 m (``labwave.tuning.calibrate`` at the twin's model, as
   ``labwave calibrate --model`` runs it): the runs a lab has before it asks for a new wave. Write the
   calibrated profile (``calibrated_profile_text``, what the CLI writes).
2. For each target the calibration did not see (``--targets``, default ε = 0.2, 0.45, 0.6: one between
   the fitted ε, two past them), two starts:

   * **theory drive** — the theory's drive is run on the plant; ``correct_drive`` takes ONE Newton
     step from it with the twin's slope dA/dε_drive, once on the calibrated profile, once on the
     bundled, uncalibrated one; each corrected drive is run on the plant;
   * **calibrated twin** — ``first_drive`` (``labwave correct`` with no run) inverts the calibrated
     twin for the ε_drive that gives the target at WG1, with no plant run; the plant runs it (the
     lab's first run: off by the calibration's prediction error); ONE Newton step from that run
     (``correct_drive``, the calibrated twin's slope); the corrected drive is run on the plant; then the
     loop's next (secant) step from the plant's two runs, and its third run (``error_after_two_steps``);
     and, from the same first run, the **model-ratio step** (``correct_drive(..., reference_runs=...)``,
     ``labwave correct --reference-run``): the calibration's run nearest the first drive is the reference,
     the slope is the twin's curve times the plant-to-twin ratio m linear through that run and the first
     run; its plant run, its next (secant) step and that step's plant run (the ``ratio_*`` columns;
     ``--no-ratio`` leaves it out).

   The amplitude error at the correction gauge (WG1, 10 d) on the plant's second run, after that
   one step, is the figure (target: within 0.5 %); for the calibrated twin's start the first run's
   error is the other. Beside them, the plant's own slope from its two runs (the secant) shows how
   far the twin's slope was from the plant's, and the error one Newton step leaves by that slope,
   −(error before) × (plant slope / twin slope − 1) (``predicted_error_after``).

Writes docs/validation/calibrated_correction.csv (``--output``) and .md (from every
calibrated_correction*.csv) and prints every figure.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import pandas as pd

from benchmarks._common import VALIDATION, machine, parser, today, write_csv, write_text
from benchmarks.studies.calibration_study import DEPTH, FLUME, NOISE, QUANTISATION, lab_runs
from labwave.flume import CALIBRATION_PARAMETERS, calibrated_profile_text, load_flume
from labwave.tuning import correct_drive, first_drive, synthetic_lab, write_correction, write_first_drive
from labwave.tuning.calibrate import calibrate

TWIN = "sgn"
PLANT = "potential"
"""The defaults of ``--twin`` and ``--plant``."""
TARGET = 0.005
"""One step must bring the correction gauge within this fraction of the target [-] (issue 29, item 4)."""


def plant_truth(gain: float) -> dict:
    """The plant's flume parameters: only the servo falls short; laminar walls, no gap, no delay."""
    return {"servo_gain": float(gain), "wall_stress_factor": 1.0, "gap": 0.0, "trigger_delay": 0.0}


def plant_run(drive, truth, resolution, seed, plant=PLANT, *, noisy=True):
    """The plant's record of ``drive`` (the bundled flume's gauges; the plant never reads a calibration); without
    the gauges' noise and quantisation where not ``noisy``."""
    return synthetic_lab(drive, flume=FLUME, response=1.0, paddle_gain=truth["servo_gain"], gap=truth["gap"],
                         wall_stress_factor=truth["wall_stress_factor"], trigger_delay=truth["trigger_delay"],
                         noise=NOISE if noisy else 0.0, quantisation=QUANTISATION if noisy else 0.0,
                         resolution=resolution, model=plant, seed=seed)


def noiseless_error(drive, truth, resolution, target: float, plant=PLANT) -> float:
    """The plant's amplitude error at WG1 for ``drive`` with noiseless gauges [-]: the error itself, where the
    noisy record's is the error a lab would measure (0.5 mm noise moves a pulse's crest by about 0.1 mm)."""
    from labwave.tuning import gauge_pulse

    ds = plant_run(drive, truth, resolution, seed=0, plant=plant, noisy=False)
    return gauge_pulse(ds, gauge="WG1", target_amplitude=target).amplitude / target - 1.0


def calibrated_profile(folder: Path, truth, *, fit="gain", fit_epsilons=(0.1, 0.3), plant_resolution=None,
                       twin_resolution=None, log=print, twin=TWIN, plant=PLANT):
    """Calibrate the twin on the plant's runs at ``fit_epsilons``; returns (profile path, Calibration, the
    calibration's (run file, drive file) pairs: the model-ratio step's reference runs)."""
    labs = lab_runs(folder, truth, plant, plant_resolution, fit_epsilons, seed=0)
    cal = calibrate([labs[e][0] for e in fit_epsilons], [labs[e][1] for e in fit_epsilons], FLUME, fit=fit,
                    model=twin, resolution=twin_resolution)
    path = folder / "plant_flume.toml"
    path.write_text(calibrated_profile_text(load_flume(FLUME), cal.flume_calibration()), encoding="utf-8")
    log(f"calibrated on ε = {'+'.join(f'{e:g}' for e in fit_epsilons)}: {cal.model} at {cal.resolution:g}, "
        f"{cal.iterations} steps, {cal.twin_runs} twin runs, {cal.wall_s:.1f} s; "
        + ", ".join(f"{n} {cal.values[CALIBRATION_PARAMETERS[n][0]]:.5g} ± {cal.standard_error(n):.2g}"
                    for n in cal.fitted))
    return path, cal, [(labs[e][0], labs[e][1]) for e in fit_epsilons]


def one_step(folder: Path, eps: float, truth, profiles: dict, *, plant_resolution=None, twin_resolution=None,
             log=print, twin=TWIN, plant=PLANT, references=()):
    """The theory's drive at ``eps`` on the plant, one correction per profile, each corrected drive on the plant.

    ``profiles``: label → flume profile (name or path). Returns one row per profile."""
    from labwave.tuning import tuned_programme
    from labwave.wavemaker import write_drive_file

    drive = folder / f"target_{eps}.csv"
    write_drive_file(tuned_programme(load_flume(FLUME), "rayleigh", "gm", DEPTH, eps), drive, force=True)
    before = plant_run(drive, truth, plant_resolution, seed=int(1000 * eps), plant=plant)
    rows = []
    for label, profile in profiles.items():
        t0 = time.perf_counter()
        c = correct_drive(before, drive, flume=profile, model=twin, resolution=twin_resolution)
        step_s = time.perf_counter() - t0
        corrected = folder / f"target_{eps}_{label}_1.csv"
        write_correction(c, corrected, force=True)
        after = plant_run(corrected, truth, plant_resolution, seed=int(1000 * eps) + 1, plant=plant)
        # the corrected drive's plant run, fed back: the second correction's secant slope is the plant's own
        again = correct_drive(after, corrected, flume=profile, model=twin, resolution=twin_resolution)
        row = dict(target_epsilon=eps, start="theory drive", profile=label, gauge=c.pulse.gauge,
                   target_amplitude=c.target_amplitude, twin_prediction_error=float("nan"),
                   prediction_sigma=float("nan"), first_drive_runs=0, first_drive_wall_s=float("nan"),
                   plant_model=str(before.attrs.get("lab_model", plant)), twin_model=twin,
                   plant_resolution=float(before.attrs.get("resolution", float("nan"))),
                   error_before=c.measured_error, error_after_one_step=again.measured_error,
                   error_before_noiseless=float("nan"),
                   error_after_noiseless=noiseless_error(corrected, truth, plant_resolution, c.target_amplitude,
                                                         plant),
                   within_target=abs(again.measured_error) <= TARGET, epsilon_drive_before=c.drive.epsilon_drive,
                   epsilon_drive_after=c.epsilon_drive, twin_slope_m=c.slope, plant_slope_m=again.slope,
                   slope_error=c.slope / again.slope - 1.0, slope_step=again.step,
                   predicted_error_after=-c.measured_error * (again.slope / c.slope - 1.0),
                   slope_model=c.sensitivity.model, slope_resolution=c.sensitivity.resolution,
                   step_wall_s=step_s)
        rows.append(row)
        _log_row(row, twin, log)
    if "calibrated" in profiles:
        rows.append(twin_start(folder, eps, drive, truth, profiles["calibrated"], plant_resolution=plant_resolution,
                               twin_resolution=twin_resolution, twin=twin, plant=plant, references=references))
    return rows


def twin_start(folder: Path, eps: float, drive: Path, truth, profile, *, plant_resolution=None,
               twin_resolution=None, twin=TWIN, plant=PLANT, references=()) -> dict:
    """The loop started from the calibrated twin: ``first_drive`` inverts the calibrated twin of ``profile`` for
    the ε_drive that gives the target at WG1 (no plant run); the plant runs it (the lab's FIRST run, off by the
    calibration's prediction error); ``correct_drive`` takes one Newton step from that run on the twin's slope;
    the plant runs the corrected drive (the SECOND run: the error "after one step"). Where ``references`` (the
    calibration's runs and drives) are given, the model-ratio step from the same first run too
    (``correct_drive(..., reference_runs=references)``), its plant run and its next (secant) step's plant run
    (the ``ratio_*`` columns). Returns the row."""
    def plant_step(correction, path, seed):
        """Write ``correction`` to ``path``, run it on the plant (noise ``seed``) and correct from that run."""
        write_correction(correction, path, force=True)
        run = plant_run(path, truth, plant_resolution, seed=seed, plant=plant)
        return correct_drive(run, path, flume=profile, model=twin, resolution=twin_resolution)

    t0 = time.perf_counter()
    first = first_drive(drive, flume=profile, model=twin, resolution=twin_resolution)
    first_s = time.perf_counter() - t0
    path = folder / f"target_{eps}_twin_0.csv"
    write_first_drive(first, path, force=True)
    run1 = plant_run(path, truth, plant_resolution, seed=int(1000 * eps) + 2, plant=plant)
    t1 = time.perf_counter()
    c = correct_drive(run1, path, flume=profile, model=twin, resolution=twin_resolution)
    step_s = time.perf_counter() - t1
    corrected = folder / f"target_{eps}_twin_1.csv"
    again = plant_step(c, corrected, int(1000 * eps) + 3)
    # the loop goes on: the secant step from the two plant runs, and the plant's third run
    third = plant_step(again, folder / f"target_{eps}_twin_2.csv", int(1000 * eps) + 4)
    ratio = {}
    if references:
        t2 = time.perf_counter()
        cr = correct_drive(run1, path, flume=profile, model=twin, resolution=twin_resolution,
                           reference_runs=references)
        ratio_s = time.perf_counter() - t2
        corrected_r = folder / f"target_{eps}_twin_1_ratio.csv"
        again_r = plant_step(cr, corrected_r, int(1000 * eps) + 5)
        third_r = plant_step(again_r, folder / f"target_{eps}_twin_2_ratio.csv", int(1000 * eps) + 6)
        ratio = dict(ratio_reference_epsilon=cr.reference.epsilon_drive, ratio_reference_ratio=cr.reference.ratio,
                     ratio_run_ratio=cr.run_ratio, ratio_slope_m=cr.slope, ratio_epsilon_drive_after=cr.epsilon_drive,
                     ratio_plant_slope_m=again_r.slope, ratio_slope_error=cr.slope / again_r.slope - 1.0,
                     ratio_error_after_one_step=again_r.measured_error,
                     ratio_error_after_noiseless=noiseless_error(corrected_r, truth, plant_resolution,
                                                                 cr.target_amplitude, plant),
                     ratio_error_after_two_steps=third_r.measured_error, ratio_second_step=again_r.step,
                     ratio_within_target=abs(again_r.measured_error) <= TARGET, ratio_step_wall_s=ratio_s)
        print(f"ε = {eps:g}, calibrated twin, model-ratio step (reference ε_drive {cr.reference.epsilon_drive:.4f}, "
              f"m {cr.reference.ratio:.4f} there, {cr.run_ratio:.4f} here; slope {cr.slope * 1e3:.2f} mm against "
              f"the twin's {c.slope * 1e3:.2f} mm, the plant's secant {again_r.slope * 1e3:.2f} mm "
              f"({ratio['ratio_slope_error']:+.2%}); ε_drive → {cr.epsilon_drive:.4f}, {ratio_s:.1f} s): after one "
              f"step {again_r.measured_error:+.3%} (noiseless {ratio['ratio_error_after_noiseless']:+.3%}), after "
              f"a second ({again_r.step}) step {third_r.measured_error:+.3%}")
    row = dict(target_epsilon=eps, start="calibrated twin", profile="calibrated", gauge=c.pulse.gauge,
               target_amplitude=c.target_amplitude, twin_prediction_error=first.predicted_error,
               prediction_sigma=first.prediction_sigma, first_drive_runs=len(first.runs), first_drive_wall_s=first_s,
               plant_model=str(run1.attrs.get("lab_model", plant)), twin_model=twin,
               plant_resolution=float(run1.attrs.get("resolution", float("nan"))),
               error_before=c.measured_error, error_after_one_step=again.measured_error,
               error_before_noiseless=noiseless_error(path, truth, plant_resolution, c.target_amplitude, plant),
               error_after_noiseless=noiseless_error(corrected, truth, plant_resolution, c.target_amplitude, plant),
               error_after_two_steps=third.measured_error, second_step=again.step,
               within_target=abs(again.measured_error) <= TARGET, epsilon_drive_before=c.drive.epsilon_drive,
               epsilon_drive_after=c.epsilon_drive, twin_slope_m=c.slope, plant_slope_m=again.slope,
               slope_error=c.slope / again.slope - 1.0, slope_step=again.step,
               predicted_error_after=-c.measured_error * (again.slope / c.slope - 1.0),
               slope_model=c.sensitivity.model, slope_resolution=c.sensitivity.resolution, step_wall_s=step_s,
               **ratio)
    print(f"ε = {eps:g}, calibrated twin's drive (ε_drive {first.epsilon_drive:.4f}, {len(first.runs)} twin runs, "
          f"{first_s:.1f} s; its twin {first.predicted_error:+.4%} of the target, the calibration's σ_A "
          f"{first.prediction_sigma:.3%}): the plant's first run {row['error_before']:+.3%}")
    _log_row(row, twin)
    print(f"ε = {eps:g}, calibrated twin: after a second ({again.step}) step {third.measured_error:+.3%}")
    return row


def _log_row(row: dict, twin: str, log=print) -> None:
    log(f"ε = {row['target_epsilon']:g}, {row['start']}, {row['profile']} profile: before {row['error_before']:+.3%}, "
        f"after one step {row['error_after_one_step']:+.3%} at {row['gauge']} (ε_drive "
        f"{row['epsilon_drive_before']:.4f} → {row['epsilon_drive_after']:.4f}; slope {twin} "
        f"{row['twin_slope_m'] * 1e3:.2f} mm, plant {row['plant_slope_m'] * 1e3:.2f} mm ({row['slope_error']:+.2%}); "
        f"−e·(s_plant/s_twin − 1) = {row['predicted_error_after']:+.3%}; step {row['step_wall_s']:.1f} s; "
        f"noiseless gauges: before {row['error_before_noiseless']:+.3%}, after {row['error_after_noiseless']:+.3%})")


def _log_chooser(twin: str, epsilons=(0.1, 0.2, 0.3, 0.45, 0.6)) -> None:
    """Print the model the twin's chooser takes at 1 % for each ε's scene (no gap) beside ``twin``."""
    from labwave.twin import make_scene
    from labwave.twin.run import plan_twin

    picks = {e: plan_twin(make_scene(load_flume(FLUME), "rayleigh", "gm", DEPTH, e)).model for e in epsilons}
    print("the chooser's twin at 1 %: " + ", ".join(f"ε {e:g}: {m}" for e, m in picks.items())
          + f"; this study's twin: {twin}")


def main(argv=None) -> int:
    p = parser(__doc__)
    p.add_argument("--plant-gain", type=float, default=0.94, help="the plant's servo gain (default 0.94)")
    p.add_argument("--twin", default=TWIN, help=f"the twin's model: calibrated, and the correction's slope "
                                                f"(default {TWIN})")
    p.add_argument("--plant", default=PLANT, help=f"the plant's model (default {PLANT})")
    p.add_argument("--fit", default="gain", help="the parameters calibrated (default gain)")
    p.add_argument("--fit-epsilons", default="0.1,0.3",
                   help="the ε of the plant's runs the twin is calibrated on (comma-separated; default 0.1,0.3)")
    p.add_argument("--targets", default="0.2,0.45,0.6", help="targets' ε not in the calibration (comma-separated)")
    p.add_argument("--plant-ny", type=float, default=None, help="the plant's resolution (default: sized at 1 %%)")
    p.add_argument("--ny", type=float, default=None, help="the twin's resolution (default: sized at 1 %%)")
    p.add_argument("--no-ratio", action="store_true",
                   help="leave out the model-ratio step (reference runs: the calibration's)")
    p.add_argument("--output", default="calibrated_correction",
                   help="the CSV's name under docs/validation/ (default calibrated_correction; the markdown "
                        "gathers every calibrated_correction*.csv)")
    args = p.parse_args(argv)
    truth = plant_truth(args.plant_gain)
    rows = []
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        _log_chooser(args.twin)
        fit_epsilons = tuple(float(e) for e in args.fit_epsilons.split(","))
        profile, cal, references = calibrated_profile(folder, truth, fit=args.fit, fit_epsilons=fit_epsilons,
                                          plant_resolution=args.plant_ny,
                                          twin_resolution=args.ny, twin=args.twin, plant=args.plant)
        for eps in (float(e) for e in args.targets.split(",")):
            rows += one_step(folder, eps, truth, {"calibrated": str(profile), "uncalibrated": FLUME},
                             plant_resolution=args.plant_ny, twin_resolution=args.ny, twin=args.twin,
                             plant=args.plant, references=() if args.no_ratio else references)
    frame = pd.DataFrame(rows)
    for n in cal.fitted:
        frame[f"calibrated_{n}"] = cal.values[CALIBRATION_PARAMETERS[n][0]]
        frame[f"calibrated_{n}_se"] = cal.standard_error(n)
    frame["plant_gain"] = args.plant_gain
    frame["fit_epsilons"] = "+".join(f"{e:g}" for e in fit_epsilons)
    frame["calibration_model"] = cal.model
    frame["calibration_resolution"] = cal.resolution
    frame["calibration_wall_s"] = cal.wall_s
    frame["study_wall_s"] = time.perf_counter() - t0
    frame["machine"] = machine()
    frame["date"] = today()
    write_csv(frame, VALIDATION / f"{args.output}.csv")
    write_text(VALIDATION / "calibrated_correction.md", markdown())
    for start in ("theory drive", "calibrated twin"):
        ok = frame[(frame.profile == "calibrated") & (frame.start == start)].within_target
        print(f"calibrated profile, from the {start}: {int(ok.sum())} of {len(ok)} targets within {TARGET:.1%} "
              f"after one step")
    if "ratio_within_target" in frame:
        ok = frame[frame.start == "calibrated twin"].ratio_within_target.astype(bool)
        print(f"calibrated profile, from the calibrated twin, model-ratio step: {int(ok.sum())} of {len(ok)} targets "
              f"within {TARGET:.1%} after one step")
    return 0


def markdown() -> str:
    """docs/validation/calibrated_correction.md from every calibrated_correction*.csv written so far."""
    lines = ["# `labwave correct` with a calibrated profile: one step on a plant of other physics", "",
             "Written by `benchmarks/studies/calibrated_correction.py` (its docstring says what it does); rerun",
             "`nice python -m benchmarks.studies.calibrated_correction` (the SGN twin on a potential plant, each",
             "run sized by the chooser) and `--twin potential --plant sgn --output",
             "calibrated_correction_potential_twin` (the chooser's twin, the potential model, on an SGN plant);",
             "`--plant-ny 4 --targets 0.2,0.45 --output calibrated_correction_plant4` (a finer plant) and",
             "`--twin potential --plant sgn --fit-epsilons 0.3,0.45 --targets 0.6 --output",
             "calibrated_correction_potential_twin_fit0.3_0.45` (calibrated nearer the target). The plant",
             "has a servo gain of 0.94, laminar walls, no gap, no delay, the bundled flume's gauges with 0.5 mm",
             "noise and 0.1 mm quantisation; the twin is the other model (each section names both), its gain",
             "calibrated on the plant's runs at ε = 0.1 and 0.3 unless its section says otherwise.", "",
             "Two starts. **theory drive**: the theory's drive at the target is the lab's first run, and one",
             "Newton step (the twin's slope) from it gives the second run. **calibrated twin**: the first drive",
             "is the one the calibrated twin predicts gives the target (`labwave correct` with no run,",
             "`first_drive`), so the plant's first run is off by the calibration's prediction error; one Newton",
             "step from that run gives the second run. \"First run\" is the plant's error on the run the step",
             "corrects, \"after one step\" on the run of the corrected drive (the second plant run in both",
             "starts). σ_A is the calibration's standard errors carried to WG1 (the note's ±, no model error in",
             "it). The plant slope is the secant of the plant's two runs; the slope error is the twin's slope",
             "over it, less one; the column −e·(s_plant/s_twin − 1) is the error one Newton step leaves by that",
             "slope ratio (with the secant as the plant's slope it is an identity, not an independent check: it",
             "says the miss is the slopes' ratio and nothing else; where the step is small the secant carries",
             "the gauges' noise). **Model-ratio step** (each section's second table): from the calibrated twin's",
             "first run, one step whose slope is the twin's curve times the plant-to-twin amplitude ratio m, linear",
             "through the calibration's run nearest the first drive and the first run (`labwave correct",
             "--reference-run`); its columns are the second plant run's error (noisy and noiseless gauges), the",
             "third run's after the next (secant) step, m at the reference and at the first run, the twin's, the",
             "rule's and the plant's slope (the secant of the first run and the rule's second run) and the rule's",
             "slope error.", ""]
    for path in sorted(VALIDATION.glob("calibrated_correction*.csv")):
        frame = pd.read_csv(path)
        if "start" not in frame:
            frame["start"] = "theory drive"
        r0 = frame.iloc[0]
        fitted = [c[len("calibrated_"):] for c in frame.columns
                  if c.startswith("calibrated_") and not c.endswith("_se")]
        fit_text = ", ".join(f"{n} {r0[f'calibrated_{n}']:.5g} ± {r0[f'calibrated_{n}_se']:.2g}" for n in fitted)
        ppd = ", ".join(f"{v:g}" for v in sorted(set(frame.plant_resolution)))
        plant = str(r0.plant_model) if "plant_model" in frame else PLANT
        twin = str(r0.twin_model) if "twin_model" in frame else TWIN
        fitted_at = " and ".join(str(r0.fit_epsilons).split("+")) if "fit_epsilons" in frame else "0.1 and 0.3"
        lines += [f"## Plant {plant} at {ppd} points per depth, twin {twin} ({path.name})", "",
                  f"Calibration of {twin} on the plant's runs at ε = {fitted_at} (Rayleigh GM, d = 0.3 m): {fit_text} "
                  f"({r0.calibration_model} at {r0.calibration_resolution:g}, {r0.calibration_wall_s:.0f} s); the "
                  f"plant's gain is {r0.plant_gain:g}.", "",
                  "| target ε | start | profile | first run | after one step | noiseless gauges: first, after | "
                  "−e·(s_plant/s_twin − 1) | σ_A | ε_drive first → after | twin slope [mm] | plant slope [mm] | "
                  "slope error |",
                  "|---|---|---|---|---|---|---|---|---|---|---|---|"]
        for _, r in frame.sort_values(["target_epsilon", "start"], kind="stable").iterrows():
            predicted = -r.error_before * (r.plant_slope_m / r.twin_slope_m - 1.0)
            sigma = r.get("prediction_sigma", float("nan"))
            quiet = ", ".join("–" if pd.isna(v) else f"{v:+.3%}"
                              for v in (r.get("error_before_noiseless", float("nan")),
                                        r.get("error_after_noiseless", float("nan"))))
            lines.append(f"| {r.target_epsilon:g} | {r.start} | {r.profile} | {r.error_before:+.3%} | "
                         f"{r.error_after_one_step:+.3%} | {quiet} | {predicted:+.3%} | "
                         f"{'' if pd.isna(sigma) else f'{sigma:.3%}'} | {r.epsilon_drive_before:.4f} → "
                         f"{r.epsilon_drive_after:.4f} | {r.twin_slope_m * 1e3:.2f} | {r.plant_slope_m * 1e3:.2f} | "
                         f"{r.slope_error:+.2%} |")
        lines.append("")
        for start in ("theory drive", "calibrated twin"):
            cal = frame[(frame.profile == "calibrated") & (frame.start == start)]
            if not len(cal):
                continue
            first = (f"first run {', '.join(f'{e:+.3%}' for e in cal.error_before)}; " if start == "calibrated twin"
                     else "")
            two = (f"; after a second (secant) step {', '.join(f'{e:+.3%}' for e in cal.error_after_two_steps)}"
                   if start == "calibrated twin" and "error_after_two_steps" in cal else "")
            after = ", ".join(f"{e:+.3%} (ε {t:g})" for e, t in zip(cal.error_after_one_step, cal.target_epsilon))
            lines.append(f"From the {start}, calibrated profile, at {r0.gauge}: {first}after one step {after}; "
                         f"{int(cal.within_target.sum())} of {len(cal)} within {TARGET:.1%}{two}.")
        ratio = frame[(frame.start == "calibrated twin") & frame.get("ratio_slope_m", pd.Series(
            float("nan"), index=frame.index)).notna()] if "ratio_slope_m" in frame else frame.iloc[0:0]
        if len(ratio):
            lines += ["", "Model-ratio step from the same first run (the calibration's run nearest the first drive "
                          "as the reference):", "",
                      "| target ε | first run | one step: twin's slope | one step: model ratio | noiseless | "
                      "two steps: model ratio | reference ε_drive | m ref → m run | slope: twin, ratio, plant [mm] | "
                      "ratio slope error | ε_drive after |",
                      "|---|---|---|---|---|---|---|---|---|---|---|"]
            for _, r in ratio.sort_values("target_epsilon").iterrows():
                lines.append(f"| {r.target_epsilon:g} | {r.error_before:+.3%} | {r.error_after_one_step:+.3%} | "
                             f"{r.ratio_error_after_one_step:+.3%} | {r.ratio_error_after_noiseless:+.3%} | "
                             f"{r.ratio_error_after_two_steps:+.3%} | {r.ratio_reference_epsilon:.4f} | "
                             f"{r.ratio_reference_ratio:.4f} → {r.ratio_run_ratio:.4f} | {r.twin_slope_m * 1e3:.2f}, "
                             f"{r.ratio_slope_m * 1e3:.2f}, {r.ratio_plant_slope_m * 1e3:.2f} | "
                             f"{r.ratio_slope_error:+.2%} | {r.ratio_epsilon_drive_after:.4f} |")
            lines += ["", f"Model-ratio step, at {r0.gauge}: after one step "
                          + ", ".join(f"{e:+.3%} (ε {t:g})" for e, t in zip(ratio.ratio_error_after_one_step,
                                                                            ratio.target_epsilon))
                          + f"; {int(ratio.ratio_within_target.sum())} of {len(ratio)} within {TARGET:.1%}; after a "
                          f"second (secant) step "
                          + ", ".join(f"{e:+.3%}" for e in ratio.ratio_error_after_two_steps) + "."]
        lines += ["", f"Run {r0.date} on {r0.machine}, {r0.study_wall_s:.0f} s in all.", ""]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    raise SystemExit(main())
