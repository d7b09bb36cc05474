"""Readers of gauge files: each turns one file into a :class:`RawRecording`.

A reader only *parses*: it returns the channel values exactly as written (file
units), the time column if there is one, the header's keys, and what it could
not read (unreadable cells, a truncated last line). Calibration, still-water
levels, quality flags and the GaugeDataset are built from it by
:func:`labwave.gauges.ingest.read_gauge_file`, the same way for every reader.

Readers are chosen through the registry :data:`READERS` (name ->
:class:`Reader`): :func:`sniff_format` asks each reader's ``sniff`` whether it
recognises the file's first bytes. Another DAQ's format (a binary one, say) is
one more function and one :func:`register_reader` call.

Two readers ship:

``labtext``
    the lab text format of ``docs/gauge_file_format.md``: a block of
    ``# key: value`` lines, a row of column names, then numeric rows;
``csv``
    a plain CSV with no header block; the flume profile supplies the channel
    map, the sample rate and the units.

Parsing is pandas' C parser on the whole file (no Python loop per row).
"""

from __future__ import annotations

import difflib
import math
import re
import warnings
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path
from typing import Callable

import numpy as np
import pandas as pd

from labwave.errors import IngestError
from labwave.flume import DAQ_UNITS

#: units a lab file may be written in, and their factor to SI (mm -> m, V -> V): the profiles' table
FILE_UNITS = DAQ_UNITS
_BOM = b"\xef\xbb\xbf"

#: header keys of the lab text format: key -> (required, what is expected)
HEADER_KEYS = {
    "run": (True, "a run name"),
    "start": (True, "the start of logging in ISO 8601, e.g. 2019-03-04T10:15:00"),
    "sample_rate_hz": (True, "the sampling rate in Hz, a positive number"),
    "units": (True, "the unit of the channel values, 'V' or 'mm'"),
    "channels": (True, "the channel names, comma-separated"),
    "positions_m": (False, "one distance from the paddle's mid-stroke [m] per channel, comma-separated"),
    "trigger_s": (False, "the paddle trigger (start of the stroke phase) on the logging clock [s]"),
    "depth_m": (False, "the still-water depth [m]"),
    "gain": (False, "one calibration gain per channel, such as '50 mm/V' or '1 mm/mm'"),
    "offset": (False, "one calibration offset per channel, such as '0 mm'"),
    "quiet_window_s": (False, "start and end of the still-water window, from the trigger [s]"),
    "theory": (False, "the target theory's name"),
    "method": (False, "the generation method (gm or mmtm)"),
    "epsilon": (False, "the target relative amplitude A/d"),
}

#: how many unreadable cells are listed by line and column in the attributes
MAX_LISTED_CELLS = 20


@dataclass
class RawRecording:
    """What a reader found in one file, before calibration.

    Attributes
    ----------
    path : str
        The file.
    reader : str
        Name of the reader that parsed it.
    channels : list of str
        Channel names, in column order of ``values``.
    values : numpy.ndarray, shape (n_channel, n_sample)
        Channel values as written, in ``units``; NaN where a cell was blank,
        NaN or unreadable, ±inf where it said so (channel-major, C-contiguous;
        the ingest sets non-finite values to NaN and flags them).
    units : str
        Unit of ``values`` (a key of :data:`FILE_UNITS`).
    sample_rate_hz : float
        Sampling rate [Hz].
    time : numpy.ndarray or None
        The file's time column on the logging clock [s], NaN where unreadable.
    first_line : int
        1-based file line of the first sample (sample i is on line first_line + i).
    header : dict
        The header's keys (parsed values), including ``run``, ``start``, ``trigger_s``.
    header_lines : dict
        Header key -> 1-based line where it was given.
    unreadable : numpy.ndarray of bool, shape (n_channel, n_sample)
        Cells that held text that is not a number (kept as NaN); a read-only all-False view when
        every cell was a number.
    unreadable_cells : list of str
        The first :data:`MAX_LISTED_CELLS` of them, as "line L, column C: 'text'".
    truncated_row : int or None
        Index of a truncated last sample (fewer fields than columns, or no final newline).
    time_unreadable : numpy.ndarray of bool or None
        Samples whose time cell was blank or unreadable (None: no time column); a read-only
        all-False view when every time was read.
    notes : list of str
        Assumptions the reader made (e.g. "sample rate from the flume profile").
    """

    path: str
    reader: str
    channels: list
    values: np.ndarray
    units: str
    sample_rate_hz: float
    time: np.ndarray | None
    first_line: int
    header: dict
    header_lines: dict = field(default_factory=dict)
    unreadable: np.ndarray | None = None
    unreadable_cells: list = field(default_factory=list)
    truncated_row: int | None = None
    time_unreadable: np.ndarray | None = None
    notes: list = field(default_factory=list)


