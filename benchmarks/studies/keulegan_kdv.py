"""Keulegan's law from the damped KdV equation, set beside eq. 32 and beside SGN: bug or physics?

The damped KdV equation (:mod:`labwave.twin.verification.damped_kdv`) carries the same laminar
wall stress as the fast models (√ν ∂ₜ^½ u × (1 + 2d/B)) in its weakly nonlinear
limit, with nothing of SGN's code. For a KdV soliton placed at ε = A/d, it measures
over 80 d and 320 d:

* the crest's loss against eq. 32 (from the crest at the start, over the crest's path);
* the slope of (A/d)^(−1/4) against x/d over the second half, against Keulegan's k,
  for the crest and for the amplitude of the sech² with the wave's energy ∫η²;
* the shelf behind the soliton (mean η 8–12 widths behind the crest) against the
  mass balance of Knickerbocker & Newell (1980) for a soliton that has left its shelf
  behind: h_s = −(dM/dt)/(c₀A/2d) with the adiabatic dA/dt, i.e. h_s = 16 k_a d (A/d)^(−1/4)/√3;
  and how far the soliton has moved from where it started in the frame of the shelf
  (``frame_travel_widths``: (c − c₀) t in soliton widths 1/κ) — K&N's soliton follows the
  adiabatic law once it has outrun its shelf;

each with the half-derivative in the moving frame (``frame``: the Fourier multiplier
(−ic₀k)^½, Ott & Sudan's form) and in time at a fixed place (``memory``: the fast
models' exponential sum). SGN's placed wave (:func:`labwave.twin.verification.keulegan.placed_wave_damping`,
Rayleigh's wave at 6 cells per depth, 40 d of still water either side) is run for the
same ε and distances, so that SGN/KdV can be followed as ε → 0.

Writes docs/validation/keulegan_kdv.csv. Usage (2 shared cores: KdV 1–20 s a run,
SGN 10–60 s):
  nice python -m benchmarks.studies.keulegan_kdv
  nice python -m benchmarks.studies.keulegan_kdv --epsilons 0.05 --no-sgn
"""

from __future__ import annotations

import math
import time

import numpy as np
import pandas as pd

from benchmarks._common import VALIDATION, parser, write_csv
from labwave.theory.damping import keulegan_amplitude, keulegan_rate
from labwave.twin.verification.damped_kdv import adiabatic_rate, damped_kdv_soliton

OUT = VALIDATION / "keulegan_kdv.csv"
DEPTH = 0.3
WIDTH = 1.0
NU = 1.0e-6
EPSILONS = (0.025, 0.05, 0.1, 0.3)
DISTANCES = (10.0, 80.0, 320.0)


def _row(model, eps, walls, width, distance, start, path_x, path_a, wall_s, energy=None, shelf=None):
    """One CSV row from a crest path (x from the start [m], crest [m]) cut at ``distance`` depths."""
    path_x, path_a = np.asarray(path_x, dtype=float), np.asarray(path_a, dtype=float)
    cut = path_x <= distance * DEPTH * (1 + 1e-9)
    if not cut.all():          # end the path at the distance (interpolated), records before it kept
        end = distance * DEPTH
        path_a = np.append(path_a[cut], np.interp(end, path_x, path_a))
        energy = None if energy is None else np.append(np.asarray(energy)[cut], np.interp(end, path_x, energy))
        shelf = None if shelf is None else np.append(np.asarray(shelf)[cut], np.interp(end, path_x, shelf))
        path_x = np.append(path_x[cut], end)
    k = keulegan_rate(DEPTH, width, NU)
    keul = 1.0 - keulegan_amplitude(start, path_x[-1], DEPTH, width, NU) / start
    loss = 1.0 - path_a[-1] / start
    xs = path_x / DEPTH
    half = xs >= 0.5 * xs[-1] - 1e-9
    if half.sum() < 2:         # too few records in the second half: from the start
        half = np.ones_like(xs, dtype=bool)
    slope = float(np.polyfit(xs[half], (path_a[half] / DEPTH) ** -0.25, 1)[0])
    row = dict(model=model, epsilon=eps, walls=walls, distance_depths=distance, x_over_d=round(xs[-1], 3),
               start_amplitude=start, loss=loss, keulegan_loss=keul, ratio=loss / keul,
               slope_ratio=slope / k, energy_slope_ratio=float("nan"), shelf_over_A=float("nan"),
               shelf_theory_over_A=float("nan"), frame_travel_widths=float("nan"), wall_s=round(wall_s, 1))
    if energy is not None:
        e_slope = float(np.polyfit(xs[half], (np.asarray(energy)[half] / DEPTH) ** -0.25, 1)[0])
        row["energy_slope_ratio"] = e_slope / k
    if shelf is not None:
        a_end = path_a[-1]
        # how far the soliton has outrun its shelf (still in the c₀ frame): (c/c₀ − 1) x / (c/c₀) in widths 1/κ
        travel = 0.5 * eps * xs[-1] * DEPTH / (1 + 0.5 * eps)
        row["frame_travel_widths"] = travel * math.sqrt(3 * eps * DEPTH / (4 * DEPTH ** 3))
        row["shelf_over_A"] = float(shelf[-1] / a_end)
        row["shelf_theory_over_A"] = 16.0 * adiabatic_rate(DEPTH, width, NU) * DEPTH * (a_end / DEPTH) ** -0.25 \
            / math.sqrt(3.0) / a_end
    return row


