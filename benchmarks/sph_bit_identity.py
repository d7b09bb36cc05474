"""Bit-identity check of the WCSPH twin: the seed's scene run and saved, or compared with a saved run.

Runs the seed's scene (Rayleigh by GM, d = 0.3 m, ε = 0.3, on the bundled flume; default
SPH options) at ``--ny`` to ``--t-end`` simulated seconds with :func:`~labwave.twin.sph.run_sph`
(one advance per gauge sample, as a real run), and takes its gauges (``eta`` [m], ``time``
[s]) and the final particle state (``S``, ``kind``, from the run's last checkpoint).

``--save FILE`` writes them to an npz; ``--compare FILE`` runs again and compares every
array with the saved one by ``np.array_equal`` (NaN equal to NaN): it prints each array's
shape and largest absolute difference, and exits with status 1 unless all are bit
identical. Use it around a change that must not alter the numbers (a refactor of the
kernels or of the time loop): save before the change, compare after.

Usage: ``python -m benchmarks.sph_bit_identity [--ny 8] [--t-end 1] (--save FILE | --compare FILE)``.
The last line reads ``bit_identical=True`` or ``bit_identical=False``.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import numpy as np

from benchmarks._common import parser, seed_scene
from labwave.twin.sph import run_sph

KEYS = ("eta", "time", "S", "kind")


def run(ny: int, t_end: float) -> dict:
    """Gauges and final particle state of the seed's scene at ``ny`` to ``t_end`` [s]."""
    scene = seed_scene()
    with tempfile.TemporaryDirectory() as tmp:
        ck = Path(tmp) / "final.npz"
        ds = run_sph(scene, progress=False, ny=ny, until=t_end, checkpoint_path=ck)
        with np.load(ck) as f:
            S, kind = f["S"].copy(), f["kind"].copy()
    return dict(eta=ds.eta.values.copy(), time=ds.time.values.copy(), S=S, kind=kind,
                ny=np.int64(ny), t_end=np.float64(t_end), steps=np.int64(ds.attrs["steps"]))


def compare(new: dict, saved) -> bool:
    """Print shape and max |difference| of each array; True when all are bit identical."""
    same = True
    for key in KEYS:
        a, b = np.asarray(new[key]), np.asarray(saved[key])
        equal = a.shape == b.shape and np.array_equal(a, b, equal_nan=a.dtype.kind == "f")
        diff = float(np.nanmax(np.abs(a.astype(float) - b.astype(float)))) if a.shape == b.shape else np.nan
        print(f"  {key:5s} shape {a.shape} (saved {b.shape}): max |difference| {diff:.3g}, "
              f"{'bit identical' if equal else 'DIFFERENT'}")
        same &= equal
    print(f"  steps {int(new['steps'])} (saved {int(saved['steps'])})")
    return same and int(new["steps"]) == int(saved["steps"])


def main(argv=None):
    ap = parser(__doc__)
    ap.add_argument("--ny", type=int, default=8, help="particles over the depth (default 8)")
    ap.add_argument("--t-end", type=float, default=1.0, help="simulated seconds (default 1)")
    what = ap.add_mutually_exclusive_group(required=True)
    what.add_argument("--save", type=Path, metavar="FILE", help="write the run's arrays to this npz")
    what.add_argument("--compare", type=Path, metavar="FILE", help="compare the run with this npz")
    args = ap.parse_args(argv)
    if args.compare is not None:
        with np.load(args.compare) as f:
            saved = {key: f[key].copy() for key in f.files}
        if (int(saved["ny"]), float(saved["t_end"])) != (args.ny, args.t_end):
            ap.error(f"{args.compare} holds ny = {int(saved['ny'])}, t_end = {float(saved['t_end'])} s; "
                     f"asked ny = {args.ny}, t_end = {args.t_end} s")
    new = run(args.ny, args.t_end)
    print(f"seed scene, ny = {args.ny}, to {args.t_end:g} s: {int(new['steps'])} steps, "
          f"{new['S'].shape[1]} particles, eta {new['eta'].shape}")
    if args.save is not None:
        np.savez(args.save, **new)
        print(f"saved to {args.save}")
        return
    same = compare(new, saved)
    print(f"bit_identical={same}")
    sys.exit(0 if same else 1)


if __name__ == "__main__":
    main()