@dataclass(frozen=True)
class Reader:
    """A registered file reader.

    Attributes
    ----------
    name : str
    sniff : callable
        ``sniff(head: bytes) -> bool``: does this reader recognise a file that starts so?
    read : callable
        ``read(path, flume) -> RawRecording``.
    description : str
    fallback : bool
        Tried only after every other reader (the plain CSV reader, which accepts any text).
    """

    name: str
    sniff: Callable[[bytes], bool]
    read: Callable
    description: str = ""
    fallback: bool = False


#: the registry of readers, tried in insertion order by :func:`sniff_format` (fallbacks last)
READERS: dict[str, Reader] = {}


def register_reader(name: str, sniff: Callable[[bytes], bool], read: Callable, description: str = "",
                    *, fallback: bool = False) -> Reader:
    """Add (or replace) a reader in :data:`READERS`; return it.

    Parameters
    ----------
    name : str
        Registry key (also ``format=`` of :func:`~labwave.gauges.ingest.read_gauge_file`).
    sniff : callable
        ``sniff(head: bytes) -> bool`` on the file's first 4 kB.
    read : callable
        ``read(path, flume) -> RawRecording``.
    description : str
    fallback : bool
        Try this reader only after all others.
    """
    reader = Reader(name=name, sniff=sniff, read=read, description=description, fallback=fallback)
    READERS[name] = reader
    return reader


def sniff_format(path) -> str:
    """The name of the first registered reader that recognises ``path``.

    Raises
    ------
    IngestError
        When the file cannot be opened, is empty, or no reader recognises it.
    """
    path = Path(path)
    try:
        with open(path, "rb") as fh:
            head = fh.read(4096)
    except OSError as exc:
        raise IngestError(f"cannot open: {exc.strerror or exc}", path=path) from None
    if not head.strip():
        raise IngestError("the file is empty: expected a header block or a row of column names", path=path, line=1)
    for reader in sorted(READERS.values(), key=lambda r: r.fallback):
        if reader.sniff(head):
            return reader.name
    raise IngestError(f"no reader recognises this file (readers: {', '.join(READERS)})", path=path, line=1)


# ---- helpers shared by the text readers ---------------------------------
def _split_names(text: str, sep: str) -> list[str]:
    return [part.strip() for part in text.split(sep)]


def _tail_info(path: Path, n_columns: int, sep: str) -> tuple[int, bool]:
    """(number of trailing blank lines, is the last non-blank line truncated?)."""
    size = path.stat().st_size
    with open(path, "rb") as fh:
        fh.seek(max(0, size - 65536))
        tail = fh.read().decode("utf-8", errors="replace")
    lines = tail.split("\n")
    # a final "\n" gives one empty string that is not a line of its own
    ends_with_newline = tail.endswith("\n")
    if ends_with_newline:
        lines = lines[:-1]
    blank = 0
    while lines and not lines[-1].strip():
        blank += 1
        lines.pop()
    if not lines:
        return blank, False
    last = lines[-1].rstrip("\r")
    short = last.count(sep) < n_columns - 1
    no_newline = not ends_with_newline and blank == 0
    return blank, short or no_newline


