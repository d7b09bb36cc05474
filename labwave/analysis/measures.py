"""All of the seed's measures on one GaugeDataset, as tables and JSON (seed §6, Tables 1–2).

:func:`analyse` runs, for every run of the dataset and every live gauge:
the main pulse (amplitude, crest arrival), the trailing wave a′/A, the
stability A_R against the gauge at 10 d (seed §6.1), Keulegan's predicted
amplitude from that gauge (eq. 32, with the flume's width), and with a theory
the RMS difference of the pulse from the theory's profile; for the run, the
celerity between gauge pairs (crest times and cross-correlation) and over the
seed's stretch (§6.3: the gauges at 10 d and 80 d where the dataset has both,
else first to last gauge; ``celerity_stretch`` says which), and its deviation
δ % from the exact solitary wave's celerity (NaN, with ``celerity_note``, where
the exact solution has no wave at the reference ε: a quiet record, or one above
the solver's range).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np
import pandas as pd
import xarray as xr

from labwave.analysis.celerity import celerity_from_crests, celerity_from_xcorr
from labwave.theory.damping import keulegan_amplitude
from labwave.analysis.profile import profile_rms
from labwave.analysis.pulse import main_pulse, trailing_wave
from labwave.constants import WATER_KINEMATIC_VISCOSITY
from labwave.errors import ConfigError, LabwaveWarning
from labwave.gauges.schema import QUALITY_FLAGS, validate_gauge_dataset
from labwave.gauges.stacking import run_attribute, run_names, select_run
from labwave.theory import THEORIES, get_theory

#: quality bits that take a sample out of the analysis (missing is NaN already)
EXCLUDED_FLAGS = QUALITY_FLAGS["clipped"] | QUALITY_FLAGS["dead_channel"] | QUALITY_FLAGS["not_recorded"]

#: the seed's single-letter case labels
THEORY_LETTERS = {"boussinesq": "B", "rayleigh": "R", "grimshaw": "G", "fenton": "F", "exact": "E"}


@dataclass
class AnalysisResult:
    """What :func:`analyse` found.

    Attributes
    ----------
    gauges : pandas.DataFrame
        One row per (run, gauge); columns documented in ``docs/analysis.md``.
    runs : list of dict
        One dict per run: celerities, δ %, the reference gauge, a′/A at the farthest gauge...
    meta : dict
        Depth, target ε, theory, how the exact celerity was obtained.
    """

    gauges: pd.DataFrame
    runs: list = field(default_factory=list)
    meta: dict = field(default_factory=dict)

    def to_json(self) -> dict:
        """The ``--json`` view: per gauge ``gauge``, ``x_m``, ``amplitude_m``, ``arrival_s``,
        ``trailing_ratio``, ``stability_pct`` (and more), per run ``celerity_m_s`` and, with a
        theory, ``celerity_deviation_pct``. One run: one object; several: ``{"runs": [...]}``."""
        out = []
        for run in self.runs:
            rows = self.gauges[self.gauges["run"] == run["run"]]
            obj = {k: _plain(v) for k, v in run.items()}
            if not self.meta.get("theory"):
                for key in ("celerity_deviation_pct",):
                    obj.pop(key, None)
            obj["gauges"] = [{k: _plain(v) for k, v in row.items() if k != "run"}
                             for row in rows.to_dict(orient="records")]
            out.append(obj)
        meta = {k: _plain(v) for k, v in self.meta.items()}
        if len(out) == 1:
            return {**meta, **out[0]}
        return {**meta, "runs": out}

    def seed_table(self) -> pd.DataFrame:
        """The layout of the seed's Tables 1 and 2: Nonlinearity, Case, a′/A (farthest gauge), δ %."""
        rows = []
        for run in self.runs:
            eps = run.get("epsilon_target", self.meta.get("epsilon_target", float("nan")))  # each run's own
            rows.append({"Nonlinearity": f"ε = {eps:g}",
                         "Case": run.get("case", ""), "Run": run["run"],
                         f"a'/A (x = {run.get('trailing_gauge_x_over_d', float('nan')):.0f}d)":
                             run.get("trailing_ratio_farthest"),
                         "δ %": run.get("celerity_deviation_pct")})
        return pd.DataFrame(rows)


def _plain(v):
    if isinstance(v, (np.floating, float)):
        return None if not math.isfinite(float(v)) else float(v)
    if isinstance(v, np.integer):
        return int(v)
    if isinstance(v, np.ndarray):
        return [_plain(x) for x in v.tolist()]
    return v


