"""The report's figures: matplotlib figures embedded as PNG data URIs, and the drive file's plot.

The gauge figures are :mod:`labwave.plots` / :func:`labwave.analysis.compare.plot_compare`'s;
the only figure drawn here is the drive file's (its samples as read, not a
:class:`~labwave.wavemaker.Programme`).
"""

from __future__ import annotations

import base64
import io
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

#: resolution of the embedded PNGs [dots per inch]: sharp on screen and on an A4 print at full
#: width (17 cm), about 100-200 kB a figure
DPI = 110


def data_uri(fig: Figure, *, dpi: int = DPI) -> str:
    """``fig`` as a ``data:image/png;base64,...`` URI (the figure is closed afterwards)."""
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=dpi, bbox_inches="tight")
    fig.clear()
    return "data:image/png;base64," + base64.b64encode(buffer.getvalue()).decode("ascii")


_PHASE_COLOURS = {"ramp": "#8da0cb", "hold": "#cccccc", "stroke": "#fc8d62", "retract": "#66c2a5"}


def plot_drive(drive, limits: dict) -> Figure:
    """The drive file's position and velocity against time, phases shaded, the limits dashed.

    Parameters
    ----------
    drive : labwave.wavemaker.export.DriveFile
        The drive file as read.
    limits : dict
        ``half_stroke_m`` [m] and ``velocity_m_s`` [m/s] (NaN where unknown).
    """
    t, x, ph = drive.t, drive.x, drive.phase
    u = np.gradient(x, t)
    fig = Figure(figsize=(9.0, 3.4))
    ax = fig.subplots()
    edges = np.flatnonzero(ph[1:] != ph[:-1]) + 1
    for a, b in zip(np.r_[0, edges], np.r_[edges, len(t) - 1]):
        ax.axvspan(t[a], t[b], color=_PHASE_COLOURS.get(str(ph[a]), "#eeeeee"), alpha=0.35, lw=0)
        if t[b] - t[a] > 0.06 * (t[-1] - t[0]):
            ax.text(0.5 * (t[a] + t[b]), 0.98, str(ph[a]), transform=ax.get_xaxis_transform(),
                    ha="center", va="top", fontsize=8)
    ax.plot(t, x * 1e3, color="k", lw=1.2, label="position")
    half = limits.get("half_stroke_m", np.nan)
    if np.isfinite(half):
        for sign in (-1, 1):
            ax.axhline(sign * half * 1e3, color="k", ls="--", lw=0.8)
    ax.set_xlabel("drive time t [s]")
    ax.set_ylabel("paddle position from mid-stroke [mm]")
    ax_u = ax.twinx()
    ax_u.plot(t, u, color="tab:red", lw=1.0, label="velocity")
    vmax = limits.get("velocity_m_s", np.nan)
    if np.isfinite(vmax):
        ax_u.axhline(vmax, color="tab:red", ls=":", lw=0.8)
        ax_u.axhline(-vmax, color="tab:red", ls=":", lw=0.8)
    ax_u.set_ylabel("velocity [m/s]", color="tab:red")
    ax.set_title(f"drive file {Path(drive.path).name}: position (stroke limit dashed), "
                 f"velocity (limit dotted)", fontsize=9)
    fig.tight_layout()
    return fig
