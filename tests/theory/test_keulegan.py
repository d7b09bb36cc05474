"""Keulegan's eq. 32 against an independent evaluation (its ODE in x) and the reference table
(tests/data/reference/keulegan_losses.csv)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from scipy.integrate import solve_ivp

from labwave.theory.damping import keulegan_amplitude, keulegan_loss_pct
from labwave.constants import GRAVITY

D, B, NU = 0.3, 1.0, 1.0e-6
EPSILONS = (0.1, 0.3, 0.6)
SEED_QUOTED = (4.0, 5.3, 6.3)  # seed §6.1, said to be "over 80d"


def ode_loss_pct(eps, x_over_d, depth=D, width=B, nu=NU, g=GRAVITY):
    """Integrate dA/dx = −(4k/d) d (A/d)^(5/4), the derivative of eq. 32, from A_i = ε d."""
    k = (1 + 2 * depth / width) / 12 * np.sqrt(nu / (np.sqrt(g) * depth ** 1.5))
    sol = solve_ivp(lambda x, a: -4 * k / depth * depth * (a / depth) ** 1.25, (0, x_over_d * depth),
                    [eps * depth], rtol=1e-11, atol=1e-14)
    return 100 * (1 - sol.y[0, -1] / (eps * depth))


def reference_losses(reference_dir):
    """keulegan_losses.csv: {distance/d: [loss % at EPSILONS]} (3.28, 4.28, 5.07 % over 80d; 4.07, 5.32, 6.28 % over 100d)."""
    table = pd.read_csv(reference_dir / "keulegan_losses.csv", comment="#")
    return {int(dist): rows.set_index("epsilon").loc[list(EPSILONS), "loss_pct"].tolist()
            for dist, rows in table.groupby("distance_over_depth")}


@pytest.mark.parametrize("x_over_d", [10, 80, 100, 300])
@pytest.mark.parametrize("eps", EPSILONS)
def test_closed_form_matches_the_ode(eps, x_over_d):
    assert keulegan_loss_pct(eps, x_over_d, D, B, NU) == pytest.approx(ode_loss_pct(eps, x_over_d), rel=1e-7)


def test_matches_the_reference_table(reference_dir):
    ref = reference_losses(reference_dir)
    for distance, values in ref.items():
        ours = keulegan_loss_pct(np.array(EPSILONS), distance, D, B, NU)
        np.testing.assert_allclose(ours, values, atol=0.005)  # the table rounds to 0.01 %


def test_the_seeds_numbers_are_the_100d_ones():
    """The seed's 4 / 5.3 / 6.3 % 'over 80d' are Keulegan's losses over 100d, not 80d."""
    at_80 = keulegan_loss_pct(np.array(EPSILONS), 80, D, B, NU)
    at_100 = keulegan_loss_pct(np.array(EPSILONS), 100, D, B, NU)
    np.testing.assert_allclose(at_100, SEED_QUOTED, atol=0.08)
    assert np.all(np.abs(at_80 - np.array(SEED_QUOTED)) > 0.7)


def test_width_and_limits():
    # a wider flume damps less (sidewalls matter less); no distance, no loss
    assert keulegan_loss_pct(0.3, 80, D, 10.0, NU) < keulegan_loss_pct(0.3, 80, D, 1.0, NU)
    assert keulegan_amplitude(0.09, 0.0, D, B, NU) == pytest.approx(0.09)
    a = keulegan_amplitude(0.09, np.array([3.0, 24.0]), D, B, NU)
    assert a.shape == (2,) and a[1] < a[0] < 0.09
    # composition: 0 -> x1 -> x2 equals 0 -> x2 (eq. 32 is a flow in x)
    assert keulegan_amplitude(keulegan_amplitude(0.09, 5.0, D, B), 7.0, D, B) == pytest.approx(
        keulegan_amplitude(0.09, 12.0, D, B), rel=1e-12)
