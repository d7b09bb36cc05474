"""labwave optimise on the seed's flume: the optimised drive against the eight theory drives, and its cost.

    nice python -m benchmarks.studies.optimise_study                 # ε = 0.3: ≈ 30 min on 2 busy cores
    nice python -m benchmarks.studies.optimise_study --epsilon 0.6

Runs labwave.tuning.optimise.optimise_drive for --theory/--method (default Fenton by GM,
the purest theory drive in potential flow: docs/validation/potential_validation.md) at
d = 0.3 m with its default stage (the potential twin at 3 points per depth, 16 runs), then
the eight theory/method drives in the same twin, and (--check-ppd 4) the optimum and the
best theory drive once more at 4 points per depth, so that an optimum that exploits the
grid's own error shows.
Prints the table (amplitude error at 10 d, tail ratio = max |η| behind the pulse at 80 d
over the crest, labwave.analysis's a′/A at 80 d, NaN below its 0.2 % floor), the targets
(tail ratio at most a third of the best theory drive's, amplitude at 10 d within 1 %) and
the wall time against the 30 min target. Writes docs/validation/optimise_eps<ε>.csv and
docs/figures/optimise_eps<ε>.png.
"""

from __future__ import annotations

import math

import pandas as pd

from benchmarks._common import DOCS, SEED_FLUME, VALIDATION, machine, parser, save_png, today, write_csv
from labwave.flume import load_flume
from labwave.plots import plot_optimisation
from labwave.tuning.optimise import DEFAULT_STAGES, evaluate_drive, evaluate_theories, optimise_drive


def main(argv=None):
    ap = parser(__doc__)
    ap.add_argument("--epsilon", type=float, default=0.3)
    ap.add_argument("--theory", default="fenton")
    ap.add_argument("--method", default="gm")
    ap.add_argument("--modes", type=int, default=5)
    ap.add_argument("--stages", default=",".join(f"{p:g}:{n}" for p, n in DEFAULT_STAGES),
                    help="points-per-depth:runs of each stage")
    ap.add_argument("--check-ppd", type=float, default=4.0,
                    help="also run the optimum and the best theory drive at this resolution (0: no check)")
    args = ap.parse_args(argv)
    stages = [(float(a), int(b)) for a, b in (part.split(":") for part in args.stages.split(","))]
    flume = load_flume(SEED_FLUME)
    result = optimise_drive(flume, args.theory, args.method, 0.3, args.epsilon, modes=args.modes, stages=stages,
                            log=lambda line: print(line, flush=True))
    table = result.table()
    print(table[["drive", "epsilon_drive", "amplitude_error_10d", "tail_ratio_80d", "trailing_ratio_80d"]]
          .to_string(index=False, float_format=lambda v: f"{v:.3g}"))
    best = result.best_theory
    opt = result.optimised
    ratio = opt.tail_ratio / best.tail_ratio
    print(result.message)
    print(f"target: tail ratio ≤ 1/3 of the best theory drive's ({best.label}): {ratio:.2f} "
          f"({'met' if ratio <= 1 / 3 else 'NOT met'}); amplitude at 10 d within 1 %: {opt.amplitude_error:+.3%} "
          f"({'met' if abs(opt.amplitude_error) <= 0.01 else 'NOT met'})")
    print(f"one optimisation (search {sum(s['evaluations'] for s in result.stages)} runs, baseline 8 runs): "
          f"{result.wall_s / 60:.1f} min (target ≤ 30 min): "
          + "; ".join(f"stage {k + 1} {s['evaluations']} runs at {s['points_per_depth']:g} ppd in {s['wall_s']:.0f} s"
                      for k, s in enumerate(result.stages)))
    if args.check_ppd:
        fine_opt = evaluate_drive(flume, opt.theory, opt.method, 0.3, args.epsilon, opt.epsilon_drive,
                                  opt.coefficients, resolution=args.check_ppd)
        fine_best = evaluate_theories(flume, 0.3, args.epsilon, args.check_ppd, drives=((best.theory, best.method),))[0]
        print(f"check at {args.check_ppd:g} points per depth: optimised tail ratio {fine_opt.tail_ratio:.2e}, "
              f"amplitude at 10 d {fine_opt.amplitude_error:+.3%}; {fine_best.label} {fine_best.tail_ratio:.2e}, "
              f"{fine_best.amplitude_error:+.3%}; ratio {fine_opt.tail_ratio / fine_best.tail_ratio:.2f}")
        checks = pd.DataFrame([{**fine_opt.as_dict(), "drive": f"optimised (check at {args.check_ppd:g})"},
                               {**fine_best.as_dict(), "drive": f"{fine_best.label} (check at {args.check_ppd:g})"}])
        table = pd.concat([table, checks], ignore_index=True)
    table["ratio_to_best_theory"] = table["tail_ratio_80d"] / best.tail_ratio
    table["epsilon"] = args.epsilon
    table["wall_s_total"] = result.wall_s
    table["machine"] = machine()
    table["date"] = today()
    tag = f"{args.epsilon:g}" + ("" if (args.theory, args.method) == ("fenton", "gm") else
                                 f"_{args.theory}_{args.method}")
    write_csv(table, VALIDATION / f"optimise_eps{tag}.csv")
    save_png(plot_optimisation(result), DOCS / "figures" / f"optimise_eps{tag}.png")
    return 0 if (ratio <= 1 / 3 and abs(opt.amplitude_error) <= 0.01 and math.isfinite(ratio)) else 1


if __name__ == "__main__":
    main()
