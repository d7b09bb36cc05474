"""Where the cases of a sweep run: a local process pool or a Dask cluster, behind one interface.

By default a local process pool (:class:`concurrent.futures.ProcessPoolExecutor`,
spawned processes, one per core) whose workers each get ``cores // workers``
numba threads (``NUMBA_NUM_THREADS`` in the worker's environment and
:func:`numba.set_num_threads` in each task), so that workers do not
oversubscribe the cores. With ``scheduler="local"`` a Dask
``distributed.LocalCluster`` (one single-threaded worker process per core),
with ``scheduler="tcp://host:8786"`` an existing Dask cluster, or a
``distributed.Client`` passed in: the same tasks, the same records. On a Dask
cluster each task sets numba's threads to its host's cores divided by the
task slots on that host. Dask's ``distributed`` does all the scheduling.
"""

from __future__ import annotations

import os
import time as _time
import traceback
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

from labwave.errors import ConfigError
from labwave.sweep.cases import Case
from labwave.sweep.one_case import run_case


def _set_numba_threads(n: int) -> int:
    """Set numba's thread count for this thread (never above what its pool was started with)."""
    try:
        import numba
    except ImportError:  # pragma: no cover
        return 0
    n = max(1, min(int(n), int(numba.config.NUMBA_NUM_THREADS)))
    numba.set_num_threads(n)
    return n


def _pool_initializer(threads: int) -> None:
    """Local pool workers: numba's pool sized before numba is imported."""
    os.environ["NUMBA_NUM_THREADS"] = str(threads)


def task(case: Case, settings: dict, threads) -> dict:
    """Run one case in a worker; never raises (a failure is returned as a record).

    Parameters
    ----------
    case : Case
    settings : dict
        Keyword arguments of :func:`~labwave.sweep.one_case.run_case` (``flume``,
        ``tolerance``, ``job``, ``losses``, ``leak``, optionally ``tail_lengths``).
    threads : int or dict
        numba threads for this task, or (on a Dask cluster) worker address → threads.

    Returns
    -------
    dict
        ``status`` ``done`` and ``dataset`` (with ``wall_s`` [s] and
        ``numba_threads`` in its attributes), or ``status`` ``failed`` with
        ``error_type``, ``error``, ``traceback`` and ``wall_s`` [s].
    """
    start = _time.perf_counter()
    if isinstance(threads, dict):
        try:
            from distributed import get_worker
            threads = threads.get(get_worker().address, 1)
        except (ImportError, ValueError):
            threads = 1
    numba_threads = _set_numba_threads(threads)
    try:
        ds = run_case(case, **settings)
        ds.attrs["wall_s"] = float(_time.perf_counter() - start)
        ds.attrs["numba_threads"] = int(numba_threads)
        return {"status": "done", "dataset": ds}
    except Exception as exc:  # noqa: BLE001 - a failed case is data, not a crash of the sweep
        return {"status": "failed", "error_type": type(exc).__name__, "error": str(exc),
                "traceback": traceback.format_exc(), "wall_s": float(_time.perf_counter() - start)}


class Engine:
    """Submit tasks and wait for them, on a local pool or a Dask client (one interface for the loop).

    Parameters
    ----------
    scheduler : None, 'processes', 'local', str or distributed.Client
        None or ``"processes"``: a local process pool; ``"local"``: a Dask
        LocalCluster; ``"tcp://host:port"``: that Dask scheduler; or a Client
        (not closed by :meth:`close`).
    workers : int or None
        Workers of the local pool or LocalCluster (default: the cores).

    Attributes
    ----------
    slots : int
        How many tasks run at once.
    threads : int or dict
        numba threads per task, or worker address → threads on a Dask cluster.
    description : str
        Where the tasks run, in words.

    Raises
    ------
    ConfigError
        An unknown scheduler, an unreachable one, or Dask not installed.
    """

    def __init__(self, scheduler, workers):
        self.client = self.cluster = self.pool = None
        self._own_client = False
        cores = os.cpu_count() or 1
        if scheduler is None or scheduler == "processes":
            n = int(workers or cores)
            self.slots = n
            self.threads = max(1, cores // n)
            import multiprocessing
            self.pool = ProcessPoolExecutor(max_workers=n, mp_context=multiprocessing.get_context("spawn"),
                                            initializer=_pool_initializer, initargs=(self.threads,))
            self.description = f"local process pool of {n} workers, {self.threads} numba thread(s) each"
            return
        try:
            from distributed import Client, LocalCluster
        except ImportError as exc:  # pragma: no cover
            raise ConfigError(f"--scheduler needs dask[distributed] ({exc})") from None
        if hasattr(scheduler, "submit") and hasattr(scheduler, "scheduler_info"):
            self.client = scheduler
            self._own_client = False
        elif scheduler == "local":
            n = int(workers or cores)
            self.cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                        host="127.0.0.1", dashboard_address=None,
                                        env={"NUMBA_NUM_THREADS": str(max(1, cores // n))})
            self.client = Client(self.cluster)
            self._own_client = True
        elif isinstance(scheduler, str) and "://" in scheduler:
            try:
                self.client = Client(scheduler, timeout=30)
            except OSError as exc:
                raise ConfigError(f"cannot reach the Dask scheduler {scheduler}: {exc}") from None
            self._own_client = True
        else:
            raise ConfigError(f"--scheduler {scheduler!r}: expected 'local' or an address like tcp://host:8786")
        info = self.client.scheduler_info(n_workers=-1)["workers"] if _takes_n_workers(self.client) \
            else self.client.scheduler_info()["workers"]
        cpus = self.client.run(os.cpu_count)
        slots_on_host = {}
        for addr, w in info.items():
            slots_on_host[w["host"]] = slots_on_host.get(w["host"], 0) + int(w["nthreads"])
        self.threads = {addr: max(1, int(cpus.get(addr) or 1) // slots_on_host[w["host"]])
                        for addr, w in info.items()}
        self.slots = max(1, sum(int(w["nthreads"]) for w in info.values()))
        self.description = f"Dask cluster {self.client.scheduler.address}: {len(info)} workers, {self.slots} slots"

    def submit(self, case, settings, key):
        """Send one case to run (:func:`task`); ``key`` names the Dask task. Returns its future."""
        if self.pool is not None:
            return self.pool.submit(task, case, settings, self.threads)
        return self.client.submit(task, case, settings, self.threads, key=key, pure=False)

    def wait_some(self, futures):
        """Block until at least one of ``futures`` is done; return (done, not_done)."""
        if self.pool is not None:
            done, rest = wait(futures, return_when=FIRST_COMPLETED)
            return done, rest
        from distributed import wait as dwait
        res = dwait(list(futures), return_when="FIRST_COMPLETED")
        return set(res.done), set(res.not_done)

    def result(self, future):
        """The record a finished future returned (raises what the worker's loss raised)."""
        return future.result()

    def cancel(self, futures):
        """Cancel the futures that have not finished."""
        for f in futures:
            f.cancel()

    def close(self, *, wait: bool = True):
        """Shut the pool down (waiting for running tasks when ``wait``), or close the client and cluster it made."""
        if self.pool is not None:
            self.pool.shutdown(wait=wait, cancel_futures=True)
        if self.client is not None and self._own_client:
            self.client.close()
        if self.cluster is not None:
            self.cluster.close()


def _takes_n_workers(client) -> bool:
    """Whether this ``distributed`` version's ``scheduler_info`` takes ``n_workers``."""
    import inspect
    return "n_workers" in inspect.signature(client.scheduler_info).parameters
