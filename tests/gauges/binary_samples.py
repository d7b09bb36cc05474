"""Small TDMS and MAT files for the reader tests: the clean 10 Hz two-channel run of ``conftest.small_rows``,
and the data samples' paths and the η tolerance each file's precision allows."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from labwave.gauges.readers import write_mat, write_tdms
from labwave.flume import load_flume

from .conftest import small_rows

SAMPLES = Path(__file__).resolve().parents[2] / "data_samples"
#: the text sample, and the same synthetic run as TDMS and MAT (data_samples/make_samples.py)
TEXT_SAMPLE = SAMPLES / "rayleigh_gm_eps0.3.txt"
TDMS_SAMPLE = SAMPLES / "rayleigh_gm_eps0.3.tdms"
MAT_SAMPLE = SAMPLES / "rayleigh_gm_eps0.3.mat"


def small_columns(n=60):
    """(time [s], {WG1: mm, WG2: mm}) of ``small_rows``: a bump passing, still water reading 5 mm."""
    rows = [[float(v) for v in r.split(",")] for r in small_rows(n)]
    arr = np.array(rows)
    return arr[:, 0], {"WG1": arr[:, 1], "WG2": arr[:, 2]}


def small_tdms(path, *, channels=None, channel_properties=None, group_properties=None, root_properties=None,
               increment=0.1, units="mm", start="2026-01-01T09:00:00", segments=1, group="small", dtype=np.float64,
               extra=None):
    """The small run as a TDMS file: positions and depth in properties, trigger 0.5 s (as SMALL_HEADER).

    ``channel_properties`` entries add to or replace (None: remove) each channel's; ``extra`` adds
    channels (time, trigger, ...) after the gauges."""
    _, cols = small_columns()
    chans = dict(channels if channels is not None else cols)
    if extra:
        chans.update(extra)
    props = {"WG1": {"position_m": 3.0}, "WG2": {"position_m": 9.0}}
    for name, more in (channel_properties or {}).items():
        props.setdefault(name, {}).update(more)
    gprops = {"trigger_s": 0.5, "depth_m": 0.3}
    gprops.update(group_properties or {})
    gprops = {k: v for k, v in gprops.items() if v is not None}
    return write_tdms(path, chans, group=group, increment=increment, units=units, start=start, dtype=dtype,
                      channel_properties=props, group_properties=gprops, root_properties=root_properties,
                      segments=segments, force=True)


def small_mat(path, *, drop=(), struct="run", **changes):
    """The small run as a .mat file (a struct ``run``, or top-level variables with ``struct=None``);
    ``changes`` add or replace variables, ``drop`` leaves some out."""
    t, cols = small_columns()
    variables = {"time": t, **cols, "channels": ["WG1", "WG2"], "units": "mm", "sample_rate_hz": 10.0,
                 "start": "2026-01-01T09:00:00", "run": "small", "positions_m": np.array([3.0, 9.0]),
                 "trigger_s": 0.5, "depth_m": 0.3}
    variables.update(changes)
    for key in drop:
        variables.pop(key)
    return write_mat(path, variables, struct=struct, force=True)


def profile_with(tmp_path, tables: str) -> Path:
    """The bundled profile with ``tables`` (TOML text, e.g. a [readers.tdms] table) appended."""
    text = Path(load_flume("iitb_hr_wallingford").source).read_text()
    path = tmp_path / "lab.toml"
    path.write_text(text + "\n" + tables)
    return path


def eta_tolerance(calibrated_max: float, file_relative_precision: float) -> float:
    """Largest |η_file − η_text| [m] the file's own precision allows, for calibrated values up to
    ``calibrated_max`` [m] in magnitude.

    Each raw value the file holds is the text's within ``file_relative_precision`` of itself (half an
    ulp: 2⁻²⁴ for float32, 2⁻⁵³ for float64), so its calibrated value is off by at most that
    fraction of ``calibrated_max``, and the still-water level (a mean of such values) by at most as
    much again. The ingest then stores the calibrated value and η in float32 in both paths: two
    roundings that can each land one float32 ulp apart from the text's where the inputs differ.
    """
    ulp32 = float(np.spacing(np.float32(calibrated_max)))
    return 2.0 * file_relative_precision * calibrated_max + 2.0 * ulp32


def three_formats(folder: Path, **scene):
    """One synthetic run (``scene``: keywords of ``synthetic_recording``) written as lab text, TDMS
    (float32 volts, calibration in the channels' properties) and MAT (double mm): the three paths and
    the truth."""
    from labwave.gauges.synthetic import write_synthetic_binary, write_synthetic_recording

    truth = write_synthetic_recording(folder / "run.txt", force=True, **scene)
    for suffix in (".tdms", ".mat"):
        write_synthetic_binary(folder / f"run{suffix}", force=True, **scene)
    return folder / "run.txt", folder / "run.tdms", folder / "run.mat", truth
