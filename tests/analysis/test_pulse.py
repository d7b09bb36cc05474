"""Pulse metrics on analytic signals: sub-sample crest, trailing wave, celerity two ways."""

from __future__ import annotations

import math

import numpy as np
import pytest

from labwave.analysis import (celerity_from_crests, celerity_from_xcorr, main_pulse, noise_level,
                              profile_rms, trailing_wave, xcorr_lag)
from labwave.theory import get_theory

RATE = 80.0


def sampled(theory="rayleigh", eps=0.3, depth=0.3, crest=10.0 + 0.37 / RATE, duration=25.0):
    wave = get_theory(theory).from_epsilon(depth, eps)
    t = np.arange(0.0, duration, 1 / RATE)
    return t, wave.eta(wave.celerity * (t - crest)), wave


@pytest.mark.parametrize("theory", ["boussinesq", "rayleigh", "fenton"])
@pytest.mark.parametrize("eps", [0.1, 0.3, 0.5])
def test_sub_sample_crest_of_a_theory_profile(theory, eps):
    crest = 10.0 + 0.37 / RATE  # between samples
    t, eta, wave = sampled(theory, eps, crest=crest)
    p = main_pulse(t, eta)
    # the degree-8 fit's bias: 6e-5 A on sech² crests, 6e-4 A on Fenton's sharper ε = 0.5 crest
    assert p.amplitude == pytest.approx(wave.amplitude, rel=1e-4 if theory != "fenton" else 1e-3)
    assert p.arrival == pytest.approx(crest, abs=1e-4)
    # full width at half maximum of A sech²(βθ/2): 4 asech(√½)/β in θ, over c in time
    fwhm = 4 * math.acosh(math.sqrt(2.0)) / (wave.decay * wave.celerity)
    if theory != "fenton":
        assert p.fwhm == pytest.approx(fwhm, abs=2.5 / RATE)


def test_sub_sample_beats_the_highest_sample_when_sampling_is_coarse():
    wave = get_theory("rayleigh").from_epsilon(0.3, 0.6)
    t = np.arange(0.0, 20.0, 1 / 20.0)  # 20 Hz, crest half-way between samples
    crest = 10.0 + 0.5 / 20.0
    eta = wave.eta(wave.celerity * (t - crest))
    p = main_pulse(t, eta)
    assert abs(p.amplitude - wave.amplitude) < 0.1 * abs(eta.max() - wave.amplitude)
    assert abs(p.arrival - crest) < 0.05 / 20.0


def test_the_incident_pulse_not_a_later_higher_reflection():
    """A reflection from the far wall passes the gauge again later, a little higher after its
    run-up: the main pulse is the incident wave (its crest and time), not the higher one."""
    t, eta, wave = sampled(duration=40.0)
    reflected = wave.eta(-wave.celerity * (t - 30.0)) * 1.001     # leftward, 0.1 % higher
    p = main_pulse(t, eta + reflected)
    assert p.arrival == pytest.approx(10.0 + 0.37 / RATE, abs=1e-3)
    assert p.amplitude == pytest.approx(wave.amplitude, rel=1e-4)
    # a record whose later pulse is far higher (a different event) still takes the higher one
    big = main_pulse(t, eta + 3.0 * reflected)
    assert big.arrival == pytest.approx(30.0, abs=1e-3)


def test_noise_level_estimate():
    rng = np.random.default_rng(0)
    t, eta, _ = sampled()
    assert noise_level(eta + rng.normal(0, 1e-3, eta.size)) == pytest.approx(1e-3, rel=0.06)
    assert noise_level(eta) < 2e-4  # the smooth pulse itself is not noise


def test_nan_samples_are_ignored():
    t, eta, wave = sampled()
    eta = eta.copy()
    eta[np.argmax(eta)] = np.nan  # the crest sample dropped
    p = main_pulse(t, eta)
    assert p.amplitude == pytest.approx(wave.amplitude, rel=5e-4)


def test_all_nan_gives_nan():
    t = np.arange(100) / RATE
    p = main_pulse(t, np.full(100, np.nan))
    assert math.isnan(p.amplitude) and math.isnan(trailing_wave(t, np.full(100, np.nan), p).ratio)


def tail(t, t0, depth, period, sign=-1.0):
    """One Gaussian-enveloped dip (sign −1) or bump (+1) of unit height at t0, then nothing."""
    return sign * np.exp(-((t - t0) / (0.25 * period)) ** 2)


