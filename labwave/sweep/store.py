"""The output folder of a sweep: case hashes, result and error files, what a re-run may skip.

Per case ``<name>``, in the output folder:

* ``<name>.nc`` — the case's result: the twin's GaugeDataset plus the case's
  measures; its attributes hold the case's fields and its content hash
  (:func:`case_hash`: the case, the sweep's settings, the flume profile's
  text and the labwave version);
* ``<name>.error.json`` — a failed case: error type, message, traceback, the
  case and its hash.

Every file is written to a temporary name and renamed into place
(:func:`labwave._io.atomic_write`), so a sweep killed at any moment leaves only
whole files; the temporary files of a killed write are removed by the next
sweep (:func:`clear_temporary`).
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np
import xarray as xr

from labwave import __version__
from labwave._io import TMP_PREFIX, atomic_write
from labwave.sweep.cases import Case


def result_path(out: Path, name: str) -> Path:
    """The result file of case ``name`` in the output folder ``out``."""
    return Path(out) / f"{name}.nc"


def error_path(out: Path, name: str) -> Path:
    """The failure record of case ``name`` in the output folder ``out``."""
    return Path(out) / f"{name}.error.json"


def clear_temporary(out: Path) -> None:
    """Remove the temporary files a sweep killed while writing left in ``out``."""
    for stale in Path(out).glob(f"{TMP_PREFIX}*"):
        stale.unlink()


def _flume_text(flume) -> str:
    from labwave.flume import load_flume
    return Path(load_flume(flume).source).read_text(encoding="utf-8")


def case_hash(case: Case, settings: dict) -> str:
    """Content hash of a case: its fields, the sweep settings, the flume profile's text, labwave's version.

    Parameters
    ----------
    case : Case
    settings : dict
        ``flume`` (name or path), ``tolerance`` [-], ``job``, optionally ``tail_lengths`` [-].

    Returns
    -------
    str
        SHA-256 hex digest.
    """
    blob = json.dumps({"case": case.as_dict(), "tolerance": float(settings["tolerance"]),
                       "job": settings["job"], "tail_lengths": settings.get("tail_lengths"),
                       "flume_profile": _flume_text(settings["flume"]),
                       "labwave_version": __version__}, sort_keys=True)
    return hashlib.sha256(blob.encode("utf-8")).hexdigest()


def netcdf_attr(value):
    """An attribute value netCDF can store."""
    if isinstance(value, (bool, np.bool_)):
        return int(value)
    if value is None:
        return ""
    if isinstance(value, (str, int, float, np.integer, np.floating)):
        return value
    if isinstance(value, np.ndarray) and value.dtype.kind in "if":
        return value
    return json.dumps(value, default=str)


def write_atomic(path: Path, write) -> None:
    """Call ``write(tmp_path)`` and rename the temporary file onto ``path`` (the sweep owns its files)."""
    atomic_write(path, write, force=True)


def stored_hash(path: Path) -> str | None:
    """The ``case_hash`` attribute of a case file, or None when it is unreadable."""
    try:
        with xr.open_dataset(path) as ds:
            return str(ds.attrs.get("case_hash", ""))
    except Exception:  # noqa: BLE001 - a damaged file is simply not a result
        return None


def error_record(path: Path) -> dict | None:
    """The failure record in ``path``, or None when it is missing or unreadable."""
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None


def write_case(out: Path, case: Case, digest: str, record: dict) -> None:
    """Write the outcome of one case: its result file when it is done, else its failure record.

    Parameters
    ----------
    out : pathlib.Path
        Output folder.
    case : Case
    digest : str
        The case's :func:`case_hash`.
    record : dict
        ``status`` (``done`` / ``failed``); ``dataset`` when done; ``error_type``,
        ``error``, ``traceback``, ``wall_s`` [s] when failed.
    """
    nc, err = result_path(out, case.name), error_path(out, case.name)
    if record["status"] == "done":
        ds = record["dataset"]
        ds.attrs.update(case_hash=digest, case_name=case.name, labwave_version=__version__)
        write_atomic(nc, lambda tmp: ds.to_netcdf(tmp))
        if err.exists():
            err.unlink()
    else:
        rec = {k: record[k] for k in ("error_type", "error", "traceback", "wall_s")}
        rec.update(case=case.as_dict(), case_name=case.name, case_hash=digest, labwave_version=__version__)
        write_atomic(err, lambda tmp: tmp.write_text(json.dumps(rec, indent=2), encoding="utf-8"))
