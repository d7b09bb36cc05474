"""The exact (Euler) solitary wave: against the reference table, itself, Rayleigh and the wavemaker."""

import json
import math
import warnings

import numpy as np
import pandas as pd
import pytest
from scipy import integrate
from scipy.fft import dct
from scipy.optimize import brentq

from labwave.cli import main
from labwave.constants import FASTEST_FROUDE, GRAVITY, WATER_DENSITY
from labwave.errors import ConfigError, ConvergenceError, LabwaveWarning
from labwave.theory import THEORIES, get_theory
from labwave.theory import exact as ex
from labwave.theory.exact import Exact, fastest_wave, petviashvili, solve
from labwave.theory.rayleigh import Rayleigh


@pytest.fixture(scope="module")
def table(reference_dir):
    return pd.read_csv(reference_dir / "exact_solitary_wave.csv", comment="#")


@pytest.fixture(scope="module")
def profile_table(reference_dir):
    return pd.read_csv(reference_dir / "exact_profile_eps0.3.csv", comment="#")


def test_registered_as_exact():
    assert THEORIES["exact"] is Exact and get_theory("EXACT") is Exact


# ---- the independent computation in tests/data/reference -------------------------------
@pytest.mark.parametrize("row", range(6))
def test_matches_reference_table(table, row):
    r = table.iloc[row]
    s = solve(r.epsilon)
    assert s.spectral_tail < 1e-9
    # the table is given to 12 decimals; 1e-6 is asked, we hold 1e-9
    for ours, theirs in ((s.froude, r.froude), (s.mass, r.mass), (s.kinetic_energy, r.kinetic_energy),
                         (s.potential_energy, r.potential_energy)):
        assert ours == pytest.approx(theirs, rel=1e-9, abs=2e-12)


def test_dimensional_quantities_follow_the_table(table):
    r = table.set_index("epsilon").loc[0.5]
    d = 0.45
    w = Exact.from_epsilon(d, 0.5)
    assert w.celerity == pytest.approx(r.froude * math.sqrt(GRAVITY * d), rel=1e-10)
    assert w.froude == pytest.approx(r.froude, rel=1e-10)
    assert w.volume == pytest.approx(r.mass * d**2, rel=1e-10)
    scale = WATER_DENSITY * GRAVITY * d**3
    assert w.kinetic_energy == pytest.approx(r.kinetic_energy * scale, rel=1e-9)
    assert w.potential_energy == pytest.approx(r.potential_energy * scale, rel=1e-9)
    assert w.energy == pytest.approx((r.kinetic_energy + r.potential_energy) * scale, rel=1e-9)
    assert w.eta(0.0) == pytest.approx(0.5 * d, rel=1e-13)


def test_profile_matches_reference(profile_table):
    d = 0.3
    w = Exact.from_epsilon(d, 0.3)
    x = profile_table.x_over_d.to_numpy() * d
    assert np.allclose(w.eta(x) / d, profile_table.eta_over_d, rtol=0, atol=6e-9)  # table: 8 decimals
    assert np.allclose(w.eta(-x), w.eta(x), rtol=0, atol=1e-15)                    # even


def test_fastest_wave(table):
    eps_max, f_max = fastest_wave()
    row = table.iloc[(table.epsilon - 0.796).abs().argmin()]
    assert abs(eps_max - row.epsilon) < 2e-3
    # the tabulated wave at 0.796 is within 1e-6 of the fastest and not faster
    assert row.froude - 1e-12 <= f_max < row.froude * (1 + 1e-6)
    assert solve(eps_max - 0.01).froude < f_max > solve(eps_max + 0.01).froude
    # labwave's constant is the rounded maximum, and the refusal of faster theories spares the exact one
    assert f_max == pytest.approx(FASTEST_FROUDE, abs=5e-7)
    assert Exact.from_epsilon(0.3, eps_max).validity().ok


@pytest.mark.parametrize("eps", [0.7, 0.796, 0.81])
def test_validity_accepts_waves_up_to_near_the_highest(eps):
    w = Exact.from_epsilon(0.3, eps)
    with warnings.catch_warnings():
        warnings.simplefilter("error", LabwaveWarning)
        assert w.check() is w


def test_refused_beyond_the_solver_and_the_highest_wave():
    assert not Exact.from_epsilon(0.3, 0.83).validity().ok   # between the solver's limit and the highest
    assert not Exact.from_epsilon(0.3, 0.84).validity().ok
    with pytest.raises(ConfigError):
        solve(0.83)
    with pytest.raises(ConfigError):
        solve(0.0)
    with pytest.raises(ConfigError):
        solve(0.3, modes=8)


# ---- self-consistency: no table needed ---------------------------------------------------
@pytest.mark.parametrize("eps", [0.01, 0.05, 0.2, 0.45, 0.65, 0.75, 0.8])
def test_froude_energy_identity(eps):
    # for every solitary wave of the Euler equations F² = 1 + 3 PE / M (Longuet-Higgins 1974)
    s = solve(eps)
    assert s.froude**2 == pytest.approx(1 + 3 * s.potential_energy / s.mass, rel=1e-12)
    # and the tail decays as the linear theory says: tan κ/κ = F²
    assert math.tan(s.decay) / s.decay == pytest.approx(s.froude**2, rel=1e-13)


