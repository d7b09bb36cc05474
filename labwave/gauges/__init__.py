"""Gauge recordings: the GaugeDataset schema, readers of lab files, synthetic recordings.

Importing this package does not import numba: the kernels of the ingest are imported by the
functions that run them.
"""

from labwave.gauges.ingest import ingest_files, read_gauge_file
from labwave.gauges.netcdf import open_gauge_dataset, write_gauge_dataset
from labwave.gauges.readers import READERS, RawRecording, register_reader, sniff_format
from labwave.gauges.schema import QUALITY_FLAGS, make_gauge_dataset, validate_gauge_dataset
from labwave.gauges.stacking import stack_runs
from labwave.gauges.synthetic import synthetic_recording, write_synthetic_recording

__all__ = [
    "QUALITY_FLAGS",
    "READERS",
    "RawRecording",
    "ingest_files",
    "make_gauge_dataset",
    "open_gauge_dataset",
    "read_gauge_file",
    "register_reader",
    "sniff_format",
    "stack_runs",
    "synthetic_recording",
    "validate_gauge_dataset",
    "write_gauge_dataset",
    "write_synthetic_recording",
]
