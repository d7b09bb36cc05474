"""The damped KdV equation (labwave.twin.verification.damped_kdv): an independent check of Keulegan's law.

Three checks that could fail: the adiabatic coefficient in closed form against a numerical
quadrature and against Keulegan's 1/12; the wall stress's work on a sech² evaluated by FFT
(a different computation) against that coefficient; and short solver runs: the undamped
soliton kept, and the damped one's energy losing at the adiabatic rate (per unit c₀t), both
half-derivatives alike.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad

from labwave.constants import GRAVITY
from labwave.errors import ConfigError
from labwave.theory.damping import keulegan_amplitude, keulegan_rate
from labwave.twin.verification.damped_kdv import (adiabatic_coefficient, adiabatic_rate, damped_kdv_soliton,
                                                    left_going_offset)

D, B, NU = 0.3, 1.0, 1.0e-6


def test_adiabatic_coefficient_closed_form_against_quadrature_and_keulegan():
    integral = quad(lambda q: q ** 2.5 / math.sinh(q) ** 2, 1e-12, 60.0, limit=200)[0]
    shape = 4.0 * (2.0 / math.pi) ** 1.5 * integral / (math.pi * math.sqrt(2.0))
    assert adiabatic_coefficient() == pytest.approx(0.75 ** 0.25 * shape / 8.0, rel=1e-9)
    # Keulegan's 1/12 is this coefficient to 0.6 %. Regression pin (the code's own value); the
    # independent checks are the quadrature above and test_stress_work_on_a_sech2_gives_the_adiabatic_rate.
    assert adiabatic_coefficient() * 12.0 == pytest.approx(1.00621, abs=2e-5)
    assert adiabatic_rate(D, B, NU) / keulegan_rate(D, B, NU) == pytest.approx(1.00621, abs=2e-5)
    with pytest.raises(ConfigError, match="width"):
        adiabatic_rate(D, 0.0, NU)


@pytest.mark.parametrize("eps", [0.05, 0.3])
def test_stress_work_on_a_sech2_gives_the_adiabatic_rate(eps):
    """d/dt ∫η² = −2α ∫η (−c₀∂ₓ)^½η on η = A sech²(κx), by FFT on a long grid, gives
    d(A/d)^(−1/4)/d(c₀t/d) of :func:`adiabatic_rate`."""
    c0 = math.sqrt(GRAVITY * D)
    alpha = (1 + 2 * D / B) * math.sqrt(NU) / (2 * D)
    amp = eps * D
    kappa = math.sqrt(3 * amp / (4 * D ** 3))
    n, length = 1 << 15, 2000 * D
    dx = length / n
    x = np.arange(n) * dx - length / 2
    eta = amp / np.cosh(np.minimum(np.abs(kappa * x), 300.0)) ** 2
    k = 2 * np.pi * np.fft.rfftfreq(n, dx)
    half = np.fft.irfft(np.sqrt(-1j * c0 * k + 0j) * np.fft.rfft(eta), n)
    de_dt = -2 * alpha * np.sum(eta * half) * dx
    energy = np.sum(eta ** 2) * dx
    da_dt = amp * de_dt / (1.5 * energy)                      # ∫η² ∝ A^(3/2)
    rate = -0.25 * (amp / D) ** -1.25 * (da_dt / D) / (c0 / D)
    assert rate == pytest.approx(adiabatic_rate(D, B, NU), rel=4e-3)


def test_undamped_soliton_is_kept():
    r = damped_kdv_soliton(0.2, D, B, nu=0.0, distance_depths=10.0, records=3, ahead_depths=30.0,
                           behind_depths=30.0)
    assert np.allclose(r.amplitude / r.amplitude[0], 1.0, atol=1e-6)
    # the crest travels at c = c₀ (1 + ε/2)
    assert r.distance[-1] == pytest.approx(10.0 * D, rel=1e-6)


@pytest.mark.parametrize("half, distance", [("frame", 30.0), ("memory", 15.0)])
def test_damped_soliton_energy_loses_at_the_adiabatic_rate(half, distance):
    """ε = 0.3: the energy amplitude's (A/d)^(−1/4) grows at the adiabatic rate per c₀t — per distance
    travelled 1/(1 + ε/2) of it; the crest falls more slowly than the energy says (it lags, 0.9-1.0
    of that rate once 10 d on); the loss below eq. 32's."""
    eps = 0.3
    r = damped_kdv_soliton(eps, D, B, nu=NU, distance_depths=distance, half_derivative=half, records=7,
                           ahead_depths=40.0, behind_depths=60.0, cells_per_depth=6.0)
    per_distance = r.slope(0.0, distance, energy=True)
    speed = 1 + eps / 2
    # frame: ∂ₜ ≈ −c₀∂ₓ; memory: the crest passes a place at c, so the layer's rate rises by √(c/c₀)
    expected = adiabatic_rate(D, B, NU) / speed * (math.sqrt(speed) if half == "memory" else 1.0)
    assert per_distance == pytest.approx(expected, rel=0.03)
    if distance > 20.0:
        assert 0.9 * per_distance < r.slope(10.0, distance) < per_distance
    keulegan = 1 - keulegan_amplitude(r.amplitude[0], r.distance[-1], D, B, NU) / r.amplitude[0]
    assert 0.7 * keulegan < r.loss(distance) < keulegan


