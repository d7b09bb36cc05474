"""The potential-flow twin against analytic results: spectral operators on polynomials, the Laplace
solve on an exact harmonic field under a curved surface, the exact solitary wave travelling in a
still tank, the piston-driven scene's conservation, its failures and its place in the registry."""

import math

import numpy as np
import pytest

from labwave.errors import SimulationError
from labwave.gauges.schema import validate_gauge_dataset
from labwave.twin.fd import FixedWall
from labwave.twin.models import MODELS
from labwave.twin.potential import (
    PotentialFlume,
    chebyshev,
    gregory_weights,
    run_potential,
)
from labwave.twin.run import plan_twin
from labwave.twin.scene import make_scene
from labwave.twin.verification.propagation import propagation_test


@pytest.mark.parametrize("levels", [5, 8, 12])
def test_chebyshev_derivative_and_quadrature_are_exact_on_polynomials(levels):
    sigma, d, q = chebyshev(levels)
    assert sigma[0] == 0.0 and sigma[-1] == pytest.approx(1.0) and np.all(np.diff(sigma) > 0)
    for n in range(levels):
        np.testing.assert_allclose(d @ sigma**n, n * sigma ** max(n - 1, 0) if n else 0.0, atol=1e-9)
        assert q @ sigma**n == pytest.approx(1.0 / (n + 1), rel=1e-12)


def test_gregory_weights_integrate_cubics_exactly():
    n = 41
    x = np.linspace(0.0, 1.0, n)
    w = gregory_weights(n) / (n - 1)
    np.testing.assert_allclose(gregory_weights(n)[:4], [3 / 8, 7 / 6, 23 / 24, 1.0], rtol=1e-14)
    for p in range(4):
        assert w @ x**p == pytest.approx(1.0 / (p + 1), rel=1e-12)


@pytest.mark.parametrize("corrections,degree", [(0, 1), (1, 1), (3, 3), (4, 5), (6, 7)])
def test_gregory_weights_of_other_orders_are_exact_to_their_degree(corrections, degree):
    n = 41
    x = np.linspace(0.0, 1.0, n)
    w = gregory_weights(n, corrections) / (n - 1)
    for p in range(degree + 1):
        assert w @ x**p == pytest.approx(1.0 / (p + 1), rel=1e-12)
    assert abs(w @ x ** (degree + 1) - 1.0 / (degree + 2)) > 1e-13     # and not beyond


def test_laplace_solve_recovers_an_exact_harmonic_field_under_a_curved_surface():
    """φ = cos(kx) cosh(k(z + d)) is harmonic, has φ_z = 0 on the bed and φ_x = 0 at x = 0 and at
    x = ℓ when kℓ = mπ: given its surface values under any η(x), the solve must return its φ_z there."""
    depth, ell = 0.3, 3.0
    k = 4 * math.pi / ell
    flume = PotentialFlume(ell, depth, 241, 12, FixedWall(0.0))
    x = flume.x_of(np.arange(flume.nodes))
    eta = 0.06 * np.exp(-((x - 1.3) / 0.4) ** 2)
    phis = np.cos(k * x) * np.cosh(k * (eta + depth))
    _, _, _, fields = flume.rates(0.0, eta, phis)
    w_exact = k * np.cos(k * x) * np.sinh(k * (eta + depth))
    assert np.max(np.abs(fields["w"] - w_exact)) < 1e-4 * np.max(np.abs(w_exact))


def test_exact_solitary_wave_travels_unchanged_over_20_depths():
    r = propagation_test(0.3, points_per_depth=4.0, distance_depths=20.0)
    assert abs(r.amplitude_change) < 1e-3
    assert abs(r.celerity_error) < 5e-4
    assert abs(r.volume_error) < 1e-8
    assert abs(r.energy_error) < 1e-5


@pytest.fixture(scope="module")
def short_scene(flume):
    """The seed's drive (Rayleigh GM, ε = 0.3) with one gauge at 10 d: a 10 s run."""
    return make_scene(flume, "rayleigh", "gm", 0.3, 0.3, gauges=[("WG1", 3.0)])