def _read_table(path: Path, skiprows: int, names: list[str] | None, sep: str,
                first_line: int, n_columns: int) -> pd.DataFrame:
    """The numeric rows with pandas' C parser; an IngestError naming the line on a malformed row."""
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", pd.errors.ParserWarning)
            df = pd.read_csv(path, sep=sep, skiprows=skiprows, header=None if names else 0, names=names,
                             skip_blank_lines=False, engine="c", index_col=False)
        if any(issubclass(w.category, pd.errors.ParserWarning) for w in caught):
            # pandas would drop the extra fields of the first row: refuse instead of losing them
            raise IngestError(f"expected {n_columns} fields (one per column), found more",
                              path=path, line=first_line)
    except pd.errors.EmptyDataError:
        df = pd.DataFrame(columns=names or [])
    except pd.errors.ParserError as exc:
        m = re.search(r"Expected (\d+) fields in line (\d+), saw (\d+)", str(exc))
        if m:
            raise IngestError(f"expected {n_columns} fields (one per column), found {m.group(3)}",
                              path=path, line=int(m.group(2))) from None
        raise IngestError(f"cannot parse the numeric rows: {exc}", path=path, line=first_line) from None
    except UnicodeDecodeError as exc:
        raise IngestError(f"not a text file (undecodable byte at offset {exc.start})",
                          path=path) from None
    return df


def _buffer_of(a: np.ndarray) -> np.ndarray:
    """The array that owns the memory ``a`` views."""
    while isinstance(a.base, np.ndarray):
        a = a.base
    return a


def _channel_rows(df: pd.DataFrame, locs: list[int]) -> np.ndarray | None:
    """The float64 columns ``locs`` (consecutive, ascending) as the rows of one channel-major matrix
    without a copy, when pandas holds them in one 2-D block, else None."""
    if locs != list(range(locs[0], locs[0] + len(locs))):
        return None  # columns not in the channels' order: rows of a copy instead
    first = df.iloc[:, locs[0]].to_numpy(copy=False)
    if len(locs) == 1:
        return first[None, :] if first.flags.c_contiguous else None
    if _buffer_of(first) is not _buffer_of(df.iloc[:, locs[-1]].to_numpy(copy=False)):
        return None  # not one block (DataFrame.to_numpy would copy the whole frame)
    whole = df.to_numpy(copy=False).T  # one block: a transposed view of it (columns as C rows)
    if not (whole.flags.c_contiguous and np.shares_memory(whole, first)):
        return None
    return whole[locs[0]: locs[0] + len(locs)]


def _numeric(df: pd.DataFrame, columns: list[str], path: Path, first_line: int):
    """Float matrix (channel-major) of ``columns``, the unreadable-cell mask and the first ones listed."""
    n = len(df)
    listed: list[str] = []
    locs = [df.columns.get_loc(c) for c in columns]
    kinds = set(df.dtypes.tolist())  # the columns' dtypes, each once
    if all(pd.api.types.is_float_dtype(t) for t in kinds):
        # the usual case, all numbers: no cell unreadable (a read-only all-False view, no memory)
        unreadable = np.broadcast_to(np.False_, (len(columns), n))
        if kinds == {np.dtype(np.float64)}:
            block = _channel_rows(df, locs)
            if block is not None:  # pandas holds one 2-D block: the channels as a view (no copy)
                return block, unreadable, listed
        # one array per column (pandas made several blocks): one copy, column by column,
        # into the channel-major matrix (DataFrame.to_numpy would interleave row by row)
        values = np.empty((len(locs), n))
        for j, k in enumerate(locs):
            values[j] = df.iloc[:, k].to_numpy(dtype=float)
        return values, unreadable, listed
    unreadable = np.zeros((len(columns), n), dtype=bool)
    values = np.empty((len(columns), n), dtype=float)
    for j, col in enumerate(columns):
        series = df[col]
        if pd.api.types.is_float_dtype(series.dtype) or pd.api.types.is_integer_dtype(series.dtype):
            values[j] = series.to_numpy(dtype=float, na_value=np.nan)
            continue
        num = pd.to_numeric(series, errors="coerce")
        values[j] = num.to_numpy(dtype=float, na_value=np.nan)
        text = series.astype("string")
        bad = (num.isna() & text.notna() & (text.str.strip() != "")).to_numpy(dtype=bool)
        unreadable[j] = bad
        for i in np.flatnonzero(bad)[: max(0, MAX_LISTED_CELLS - len(listed))]:
            listed.append(f"line {first_line + int(i)}, column {col}: {str(series.iloc[i])!r}")
    return values, unreadable, listed


