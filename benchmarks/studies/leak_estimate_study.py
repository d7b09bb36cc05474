"""Does ``labwave analyse --drive`` recover a known gap? Twin-made recordings with gaps, read back.

Recordings: the seed's drive (Rayleigh by GM, d = 0.3 m, ε = 0.3 unless ``--epsilon``)
on the bundled flume, gauges at 10 d and 30 d, made by the twin with the leak model
and the boundary layers at gaps of 2, 5 and 10 mm: SGN at 4 cells per depth, and
(``--potential``) the potential model at 3 points per depth — a different model from
the SGN twin the estimate reads back through. 0.1 mm of Gaussian noise is added.
Each is estimated by :func:`labwave.twin.leak_estimate.estimate_leak` (SGN twin at
gaps 0, 4, 8, 16 mm).

Writes docs/validation/leak_estimate_study.csv. Usage (≈ 3 min; + 5 min with --potential):
  nice python -m benchmarks.studies.leak_estimate_study --potential
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np
import pandas as pd

from benchmarks._common import SEED_FLUME, VALIDATION, parser, write_csv
from labwave.flume import load_flume
from labwave.theory import get_theory
from labwave.twin.leak_estimate import estimate_leak
from labwave.twin.run import run_twin
from labwave.twin.scene import make_scene
from labwave.wavemaker import build_programme, write_drive_file

OUT = VALIDATION / "leak_estimate_study.csv"


def main(argv=None):
    ap = parser(__doc__)
    ap.add_argument("--epsilon", type=float, default=0.3)
    ap.add_argument("--depth", type=float, default=0.3)
    ap.add_argument("--gaps", type=float, nargs="+", default=[0.002, 0.005, 0.01])
    ap.add_argument("--potential", action="store_true", help="also a potential-flow recording at 5 mm")
    args = ap.parse_args(argv)
    flume = load_flume(SEED_FLUME)
    d, eps = args.depth, args.epsilon
    rng = np.random.default_rng(17)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        drive = write_drive_file(build_programme(flume, get_theory("rayleigh").from_epsilon(d, eps), "gm"),
                                 Path(tmp) / "drive.csv")
        cases = [("sgn", g, 4.0) for g in args.gaps] + ([("potential", 0.005, 3.0)] if args.potential else [])
        for model, gap, res in cases:
            scene = make_scene(flume, "rayleigh", "gm", d, eps, gap=gap, drive=drive,
                               gauges=[("WG1", 10 * d), ("WG2", 30 * d)], tolerance=1.0)
            ds = run_twin(scene, model, progress=False, resolution=res, leak=True)
            ds["eta"] = ds["eta"] + 1e-4 * rng.standard_normal(ds["eta"].shape)
            est = estimate_leak(ds, drive, flume)
            row = dict(recording=model, epsilon=eps, true_gap_m=gap, **{k: v for k, v in est.items()
                                                                       if not isinstance(v, list)})
            row["error_rel"] = est["leak_gap_m"] / gap - 1.0
            rows.append(row)
            print({k: (round(v, 5) if isinstance(v, float) else v) for k, v in row.items()}, flush=True)
    write_csv(pd.DataFrame(rows), OUT)


if __name__ == "__main__":
    main()
