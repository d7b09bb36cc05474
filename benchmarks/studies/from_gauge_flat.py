"""A flat flume driven from WG1 (labwave.tuning.from_gauge) on data_samples/: WG2–WG4 against the files' truths.

    nice python -m benchmarks.studies.from_gauge_flat --write      # ≈ 3 min on 2 shared cores
    nice python -m benchmarks.studies.from_gauge_flat --runs sgn:walls --files rayleigh_gm_eps0.3.txt

Each lab-text sample of data_samples/ (README.md there: a theory's solitary wave whose amplitude
decays by Keulegan's eq. 32 while its crest travels at the theory's celerity of the paddle's
amplitude, 1 mm noise, a 5 mm offset, 0.5 % dropouts; truths in truth.json; the .tdms and .mat
files are the ε = 0.3 Rayleigh run again and are not repeated) is ingested, and the twin is driven
so that it reproduces WG1's record (twin_from_gauge) with each model and losses of ``--runs``
(default: SGN and the potential model with their wall losses, and both without losses, which
separates the boundary layer's effect on the arrival). Per file and run:

* the WG1 match: the RMS of twin − record over the pulse's window relative to the crest, against the
  smoothed record (what the correction aims at: GaugeDrive.error), the raw record (GaugeDrive.raw_error)
  and the noise-free record (the generator's signal, rebuilt by labwave.gauges.synthetic from
  data_samples/make_samples.py's scene and seed); and the noise floor: the smoothed record against the
  noise-free one (what no twin can match better than, unless it reproduces the noise);
* per gauge: the twin's crest and crest time (labwave.analysis.pulse.main_pulse on the twin's dataset,
  on the run's own time axis) against the truth and against the record's own (main_pulse of the
  record: labwave's analysis); the arrival errors relative to the truth's time from the trigger; the
  travel time from WG1 against the truth's;
* the arrival a lossy, exact model would have against the truth: the truth's crest travels at one
  celerity, that of the paddle's amplitude, while a real crest travels at that of its own (lower,
  decaying) amplitude and lags behind by the boundary layer's phase shift. Both are measured on the
  damped KdV equation (labwave.twin.verification.damped_kdv, an independent solver): a soliton of the
  truth's WG1 amplitude run from WG1 with the twin's laminar layers (bed and both walls) and
  without (ν = 0), plus the difference of the inviscid crest's travel at its own celerity (the
  theory's, of WG1's amplitude) from the truth's.

Writes docs/validation/from_gauge_flat.{csv,md} with --write; prints every figure.
"""

from __future__ import annotations

import importlib.util
import json
import math
import time
import warnings

import numpy as np
import pandas as pd

from benchmarks._common import REPO, VALIDATION, parser, write_csv, write_text
from labwave.analysis.measures import masked_eta
from labwave.analysis.pulse import main_pulse
from labwave.constants import GRAVITY, WATER_KINEMATIC_VISCOSITY
from labwave.errors import LabwaveWarning, SimulationError
from labwave.flume import load_flume
from labwave.gauges.ingest import read_gauge_file
from labwave.gauges.synthetic import synthetic_recording
from labwave.theory import get_theory
from labwave.tuning.from_gauge import smoothed_record, twin_from_gauge
from labwave.twin.verification.damped_kdv import damped_kdv_soliton

SAMPLES = REPO / "data_samples"
FLUME = "iitb_hr_wallingford"
FILES = ("rayleigh_gm_eps0.1.txt", "rayleigh_gm_eps0.3.txt", "fenton_mmtm_eps0.3.txt", "rayleigh_gm_eps0.6.txt")
RUNS = ("sgn:walls", "potential:walls", "sgn:none", "potential:none")
"""model:losses of each twin run per file."""
TARGETS = {"amplitude": 0.01, "arrival": 0.002, "wg1_rms": 0.01}
"""Issue 30 item 3: WG2–WG4 within 1 % in amplitude and 0.2 % in arrival; WG1 matched within 1 % RMS of its crest."""


