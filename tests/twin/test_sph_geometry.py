"""Particle layouts of the SPH twin: the closed tank, still and holding a wave."""

import numpy as np
import pytest

from labwave.constants import GRAVITY, WATER_DENSITY
from labwave.theory import get_theory
from labwave.twin.sph.pairforces import FLUID, WALL
from labwave.twin.sph.geometry import tank_layout, wall_layers
from labwave.twin.sph.integrate import MASS, RHO, X, Y
from labwave.twin.sph.kernels import hydrostatic_density

C_S = 10 * np.sqrt(GRAVITY * 0.3)


def test_still_tank_fills_its_area_on_the_lattice():
    lay = tank_layout(1.0, 0.3, 12, c_s=C_S, rho0=WATER_DENSITY, g=GRAVITY)
    dp = 0.3 / 12
    fl = lay.kind == FLUID
    assert lay.dp == pytest.approx(dp)
    # particle count = area / λ², positions inside the tank, one volume λ² each
    assert lay.n_fluid == round(1.0 * 0.3 / dp**2)
    x, y = lay.S[X, fl], lay.S[Y, fl]
    assert x.min() == pytest.approx(dp / 2) and x.max() == pytest.approx(1.0 - dp / 2)
    assert y.min() == pytest.approx(dp / 2) and y.max() == pytest.approx(0.3 - dp / 2)
    np.testing.assert_allclose(lay.S[MASS], lay.S[RHO] * dp**2)
    # hydrostatic density of each particle's depth: heaviest at the bed, ρ0 + ρ0 g d/c_s² to first order
    np.testing.assert_allclose(lay.S[RHO, fl], hydrostatic_density(0.3 - y, WATER_DENSITY, C_S, GRAVITY))
    assert lay.S[RHO, fl].max() == pytest.approx(WATER_DENSITY * (1 + GRAVITY * 0.3 / C_S**2), rel=1e-3)
    # walls: `layers` columns each side of the full height 2d, and the bed under both
    walls = lay.kind == WALL
    assert np.count_nonzero(walls) == 2 * 3 * 24 + (40 + 2 * 3) * 3


def test_tank_holding_a_wave_fills_below_its_surface():
    d, ny, length, x0 = 0.3, 16, 4.0, 1.5
    wave = get_theory("rayleigh").from_epsilon(d, 0.3)

    def surface(x):
        return wave.eta(x0 - x)

    layers = wall_layers(2.0)
    lay = tank_layout(length, d, ny, surface=surface, c_s=C_S, rho0=WATER_DENSITY, g=GRAVITY, layers=layers)
    dp = d / ny
    fl = lay.kind == FLUID
    x, y = lay.S[X, fl], lay.S[Y, fl]
    top = d + surface(x)
    # every fluid particle below the wave's surface and inside the walls
    assert np.all(y < top) and np.all(y > 0) and np.all((x > 0) & (x < length))
    # none missing: the next lattice point above each column's highest particle is above the surface
    for xc in np.unique(np.round(x, 12))[:: 8]:
        col = y[np.isclose(x, xc)]
        assert col.max() + dp >= d + surface(np.array([xc]))[0]
    # the fluid's volume is the still water's plus the wave's, to a lattice row per column
    still = length * d
    assert abs(lay.n_fluid * dp**2 - (still + wave.volume)) < length * dp
    assert lay.n_fluid > round(still / dp**2)
    # mass ρ λ², ρ hydrostatic below the local surface: the bed under the crest is denser than far from it
    np.testing.assert_allclose(lay.S[MASS], lay.S[RHO] * dp**2)
    np.testing.assert_allclose(lay.S[RHO, fl], hydrostatic_density(top - y, WATER_DENSITY, C_S, GRAVITY))
    bed = y < dp
    under_crest = lay.S[RHO, fl][bed & (np.abs(x - x0) < dp)]
    far = lay.S[RHO, fl][bed & (x > length - 2 * dp)]
    assert under_crest.min() > far.max()
    # walls as in the still tank (their layer count follows h)
    still_lay = tank_layout(length, d, ny, c_s=C_S, rho0=WATER_DENSITY, g=GRAVITY, layers=layers)
    assert np.count_nonzero(lay.kind == WALL) == np.count_nonzero(still_lay.kind == WALL)
    assert lay.bounds == still_lay.bounds
