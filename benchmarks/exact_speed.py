"""Time per solve of the exact solitary wave (labwave.theory.exact), cold and cached.

For ε = 0.1, 0.3, 0.6, 0.79 (and 0.796, 0.81, 0.825 near the highest wave) at the
default ("full precision") resolution: the wall time of a cold solve (best and
median of several repeats), the time of a repeated (cached) call, the Newton
iterations of the finest level, the spectral tail, and the deviation from the
independent computation in tests/data/reference/exact_solitary_wave.csv where it
has the row. A cold solve is one the solver's caches hold nothing for: repeat k
solves ε (1 − k·1e-12), a new wave to the caches and the same one to 1e-12.
Writes docs/benchmarks/exact_speed.csv. ≈ 10 s.

    python -m benchmarks.exact_speed            # the timings
    python -m benchmarks.exact_speed --modes    # the resolution table behind default_modes()

On a shared machine the best of the repeats is the figure to quote; the median
shows the spread.
"""

import statistics
import sys
import time
import warnings

import pandas as pd

from benchmarks._common import REFERENCE, TIMINGS, parser, write_csv
from labwave.errors import ConvergenceError, LabwaveWarning
from labwave.theory import exact

REFERENCE_WAVES = REFERENCE / "exact_solitary_wave.csv"
EPSILONS = (0.1, 0.3, 0.6, 0.79, 0.796, 0.81, 0.825)
NUDGE = 1e-12
"""Relative step of ε between cold repeats [-] (each repeat is a wave the caches have not seen)."""


def cold(eps, repeats):
    """The solution at ε and the wall times [s] of ``repeats`` cold solves (repeat 0 at ε itself)."""
    times = []
    for k in range(repeats):
        t0 = time.perf_counter()
        sol = exact.solve(eps * (1.0 - k * NUDGE))
        times.append(time.perf_counter() - t0)
        if k == 0:
            first = sol
    return first, times


def cached(eps, repeats=200):
    exact.solve(eps)
    t0 = time.perf_counter()
    for _ in range(repeats):
        exact.solve(eps)
    return (time.perf_counter() - t0) / repeats


def timings():
    ref = pd.read_csv(REFERENCE_WAVES, comment="#").set_index("epsilon") if REFERENCE_WAVES.exists() else None
    rows = []
    print(f"{'eps':>6} {'modes':>6} {'cold best':>10} {'median':>9} {'cached':>9} {'newton':>6} "
          f"{'tail':>8} {'froude':>18} {'dF/F ref':>9} {'dM/M ref':>9}")
    for eps in EPSILONS:
        repeats = 7 if eps <= 0.6 else 3
        sol, times = cold(eps, repeats)
        t_cached = cached(eps)
        dF = dM = float("nan")
        if ref is not None and eps in ref.index:
            dF = sol.froude / ref.loc[eps, "froude"] - 1
            dM = sol.mass / ref.loc[eps, "mass"] - 1
        row = {"epsilon": eps, "modes": sol.modes, "cold_best_ms": 1e3 * min(times),
               "cold_median_ms": 1e3 * statistics.median(times), "cached_us": 1e6 * t_cached,
               "newton_iterations": sol.iterations,
               "spectral_tail": sol.spectral_tail, "froude": sol.froude,
               "froude_rel_dev_ref": dF, "mass_rel_dev_ref": dM}
        rows.append(row)
        print(f"{eps:6.3f} {sol.modes:6d} {row['cold_best_ms']:8.1f}ms {row['cold_median_ms']:7.1f}ms "
              f"{row['cached_us']:7.1f}us {sol.iterations:6d} {sol.spectral_tail:8.1e} "
              f"{sol.froude:18.15f} {dF:9.1e} {dM:9.1e}", flush=True)
    t0 = time.perf_counter()
    eps_max, f_max = exact.fastest_wave()
    print(f"fastest wave: ε = {eps_max:.6f}, F = {f_max:.10f} ({time.perf_counter() - t0:.2f} s)")
    write_csv(pd.DataFrame(rows), TIMINGS / "exact_speed.csv")


def modes_table():
    """Spectral tail against modes: the smallest power of two with tail < 1e-14 is default_modes."""
    warnings.simplefilter("ignore", LabwaveWarning)
    for eps in (0.01, 0.1, 0.12, 0.2, 0.35, 0.4, 0.52, 0.55, 0.64, 0.67, 0.725, 0.74, 0.775, 0.785, 0.8,
                0.805, 0.815, 0.82, 0.825):
        cells = []
        for m in (256, 512, 1024, 2048, 4096, 8192, 16384, 32768, 65536):
            try:
                sol = exact.solve(eps, m)
            except ConvergenceError:     # too few modes for this wave: no discrete solution
                cells.append(f"{m}:fails")
                continue
            cells.append(f"{m}:{sol.spectral_tail:.0e}")
            if sol.spectral_tail < 1e-14:
                break
        print(f"{eps:6.3f} default {exact.default_modes(eps):6d} | " + " ".join(cells), flush=True)


def main(argv=None):
    ap = parser(__doc__)
    ap.add_argument("--modes", action="store_true", help="print the resolution table instead (writes nothing)")
    args = ap.parse_args(argv)
    return modes_table() if args.modes else timings()


if __name__ == "__main__":
    sys.exit(main())