def exact_reference(depth: float, epsilon: float) -> tuple[float, str, str]:
    """The exact solitary wave's celerity [m/s] at ε, which solution gave it, and why it is NaN.

    Uses the registry's ``exact`` theory when labwave has one, else Fenton's
    ninth-order series (the best available estimate, within about 0.1 % of the
    exact celerity up to ε ≈ 0.5), and says which. The solution's
    ``validity()`` is asked first: outside its range (the exact solver's
    1e-4 ≤ ε ≤ 0.825: a quiet, still-water record, or a wave above the
    highest the solver computes) the celerity is NaN and the note says why;
    nothing is raised.

    Returns
    -------
    celerity : float
        [m/s], NaN when not available.
    name : str
        ``"exact"`` or ``"fenton"``.
    note : str
        Empty when the celerity is a number, else the reason it is NaN.
    """
    name = "exact" if "exact" in THEORIES else "fenton"
    if not (math.isfinite(epsilon) and epsilon > 0):
        return math.nan, name, f"no reference celerity: ε = {epsilon:.4g} is not a positive number"
    wave = get_theory(name).from_epsilon(depth, epsilon)
    v = wave.validity()
    if not v.ok:
        return math.nan, name, f"no reference celerity: {v.reason}"
    return float(wave.celerity), name, ""


def exact_celerity(depth: float, epsilon: float) -> float:
    """The exact solitary wave's celerity [m/s] at ε.

    As :func:`exact_reference` without the solution's name and the note: NaN
    (not an error) where ε is outside the solution's range.
    """
    return exact_reference(depth, epsilon)[0]


def _xcorr(t, eta, x, pulses, a: int, b: int) -> float:
    """Cross-correlation celerity [m/s] between gauges a and b, each windowed ±1.5 FWHM about its crest."""
    pa, pb = pulses[a], pulses[b]
    return celerity_from_xcorr(t, eta[a], eta[b], x[a], x[b],
                               window1=(pa.arrival - 1.5 * pa.fwhm, pa.arrival + 1.5 * pa.fwhm),
                               window2=(pb.arrival - 1.5 * pb.fwhm, pb.arrival + 1.5 * pb.fwhm))


#: a gauge counts as "at 10 d" (or 80 d) when its x/d is within this of 10 (or 80)
STRETCH_TOLERANCE_D = 2.0


def _stretch_gauges(x: np.ndarray, depth: float, live: np.ndarray):
    """(gauge at 10 d, gauge at 80 d), the live ones nearest within STRETCH_TOLERANCE_D depths, else None."""
    out = []
    for station in (10.0, 80.0):
        dist = np.abs(x[live] / depth - station)
        if not dist.size or dist.min() > STRETCH_TOLERANCE_D:
            return None
        out.append(int(live[np.argmin(dist)]))
    return tuple(out)


def masked_eta(ds: xr.Dataset) -> xr.DataArray:
    """The dataset's η [m] with the samples that ``EXCLUDED_FLAGS`` take out of the analysis set to NaN."""
    eta = ds["eta"]
    if "quality" in ds:
        eta = eta.where((ds["quality"] & EXCLUDED_FLAGS) == 0)
    return eta


def _width(ds: xr.Dataset, width, run: int = 0) -> float:
    """Flume width B [m] of run ``run``: as given, else the dataset's ``flume_width``, else its profile's."""
    if width is not None:
        return float(width)
    w = float(run_attribute(ds, "flume_width", run, math.nan))
    if math.isfinite(w) and w > 0:
        return w
    name = str(run_attribute(ds, "flume", run, ""))
    if name:
        from labwave.flume import load_flume

        try:
            return load_flume(name).width
        except ConfigError:
            pass
    return math.nan


def _reference_gauge(x: np.ndarray, depth: float, live: np.ndarray) -> int:
    """Index of the live gauge nearest 10 d (seed §6.1) within 2 d, else the first live gauge."""
    idx = np.flatnonzero(live)
    if not idx.size:
        return -1
    near = idx[np.argmin(np.abs(x[idx] - 10.0 * depth))]
    if abs(x[near] - 10.0 * depth) <= 2.0 * depth:
        return int(near)
    return int(idx[np.argmin(x[idx])])