@pytest.fixture(scope="module")
def short_run(short_scene):
    return run_potential(short_scene, resolution=4.0, progress=False)


def test_piston_run_is_a_gauge_dataset_with_its_diagnostics(short_run, short_scene):
    ds = validate_gauge_dataset(short_run)
    assert ds.attrs["source"] == "potential" and ds.attrs["model"] == "potential"
    assert {"paddle_x", "volume", "energy", "piston_work"} <= set(ds.variables)
    np.testing.assert_allclose(ds["paddle_x"].values[[0, -1]],
                               [short_scene.trajectory.x_start, short_scene.trajectory.x_end], atol=1e-12)
    # the crest reaches 10 d near the target height (Rayleigh GM overshoots a little in the Euler equations)
    assert 1.0 < float(ds["eta"].max()) / short_scene.wave.amplitude < 1.06


def test_piston_run_keeps_volume_and_energy_through_the_stroke(short_run, short_scene):
    """Just after the stroke: ∫η dx against the volume the piston displaced, and the energy in the
    tank against the piston's work (later, the wave's reflections from the near far wall of this
    short tank go in and out of both walls' corners)."""
    ds = short_run
    after = int(np.searchsorted(ds["time"].values, short_scene.trajectory.duration))
    moved = ds["paddle_x"].values[after] - ds["paddle_x"].values[0]
    stroke = short_scene.trajectory.x_end - short_scene.trajectory.x_start
    assert moved == pytest.approx(stroke, rel=1e-12)
    volume_error = (float(ds["volume"][after]) - short_scene.depth * stroke) / (short_scene.depth * stroke)
    assert abs(volume_error) < 1e-9       # asked: 1e-6; without the face's flux correction 6.7e-5
    work = float(ds["piston_work"][after])
    assert work > 0.5 * 1000 * 9.81 * short_scene.depth ** 2 * stroke   # at least the hydrostatic part
    assert abs(float(ds["energy"][after]) - work) < 1e-4 * work


def test_volume_after_the_stroke_at_the_default_resolution(short_scene, short_run):
    """∫η dx just after the stroke against the volume the piston displaced, d S, at the resolution the
    model sizes for the scene's tolerance (2 points per depth; 1e-6 is asked). The face's
    flux correction keeps it; the correction itself must be a truncation error: a small part of the
    paddle's speed that falls fast with the grid (without it the volume misses by 6.3e-4 of d S here,
    6.7e-5 at 4 points per depth)."""
    ds = run_potential(short_scene, progress=False)
    ppd = ds.attrs["points_per_depth"]
    assert ppd < short_run.attrs["points_per_depth"]
    after = int(np.searchsorted(ds["time"].values, short_scene.trajectory.duration))
    stroke = short_scene.trajectory.x_end - short_scene.trajectory.x_start
    assert ds["paddle_x"].values[after] - ds["paddle_x"].values[0] == pytest.approx(stroke, rel=1e-12)
    volume_error = (float(ds["volume"][after]) - short_scene.depth * stroke) / (short_scene.depth * stroke)
    assert abs(volume_error) < 1e-9
    peak = short_scene.trajectory.peak_velocity
    coarse, fine = ds.attrs["face_flux_correction"], short_run.attrs["face_flux_correction"]
    assert 0.0 < coarse < 0.02 * peak
    # order about 3 in the grid: at least 2 between the two resolutions
    assert fine < coarse * (ppd / short_run.attrs["points_per_depth"]) ** 2


