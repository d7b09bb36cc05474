"""The solitary-wave theories against each other, the seed and the reference files."""

import json
import math
import warnings

import numpy as np
import pandas as pd
import pytest
from scipy import integrate

from labwave.errors import ConfigError, LabwaveWarning
from labwave.theory import THEORIES, get_theory
from labwave.theory.fenton import fenton_coefficients

APPROXIMATE = [name for name in THEORIES if name != "exact"]


@pytest.mark.parametrize("name", list(THEORIES))
@pytest.mark.parametrize("eps", [0.1, 0.3, 0.6])
def test_eta_integrates_to_volume(name, eps):
    w = get_theory(name).from_epsilon(0.3, eps)
    half, _ = integrate.quad(lambda t: w.eta(t), 0, 40 * w.depth, limit=400)
    assert 2 * half == pytest.approx(w.volume, rel=1e-7)
    th = np.linspace(-5, 5, 7)
    assert np.allclose(w.cumulative_volume(th) + w.cumulative_volume(-th), w.volume, rtol=1e-9)
    assert w.eta(0.0) == pytest.approx(w.amplitude, rel=2e-4)  # crest (Fenton's rounding: 1e-4)


def test_boussinesq_from_volume_is_the_closed_form_inverse():
    """A sech²(βθ/2) with β = √(3A/d³) holds V = 4A/β = 4√(A d³/3), so A = 3V²/(16 d³)."""
    depth, volume = 0.3, 0.05
    w = get_theory("boussinesq").from_volume(depth, volume)
    assert w.amplitude == pytest.approx(3.0 * volume ** 2 / (16.0 * depth ** 3), rel=1e-10)


@pytest.mark.parametrize("name", list(THEORIES))
@pytest.mark.parametrize("eps", [0.1, 0.5])
def test_from_volume_finds_the_wave_that_holds_it(name, eps):
    theory = get_theory(name)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", LabwaveWarning)
        w = theory.from_epsilon(0.4, eps)
        assert theory.from_volume(0.4, w.volume).epsilon == pytest.approx(eps, rel=1e-9)
    with pytest.raises(ConfigError, match="holds volume"):
        theory.from_volume(0.4, 10.0)


@pytest.mark.parametrize("name", list(THEORIES))
def test_small_amplitude_limit_is_first_order_wave(name):
    # as ε → 0 every theory tends to η = A sech²(√(3ε/4) θ/d), c = √(gd)(1 + ε/2)
    d, eps = 1.0, 1e-3
    w = get_theory(name).from_epsilon(d, eps)
    k = math.sqrt(0.75 * eps) / d
    assert w.froude == pytest.approx(1 + eps / 2, abs=1e-6)
    assert w.decay == pytest.approx(2 * k, rel=2e-3)
    th = np.linspace(0, 4 / k, 50)
    assert np.allclose(w.eta(th), w.amplitude / np.cosh(k * th) ** 2, atol=2e-3 * w.amplitude)


def test_celerities_order_as_seed_fig4(reference_dir):
    # seed Fig. 4: B = R above G above F, Fenton closest to the exact (Byatt-Smith) speed
    exact = pd.read_csv(reference_dir / "exact_solitary_wave.csv", comment="#")
    for eps, f_exact in zip(exact.epsilon, exact.froude):
        if eps > 0.6:
            continue
        f = {n: get_theory(n).from_epsilon(0.3, eps).froude for n in APPROXIMATE}
        assert f["boussinesq"] == pytest.approx(f["rayleigh"])
        assert f["rayleigh"] > f["grimshaw"] > f["fenton"]
        assert min(f, key=lambda n: abs(f[n] - f_exact)) == "fenton"


def test_fenton_at_0_3_matches_exact_wave(reference_dir):
    exact = pd.read_csv(reference_dir / "exact_solitary_wave.csv", comment="#").set_index("epsilon")
    w = get_theory("fenton").from_epsilon(0.3, 0.3)
    assert w.froude == pytest.approx(exact.loc[0.3, "froude"], abs=1e-5)      # 1.13752
    assert w.volume / w.depth**2 == pytest.approx(exact.loc[0.3, "mass"], abs=1e-4)  # S/d = 1.3707