@pytest.mark.filterwarnings("ignore:exact solitary wave.*use more modes:labwave.errors.LabwaveWarning")
def test_converges_exponentially_with_modes():
    eps = 0.6
    best = solve(eps, 4096)
    errors = [abs(solve(eps, m).froude - best.froude) for m in (256, 512, 1024)]
    masses = [abs(solve(eps, m).mass - best.mass) for m in (256, 512, 1024)]
    assert errors[0] > 1e-6 and masses[0] > 1e-6              # really under-resolved
    assert errors[1] < 1e-2 * errors[0] and errors[2] < 1e-2 * errors[1]
    assert masses[1] < 1e-2 * masses[0] and masses[2] < 1e-2 * masses[1]
    assert abs(solve(eps, 2048).froude - best.froude) < 1e-13
    assert solve(eps, 256).spectral_tail > 1e-6 > 1e-14 > solve(eps, 2048).spectral_tail


def test_under_resolved_wave_is_flagged():
    with pytest.warns(LabwaveWarning, match="use more modes"):
        ex._solution.cache_clear()   # the warning is issued when the wave is first built
        solve(0.7, 256)


def test_small_amplitude_limit_is_rayleigh():
    # as ε → 0: F² = 1 + ε − ε²/20 + O(ε³) (Rayleigh has 1 + ε), profile → Rayleigh's sech²
    diffs = []
    for eps in (1e-3, 1e-2):
        d = 1.0
        e, r = Exact.from_epsilon(d, eps), Rayleigh.from_epsilon(d, eps)
        assert (e.froude**2 - r.froude**2) / eps**2 == pytest.approx(-1 / 20, rel=0.1)
        assert e.decay == pytest.approx(r.decay, rel=2 * eps)
        assert e.volume == pytest.approx(r.volume, rel=2 * eps)
        th = np.linspace(0, 8 / r.decay, 200)
        diffs.append(np.max(np.abs(e.eta(th) - r.eta(th))) / e.amplitude)
    assert diffs[0] < 2e-3 and diffs[1] < 2e-2
    assert diffs[1] / diffs[0] == pytest.approx(10, rel=0.3)    # the difference is first order in ε


@pytest.mark.parametrize("eps", [0.1, 0.6, 0.79])
def test_profile_integrates_to_volume(eps):
    d = 0.3
    w = Exact.from_epsilon(d, eps)
    half, _ = integrate.quad(w.eta, 0, 60 * d, limit=500, epsabs=1e-15)
    assert 2 * half == pytest.approx(w.volume, rel=1e-10)
    assert w.cumulative_volume(0.0) == pytest.approx(w.volume / 2, rel=1e-13)
    assert w.cumulative_volume(1e3) == pytest.approx(w.volume, rel=1e-12)
    assert w.cumulative_volume(-1e3) == pytest.approx(0.0, abs=1e-14 * w.volume)
    th = np.linspace(0.2, 3, 5)
    part = [integrate.quad(w.eta, 0, t, epsabs=1e-15)[0] for t in th]
    assert np.allclose(w.cumulative_volume(th) - w.volume / 2, part, rtol=1e-10, atol=0)