@pytest.mark.parametrize("sign,kind", [(-1.0, "trough"), (1.0, "peak")])
def test_trailing_wave_closest_behind_the_pulse(sign, kind):
    t, eta, wave = sampled()
    p = main_pulse(t, eta)
    t1 = p.arrival + 2.2
    a1 = 0.04 * wave.amplitude
    signal = eta + a1 * tail(t, t1, 0.3, 1.0, sign) + 2 * a1 * tail(t, t1 + 1.5, 0.3, 1.0, -sign)
    tr = trailing_wave(t, signal, main_pulse(t, signal))
    assert tr.kind == kind
    assert tr.ratio == pytest.approx(0.04, abs=1e-3)
    assert tr.time == pytest.approx(t1, abs=0.02)


def test_shelf_then_peak_counts_the_peak():
    """A pulse settling on a positive shelf: the positive minimum is not a trough; the next peak is it."""
    t, eta, wave = sampled()
    p = main_pulse(t, eta)
    shelf = 0.02 * wave.amplitude * (t > p.arrival + 0.6) * (t < p.arrival + 6)
    shelf = np.convolve(shelf, np.ones(20) / 20, mode="same")
    bump = 0.05 * wave.amplitude * tail(t, p.arrival + 3.0, 0.3, 1.0, 1.0)
    tr = trailing_wave(t, eta + shelf + bump, p)
    assert tr.kind == "peak" and tr.ratio == pytest.approx(0.07, abs=2e-3)


def sph_like(t, tc, wave, trailing):
    """An SPH twin's record at 80 d: a broader (×1.25), lower (×0.9) pulse settling on a slowly decaying
    shelf (0.1 A, 4 s e-folding), and behind it the trailing extremum ``trailing(s)``, s = t − tc."""
    s = t - tc
    amp = 0.9 * wave.amplitude
    shelf = 0.1 * amp * np.exp(-np.clip(s, 0.0, None) / 4.0) * 0.5 * (1.0 + np.tanh((s - 0.8) / 0.3))
    return 0.9 * wave.eta(0.8 * wave.celerity * s) + shelf + amp * trailing(s)


def test_a_peak_near_the_end_of_the_horizon_counts():
    """A trailing peak just inside the search horizon, behind a positive shelf: the segment's end
    must not flatten its prominence (the potential model's R MMTM at ε = 0.6 at 80 d)."""
    t, eta, wave = sampled(duration=40.0)
    p = main_pulse(t, eta)
    horizon = 12.0 * p.fwhm
    shelf = 0.005 * wave.amplitude * (t > p.arrival + 0.6)
    shelf = np.convolve(shelf, np.ones(20) / 20, mode="same")
    t1 = p.arrival + horizon - 0.1
    bump = 0.03 * wave.amplitude * tail(t, t1, 0.3, 2.0, 1.0)
    tr = trailing_wave(t, eta + shelf + bump, p)
    assert tr.kind == "peak"
    assert tr.ratio == pytest.approx(0.035, abs=1e-3)
    assert tr.time == pytest.approx(t1, abs=0.02)
    # beyond the horizon it is not taken
    late = 0.03 * wave.amplitude * tail(t, p.arrival + horizon + 1.0, 0.3, 2.0, 1.0)
    assert math.isnan(trailing_wave(t, eta + shelf + late, p).ratio)


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("case", ["trough behind a shelf", "bump on the rear flank"])
def test_trailing_wave_is_never_the_crest_on_an_sph_like_record(case, seed):
    """The twin engineer's report: on SPH records at 80 d a′/A came out ≈ 1.1, the main crest itself.
    The true trailing extremum comes from the noise-free signal on a fine grid; 1 % noise (of A) on top."""
    wave = get_theory("rayleigh").from_epsilon(0.3, 0.25)
    t = np.arange(0.0, 30.0, 1 / RATE)
    tc = 10.0 + 0.3 / RATE
    if case == "trough behind a shelf":
        kind, window = "trough", (tc + 4.0, tc + 8.0)
        def trailing(s):
            return -0.1 * np.exp(-((s - 6.0) / 0.5) ** 2)
    else:
        kind, window = "peak", (tc + 0.8, tc + 1.6)  # a bump 0.25 A high, 1.2 s behind the crest
        def trailing(s):
            return 0.25 * np.exp(-((s - 1.2) / 0.3) ** 2)
    fine = np.linspace(*window, 40001)
    clean_fine = sph_like(fine, tc, wave, trailing)
    k = int(np.argmin(clean_fine) if kind == "trough" else np.argmax(clean_fine))
    rng = np.random.default_rng(seed)
    eta = sph_like(t, tc, wave, trailing) + rng.normal(0.0, 0.01 * 0.9 * wave.amplitude, t.size)
    p = main_pulse(t, eta)
    tr = trailing_wave(t, eta, p)
    assert tr.kind == kind
    assert tr.time == pytest.approx(fine[k], abs=0.1)
    # the ratio's scatter over 200 seeds is 0.0024 (1 σ) for the trough: 4 σ
    assert tr.ratio == pytest.approx(abs(clean_fine[k]) / p.amplitude, abs=0.01)