def kdv_rows(eps: float, distances, half_derivative: str, walls: str) -> list[dict]:
    """One damped KdV run to the longest distance; a row for each distance (its path cut there)."""
    width = WIDTH if walls == "walls" else math.inf
    t0 = time.perf_counter()
    longest = max(distances)
    r = damped_kdv_soliton(eps, DEPTH, width, nu=NU, distance_depths=longest, half_derivative=half_derivative,
                           records=int(longest / 5) + 1)
    wall = time.perf_counter() - t0
    return [_row(f"kdv-{half_derivative}", eps, walls, width, dist, r.amplitude[0], r.distance, r.amplitude,
                 wall, energy=r.energy_amplitude, shelf=r.shelf) for dist in distances]


def sgn_rows(eps: float, distances, walls: str) -> list[dict]:
    """One SGN placed-wave run to the longest distance (crest every ~10 d); a row for each distance."""
    from labwave.twin.verification.keulegan import placed_wave_damping

    width = WIDTH if walls == "walls" else math.inf
    longest = max(distances)
    r = placed_wave_damping("sgn", eps, DEPTH, width, nu=NU, resolution=6.0, distance_depths=longest,
                            margin_depths=40.0, stations=int(longest / 10) - 1)
    xs = [0.0] + [p[0] for p in r.path]
    amps = [r.start_amplitude] + [p[1] for p in r.path]
    return [_row("sgn", eps, walls, width, dist, r.start_amplitude, xs, amps, r.wall_s) for dist in distances]


def main(argv=None):
    ap = parser(__doc__)
    ap.add_argument("--epsilons", type=float, nargs="+", default=list(EPSILONS))
    ap.add_argument("--distances", type=float, nargs="+", default=list(DISTANCES))
    ap.add_argument("--walls", nargs="+", default=["walls", "bed"], choices=["walls", "bed"])
    ap.add_argument("--no-sgn", action="store_true", help="damped KdV only")
    args = ap.parse_args(argv)
    old = pd.read_csv(OUT) if OUT.exists() else None
    rows = []
    dists = sorted(args.distances)
    for eps in args.epsilons:
        for walls in args.walls:
            jobs = [("kdv-frame", lambda: kdv_rows(eps, dists, "frame", walls)),
                    ("kdv-memory", lambda: kdv_rows(eps, dists, "memory", walls))]
            if not args.no_sgn:
                jobs.append(("sgn", lambda: sgn_rows(eps, dists, walls)))
            for model, job in jobs:
                new = job()
                for r in new:
                    print({k: (round(v, 4) if isinstance(v, float) else v) for k, v in r.items()}, flush=True)
                rows += new
                if old is not None:   # keep what this invocation does not remeasure
                    redone = np.isclose(old.distance_depths.to_numpy()[:, None], np.array(dists)[None, :]).any(axis=1)
                    old = old[~((old.model == model) & np.isclose(old.epsilon, eps) & (old.walls == walls) & redone)]
                frame = pd.DataFrame(rows) if old is None else pd.concat([old, pd.DataFrame(rows)])
                write_csv(frame.sort_values(["walls", "epsilon", "distance_depths", "model"]), OUT)


if __name__ == "__main__":
    main()