def test_fenton_coefficients_are_the_reference_table(reference_dir):
    table = json.loads((reference_dir / "fenton1972_table1.json").read_text())
    ours = fenton_coefficients()
    assert ours["celerity_squared"] == table["celerity_squared_series"]["coeffs"]
    assert ours["decay"] == table["decay_series"]["coeffs"]
    assert ours["eta_rows"] == table["eta_series"]["rows"]
    # the reference README: the table puts the crest at 0.600047 d at ε = 0.6
    assert get_theory("fenton").from_epsilon(1.0, 0.6).eta(0.0) == pytest.approx(0.600047, abs=2e-6)


def test_grimshaw_is_fenton_to_third_order():
    rows = fenton_coefficients()["eta_rows"][:3]
    assert rows == [[1.0], [-0.75, 0.75], [0.625, -1.8875, 1.2625]]
    for eps in (0.05, 0.1):
        g, f = (get_theory(n).from_epsilon(1.0, eps) for n in ("grimshaw", "fenton"))
        th = np.linspace(0, 10, 41)
        assert np.max(np.abs(g.eta(th) - f.eta(th))) < 3 * eps**4


def test_rayleigh_has_the_largest_stroke():
    # seed Fig. 2: Rayleigh needs the largest stroke at every ε
    for eps in np.linspace(0.05, 0.65, 13):
        s = {n: get_theory(n).from_epsilon(0.3, eps).volume for n in THEORIES}
        assert max(s, key=s.get) == "rayleigh"


def test_unknown_theory_lists_names():
    with pytest.raises(ConfigError) as err:
        get_theory("stokes")
    for name in THEORIES:
        assert name in str(err.value)


# ---- where each theory stops making sense ("test stability where methods fail") -------------
@pytest.mark.parametrize("name,breaks_between", [
    ("boussinesq", (0.67, 0.68)),  # c = √(g(d+A)) outruns the fastest solitary wave (F = 1.2942)
    ("rayleigh", (0.67, 0.68)),
    ("grimshaw", (0.71, 0.73)),
    ("fenton", (0.75, 0.76)),
])
def test_theory_refused_where_it_outruns_the_fastest_wave(name, breaks_between, reference_dir):
    exact = pd.read_csv(reference_dir / "exact_solitary_wave.csv", comment="#")
    fastest = exact.froude.max()
    lo, hi = breaks_between
    ok = get_theory(name).from_epsilon(0.3, lo)
    bad = get_theory(name).from_epsilon(0.3, hi)
    assert ok.froude < fastest < bad.froude
    assert ok.validity().ok
    v = bad.validity()
    assert not v.ok and "faster than any solitary wave" in v.reason
    with pytest.raises(ConfigError):
        bad.check()


@pytest.mark.parametrize("name", APPROXIMATE)
def test_warns_outside_recommended_range(name):
    cls = get_theory(name)
    inside = cls.from_epsilon(0.3, cls.recommended_max_epsilon - 0.05)
    outside = cls.from_epsilon(0.3, min(cls.recommended_max_epsilon + 0.05, 0.66))
    with warnings.catch_warnings():
        warnings.simplefilter("error", LabwaveWarning)
        inside.check()
    with pytest.warns(LabwaveWarning, match="recommended only up to"):
        outside.check()


@pytest.mark.parametrize("name", list(THEORIES))
def test_no_wave_above_the_highest(name):
    v = get_theory(name).from_epsilon(0.3, 0.84).validity()
    assert not v.ok


def test_bad_inputs_refused():
    with pytest.raises(ConfigError):
        get_theory("rayleigh")(depth=-0.3, amplitude=0.1)
    with pytest.raises(ConfigError):
        get_theory("rayleigh")(depth=0.3, amplitude=float("nan"))
