"""Regenerate the sample gauge files of this folder and their truths (``truth.json``, README table).

Usage: ``python data_samples/make_samples.py [--force]``

Each sample is a synthetic recording (:mod:`labwave.gauges.synthetic`) of the
IIT Bombay flume's four gauges (10d, 30d, 50d, 80d at d = 0.3 m) with the
issue's must-show imperfections: 1 mm noise, a 5 mm calibration offset, 0.5 %
dropouts, quantised to the gauges' 0.1 mm. The truths come from the generator
(the noise-free signal), not from labwave's analysis.

One run (:data:`BINARY_RUN`) is also written as a LabVIEW TDMS file and a MATLAB
.mat file: the same synthetic recording (scene and noise seed) as its .txt, so
all three ingest to the same η (``tests/gauges/test_readers_tdms.py``,
``test_readers_mat.py``). The TDMS file holds volts in single precision (SGL), as
a gauge's conditioning unit at 50 mm/V gives them, with its calibration in the
channels' properties; the .mat file holds a struct ``run`` of double-precision
millimetres and the lab text format's header keys.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

HERE = Path(__file__).resolve().parent

SAMPLES = [
    # file, epsilon, theory, method, trailing ratio, seed
    ("rayleigh_gm_eps0.1.txt", 0.1, "rayleigh", "gm", 0.10, 11),
    ("rayleigh_gm_eps0.3.txt", 0.3, "rayleigh", "gm", 0.05, 12),
    ("fenton_mmtm_eps0.3.txt", 0.3, "fenton", "mmtm", 0.08, 13),
    ("rayleigh_gm_eps0.6.txt", 0.6, "rayleigh", "gm", 0.03, 14),
]
IMPERFECTIONS = dict(noise=0.001, offset=0.005, dropout=0.005)
#: the sample also written as TDMS and MAT, and the TDMS file's calibration [mm/V]
BINARY_RUN = "rayleigh_gm_eps0.3.txt"
TDMS_MM_PER_V = 50.0


def write_binary_twins(force: bool) -> list[str]:
    """Write :data:`BINARY_RUN`'s recording as ``.tdms`` and ``.mat``; return their file names."""
    from labwave.gauges.synthetic import write_synthetic_binary

    name, eps, theory, method, ratio, seed = next(s for s in SAMPLES if s[0] == BINARY_RUN)
    stem = name.removesuffix(".txt")
    out = []
    for suffix in (".tdms", ".mat"):
        write_synthetic_binary(HERE / f"{stem}{suffix}", force=force, mm_per_volt=TDMS_MM_PER_V, epsilon=eps,
                               theory=theory, method=method, trailing_ratio=ratio, seed=seed, run=stem,
                               **IMPERFECTIONS)
        out.append(f"{stem}{suffix}")
    return out


def main(argv=None):
    from labwave.gauges.synthetic import write_synthetic_recording

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--force", action="store_true")
    args = parser.parse_args(argv)
    truths = {}
    for name, eps, theory, method, ratio, seed in SAMPLES:
        truth = write_synthetic_recording(HERE / name, force=args.force, epsilon=eps, theory=theory,
                                          method=method, trailing_ratio=ratio, seed=seed,
                                          run=name.removesuffix(".txt"), **IMPERFECTIONS)
        truths[name] = truth.as_dict()
    for twin in write_binary_twins(args.force):
        truths[twin] = dict(truths[BINARY_RUN], same_run_as=BINARY_RUN)
    (HERE / "truth.json").write_text(json.dumps(truths, indent=1) + "\n")
    rows = []
    for name, t in truths.items():
        amps = ", ".join(f"{a * 1e3:.2f}" for a in t["amplitude"])
        arr = ", ".join(f"{a:.3f}" for a in t["arrival"])
        tr = ", ".join(f"{r:.4f}" for r in t["trailing_ratio"])
        rows.append(f"| `{name}` | {t['theory']} | {t['epsilon']:g} | {amps} | {arr} | {t['celerity']:.4f} | {tr} |")
    print("\n".join(rows))


if __name__ == "__main__":
    main()
