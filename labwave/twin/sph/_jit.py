"""The one place that sets the numba options of the SPH kernels.

Every kernel module imports :data:`njit` (serial) or :data:`pjit`
(``parallel=True``, for the pair loops under ``prange``) from here, so the
compilation options (``cache=True``: compiled once, reused by later processes;
no ``fastmath``: float64 results are reproducible and match the numpy
reference path) are set once. The one exception is :data:`pjit_fma`, for the
Verlet-list pair loops (:mod:`~labwave.twin.sph.pairforces`): it allows fused
multiply–adds (LLVM's ``contract`` flag, nothing else of ``fastmath``), which makes
them about 15 % faster; each result is still the same on every run of one
machine, and within about 1e-14 (relative) of the unfused one.

Importing it only defines things. What the kernels need of the process is done
by :func:`prepare_runtime`, once, when the SPH model first runs (the solver's
:class:`~labwave.twin.sph.solver.Simulation` calls it):

* ``OMP_WAIT_POLICY=PASSIVE`` unless the environment sets it: on a machine
  shared with other jobs, spinning OpenMP threads steal the CPU their partner
  needs at the next barrier; passive waiting is much faster there and costs
  little on an idle machine (a few µs per parallel region);
* numba's threading layer is started (:func:`numba.get_num_threads`) before a
  cached kernel is loaded: a cached parallel kernel called from another cached
  kernel needs the layer's symbols registered first, or a fresh process cannot
  use the cache;
* the package's numba cache is dropped when any of its sources changed
  (:func:`purge_stale_cache`), unless ``NUMBA_CACHE_DIR`` puts it elsewhere.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numba


def purge_stale_cache(folder: Path) -> bool:
    """Drop the numba cache in ``folder/__pycache__`` when a source in ``folder`` changed.

    numba keys a cached function on its own file only, so a cached kernel that calls
    kernels of other modules (``integrate.advance_list`` calls the pair loops of ``pairforces``)
    keeps their old machine code after they change. This compares a hash of every
    ``*.py`` in ``folder`` with the one stored beside the cache and, when they differ,
    removes the cache files (``*.nbi``, ``*.nbc``) so that everything recompiles once.
    (A cache that numba keeps elsewhere — ``NUMBA_CACHE_DIR``, or a user cache for a
    read-only install, which is rewritten with the package anyway — is not touched.)

    Parameters
    ----------
    folder : pathlib.Path
        The package folder.

    Returns
    -------
    bool
        True when a stale cache was removed (or there was no stamp yet).
    """
    digest = hashlib.sha256(b"".join(p.read_bytes() for p in sorted(folder.glob("*.py")))).hexdigest()
    cache = folder / "__pycache__"
    stamp = cache / "numba-sources.sha256"
    try:
        if stamp.read_text() == digest:
            return False
    except OSError:
        pass
    try:
        for path in [*cache.glob("*.nbi"), *cache.glob("*.nbc")]:
            path.unlink(missing_ok=True)
        cache.mkdir(exist_ok=True)
        stamp.write_text(digest)
    except OSError:  # a read-only install: numba caches elsewhere
        pass
    return True


_prepared = False


def prepare_runtime() -> None:
    """Make the process ready for the SPH kernels, once (see the module docstring).

    Called before the first kernel runs; later calls do nothing. The thread
    policy applies only if the threading layer has not started yet.
    """
    global _prepared
    if _prepared:
        return
    os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
    if not os.environ.get("NUMBA_CACHE_DIR"):
        purge_stale_cache(Path(__file__).resolve().parent)
    numba.get_num_threads()  # starts the threading layer
    _prepared = True


#: options shared by every SPH kernel
OPTIONS = dict(cache=True, nogil=True, error_model="numpy")

#: serial kernel (small helpers, the time loop, the counting sort)
njit = numba.njit(**OPTIONS)

#: parallel kernel (pair loops under ``numba.prange``)
pjit = numba.njit(parallel=True, **OPTIONS)

#: parallel kernel that may fuse multiply-adds (the Verlet-list pair loops; see the module docstring)
pjit_fma = numba.njit(parallel=True, fastmath={"contract"}, **OPTIONS)

#: inlined scalar helper (kernel values, equation of state)
ijit = numba.njit(inline="always", **OPTIONS)

prange = numba.prange
