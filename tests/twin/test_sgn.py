"""The SGN twin against analytic results: stencils on polynomials, a manufactured elliptic
solve, Rayleigh's solitary wave (an exact SGN solution) over 80 d, and the piston-driven scene."""

import math

import numpy as np
import pytest

from labwave.gauges.schema import validate_gauge_dataset
from labwave.theory import get_theory
from labwave.twin.fd import derivative_matrix, fd_weights, lagrange_sample
from labwave.twin.scene import make_scene
from labwave.twin.sgn import ORDER, SGNFlume, run_sgn
from labwave.twin.verification.soliton import rayleigh_soliton_test


def test_fornberg_weights_reproduce_taylor_conditions():
    # an m-th derivative stencil on n nodes must differentiate every polynomial of degree < n exactly
    rng = np.random.default_rng(1)
    for nodes in (np.arange(5) - 2.0, np.arange(6) - 1.0, rng.uniform(-2, 3, 6)):
        w = fd_weights(0.3, nodes, 2)
        for k in range(len(nodes)):
            f = (nodes - 0.0) ** k
            exact1 = k * 0.3 ** (k - 1) if k >= 1 else 0.0
            exact2 = k * (k - 1) * 0.3 ** (k - 2) if k >= 2 else 0.0
            assert w[0] @ f == pytest.approx(0.3**k, abs=1e-10)
            assert w[1] @ f == pytest.approx(exact1, abs=1e-9)
            assert w[2] @ f == pytest.approx(exact2, abs=1e-8)


def test_derivative_matrices_are_fourth_order():
    errors = []
    for n in (40, 80):
        x = np.linspace(0.0, 1.0, n + 1)
        dx = 1.0 / n
        f = np.sin(3.0 * x) * np.exp(x)
        d1 = np.exp(x) * (np.sin(3 * x) + 3 * np.cos(3 * x))
        d2 = np.exp(x) * (-8 * np.sin(3 * x) + 6 * np.cos(3 * x))
        e1 = np.max(np.abs(derivative_matrix(n + 1, 1) @ f / dx - d1))
        e2 = np.max(np.abs(derivative_matrix(n + 1, 2) @ f / dx**2 - d2))
        errors.append((e1, e2))
    # the one-sided wall rows are 4th order for D1 and 4th for D2 (6 points): ratio ≥ 2^3.5
    assert errors[0][0] / errors[1][0] > 2**3.5
    assert errors[0][1] / errors[1][1] > 2**3.5


def test_lagrange_sampling_is_exact_for_quintics():
    x = np.arange(20.0)
    f = 0.1 * x**5 - x**3 + 2.0
    pos = np.array([0.0, 0.3, 7.5, 18.9, 19.0])
    assert lagrange_sample(f, pos) == pytest.approx(0.1 * pos**5 - pos**3 + 2.0, rel=1e-12)


def test_elliptic_solve_manufactured_solution_converges_at_order_four():
    # h, u given; Q = h u − (1/3)(h³ u_x)_x in closed form; the banded solve must return u
    length = 3.0
    errs = []
    for cells in (60, 120):
        f = SGNFlume(length, 0.3, cells)
        x = f.nodes()
        h = 0.3 + 0.1 * np.exp(-((x - 1.2) ** 2))
        hx = -0.2 * (x - 1.2) * np.exp(-((x - 1.2) ** 2))
        u = 0.4 * np.sin(np.pi * x / length) + 0.1 * (1 - x / length)  # u(0) = 0.1, u(L) = 0
        ux = 0.4 * np.pi / length * np.cos(np.pi * x / length) - 0.1 / length
        uxx = -0.4 * (np.pi / length) ** 2 * np.sin(np.pi * x / length)
        q = h * u - (1.0 / 3.0) * (3 * h**2 * hx * ux + h**3 * uxx)
        got = f.solve_velocity(h, q, length, u_left=0.1, u_right=0.0)
        errs.append(np.max(np.abs(got - u)))
    assert errs[1] < 1e-6
    assert errs[0] / errs[1] > 2**3.5


@pytest.fixture(scope="module")
def soliton_runs():
    return {n: rayleigh_soliton_test(0.3, 0.3, n) for n in (3, 6)}


def test_rayleigh_wave_keeps_amplitude_and_celerity_over_80d(soliton_runs):
    # stated tolerance: 0.1 % on amplitude and celerity after 80 d at 6 cells per depth
    r = soliton_runs[6]
    assert r.distance == pytest.approx(80 * 0.3)
    assert abs(r.amplitude_error) < 1e-3
    assert abs(r.celerity_error) < 1e-3
    assert abs(r.volume_error) < 1e-9