def test_no_trailing_wave_on_a_clean_pulse():
    t, eta, _ = sampled()
    tr = trailing_wave(t, eta, main_pulse(t, eta))
    assert math.isnan(tr.ratio)


def test_celerity_crests_and_cross_correlation_agree_on_a_shifted_pulse():
    c = 1.93
    x1, x2 = 3.0, 24.0
    wave = get_theory("rayleigh").from_epsilon(0.3, 0.3)
    t = np.arange(0, 40, 1 / RATE)
    t1 = 5.0 + 0.21 / RATE
    t2 = t1 + (x2 - x1) / c
    e1 = wave.eta(wave.celerity * (t - t1))
    e2 = 0.95 * wave.eta(wave.celerity * (t - t2))  # damped on the way
    p1, p2 = main_pulse(t, e1), main_pulse(t, e2)
    assert celerity_from_crests(x1, p1.arrival, x2, p2.arrival) == pytest.approx(c, rel=1e-5)
    w1 = (p1.arrival - 2 * p1.fwhm, p1.arrival + 2 * p1.fwhm)
    w2 = (p2.arrival - 2 * p2.fwhm, p2.arrival + 2 * p2.fwhm)
    assert xcorr_lag(t, e1, e2, window1=w1, window2=w2) == pytest.approx(t2 - t1, abs=2e-3)
    assert celerity_from_xcorr(t, e1, e2, x1, x2, window1=w1, window2=w2) == pytest.approx(c, rel=2e-4)
    assert math.isnan(celerity_from_crests(x1, t1, x2, t1))


def test_profile_rms_zero_for_its_own_theory_and_larger_for_another():
    t, eta, wave = sampled("rayleigh", 0.3)
    p = main_pulse(t, eta)
    same = profile_rms(t, eta, theory="rayleigh", depth=0.3, amplitude=p.amplitude, arrival=p.arrival)
    other = profile_rms(t, eta, theory="boussinesq", depth=0.3, amplitude=p.amplitude, arrival=p.arrival)
    assert same < 5e-4 * wave.amplitude
    # Boussinesq's β is larger by √(1 + ε) than Rayleigh's (a narrower pulse); an independent
    # estimate of their RMS gap over the pulse
    bous = get_theory("boussinesq").from_epsilon(0.3, 0.3)
    assert bous.decay == pytest.approx(wave.decay * math.sqrt(1.3), rel=1e-12)
    sel = bous.eta(bous.celerity * (t - p.arrival)) > 0.05 * wave.amplitude
    expected = np.sqrt(np.mean((eta[sel] - bous.eta(bous.celerity * (t[sel] - p.arrival))) ** 2))
    assert other == pytest.approx(expected, rel=0.02) and other > 0.01 * wave.amplitude


def test_crest_of_a_sampled_pulse_in_time_and_in_space():
    """The local quartic through 7 samples finds the analytic crest between samples: at 80 Hz in
    time, and every 5 cm and 10 cm in space (a Rayleigh wave, d = 0.3 m, ε = 0.3)."""
    from labwave.analysis import crest

    t, eta, wave = sampled()
    when, height = crest(t, eta)
    assert when == pytest.approx(10.0 + 0.37 / RATE, abs=1e-6)
    assert height == pytest.approx(wave.amplitude, rel=1e-6)
    for dx, tol in ((0.05, 1e-5), (0.1, 1e-4)):
        x = np.arange(-3.0, 3.0, dx) + 0.0123
        xc, h = crest(x, wave.eta(x - 0.2))
        assert xc == pytest.approx(0.2, abs=tol) and h == pytest.approx(wave.amplitude, rel=tol)
    eta[50] = math.nan  # a missing sample far from the crest is never the highest, and changes nothing
    assert crest(t, eta) == (when, height)
    top = int(np.nanargmax(eta))
    eta[top + 1] = math.nan  # one next to the crest stays out of the fit: the quartic through 6 samples
    when6, height6 = crest(t, eta)
    assert when6 == pytest.approx(when, abs=1e-5) and height6 == pytest.approx(wave.amplitude, rel=1e-5)
    eta[[top - 1, top + 2]] = math.nan  # fewer than 5 finite: the highest sample itself
    assert crest(t, eta) == (t[top], eta[top])
    assert all(math.isnan(v) for v in crest(t, np.full_like(eta, math.nan)))
