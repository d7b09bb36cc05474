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
    map, the sample rate and the units.

Both parse their numeric rows with pandas' C parser on the whole file
(:mod:`~labwave.gauges.readers.table`; no Python loop per row).
"""

from labwave.gauges.readers.labtext import HEADER_KEYS, parse_lab_header, read_lab_text, sniff_lab_text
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

register_reader("labtext", sniff_lab_text, read_lab_text,
                "lab text format: '# key: value' header block, column names, numeric rows")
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
    "read_plain_csv",
    "register_reader",
    "sniff_format",
    "sniff_lab_text",
    "sniff_plain_csv",
]
