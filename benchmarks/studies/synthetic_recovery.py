"""How well the analysis recovers a synthetic recording's truth, over many noise seeds.

The scene: the IIT Bombay flume (gauges at 10d, 30d, 50d, 80d, d = 0.3 m),
Rayleigh profile decaying as Keulegan, trailing trough a'/A = 0.05, 1 mm noise, 5 mm
calibration offset, 0.5 % dropouts. For each ε it writes N recordings (seeds 0..N-1),
ingests and analyses them, and prints the mean, standard deviation and largest error of
the amplitude [%], a'/A [-], and celerity [%] (crests and cross-correlation).
The figures of docs/analysis.md come from ``python -m benchmarks.studies.synthetic_recovery``
(writes nothing; ≈ 1 min at the default 15 seeds).
"""

from __future__ import annotations

import tempfile
import warnings
from pathlib import Path

import numpy as np

from benchmarks._common import SEED_FLUME, parser
from labwave.analysis import analyse
from labwave.errors import LabwaveWarning
from labwave.gauges.ingest import read_gauge_file
from labwave.gauges.synthetic import write_synthetic_recording


def main(argv=None):
    ap = parser(__doc__)
    ap.add_argument("--seeds", type=int, default=15, help="noise seeds per ε (default 15)")
    args = ap.parse_args(argv)
    warnings.simplefilter("ignore", LabwaveWarning)
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "s.txt"
        for eps in (0.1, 0.3, 0.6):
            ea, et, ec = [], [], []
            for seed in range(args.seeds):
                truth = write_synthetic_recording(path, force=True, epsilon=eps, seed=seed, noise=0.001,
                                                  offset=0.005, dropout=0.005, trailing_ratio=0.05)
                res = analyse(read_gauge_file(path, SEED_FLUME))
                g = res.gauges
                ea.append(100 * (g["amplitude_m"].to_numpy() / truth.amplitude - 1))
                et.append(g["trailing_ratio"].to_numpy() - truth.trailing_ratio)
                run = res.runs[0]
                ec.append([100 * (run["celerity_m_s"] / truth.celerity - 1),
                           100 * (run["celerity_xcorr_m_s"] / truth.celerity - 1)])
            ea, et, ec = np.array(ea), np.array(et), np.array(ec)
            print(f"eps {eps}: amplitude error mean {ea.mean():+.3f} %, sd {ea.std():.3f} %, largest "
                  f"{np.abs(ea).max():.3f} % of {ea.size} gauges; a'/A error mean {et.mean():+.4f}, sd "
                  f"{et.std():.4f}, largest {np.abs(et).max():.4f}; celerity largest error crests "
                  f"{np.abs(ec[:, 0]).max():.3f} %, cross-correlation {np.abs(ec[:, 1]).max():.3f} % "
                  f"of {len(ec)} runs")


if __name__ == "__main__":
    main()