@pytest.mark.parametrize("eps", [0.3, 0.75])
def test_interpolant_matches_the_spectral_series(eps):
    """Second path: the cosine series of Y and of X(α), evaluated directly, inverted by bisection."""
    s = solve(eps)
    m, length = s.modes, s.length
    b = dct(np.asarray(s.eta), type=1) / m
    b[0] /= 2
    b[-1] /= 2
    k = np.pi * np.arange(m + 1) / length
    coth = 1 / np.tanh(k[1:])

    def x_of(a):
        return a * (1 + b[0]) + np.sum(b[1:] * coth * np.sin(k[1:] * a))

    rng = np.random.default_rng(3)
    xs = np.concatenate([rng.uniform(0, 2, 8), rng.uniform(2, 25, 8)])
    direct = [np.sum(b * np.cos(k * brentq(lambda a: x_of(a) - x, 0, length, xtol=1e-15))) for x in xs]
    assert np.max(np.abs(s.profile(xs) - direct)) < 1e-12 * eps
    sel = slice(0, None, m // 16)
    assert np.allclose(s.x[sel], [x_of(a) for a in s.alpha[sel]], rtol=0, atol=1e-12)


def test_petviashvili_agrees():
    """Independent solver: Petviashvili's iteration at the F that Newton found for ε = 0.3."""
    s = solve(0.3)
    y = petviashvili(s.froude, s.modes, s.length)
    assert y[0] == pytest.approx(0.3, rel=1e-11)          # the crest comes out at the ε asked for
    assert np.max(np.abs(y - s.eta)) < 1e-11


def test_unconverged_raises():
    eta0, f2 = ex._guess(0.6, 512, ex.half_length(0.6))
    _, sym = ex._symbols(512, ex.half_length(0.6))
    with pytest.raises(ConvergenceError, match="did not converge"):
        ex._newton(0.6, eta0, f2, sym, max_iterations=2)
    with pytest.raises(ConvergenceError):
        petviashvili(1.2, 256, 40.0, max_iterations=3)


def test_falls_back_on_continuation_when_the_guess_fails(monkeypatch):
    target = 0.61
    good = ex._guess

    def bad_for_target(eps, modes, length):
        eta, f2 = good(eps, modes, length)
        return (eta, 1.0) if eps == target else (eta, f2)      # F² − 2η < 0 at the crest: refused

    monkeypatch.setattr(ex, "_guess", bad_for_target)
    with pytest.raises(ConvergenceError):
        ex._newton(target, *bad_for_target(target, 300, ex.half_length(target)),
                   ex._symbols(300, ex.half_length(target))[1])
    eta, f2, _, _ = ex._discrete(target, 300)                  # via the waves at 0.59 and 0.60
    monkeypatch.undo()
    length = ex.half_length(target)
    direct = ex._newton(target, *ex._guess(target, 300, length), ex._symbols(300, length)[1])
    assert f2 == pytest.approx(direct[1], rel=1e-12)            # the same discrete wave
    assert np.max(np.abs(eta - direct[0])) < 1e-12


def test_solutions_are_cached_and_read_only():
    a, b = Exact.from_epsilon(0.3, 0.3), Exact.from_epsilon(0.5, 0.3)
    assert a.solution is b.solution is solve(0.3)
    with pytest.raises(ValueError):
        a.solution.eta[0] = 1.0


# ---- the wavemaker: Goring's stroke is the exact volume over the depth -----------------
def test_gm_stroke_is_exact_volume_over_depth(table, flume):
    from labwave.wavemaker import build_programme, stroke_trajectory

    d = 0.3
    mass = table.set_index("epsilon").loc[0.3, "mass"]          # volume/d² of the reference computation
    w = Exact.from_epsilon(d, 0.3)
    tr = stroke_trajectory(w, "gm")
    assert tr.stroke == pytest.approx(mass * d, rel=1e-9)
    # the paddle moves at the depth-averaged velocity c η/(d + η): its travel is the stroke phase's
    travel = integrate.simpson(tr.u, x=tr.t)
    assert travel == pytest.approx(tr.x_end - tr.x_start, rel=1e-6)
    assert tr.x_end - tr.x_start == pytest.approx(0.9999 * mass * d, rel=1e-9)
    assert tr.peak_velocity == pytest.approx(w.celerity * 0.3 / 1.3, rel=1e-9)   # at the crest
    p = build_programme(flume, w, "gm")
    assert np.ptp(p.x) == pytest.approx(tr.x_end - tr.x_start, rel=1e-6)


# ---- the command line ---------------------------------------------------------------
def test_cli_theory_json(capsys, table):
    assert main(["theory", "--depth", "0.3", "--epsilon", "0.3", "--json"]) == 0
    rows = {r["theory"]: r for r in json.loads(capsys.readouterr().out)["theories"]}
    assert set(rows) == set(THEORIES)
    ref = table.set_index("epsilon").loc[0.3]
    e = rows["exact"]
    assert e["froude"] == pytest.approx(ref.froude, rel=1e-10)
    assert e["celerity_m_s"] == pytest.approx(ref.froude * math.sqrt(GRAVITY * 0.3), rel=1e-10)
    assert e["volume_m2"] == pytest.approx(ref.mass * 0.09, rel=1e-10)
    assert e["energy_j_per_m"] == pytest.approx(
        (ref.kinetic_energy + ref.potential_energy) * WATER_DENSITY * GRAVITY * 0.027, rel=1e-9)
    assert e["decay_per_m"] == pytest.approx(solve(0.3).decay / 0.3, rel=1e-12)
    assert rows["rayleigh"]["froude"] == pytest.approx(math.sqrt(1.3))
    assert "energy_j_per_m" not in rows["rayleigh"]


def test_cli_theory_profile(tmp_path, capsys, profile_table):
    out = tmp_path / "profile.csv"
    args = ["theory", "--theory", "exact", "--depth", "0.3", "--epsilon", "0.3", "--profile", str(out)]
    assert main(args) == 0
    assert "exact" in capsys.readouterr().out
    prof = pd.read_csv(out, comment="#")
    assert list(prof.columns) == ["x_m", "eta_m"]
    assert prof.eta_m.max() == pytest.approx(0.09, rel=1e-9)
    x = profile_table.x_over_d * 0.3
    assert np.allclose(np.interp(x, prof.x_m, prof.eta_m), profile_table.eta_over_d * 0.3, atol=2e-4)
    before = out.read_text()
    assert main(args) == 2                    # no overwrite without --force
    assert out.read_text() == before
    assert main(args + ["--force"]) == 0
    assert main(["theory", "--depth", "0.3", "--epsilon", "0.3", "--profile", str(tmp_path / "p.csv")]) == 2
    assert main(["theory", "--theory", "exact", "--depth", "0.3", "--epsilon", "0.83"]) == 2
    assert "outside the solver's range" in capsys.readouterr().err