def _left_going_offset_by_fft(eps):
    """L/A = (1 + 2d/B) √ν/(4c₀d) ∫₀^∞ (−c₀∂ₓ)^½ η dx / A on η = A sech²(κx), the half-derivative by FFT on a
    periodic window of 4·10⁴/κ (the |x|^(−3/2) tail it cuts costs 0.15 %; 0.99848 of the limit measured,
    rising towards it as the window grows: 0.957 at 400/κ, 0.988 at 4000/κ)."""
    c0 = math.sqrt(GRAVITY * D)
    amp = eps * D
    kappa = math.sqrt(3.0 * amp / (4.0 * D ** 3))
    n, length = 1 << 22, 4.0e4 / kappa
    dx = length / n
    x = (np.arange(n) - n // 2) * dx
    eta = amp / np.cosh(np.minimum(np.abs(kappa * x), 300.0)) ** 2
    k = 2.0 * np.pi * np.fft.rfftfreq(n, dx)
    half = np.fft.irfft(np.sqrt(-1j * c0 * k + 0j) * np.fft.rfft(eta), n)
    ahead = float(np.sum(half[x >= 0.0]) * dx)
    return (1.0 + 2.0 * D / B) * math.sqrt(NU) / (4.0 * c0 * D) * ahead / amp


def test_sgn_crest_keeps_the_left_going_offset_above_damped_kdv():
    """ε = 0.025 over 10 d: SGN (the stress on the momentum, two-way) loses less than the damped KdV
    (one-way) by the left-going wave the stress sheds under the crest (:func:`left_going_offset`,
    0.162 % of A); the rates differ by O(ε) only, so over 10 d that is most of the difference."""
    from labwave.twin.verification.keulegan import placed_wave_damping

    eps = 0.025
    sgn = placed_wave_damping("sgn", eps, D, B, nu=NU, resolution=4.0, distance_depths=10.0, margin_depths=35.0)
    kdv = damped_kdv_soliton(eps, D, B, nu=NU, distance_depths=10.0, records=3, ahead_depths=80.0,
                             behind_depths=120.0, cells_per_depth=4.0)
    offset = left_going_offset(eps, D, B, NU)
    # independent: the closed form of left_going_offset against the half-derivative by FFT on a long window
    assert offset == pytest.approx(_left_going_offset_by_fft(eps), rel=2e-3)
    assert kdv.loss(sgn.distance / D) - sgn.loss == pytest.approx(offset, rel=0.1)    # measured 1.56e-3
