"""The closed loop (labwave correct) on a synthetic lab at ε = 0.1, 0.3, 0.6 for two theories, and its cost.

    nice python -m benchmarks.studies.correction_study            # ≈ 5 min on 2 shared cores

The "lab" is the potential-flow twin (2-D, the inviscid truth) at --lab-ppd points per
depth, on the seed's flume cut to its first gauge (WG1, 10 d), with an effect no twin
contains: its gauges read --response (0.93) of the surface, and (--paddle-gain) its
piston may make less than the demanded excursion. The correction takes its slope from
--model: by default the twin's choice for the cut scene (labwave.tuning.correct's
default: the potential model at 1 %, without the lab's effect); --model sgn takes the
1-D SGN model's, so that the lab differs from it also by the 2-D flow. For each case the loop runs drive → lab → correct three times
and prints the first gauge's amplitude error before correction, after one step and
after two (targets: 1 % and 0.3 %).

Cost: one correction step (the two SGN sensitivity runs and the rest) against one twin
run of the seed's whole scene (gauges to 80 d) by the model the twin chooses at 1 %
(the potential model) and by SGN (target: a step ≤ 10 twin runs). Writes
docs/validation/correction_study.csv.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import pandas as pd

from benchmarks._common import SEED_FLUME, VALIDATION, machine, parser, today, write_csv
from labwave.flume import load_flume
from labwave.tuning import correct_drive, synthetic_lab, tuned_programme, write_correction
from labwave.twin import make_scene, run_twin
from labwave.wavemaker import write_drive_file

OUT = VALIDATION / "correction_study.csv"
CASES = [(eps, theory, method) for eps in (0.1, 0.3, 0.6) for theory, method in (("rayleigh", "gm"),
                                                                                  ("grimshaw", "gm"))]


def main(argv=None):
    ap = parser(__doc__)
    ap.add_argument("--response", type=float, default=0.93, help="fraction of the surface the lab's gauges read")
    ap.add_argument("--paddle-gain", type=float, default=1.0, help="fraction of the demand the lab's piston makes")
    ap.add_argument("--lab-model", default="potential", help="the model standing in for the lab's water")
    ap.add_argument("--lab-ppd", type=float, default=3.0, help="its resolution")
    ap.add_argument("--epsilon", type=float, nargs="+", default=None, help="only these ε")
    ap.add_argument("--model", default=None, help="the correction's model for its slope (default: the twin's)")
    ap.add_argument("--output", default=str(OUT), help="CSV to write")
    args = ap.parse_args(argv)
    flume = load_flume(SEED_FLUME)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for eps, theory, method in CASES:
            if args.epsilon and eps not in args.epsilon:
                continue
            path = Path(tmp) / f"{theory}_{method}_{eps}_0.csv"
            write_drive_file(tuned_programme(flume, theory, method, 0.3, eps), path)
            errors, steps, drives = [], [], [eps]
            for k in range(3):
                lab = synthetic_lab(path, gauges=[("WG1", 3.0)], response=args.response,
                                    paddle_gain=args.paddle_gain, model=args.lab_model, resolution=args.lab_ppd)
                c = correct_drive(lab, path, model=args.model)
                errors.append(c.measured_error)
                steps.append(c)
                path = Path(tmp) / f"{theory}_{method}_{eps}_{k + 1}.csv"
                write_correction(c, path)
                drives.append(c.epsilon_drive)
            newton = steps[0]
            row = {"epsilon": eps, "case": f"{theory[0].upper()} {method.upper()}", "lab_model": args.lab_model,
                   "lab_losses": lab.attrs.get("lab_losses", ""),
                   "slope_model": newton.sensitivity.model, "slope_resolution": newton.sensitivity.resolution,
                   "lab_ppd": args.lab_ppd, "response": args.response, "paddle_gain": args.paddle_gain,
                   "error_before": errors[0], "error_step1": errors[1], "error_step2": errors[2],
                   "eps_drive_1": drives[1], "eps_drive_2": drives[2],
                   "twin_slope_m": newton.slope, "lab_slope_m": steps[1].slope,
                   "step1_wall_s": newton.wall_s, "sensitivity_wall_s": newton.sensitivity.wall_s,
                   "step2_wall_s": steps[1].wall_s,
                   "pass": abs(errors[1]) <= 0.01 and abs(errors[2]) <= 0.003}
            rows.append(row)
            print(f"ε = {eps:g} {row['case']}: before {errors[0]:+.3%}, after one step {errors[1]:+.3%}, "
                  f"after two {errors[2]:+.4%} (ε_drive {drives[1]:.4f}, {drives[2]:.4f}; slopes twin "
                  f"{newton.slope * 1e3:.1f}, lab {steps[1].slope * 1e3:.1f} mm); step 1 {newton.wall_s:.2f} s",
                  flush=True)
    # the cost of one twin run of the whole seed scene, for the speed target
    costs = {}
    for model in ("potential", "sgn"):
        scene = make_scene(flume, "rayleigh", "gm", 0.3, 0.3)
        t0 = time.perf_counter()
        ds = run_twin(scene, None if model == "potential" else model, progress=False)
        costs[model] = time.perf_counter() - t0
        print(f"one twin run of the seed scene (R GM ε = 0.3, gauges to 80 d): {ds.attrs['model']} at "
              f"{ds.attrs['resolution']:g}: {costs[model]:.2f} s")
    frame = pd.DataFrame(rows)
    frame["twin_run_potential_s"] = costs["potential"]
    frame["twin_run_sgn_s"] = costs["sgn"]
    frame["machine"] = machine()
    frame["date"] = today()
    step = frame["step1_wall_s"].max()
    print(f"slowest correction step {step:.2f} s = {step / costs['potential']:.2f} potential twin runs, "
          f"{step / costs['sgn']:.2f} SGN twin runs of the seed scene (target ≤ 10)")
    print(f"{int(frame['pass'].sum())} of {len(frame)} cases within 1 % after one step and 0.3 % after two")
    write_csv(frame, Path(args.output))


if __name__ == "__main__":
    main()
