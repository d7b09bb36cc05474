"""The potential-flow model against the one of commit 736ef25, side by side, on the seed's scene.

The seed's scene (Rayleigh by GM, d = 0.3 m, ε = 0.3, the bundled flume iitb_hr_wallingford;
what ``labwave twin --theory rayleigh --method gm --depth 0.3 --epsilon 0.3`` runs), through
:func:`labwave.twin.run.run_twin` with the potential model forced, at the default tolerance (1 %)
and at 1e-3, sized as the twin sizes it. The reference model runs from a git worktree of commit
736ef25 (made with ``git worktree add --detach`` where ``--old`` does not exist), each run in a
fresh process with that tree first on ``sys.path``; this tree's runs are made the same way. The
two alternate (old then new, then new then old, ...), and SGN runs once per round at its
default tolerance. The compiled kernels are loaded before the timing starts (``wall_s``, ``cpu_s``: the
run alone), and so is xarray's lazy import of dask (:data:`WARM_XARRAY`); ``process_s`` is the whole
fresh process (Python's start, imports, kernels, the run), ``preload_s`` its part before the run.

First, once, a converged run of this tree (6 points per depth, 8 levels, CFL 0.5: the law puts its
grid error at 5e-5), whose main-pulse amplitude at the last gauge (80 d) is the converged answer.

Prints, per run, the wall and CPU (process) time, the grid (nodes × levels) and steps, the
main pulse's amplitude at 80 d over A and its error against the converged answer (with the error
the sizing predicts for this tree's run: grid, levels and time step,
:func:`labwave.twin.sizing.potential_settings`), the largest gauge difference from the old model's run of
the same round and tolerance over A, and the process's peak resident memory (the whole Python
process); then the old/new ratios of each round, the new model at 1e-3 against SGN at 1 %, and
the load (1-minute average, os.getloadavg) at each run. Writes docs/benchmarks/potential_speed.csv.
Takes about 5 minutes on an idle 2-core machine (the old model at 1e-3 about 16 s a run).

    python -m benchmarks.potential_speed [--rounds 2] [--old /tmp/potential_old]
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

from benchmarks._common import REPO, SEED_DEPTH, SEED_EPSILON, SEED_FLUME, TIMINGS, parser, seed_scene, write_csv
from labwave.twin.scene import make_scene
from labwave.twin.sizing import sized_resolution

OLD_COMMIT = "736ef25"
TOLERANCES = (1e-2, 1e-3)
WARM_XARRAY = True
"""Make one xarray Variable before the timing starts: xarray's first one imports dask where it is
installed (about 0.6 s, the same in every model and tree); the process's whole time is ``process_s``."""
REFERENCE_PPD = 6.0
"""Points per depth of the converged run (the law puts its grid error at 5e-5)."""
REFERENCE_LEVELS = 8
"""Chebyshev levels of the converged run (their measured error is within 7e-5)."""
REFERENCE_CFL = 0.5
"""Courant number of the converged run (the grid law's)."""