class _Shove:
    """A piston shoved forward much faster than any wave can run away from it."""

    x_start, x_end, duration, crest_time = 0.0, 0.3, 0.25, 0.1

    def position(self, t):
        t = np.clip(np.asarray(t, dtype=float), 0.0, self.duration)
        return self.x_end * (t / self.duration - np.sin(2 * np.pi * t / self.duration) / (2 * np.pi))

    def velocity(self, t):
        t = np.clip(np.asarray(t, dtype=float), 0.0, self.duration)
        return self.x_end / self.duration * (1.0 - np.cos(2 * np.pi * t / self.duration))

    def acceleration(self, t):
        t = np.clip(np.asarray(t, dtype=float), 0.0, self.duration)
        return self.x_end / self.duration * 2 * np.pi / self.duration * np.sin(2 * np.pi * t / self.duration)


def test_a_breaking_shove_stops_with_step_time_cause_and_the_gauges_so_far(short_scene):
    import dataclasses

    scene = dataclasses.replace(short_scene, trajectory=_Shove())
    with pytest.raises(SimulationError, match=r"step \d+, t = .*potential model: ") as info:
        run_potential(scene, resolution=4.0, progress=False)
    err = info.value
    assert err.step > 0 and 0.0 < err.time < scene.run_time
    assert any(cause in str(err) for cause in ("overturning", "bed", "highest", "finite", "singular"))
    partial = validate_gauge_dataset(err.partial)
    assert partial.attrs["complete"] == 0 and partial.attrs["failure"] == str(info.value) and partial.sizes["time"] >= 1


def test_potential_is_registered_between_sgn_and_sph(short_scene):
    assert list(MODELS).index("sgn") < list(MODELS).index("potential") < list(MODELS).index("sph")
    spec = MODELS["potential"]
    assert not spec.can_hold({"gap"}) and not spec.can_hold({"breaking"})
    plan = plan_twin(short_scene, "potential", resolution=4.0)
    assert plan.model == "potential" and plan.cells > 0 and plan.steps > 0
    assert "forced" in plan.reason


def test_breaking_scene_is_handed_to_sph(flume):
    """Breaking is expected from ε ≥ 0.723: the chooser sends the scene to SPH, and the potential model,
    forced, is refused before it runs (where it runs into breaking it stops: the shove above)."""
    from labwave.errors import ConfigError
    from labwave.twin.run import choose_model

    scene = make_scene(flume, "rayleigh", "gm", 0.3, 0.76)
    model, reason = choose_model(scene)
    assert model == "sph" and "breaking" in reason
    with pytest.raises(ConfigError, match="potential model cannot hold this scene: breaking expected"):
        plan_twin(scene, "potential")


def test_potential_model_refuses_a_gap(short_scene):
    import dataclasses

    from labwave.errors import ConfigError

    with pytest.raises(ConfigError, match="gap"):
        run_potential(dataclasses.replace(short_scene, gap=0.005), resolution=4.0, progress=False)


def test_set_memory_sets_the_layers_memory_and_clears_the_cached_rates():
    """A still tank with a remembered flow: the layers' stress (−√ν Σ w_k s_k z_k) drives φ̃ at once."""
    from labwave.errors import ConfigError
    from labwave.twin.losses import BoundaryLayer

    flume = PotentialFlume(6.0, 0.3, 41, 6, FixedWall(0.0))
    layer = BoundaryLayer.for_step(1e-6, 1.0, 0.01)
    with pytest.raises(ConfigError, match="set_losses first"):
        flume.set_memory(np.zeros((41, layer.modes)), np.zeros((41, layer.modes)))
    flume.set_losses(layer)
    still = flume.current_rates()[1]
    assert np.all(still == 0.0)
    with pytest.raises(ConfigError, match=r"shape \(40, "):
        flume.set_memory(np.zeros((40, layer.modes)), np.zeros((41, layer.modes)))
    z = np.outer(np.linspace(0.0, 1e-3, 41), np.ones(layer.modes))
    flume.set_memory(z, 2.0 * z)
    remembered = flume.current_rates()[1]
    assert np.any(remembered != 0.0)
    np.testing.assert_array_equal(remembered, flume.rates(flume.t, flume.eta, flume.phis, flume.aux)[1])
    assert flume.aux[2] == 0.0