def test_rayleigh_refinement_shows_fourth_order(soliton_runs):
    coarse, fine = soliton_runs[3], soliton_runs[6]
    order_profile = math.log2(coarse.profile_error / fine.profile_error)
    order_amplitude = math.log2(abs(coarse.amplitude_error / fine.amplitude_error))
    assert order_profile > ORDER - 0.5
    assert order_amplitude > ORDER - 0.5


@pytest.mark.parametrize("eps", [0.1, 0.6])
def test_rayleigh_wave_other_amplitudes(eps):
    r = rayleigh_soliton_test(eps, 0.3, 6, distance_depths=40)
    assert abs(r.amplitude_error) < 1e-3 and abs(r.celerity_error) < 1e-3


@pytest.fixture(scope="module")
def seed_scene(flume):
    return make_scene(flume, "rayleigh", "gm", 0.3, 0.3)


@pytest.fixture(scope="module")
def seed_run(seed_scene):
    return run_sgn(seed_scene, resolution=4, progress=False)


def test_seed_scene_gauge_dataset(seed_scene, seed_run):
    ds = validate_gauge_dataset(seed_run)
    assert ds.attrs["source"] == "sgn"
    assert ds.attrs["sample_rate_hz"] == seed_scene.flume.sample_rate
    assert list(ds.gauge.values) == list(seed_scene.gauge_names)
    assert ds.time.values[-1] >= seed_scene.run_time - 1.0 / seed_scene.sample_rate
    np.testing.assert_allclose(np.diff(ds.time.values), 1.0 / seed_scene.sample_rate, rtol=1e-9)
    # paddle_x is the trajectory's position at the sample times
    np.testing.assert_allclose(ds.paddle_x.values, seed_scene.trajectory.position(ds.time.values), atol=1e-12)
    assert abs(ds.attrs["volume_error"]) < 1e-6
    assert ds.attrs["wall_s"] > 0.0  # recorded; how fast is the benchmarks' figure, not a test's


def test_gm_rayleigh_in_sgn_is_the_exact_wave(seed_scene, seed_run):
    # Rayleigh's wave is exact for SGN and GM moves the paddle with its depth-averaged velocity,
    # so the twin's gauges must follow η_R(c (t − t_c) − (x − X(t_c))), t_c the paddle's crest time
    wave = get_theory("rayleigh").from_epsilon(0.3, 0.3)
    tr = seed_scene.trajectory
    tc, xc = tr.crest_time, float(tr.position(tr.crest_time))
    t = seed_run.time.values
    for g, x in enumerate(seed_run.x.values):
        exact = wave.eta(wave.celerity * (t - tc) - (x - xc))
        err = np.max(np.abs(seed_run.eta.values[g] - exact)) / wave.amplitude
        assert err < 2e-3, (x, err)  # measured 4e-4 … 1e-3 at 4 cells per depth
    # causality: still water at the 80 d gauge until the front could have come
    far = seed_run.eta.values[-1]
    early = t < (seed_run.x.values[-1] - 6 * wave.half_length) / wave.celerity
    assert np.max(np.abs(far[early])) < 1e-5 * wave.amplitude


def test_coarse_grid_refused():
    from labwave.errors import ConfigError
    with pytest.raises(ConfigError, match="too few"):
        SGNFlume(1.0, 0.3, 5)


def test_divergence_is_reported_with_the_partial_record(flume):
    import dataclasses

    from labwave.errors import SimulationError
    # SGN's grid-scale modes are slow (ω → √3 c/h), so RK4 only fails at huge steps: log at
    # 0.5 Hz and ask for a Courant number of 100, i.e. Δt = 2 s, ω Δt ≈ 11 > 2.8
    slow = dataclasses.replace(flume, sample_rate=0.5)
    scene = make_scene(slow, "rayleigh", "gm", 0.3, 0.3)
    with pytest.raises(SimulationError) as info:
        run_sgn(scene, resolution=3, cfl=100.0, progress=False)
    partial = validate_gauge_dataset(info.value.partial)
    assert 0 < partial.sizes["time"] < scene.run_time * scene.sample_rate
    assert info.value.step > 0 and partial.attrs["complete"] == 0 and partial.attrs["failure"] == str(info.value)