def _finish(df, *, path, reader, channels, time_col, units, rate, first_line, header, header_lines,
            sep, n_columns, notes) -> RawRecording:
    blank, truncated = _tail_info(path, n_columns, sep)
    if blank:
        tail = df.iloc[len(df) - blank:] if blank <= len(df) else df
        if tail.isna().all(axis=None):
            df = df.iloc[: len(df) - blank]
    if len(df) == 0:
        raise IngestError("no samples after the header: expected at least one numeric row",
                          path=path, line=first_line)
    values, unreadable, listed = _numeric(df, channels, path, first_line)
    time = time_unreadable = None
    if time_col is not None:
        tvals, tbad, tlisted = _numeric(df, [time_col], path, first_line)
        time = tvals[0]
        # all finite when the sum is (the usual file: a read-only all-False view, no pass of its own)
        time_unreadable = (np.broadcast_to(np.False_, time.shape) if math.isfinite(float(np.sum(time)))
                           else ~np.isfinite(time))
        listed = (listed + tlisted)[:MAX_LISTED_CELLS]
    return RawRecording(
        path=str(path), reader=reader, channels=list(channels), values=values, units=units,
        sample_rate_hz=float(rate), time=time, first_line=first_line, header=header,
        header_lines=header_lines, unreadable=unreadable, unreadable_cells=listed,
        truncated_row=(len(df) - 1) if truncated else None, time_unreadable=time_unreadable,
        notes=notes)


def _sep_of(line: str) -> str:
    if "," in line:
        return ","
    if "\t" in line:
        return "\t"
    if ";" in line:
        return ";"
    return ","


def _float_list(text: str, key: str, path, line, n=None, *, scalar=False) -> list[float]:
    out = []
    for part in text.split(","):
        try:
            value = float(part)
        except ValueError:
            raise IngestError(f"header key {key!r}: {part.strip()!r} is not a number "
                              f"(expected {HEADER_KEYS[key][1]})", path=path, line=line) from None
        if not math.isfinite(value):
            raise IngestError(f"header key {key!r}: {part.strip()!r} is not finite", path=path, line=line)
        out.append(value)
    if scalar and len(out) != 1:
        raise IngestError(f"header key {key!r} gives {len(out)} values; expected one number "
                          f"({HEADER_KEYS[key][1]})", path=path, line=line)
    if n is not None and len(out) != n:
        raise IngestError(f"header key {key!r} gives {len(out)} values but 'channels' names {n} "
                          f"(expected one per channel)", path=path, line=line)
    return out


# ---- the lab text format --------------------------------------------------
def _sniff_labtext(head: bytes) -> bool:
    return head.removeprefix(_BOM).lstrip().startswith(b"#")


def _parse_header(path: Path):
    """Read the ``# key: value`` block; return (header, header_lines, column-row line, column row)."""
    header: dict = {}
    lines: dict = {}
    column_row = None
    number = 0
    try:
        with open(path, "r", encoding="utf-8-sig") as fh:  # -sig: a byte-order mark (Excel) is dropped
            for number, text in enumerate(fh, start=1):
                stripped = text.strip()
                if not stripped:
                    continue
                if not stripped.startswith("#"):
                    column_row = stripped
                    break
                body = stripped.lstrip("#").strip()
                if ":" not in body:
                    continue  # a free comment
                key, value = (part.strip() for part in body.split(":", 1))
                key = key.lower()
                if key in header and header[key] != value:
                    raise IngestError(f"header key {key!r} = {value!r} contradicts line {lines[key]} "
                                      f"({header[key]!r})", path=path, line=number)
                header[key] = value
                lines.setdefault(key, number)
    except UnicodeDecodeError:
        raise IngestError("not a text file (undecodable bytes in the header)", path=path) from None
    if column_row is None:
        raise IngestError("no row of column names after the header block (expected e.g. "
                          "'time,WG1,WG2,...')", path=path, line=number + 1)
    return header, lines, number, column_row


