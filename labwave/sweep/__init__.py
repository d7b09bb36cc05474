"""Sweeps: many cases, each run drive → twin → analysis, on a process pool or a Dask cluster.

A sweep is a table of :class:`Case` rows — theory, method, depth d [m], ε,
gap [m], twin model, resolution — read from a CSV or TOML file
(:func:`read_cases`) or built as a cross product (:func:`grid_cases`).
:func:`run_sweep` runs each case with :func:`run_case` on an engine, writes one
file per case in the output folder, and rebuilds the summary (``summary.nc``,
``summary.csv``) from those files. A re-run skips every case whose stored
result matches its content hash (:func:`case_hash`).

Modules: :mod:`~labwave.sweep.cases` (the case value, tables, grids),
:mod:`~labwave.sweep.one_case` (running one case),
:mod:`~labwave.sweep.engines` (local process pool, Dask),
:mod:`~labwave.sweep.store` (the output folder: hashes, result and error files),
:mod:`~labwave.sweep.summary` (the cases × measures table) and
:mod:`~labwave.sweep.run` (:func:`run_sweep`).
"""

from labwave.sweep.cases import (AUTO_MODEL, CASE_COLUMNS, CASE_DEFAULTS, METHODS, MODELS, Case, case_models,
                                 grid_cases, make_case, read_cases)
from labwave.sweep.one_case import JOBS, case_measures, run_case
from labwave.sweep.run import SweepResult, run_sweep
from labwave.sweep.store import case_hash
from labwave.sweep.summary import SUMMARY_CSV, SUMMARY_NC, load_summary, summarise, summary_frame, write_summary

__all__ = ["AUTO_MODEL", "CASE_COLUMNS", "CASE_DEFAULTS", "Case", "JOBS", "METHODS", "MODELS", "SUMMARY_CSV",
           "SUMMARY_NC", "SweepResult", "case_hash", "case_measures", "case_models", "grid_cases", "load_summary",
           "make_case", "read_cases", "run_case", "run_sweep", "summarise", "summary_frame", "write_summary"]