RUNNER = """
import time
import json, resource, sys
import numpy as np
from labwave.flume import load_flume
from labwave.twin.fd import FixedWall
from labwave.twin.potential import PotentialFlume
from labwave.twin.run import run_twin
from labwave.twin.scene import make_scene

from labwave.analysis.pulse import main_pulse
try:
    from labwave.twin import _potential_kernels
except ImportError:                                   # the old model has no compiled kernels
    _potential_kernels = None

flume, depth, epsilon, tolerance, model, out, resolution = sys.argv[1:8]
scene = make_scene(load_flume(flume), "rayleigh", "gm", float(depth), float(epsilon), tolerance=float(tolerance),
                   resolution=None if resolution == "sized" else float(resolution))
warm = PotentialFlume(3.0, 0.3, 25, 8, FixedWall(0.0))
warm.rates(0.0, np.zeros(25), np.zeros(25))                                   # kernels loaded
if _potential_kernels is not None and hasattr(_potential_kernels, "sample"):
    _potential_kernels.sample(np.zeros((1, 8)), np.ones((1, 1)), 6, np.empty((1, 1)))
if hasattr(warm, "advance"):                                                  # the compiled loop
    from labwave.twin.losses import BoundaryLayer
    warm.set_losses(BoundaryLayer.for_step(1e-6, 0.6, 0.01))
    warm.advance(2, 0.01, np.arange(3) * 0.01, np.full((3, 1), 3.0), np.zeros((1, 3)), np.zeros((3, 5)), [1], [1])
preloaded = time.time() - float(sys.argv[8])        # the process until here: imports, kernels
if sys.argv[9] == "warm":                                    # xarray's first Variable imports dask (~0.6 s)
    import xarray
    xarray.Dataset({"x": ("t", np.zeros(2))})
cpu, wall = time.process_time(), time.perf_counter()
ds = run_twin(scene, model, progress=False, **json.loads(sys.argv[10]))
wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
np.save(out, ds.eta.values)
a_last = main_pulse(ds.time.values, ds.eta.values[-1].astype(float)).amplitude / scene.wave.amplitude
print(json.dumps(dict(wall_s=wall, cpu_s=cpu, preload_s=preloaded, amplitude=scene.wave.amplitude, a_last=a_last,
                      nodes=int(ds.attrs.get("nodes", 0)),
                      levels=int(ds.attrs.get("levels", 0)), steps=int(ds.attrs.get("steps", 0)),
                      cfl=float(ds.attrs.get("cfl", "nan")),
                      resolution=float(ds.attrs["resolution"]), energy_error=float(ds.attrs.get("energy_error", "nan")),
                      peak_rss_mib=resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0)))
"""


def old_tree(path: Path) -> Path:
    """The worktree of :data:`OLD_COMMIT` at ``path``, made there when it does not exist."""
    if not (path / "labwave" / "twin" / "potential.py").exists():
        subprocess.run(["git", "-C", str(REPO), "worktree", "add", "--detach", str(path), OLD_COMMIT], check=True)
    return path


def run_once(tree: Path, tolerance: float, model: str, out: Path, resolution: float | None = None,
             **options) -> dict:
    """One twin run in a fresh process importing labwave from ``tree``; its figures and gauges
    (sized for ``tolerance`` unless ``resolution`` is given; ``options`` go to the model)."""
    env = dict(os.environ, PYTHONPATH=str(tree))
    load = os.getloadavg()[0]
    started = time.time()
    done = subprocess.run([sys.executable, "-c", RUNNER, SEED_FLUME, str(SEED_DEPTH), str(SEED_EPSILON),
                           str(tolerance), model, str(out), "sized" if resolution is None else str(resolution),
                           repr(started), "warm" if WARM_XARRAY else "cold", json.dumps(options)],
                          cwd=tree, env=env, capture_output=True, text=True, check=False)
    if done.returncode:
        raise RuntimeError(f"{model} run in {tree} failed:\n{done.stderr}")
    row = json.loads(done.stdout.strip().splitlines()[-1])
    row["process_s"] = time.time() - started
    row["load_1min"] = load
    row["eta"] = np.load(out)
    return row


