"""Readers of gauge files: each turns one file into a :class:`RawRecording`.

A reader only *parses*: it returns the channel values exactly as written (file
units), the time column if there is one, the header's keys, and what it could
not read (unreadable cells, a truncated last line). Calibration, still-water
levels, quality flags and the GaugeDataset are built from it by
:func:`labwave.gauges.ingest.read_gauge_file`, the same way for every reader.

Readers are chosen through the registry :data:`READERS` (name ->
:class:`Reader`, in :mod:`~labwave.gauges.readers.recording`): :func:`sniff_format`
asks each reader's ``sniff`` whether it recognises the file's first bytes.
Another DAQ's format (a binary one, say) is one more module with a ``read_*``
function and one :func:`register_reader` call.

One module per format; each ``read_*`` opens the file and calls its ``parse_*``:

``labtext`` (:mod:`~labwave.gauges.readers.labtext`)
    the lab text format of ``docs/gauge_file_format.md``: a block of
    ``# key: value`` lines, a row of column names, then numeric rows;
``csv`` (:mod:`~labwave.gauges.readers.plaincsv`)
    a plain CSV with no header block; the flume profile supplies the channel
    map, the sample rate and the units;
``tdms`` (:mod:`~labwave.gauges.readers.tdms`)
    LabVIEW TDMS through npTDMS: one group per run, one channel per gauge,
    rate, start, units, calibration and trigger from the channels' properties;
``mat`` (:mod:`~labwave.gauges.readers.matfile`)
    MATLAB v5/v7 ``.mat`` through scipy.io: a struct (or variables) with time,
    one vector per gauge and the lab text format's header keys.

The binary readers share :mod:`~labwave.gauges.readers.metadata` (their metadata
checked into the same header keys); a profile's ``[readers.tdms]`` /
``[readers.mat]`` table maps a lab's own names onto the ones they read.

Both parse their numeric rows with pandas' C parser on the whole file
(:mod:`~labwave.gauges.readers.table`; no Python loop per row).
"""

from labwave.gauges.readers.labtext import HEADER_KEYS, parse_lab_header, read_lab_text, sniff_lab_text
from labwave.gauges.readers.matfile import read_mat, sniff_mat, write_mat
from labwave.gauges.readers.plaincsv import parse_csv_columns, read_plain_csv, sniff_plain_csv
from labwave.gauges.readers.recording import (
    FILE_UNITS,
    READERS,
    RawRecording,
    Reader,
    register_reader,
    sniff_format,
)
from labwave.gauges.readers.table import MAX_LISTED_CELLS
from labwave.gauges.readers.tdms import read_tdms, sniff_tdms, tdms_runs, write_tdms

register_reader("labtext", sniff_lab_text, read_lab_text,
                "lab text format: '# key: value' header block, column names, numeric rows")
register_reader("tdms", sniff_tdms, read_tdms,
                "LabVIEW TDMS: one group per run, one channel per gauge, properties for rate, units, calibration",
                runs=tdms_runs)
register_reader("mat", sniff_mat, read_mat,
                "MATLAB v5/v7 .mat: a struct or variables with time, one vector per gauge, and metadata")
register_reader("csv", sniff_plain_csv, read_plain_csv,
                "plain CSV; channel map, sample rate and units from the flume profile", fallback=True)

__all__ = [
    "FILE_UNITS",
    "HEADER_KEYS",
    "MAX_LISTED_CELLS",
    "READERS",
    "RawRecording",
    "Reader",
    "parse_csv_columns",
    "parse_lab_header",
    "read_lab_text",
    "read_mat",
    "read_plain_csv",
    "read_tdms",
    "register_reader",
    "sniff_format",
    "sniff_lab_text",
    "sniff_mat",
    "sniff_plain_csv",
    "sniff_tdms",
    "tdms_runs",
    "write_mat",
    "write_tdms",
]