def _check_header(header: dict, lines: dict, path: Path, column_line: int) -> dict:
    for key, (required, what) in HEADER_KEYS.items():
        if required and key not in header:
            close = difflib.get_close_matches(key, list(header), n=1)
            hint = f" (is {close[0]!r} a misspelling?)" if close else ""
            raise IngestError(f"header has no {key!r} key: expected '# {key}: <{what}>'{hint}",
                              path=path, line=column_line)
    parsed = dict(header)

    def where(key):
        return lines.get(key, column_line)

    try:
        datetime.fromisoformat(header["start"].replace("Z", "+00:00"))
    except ValueError:
        raise IngestError(f"header key 'start' = {header['start']!r} is not ISO 8601 "
                          f"(expected e.g. 2019-03-04T10:15:00)", path=path, line=where("start")) from None
    try:
        rate = float(header["sample_rate_hz"])
    except ValueError:
        rate = float("nan")
    if not (math.isfinite(rate) and rate > 0):
        raise IngestError(f"header key 'sample_rate_hz' = {header['sample_rate_hz']!r}: expected a "
                          f"positive number of Hz", path=path, line=where("sample_rate_hz"))
    parsed["sample_rate_hz"] = rate
    if header["units"] not in FILE_UNITS:
        raise IngestError(f"header key 'units' = {header['units']!r}: expected one of "
                          f"{', '.join(FILE_UNITS)}", path=path, line=where("units"))
    channels = _split_names(header["channels"], ",")
    if not all(channels):
        raise IngestError(f"header key 'channels' = {header['channels']!r} has an empty name",
                          path=path, line=where("channels"))
    if len(set(channels)) != len(channels):
        raise IngestError(f"header key 'channels' repeats a name: {channels}", path=path,
                          line=where("channels"))
    parsed["channels"] = channels
    n = len(channels)
    if "positions_m" in header:
        parsed["positions_m"] = _float_list(header["positions_m"], "positions_m", path, where("positions_m"), n)
    for key in ("trigger_s", "depth_m", "epsilon"):
        if key in header:
            parsed[key] = _float_list(header[key], key, path, where(key), scalar=True)[0]
    if "depth_m" in parsed and not parsed["depth_m"] > 0:
        raise IngestError(f"header key 'depth_m' = {header['depth_m']!r} must be positive",
                          path=path, line=where("depth_m"))
    if "quiet_window_s" in header:
        window = _float_list(header["quiet_window_s"], "quiet_window_s", path, where("quiet_window_s"), None)
        if len(window) != 2 or not window[1] > window[0]:
            raise IngestError(f"header key 'quiet_window_s' = {header['quiet_window_s']!r}: expected "
                              f"'start, end' with end > start", path=path, line=where("quiet_window_s"))
        parsed["quiet_window_s"] = tuple(window)
    for key in ("gain", "offset"):
        if key in header:
            items = _split_names(header[key], ",")
            if len(items) != n:
                raise IngestError(f"header key {key!r} gives {len(items)} values but 'channels' names "
                                  f"{n} (expected one per channel)", path=path, line=where(key))
            parsed[key] = items
    return parsed


def read_lab_text(path, flume=None) -> RawRecording:
    """Parse a file in the lab text format (``docs/gauge_file_format.md``).

    Parameters
    ----------
    path : str or os.PathLike
    flume : Flume, optional
        Not needed to parse (the header is complete); accepted for the reader interface.

    Returns
    -------
    RawRecording
    """
    path = Path(path)
    header, lines, column_line, column_row = _parse_header(path)
    parsed = _check_header(header, lines, path, column_line)
    sep = _sep_of(column_row)
    columns = _split_names(column_row, sep)
    channels = parsed["channels"]
    time_cols = [c for c in columns if c.lower() == "time"]
    others = [c for c in columns if c.lower() != "time"]
    if len(time_cols) > 1 or sorted(others) != sorted(channels) or len(others) != len(set(others)):
        raise IngestError(f"the column names {columns} disagree with header key 'channels' {channels} "
                          f"(expected those names, and optionally one 'time' column)",
                          path=path, line=column_line)
    df = _read_table(path, column_line - 1, None, sep, column_line + 1, len(columns))
    df.columns = columns
    return _finish(df, path=path, reader="labtext", channels=channels,
                   time_col=time_cols[0] if time_cols else None, units=header["units"],
                   rate=parsed["sample_rate_hz"], first_line=column_line + 1, header=parsed,
                   header_lines=lines, sep=sep, n_columns=len(columns), notes=[])