def analyse(ds: xr.Dataset, *, theory: str | None = None, width: float | None = None,
            nu: float = WATER_KINEMATIC_VISCOSITY) -> AnalysisResult:
    """Measure every run and gauge of a GaugeDataset as the seed does.

    Parameters
    ----------
    ds : xarray.Dataset
        A GaugeDataset (optionally with a ``run`` dimension).
    theory : str, optional
        A theory of the registry to compare profiles with (and to report δ %).
    width : float, optional
        Flume width B [m] for Keulegan (default: the dataset's ``flume_width`` or its profile's).
    nu : float
        Kinematic viscosity [m²/s].

    Returns
    -------
    AnalysisResult
    """
    validate_gauge_dataset(ds)
    if theory is not None:
        get_theory(theory)  # refuse an unknown name early, listing the valid ones
    depth = float(ds.attrs["depth"])
    runs = run_names(ds)
    t = ds["time"].values
    x = ds["x"].values
    names = [str(g) for g in ds["gauge"].values]
    rows = []
    run_out = []
    exact_name = None
    for r, run in enumerate(runs):
        # the run's own provenance (a stacked dataset holds what differs between its runs over ``run``)
        eps_target = float(run_attribute(ds, "epsilon", r, math.nan))
        B = _width(ds, width, r)
        target = str(run_attribute(ds, "theory", r, ""))
        letter = THEORY_LETTERS.get(target.lower(), target)
        case = " ".join(p for p in (letter, str(run_attribute(ds, "method", r, "")).upper()) if p)
        eta = masked_eta(select_run(ds, r)).values
        pulses = [main_pulse(t, eta[g]) for g in range(len(names))]
        live = np.array([math.isfinite(p.amplitude) for p in pulses])
        ref = _reference_gauge(x, depth, live)
        a_ref = pulses[ref].amplitude if ref >= 0 else math.nan
        for g, name in enumerate(names):
            p = pulses[g]
            tr = trailing_wave(t, eta[g], p)
            a_k = (keulegan_amplitude(a_ref, max(0.0, x[g] - x[ref]), depth, B, nu)
                   if ref >= 0 and math.isfinite(B) and math.isfinite(a_ref) else math.nan)
            rms = (profile_rms(t, eta[g], theory=theory, depth=depth, amplitude=p.amplitude,
                               arrival=p.arrival) if theory else math.nan)
            stab = 100.0 * (p.amplitude - a_ref) / a_ref if ref >= 0 else math.nan
            rows.append({
                "run": str(run), "gauge": name, "x_m": float(x[g]), "x_over_d": float(x[g] / depth),
                "amplitude_m": p.amplitude, "epsilon_measured": p.amplitude / depth,
                "arrival_s": p.arrival, "fwhm_s": p.fwhm, "noise_m": p.noise,
                "stability_pct": stab, "trailing_ratio": tr.ratio, "trailing_kind": tr.kind,
                "trailing_elevation_m": tr.elevation, "trailing_time_s": tr.time,
                "keulegan_amplitude_m": a_k,
                "keulegan_damping_pct": 100.0 * (1.0 - a_k / a_ref) if ref >= 0 else math.nan,
                "measured_damping_pct": 0.0 - stab,
                "profile_rms_m": rms, "profile_rms_pct": 100.0 * rms / p.amplitude if theory else math.nan,
            })
        idx = np.flatnonzero(live)
        info = {"run": str(run), "case": case, "epsilon_target": eps_target,
                "stability_reference_gauge": names[ref] if ref >= 0 else "",
                "celerity_m_s": math.nan, "celerity_xcorr_m_s": math.nan}
        if idx.size >= 2:
            first, last = int(idx[np.argmin(x[idx])]), int(idx[np.argmax(x[idx])])
            pf, pl = pulses[first], pulses[last]
            pairs = []
            order = idx[np.argsort(x[idx])]
            for a, b in zip(order[:-1], order[1:]):
                pa, pb = pulses[a], pulses[b]
                pairs.append({"from": names[a], "to": names[b],
                              "crest_m_s": celerity_from_crests(x[a], pa.arrival, x[b], pb.arrival),
                              "xcorr_m_s": _xcorr(t, eta, x, pulses, a, b)})
            info["celerity_pairs"] = pairs
            info["celerity_first_last_m_s"] = celerity_from_crests(x[first], pf.arrival, x[last], pl.arrival)
            # the seed's stretch (§6.3): 10 d -> 80 d where the dataset has both gauges, else first -> last
            pair = _stretch_gauges(x, depth, idx)
            if pair is not None:
                a, b = pair
                info["celerity_10d_80d_m_s"] = celerity_from_crests(x[a], pulses[a].arrival,
                                                                    x[b], pulses[b].arrival)
                info["celerity_stretch"] = "10d-80d"
            else:
                a, b = first, last
                info["celerity_stretch"] = "first-last"
            pa, pb = pulses[a], pulses[b]
            info["celerity_m_s"] = celerity_from_crests(x[a], pa.arrival, x[b], pb.arrival)
            info["celerity_xcorr_m_s"] = _xcorr(t, eta, x, pulses, a, b)
            info["celerity_gauges"] = f"{names[a]} -> {names[b]}"
            eps_ref = eps_target
            eps_source = "target"
            if not math.isfinite(eps_ref):
                eps_ref = float(np.nanmean([pa.amplitude, pb.amplitude]) / depth)
                eps_source = f"measured (mean of {names[a]} and {names[b]})"
            c_ex, exact_name, note = exact_reference(depth, eps_ref)
            info["celerity_exact_m_s"] = c_ex
            info["celerity_reference"] = exact_name
            info["celerity_reference_epsilon"] = eps_ref
            info["celerity_reference_epsilon_source"] = eps_source
            info["celerity_deviation_pct"] = 100.0 * (info["celerity_m_s"] - c_ex) / c_ex
            if note:
                info["celerity_note"] = note
                warnings.warn(f"run {run}: {note}", LabwaveWarning, stacklevel=2)
            if theory and math.isfinite(eps_ref) and eps_ref > 0:
                wave = get_theory(theory).from_epsilon(depth, eps_ref)
                info["celerity_theory_m_s"] = float(wave.celerity) if wave.validity().ok else math.nan
            info["trailing_ratio_farthest"] = rows[-len(names) + last]["trailing_ratio"]
            info["trailing_gauge"] = names[last]
            info["trailing_gauge_x_over_d"] = float(x[last] / depth)
        else:
            warnings.warn(f"run {run}: fewer than two live gauges; no celerity", LabwaveWarning, stacklevel=2)
        run_out.append(info)
    meta = {"depth_m": depth, "epsilon_target": float(run_attribute(ds, "epsilon", 0, math.nan)),
            "theory": theory or "", "target_theory": str(run_attribute(ds, "theory", 0, "")),
            "method": str(run_attribute(ds, "method", 0, "")), "flume_width_m": _width(ds, width, 0),
            "source": str(ds.attrs.get("source", "")),
            "exact_celerity_from": exact_name or ("exact" if "exact" in THEORIES else "fenton")}
    return AnalysisResult(gauges=pd.DataFrame(rows), runs=run_out, meta=meta)