def _make_samples():
    spec = importlib.util.spec_from_file_location("make_samples", SAMPLES / "make_samples.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def clean_record(name: str) -> tuple[np.ndarray, np.ndarray]:
    """The noise-free η [m] of a sample at its gauges (n, gauge) and its times from the trigger [s]."""
    ms = _make_samples()
    _, eps, theory, method, ratio, seed = next(s for s in ms.SAMPLES if s[0] == name)
    rec = synthetic_recording(FLUME, epsilon=eps, theory=theory, method=method, trailing_ratio=ratio, seed=seed,
                              run=name.removesuffix(".txt"), **ms.IMPERFECTIONS)
    return rec.time - float(rec.header["trigger_s"]), rec.clean


def exact_model(amplitude_wg1: float, distances: np.ndarray, depth: float, width: float, truth_celerity: float,
                theory: str) -> dict:
    """What an exact model with the twin's laminar layers shows against the truth at ``distances`` from WG1.

    A damped KdV soliton of WG1's amplitude (labwave.twin.verification.damped_kdv, an independent solver of
    the same layers: bed and both walls) against the same undamped, run from WG1. Returns, per distance:
    ``layer_lag`` [s], the damped crest's time less the undamped's (its slower, decaying crest and the layer's
    phase shift together); ``celerity_lag`` [s], the inviscid crest's travel at the theory's celerity of WG1's
    amplitude less the truth's at its one celerity; ``decay`` [-], the damped crest over WG1's.
    """
    reach = float(np.max(distances)) / depth + 5.0  # [depths]: past the last gauge, whose crest lags
    runs = [damped_kdv_soliton(amplitude_wg1 / depth, depth, width, nu=nu, distance_depths=reach, records=401)
            for nu in (WATER_KINEMATIC_VISCOSITY, 0.0)]
    # the records are equally spaced in steps over the run's t_end = distance / (c0 (1 + eps/2))
    t_end = reach * depth / (math.sqrt(GRAVITY * depth) * (1.0 + 0.5 * runs[0].epsilon))
    times = [np.unique(np.round(np.linspace(0, round(t_end / r.dt), 401))).astype(int) * r.dt for r in runs]
    # the crest's time at each distance, damped less undamped
    layer = np.interp(distances, runs[0].distance, times[0]) - np.interp(distances, runs[1].distance, times[1])
    c1 = float(get_theory(theory).from_epsilon(depth, amplitude_wg1 / depth).celerity)
    decay = np.interp(distances, runs[0].distance, runs[0].amplitude) / runs[0].amplitude[0]
    return {"layer_lag": layer, "celerity_lag": distances / c1 - distances / truth_celerity, "decay": decay}


def one_file(name, runs, truth, ny=None):
    """Every figure of one sample under each run of ``runs``: a list of row dicts (one per gauge and run)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", LabwaveWarning)
        lab = read_gauge_file(SAMPLES / name, FLUME)
    flume = load_flume(FLUME)
    t = np.asarray(lab["time"].values, dtype=float)
    t_clean, clean = clean_record(name)
    if not np.allclose(t_clean, t, atol=1e-9):
        raise RuntimeError(f"{name}: the rebuilt noise-free record is not on the run's time axis")
    raw = np.asarray(masked_eta(lab).values, dtype=float)  # (gauge, time)
    measured = [main_pulse(t, raw[k]) for k in range(raw.shape[0])]
    a_true = np.asarray(truth["amplitude"])
    t_true = np.asarray(truth["arrival"])
    x = np.asarray(truth["x"])
    exact = exact_model(a_true[0], x - x[0], float(truth["depth"]), flume.width, truth["celerity"], truth["theory"])
    rows = []
    for spec in runs:
        model, losses = spec.split(":")
        t0 = time.perf_counter()
        stopped = ""
        try:
            twin, found = twin_from_gauge(lab, FLUME, model=model, resolution=ny, losses=losses)
        except SimulationError as exc:
            # the prediction's run stopped: its gauges until then, if the crests had passed them
            stopped = str(exc).splitlines()[0]
            print(f"{name} {spec}: stopped: {stopped}")
            if getattr(exc, "partial", None) is None or getattr(exc, "drive", None) is None:
                rows.append({"file": name, "model": model, "losses": losses, "stopped": stopped})
                continue
            twin, found = exc.partial, exc.drive
        wall = time.perf_counter() - t0
        w0, w1 = found.window
        inside = (t >= w0) & (t <= w1)
        crest = found.amplitude
        smooth = smoothed_record(t, raw[0], found.cutoff)
        sim1 = np.asarray(twin["eta"].values[0], dtype=float)

        def rms(a, b):
            return float(np.sqrt(np.nanmean((a - b)[inside] ** 2)) / crest)

        figures = {"file": name, "model": found.model, "losses": losses, "resolution": found.resolution,
                   "wall_s": wall, "runs": len(found.errors), "carry": found.carry,
                   "wg1_rms_per_run": " ".join(f"{e:.4f}" for e in found.errors), "carries": " ".join(found.carries),
                   "wg1_rms_smoothed": rms(sim1, smooth), "wg1_rms_raw": rms(sim1, raw[0]),
                   "wg1_rms_clean": rms(sim1, clean[:, 0]), "noise_floor_smoothed": rms(smooth, clean[:, 0]),
                   "cutoff_hz": found.cutoff, "stopped": stopped}
        print(f"{name} {found.model}:{losses} at {found.resolution:g}: WG1 RMS per run "
              + ", ".join(f"{e:.2%} ({law})" for e, law in zip(found.errors, found.carries))
              + f"; the output's WG1 against the smoothed record {figures['wg1_rms_smoothed']:.2%}, raw "
              f"{figures['wg1_rms_raw']:.2%}, noise-free {figures['wg1_rms_clean']:.2%} (smoothed record against "
              f"noise-free: {figures['noise_floor_smoothed']:.2%}); {wall:.1f} s wall")
        # like with like: the truth's crest time plus what an exact model with these losses lags behind it
        expected = exact["celerity_lag"] + (exact["layer_lag"] if losses != "none" else 0.0)
        decay = exact["decay"] if losses != "none" else np.ones_like(x)
        p1 = main_pulse(t, np.nan_to_num(sim1))
        for k, gauge in enumerate(truth["gauge"]):
            p = main_pulse(t, np.nan_to_num(twin["eta"].values[k])) if k else p1
            row = dict(figures, gauge=gauge, x_m=x[k], amplitude_twin_m=p.amplitude, amplitude_truth_m=a_true[k],
                       amplitude_measured_m=measured[k].amplitude, arrival_twin_s=p.arrival,
                       arrival_truth_s=t_true[k], arrival_measured_s=measured[k].arrival,
                       amplitude_error_truth=p.amplitude / a_true[k] - 1.0,
                       amplitude_error_measured=p.amplitude / measured[k].amplitude - 1.0,
                       arrival_error_truth=p.arrival / t_true[k] - 1.0,
                       arrival_error_measured=p.arrival / measured[k].arrival - 1.0,
                       travel_error_truth_s=(p.arrival - p1.arrival) - (t_true[k] - t_true[0]),
                       expected_amplitude_error_truth=a_true[0] * decay[k] / a_true[k] - 1.0,
                       expected_layer_lag_s=exact["layer_lag"][k], expected_lag_truth_s=expected[k],
                       expected_arrival_error_truth=expected[k] / t_true[k],
                       arrival_error_exact_model=(p.arrival - t_true[k] - expected[k]) / t_true[k])
            rows.append(row)
            print(f"  {gauge}: A {p.amplitude * 1e3:7.2f} mm: {row['amplitude_error_truth']:+.2%} of the truth "
                  f"{a_true[k] * 1e3:.2f}, {row['amplitude_error_measured']:+.2%} of the record's "
                  f"{measured[k].amplitude * 1e3:.2f} (an exact model with these losses: "
                  f"{row['expected_amplitude_error_truth']:+.2%});  crest {p.arrival:7.3f} s: {row['arrival_error_truth']:+.2%}"
                  f" of the truth's {t_true[k]:.3f}, {row['arrival_error_measured']:+.2%} of the record's "
                  f"{measured[k].arrival:.3f}; travel from WG1 {row['travel_error_truth_s'] * 1e3:+.1f} ms against "
                  f"the truth's (an exact model with these losses: {expected[k] * 1e3:+.1f} ms, "
                  f"{row['expected_arrival_error_truth']:+.2%}; the twin against it {row['arrival_error_exact_model']:+.2%})")
    return rows


def _pct(v, digits=2):
    return "" if v is None or not np.isfinite(v) else f"{100 * v:+.{digits}f}"


def _met(value, bound):
    return "met" if abs(value) <= bound else "**missed**"


def markdown(frame: pd.DataFrame, command: str) -> str:
    """The study's tables (docs/validation/from_gauge_flat.md)."""
    lines = ["# A flat flume driven from WG1: the twin's WG2–WG4 on data_samples/ (generated)", "",
             f"Written by `{command}` (benchmarks/studies/from_gauge_flat.py; its docstring says how each figure "
             "is made); the discussion is in docs/lab_loop.md (\"A twin driven by a measured gauge\"). The samples "
             "are synthetic (data_samples/README.md): a theory's solitary wave decaying by Keulegan's eq. 32 while "
             "its crest keeps the theory's celerity of the paddle's amplitude, with 1 mm noise, a 5 mm offset and "
             "0.5 % dropouts. Issue 30 item 3 asks WG2–WG4 within 1 % in amplitude and 0.2 % in arrival, WG1 "
             "matched within 1 % RMS of its crest.", "",
             "## The WG1 match", "",
             "RMS of twin − record over the pulse's window relative to the crest [%]: after each twin run of the "
             "search (the carry law of each in brackets; the best run is kept), then the output's WG1 against the "
             "smoothed record (what the search aims at), the raw record and the noise-free record (the "
             "generator's signal); the noise floor is the smoothed record against the noise-free one.", "",
             "| file | model | losses | resolution | per run | smoothed | raw | noise-free | noise floor | wall [s] "
             "| note |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    has_gauge = frame["gauge"].notna() if "gauge" in frame else pd.Series(False, index=frame.index)
    for _, r in frame[has_gauge & (frame.get("gauge") == "WG1")].iterrows():
        per_run = ", ".join((f"{100 * float(e):.2f}" if np.isfinite(float(e)) else "stopped") + f" ({law})"
                            for e, law in zip(str(r["wg1_rms_per_run"]).split(), str(r["carries"]).split()))
        lines.append(f"| {r['file']} | {r['model']} | {r['losses']} | {r['resolution']:g} | {per_run} "
                     f"| {100 * r['wg1_rms_smoothed']:.2f} | {100 * r['wg1_rms_raw']:.2f} "
                     f"| {100 * r['wg1_rms_clean']:.2f} | {100 * r['noise_floor_smoothed']:.2f} | {r['wall_s']:.1f} "
                     f"| {'the prediction stopped: ' + r['stopped'] if isinstance(r['stopped'], str) and r['stopped'] else ''} |")
    for _, r in frame[~has_gauge].iterrows():
        lines.append(f"| {r['file']} | {r['model']} | {r['losses']} | | | | | | | | stopped: {r['stopped']} |")
    lines += ["", "## WG2–WG4", "",
              "Errors relative, in %; arrival from the paddle trigger. *A*: the twin's crest against the truth, "
              "against the record's own crest (labwave's analysis of the record: main_pulse), and what an exact "
              "model with the same losses shows against the truth (damped KdV from WG1's true amplitude: the "
              "twin's laminar layers, none of its code; without losses, none). *t*: the crest time against the "
              "truth's, the record's, what the exact model shows against the truth (its crest slows as it decays "
              "and lags by its layer's phase shift; the truth's keeps one celerity), and the twin against the "
              "truth plus that lag. Verdicts against the issue's bounds: A within 1 % of the truth, t within "
              "0.2 % of the truth, and of the truth plus the exact model's lag.", "",
              "| file | model | losses | gauge | A − truth | A − record | exact: A − truth | t − truth | t − record "
              "| exact: t − truth | t − (truth + lag) | A 1 % | t 0.2 % | t 0.2 % with the lag |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for _, r in frame[has_gauge & (frame.get("gauge") != "WG1")].iterrows():
        lines.append(f"| {r['file']} | {r['model']} | {r['losses']} | {r['gauge']} "
                     f"| {_pct(r['amplitude_error_truth'])} | {_pct(r['amplitude_error_measured'])} "
                     f"| {_pct(r['expected_amplitude_error_truth'])} "
                     f"| {_pct(r['arrival_error_truth'])} | {_pct(r['arrival_error_measured'])} "
                     f"| {_pct(r['expected_arrival_error_truth'])} | {_pct(r['arrival_error_exact_model'])} "
                     f"| {_met(r['amplitude_error_truth'], TARGETS['amplitude'])} "
                     f"| {_met(r['arrival_error_truth'], TARGETS['arrival'])} "
                     f"| {_met(r['arrival_error_exact_model'], TARGETS['arrival'])} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = parser(__doc__)
    ap.add_argument("--files", default=",".join(FILES), help="comma-separated samples of data_samples/")
    ap.add_argument("--runs", default=",".join(RUNS), help="comma-separated model:losses")
    ap.add_argument("--ny", type=float, default=None, help="the twin's resolution (default: sized by the twin)")
    ap.add_argument("--write", action="store_true", help="write docs/validation/from_gauge_flat.{csv,md}")
    args = ap.parse_args(argv)
    truths = json.loads((SAMPLES / "truth.json").read_text())
    runs = args.runs.split(",")
    rows = []
    for name in args.files.split(","):
        rows += one_file(name, runs, truths[name], args.ny)
    frame = pd.DataFrame(rows)
    if args.write:
        write_csv(frame, VALIDATION / "from_gauge_flat.csv", float_format="%.6g")
        command = "nice python -m benchmarks.studies.from_gauge_flat --write"
        write_text(VALIDATION / "from_gauge_flat.md", markdown(frame, command))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