# ---- plain CSV ------------------------------------------------------------
def _sniff_csv(head: bytes) -> bool:
    first = head.lstrip().split(b"\n", 1)[0]
    return bool(first) and not first.startswith(b"#")


def read_plain_csv(path, flume=None) -> RawRecording:
    """Parse a plain CSV (no header block); the flume profile gives channels, rate and units.

    The first row is either column names (``time`` optional, then channel names
    of the profile) or already numbers, in which case the columns are the
    profile's gauges in order (preceded by a time column when there is one more
    column than gauges).

    Raises
    ------
    IngestError
        Without a flume profile, or when the columns do not match it.
    """
    path = Path(path)
    if flume is None:
        raise IngestError("a plain CSV has no header block: give the flume profile (--flume) that "
                          "supplies its channel names, sample rate and units", path=path, line=1)
    with open(path, "r", encoding="utf-8", errors="replace") as fh:
        first = ""
        skipped = 0
        for first in fh:
            if first.strip():
                break
            skipped += 1
    sep = _sep_of(first)
    fields = _split_names(first.strip(), sep)
    profile = flume.gauge_names

    def is_number(text):
        try:
            float(text)
            return True
        except ValueError:
            return False

    notes = [f"channel map, sample rate ({flume.sample_rate:g} Hz) and units ({flume.daq_units}) "
             f"from the flume profile {flume.name}"]
    if all(is_number(f) for f in fields if f):
        n = len(fields)
        if n == len(profile):
            columns = list(profile)
        elif n == len(profile) + 1:
            columns = ["time"] + list(profile)
        else:
            raise IngestError(f"{n} columns, but the flume profile {flume.name} has {len(profile)} gauges "
                              f"(expected {len(profile)} columns, or {len(profile) + 1} with time first)",
                              path=path, line=skipped + 1)
        notes.append("no row of column names: columns taken as " + ", ".join(columns))
        df = _read_table(path, skipped, columns, sep, skipped + 1, len(columns))
        first_line = skipped + 1
    else:
        columns = fields
        unknown = [c for c in columns if c.lower() != "time" and c not in profile]
        if unknown or len(set(columns)) != len(columns) or not [c for c in columns if c.lower() != "time"]:
            raise IngestError(f"columns {columns}: expected names of the flume profile's gauges "
                              f"({', '.join(profile)}) and optionally 'time'", path=path, line=skipped + 1)
        df = _read_table(path, skipped, None, sep, skipped + 2, len(columns))
        df.columns = columns
        first_line = skipped + 2
    if flume.daq_units not in FILE_UNITS:
        raise IngestError(f"the flume profile's daq.units {flume.daq_units!r} is not one of "
                          f"{', '.join(FILE_UNITS)}", path=path)
    time_cols = [c for c in columns if c.lower() == "time"]
    channels = [c for c in columns if c.lower() != "time"]
    header = {"run": path.stem, "start": "", "sample_rate_hz": flume.sample_rate,
              "units": flume.daq_units, "channels": channels}
    notes.append("no trigger time: time measured from the first sample")
    return _finish(df, path=path, reader="csv", channels=channels,
                   time_col=time_cols[0] if time_cols else None, units=flume.daq_units,
                   rate=flume.sample_rate, first_line=first_line, header=header, header_lines={},
                   sep=sep, n_columns=len(columns), notes=notes)


register_reader("labtext", _sniff_labtext, read_lab_text,
                "lab text format: '# key: value' header block, column names, numeric rows")
register_reader("csv", _sniff_csv, read_plain_csv,
                "plain CSV; channel map, sample rate and units from the flume profile", fallback=True)
