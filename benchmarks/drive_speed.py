"""Time to build (and limit-check) the seed's whole set of drive programmes.

4 theories × 2 methods × ε ∈ {0.1, 0.3, 0.6} at d = 0.3 m on the bundled flume,
each a full five-phase programme at the controller rate, checked against the
limits (the largest feasible ε, a bisection, is timed apart). Prints the figures
and writes docs/benchmarks/drive_speed.csv. Takes a few seconds.

    python -m benchmarks.drive_speed
"""

import time

import pandas as pd

from benchmarks._common import SEED_FLUME, TIMINGS, parser, write_text
from labwave.flume import load_flume
from labwave.wavemaker import build_programme, max_feasible_epsilon, violations
from labwave.theory import get_theory

THEORIES = ("boussinesq", "rayleigh", "grimshaw", "fenton")
METHODS = ("gm", "mmtm")
EPSILONS = (0.1, 0.3, 0.6)


def build_all(flume):
    out = []
    for th in THEORIES:
        for m in METHODS:
            for e in EPSILONS:
                p = build_programme(flume, get_theory(th).from_epsilon(0.3, e), m)
                out.append((th, m, e, p, violations(p)))
    return out


def main(argv=None):
    parser(__doc__).parse_args(argv)
    flume = load_flume(SEED_FLUME)
    build_all(flume)  # warm caches of imports
    best = []
    for _ in range(5):
        t0 = time.perf_counter()
        rows = build_all(flume)
        best.append(time.perf_counter() - t0)
    wall = min(best)
    t0 = time.perf_counter()
    feas = max_feasible_epsilon(flume, "rayleigh", "gm", 0.5, resolution=1e-4)
    feas_s = time.perf_counter() - t0
    print(f"{len(rows)} programmes (4 theories x 2 methods x 3 eps, {rows[0][3].t.size}+ samples each, "
          f"limit-checked): best of 5 = {wall * 1e3:.1f} ms ({wall / len(rows) * 1e3:.2f} ms each)")
    print(f"largest feasible eps for rayleigh/gm at d = 0.5 m (bisection to 1e-4): {feas:.4f} in {feas_s * 1e3:.0f} ms")
    table = pd.DataFrame([{"theory": th, "method": m, "epsilon": e, "stroke_m": f"{p.trajectory.stroke:.6f}",
                           "peak_velocity_m_s": f"{abs(p.velocity).max():.5f}",
                           "peak_acceleration_m_s2": f"{abs(p.acceleration).max():.4f}",
                           "violations": ";".join(x["limit"] for x in v)} for th, m, e, p, v in rows])
    # the table, a blank line, then the timing (the file's layout)
    write_text(TIMINGS / "drive_speed.csv", table.to_csv(index=False) + f"\nall_24_programmes_s,{wall:.4f}\n")


if __name__ == "__main__":
    main()