def format_report(result: AnalysisResult) -> str:
    """The printed report: the per-gauge table and the seed's Tables 1–2 layout."""
    cols = ["run", "gauge", "x_over_d", "amplitude_m", "epsilon_measured", "arrival_s", "stability_pct",
            "trailing_ratio", "keulegan_damping_pct", "measured_damping_pct"]
    if result.meta.get("theory"):
        cols.append("profile_rms_pct")
    df = result.gauges[cols].copy()
    lines = [f"depth {result.meta['depth_m']:g} m, target ε {result.meta['epsilon_target']:g}, "
             f"flume width {result.meta['flume_width_m']:g} m, source {result.meta['source']}"]
    lines.append(df.to_string(index=False, float_format=lambda v: f"{v:.4g}"))
    for run in result.runs:
        c = run.get("celerity_m_s", math.nan)
        text = (f"run {run['run']}: celerity {c:.4f} m/s ({run.get('celerity_gauges', '')}, "
                f"{run.get('celerity_stretch', '')} stretch, crests)")
        if math.isfinite(run.get("celerity_xcorr_m_s", math.nan)):
            text += f", {run['celerity_xcorr_m_s']:.4f} m/s (cross-correlation)"
        if "celerity_10d_80d_m_s" in run:
            text += f"; 10d -> 80d {run['celerity_10d_80d_m_s']:.4f} m/s"
        if math.isfinite(run.get("celerity_exact_m_s", math.nan)):
            text += (f"; {run['celerity_reference']} at ε = {run['celerity_reference_epsilon']:.3g}: "
                     f"{run['celerity_exact_m_s']:.4f} m/s, δ = {run['celerity_deviation_pct']:+.2f} %")
        if run.get("celerity_note"):
            text += f"; δ not computed ({run['celerity_note']})"
        lines.append(text)
    lines.append("")
    lines.append("Seed Tables 1-2 layout:")
    lines.append(result.seed_table().to_string(index=False, float_format=lambda v: f"{v:.4f}"))
    return "\n".join(lines)


def write_table(result: AnalysisResult, path, *, force: bool = False):
    """Write the per-(run, gauge) table as CSV, atomically, with the seed's Tables 1–2 columns first.

    The columns ``nonlinearity`` (target ε) and ``case`` (theory letter and
    method, e.g. "R GM") lead, as in the seed's tables; ``trailing_ratio`` is
    Table 1's a′/A and ``celerity_deviation_pct`` Table 2's δ % (per run,
    repeated on its gauges' rows).

    Raises
    ------
    ConfigError
        When ``path`` exists and ``force`` is False.
    """
    from labwave._io import atomic_write, check_writable

    target = check_writable(path, force=force)
    table = result.gauges.copy()
    for key in ("celerity_deviation_pct", "celerity_m_s", "case"):
        table.insert(0, key, table["run"].map({r["run"]: r.get(key) for r in result.runs}))
    table.insert(0, "nonlinearity", result.meta["epsilon_target"])
    front = ["nonlinearity", "case", "run", "gauge", "x_over_d", "trailing_ratio", "celerity_deviation_pct"]
    table = table[front + [c for c in table.columns if c not in front]]
    return atomic_write(target, lambda tmp: table.to_csv(tmp, index=False, float_format="%.6g"), force=force)
