"""Did the optimiser exploit the potential model's error? The optimised drive and R GM through SPH.

    nice python -m benchmarks.studies.optimise_sph_check --drive optimised --ny 8   # one run per call
    nice python -m benchmarks.studies.optimise_sph_check --drive "R GM" --ny 8

Reads the optimised drive's ε_drive and shape coefficients from
docs/validation/optimise_eps<ε>.csv (optimise_study's table), runs the drive named by
--drive (``optimised`` or a theory drive such as ``R GM``) through labwave's SPH twin at
--ny particles over the depth on the seed's scene cut to 10 d and 80 d, and measures at
80 d labwave.analysis's a′/A and the tail ratio (max |η| behind the pulse over its crest),
with the amplitude at 10 d, on the record before the reflection from SPH's far wall (one wave
length past the last gauge) is back at 80 d. Appends a row to docs/validation/optimise_sph_check.csv.
The check passes when the optimised drive's a′/A (or, where the analysis finds no trailing
wave, its tail ratio) is below R GM's in the same SPH.
"""

from __future__ import annotations

import dataclasses
import time

import pandas as pd

from benchmarks._common import SEED_FLUME, VALIDATION, machine, parser, today, write_csv
from labwave.analysis.pulse import main_pulse, tail_ratio, trailing_wave
from labwave.flume import load_flume
from labwave.theory import get_theory
from labwave.tuning.shape import parse_coefficients, tuned_trajectory
from labwave.twin import make_scene, run_twin

OUT = VALIDATION / "optimise_sph_check.csv"
NAMES = {"B": "boussinesq", "R": "rayleigh", "G": "grimshaw", "F": "fenton"}


def main(argv=None):
    ap = parser(__doc__)
    ap.add_argument("--epsilon", type=float, default=0.3)
    ap.add_argument("--drive", default="optimised", help="'optimised' or a theory drive such as 'R GM'")
    ap.add_argument("--ny", type=int, default=8)
    ap.add_argument("--keep", help="also write the SPH run's GaugeDataset here (netCDF)")
    args = ap.parse_args(argv)
    flume = load_flume(SEED_FLUME)
    depth, eps = 0.3, args.epsilon
    if args.drive == "optimised":
        table = pd.read_csv(VALIDATION / f"optimise_eps{eps:g}.csv")
        row = table[table["drive"] == "optimised"].iloc[0]
        theory, method = row["theory"], row["method"]
        eps_drive = float(row["epsilon_drive"])
        coefficients = parse_coefficients(str(row["coefficients"]) if isinstance(row["coefficients"], str) else "")
    else:
        letter, method = args.drive.split()
        theory, method, eps_drive, coefficients = NAMES[letter], method.lower(), eps, ()
    scene = make_scene(flume, theory, method, depth, eps, gauges=[("10d", 10 * depth), ("80d", 80 * depth)],
                       resolution=args.ny)
    scene = dataclasses.replace(scene, trajectory=tuned_trajectory(theory, method, depth, eps_drive, coefficients))
    t0 = time.perf_counter()
    ds = run_twin(scene, "sph", progress=False)
    wall = time.perf_counter() - t0
    if args.keep:
        from labwave.gauges.netcdf import write_gauge_dataset

        write_gauge_dataset(ds, args.keep, force=True)
    t = ds["time"].values
    eta10, eta80 = ds["eta"].values
    target = get_theory("exact").from_epsilon(depth, eps)
    # SPH's tank ends one wave length past the last gauge: its reflection is back at 80 d
    # 2 (L − x)/c after the crest; the record is read only before it (less a half-length)
    back = 2.0 * (scene.tank_length - 80 * depth) / target.celerity - target.half_length / target.celerity
    p10, p80 = main_pulse(t, eta10), main_pulse(t, eta80)
    keep = t <= p80.arrival + back
    t, eta10, eta80 = t[keep], eta10[keep], eta80[keep]
    out = {"epsilon": eps, "drive": args.drive, "theory": theory, "method": method, "epsilon_drive": eps_drive,
           "ny": args.ny, "amplitude_error_10d": p10.amplitude / target.amplitude - 1,
           "A80_over_target": p80.amplitude / target.amplitude,
           "trailing_ratio_80d": trailing_wave(t, eta80, p80, horizon=back).ratio,
           "record_after_crest_s": back,
           "tail_ratio_80d": tail_ratio(t, eta80, target), "wall_s": wall, "machine": machine(), "date": today()}
    print(", ".join(f"{k} = {v:.4g}" if isinstance(v, float) else f"{k} = {v}" for k, v in out.items()))
    frame = pd.DataFrame([out])
    if OUT.exists():
        old = pd.read_csv(OUT)
        old = old[~((old["drive"] == args.drive) & (old["ny"] == args.ny) & (old["epsilon"] == eps))]
        frame = pd.concat([old, frame], ignore_index=True)
    write_csv(frame, OUT)


if __name__ == "__main__":
    main()