def main(argv=None):
    ap = parser(__doc__)
    ap.add_argument("--rounds", type=int, default=2, help="rounds of (old, new) pairs at each tolerance")
    ap.add_argument("--old", type=Path, default=Path("/tmp/potential_old"),
                    help=f"worktree of commit {OLD_COMMIT} (made if missing)")
    args = ap.parse_args(argv)
    trees = {"old": old_tree(args.old.resolve()), "new": REPO}
    scene = seed_scene()
    predicted = {tol: sized_resolution("potential", tol, make_scene(scene.flume, "rayleigh", "gm", SEED_DEPTH,
                                                                     SEED_EPSILON, tolerance=tol))[2]
                 for tol in TOLERANCES}
    rows = []

    def row(k, model, tolerance, r, difference, reference):
        error = r["a_last"] / reference - 1.0
        rows.append(dict(round=k, model=model, tolerance=tolerance, wall_s=r["wall_s"], cpu_s=r["cpu_s"],
                         process_s=r["process_s"], preload_s=r.get("preload_s", float("nan")),
                         nodes=r["nodes"], levels=r["levels"], steps=r["steps"], cfl=r["cfl"],
                         crest_80d_over_a=float(np.nanmax(r["eta"][-1])) / r["amplitude"],
                         a_80d_over_a=r["a_last"], error_vs_converged=error,
                         predicted_error=predicted[tolerance] if model == "potential_new" else float("nan"),
                         max_gauge_difference_over_a=difference, energy_error=r["energy_error"],
                         peak_rss_mib=r["peak_rss_mib"], load_1min=r["load_1min"]))
        print(f"round {k} tol {tolerance:g} {model}: wall {r['wall_s']:6.2f} s, cpu {r['cpu_s']:6.2f} s, "
              f"process {r['process_s']:6.2f} s (imports and kernels {r.get('preload_s', float('nan')):.2f} s), "
              f"{r['nodes']} x {r['levels']}, {r['steps']} steps (CFL {r['cfl']:g}), A(80 d)/A {r['a_last']:.6f} "
              f"({error:+.2e} from the converged run), peak RSS {r['peak_rss_mib']:.0f} MiB, "
              f"load {r['load_1min']:.1f}", flush=True)

    with tempfile.TemporaryDirectory() as tmp:
        ref = run_once(REPO, 1e-3, "potential", Path(tmp) / "reference.npy", resolution=REFERENCE_PPD,
                       levels=REFERENCE_LEVELS, cfl=REFERENCE_CFL)
        reference = ref["a_last"]
        print(f"converged run ({REFERENCE_PPD:g} points per depth, {ref['levels']} levels): A(80 d)/A {reference:.6f}, "
              f"wall {ref['wall_s']:.1f} s", flush=True)
        for k in range(args.rounds):
            for tolerance in TOLERANCES:
                runs = {}
                for version in (("old", "new") if k % 2 == 0 else ("new", "old")):
                    runs[version] = run_once(trees[version], tolerance, "potential", Path(tmp) / f"{version}.npy")
                a = runs["old"]["amplitude"]
                difference = float(np.nanmax(np.abs(runs["new"]["eta"] - runs["old"]["eta"]))) / a
                for version in ("old", "new"):
                    row(k, f"potential_{version}", tolerance, runs[version],
                        difference if version == "new" else 0.0, reference)
                print(f"round {k} tol {tolerance:g}: old/new wall {runs['old']['wall_s'] / runs['new']['wall_s']:.2f}, "
                      f"cpu {runs['old']['cpu_s'] / runs['new']['cpu_s']:.2f}; max |new - old| / A = {difference:.2e}; "
                      f"new within {abs(runs['new']['a_last'] / reference - 1.0):.2e} of the converged A(80 d) "
                      f"(predicted error {predicted[tolerance]:.1e})", flush=True)
            r = run_once(REPO, 1e-2, "sgn", Path(tmp) / "sgn.npy")
            row(k, "sgn", 1e-2, r, float("nan"), reference)
    table = pd.DataFrame(rows)
    for tolerance in TOLERANCES:
        sel = table[table.tolerance == tolerance]
        old, new = sel[sel.model == "potential_old"], sel[sel.model == "potential_new"]
        print(f"tol {tolerance:g}: old/new wall ratio per round {np.round(old.wall_s.values / new.wall_s.values, 2)}, "
              f"cpu {np.round(old.cpu_s.values / new.cpu_s.values, 2)}, "
              f"whole process {np.round(old.process_s.values / new.process_s.values, 2)}")
    sgn = table[table.model == "sgn"].wall_s.values
    new_fine = table[(table.model == "potential_new") & (table.tolerance == 1e-3)].wall_s.values
    print(f"new at 1e-3 / SGN at 1 % wall per round {np.round(new_fine / sgn, 2)}")
    write_csv(table.round(dict(wall_s=3, cpu_s=3, process_s=3, preload_s=3, crest_80d_over_a=6, a_80d_over_a=6, peak_rss_mib=1, load_1min=2)),
              TIMINGS / "potential_speed.csv")


if __name__ == "__main__":
    main()
