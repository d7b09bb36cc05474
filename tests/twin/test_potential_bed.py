"""The potential-flow model over a bed (labwave.twin.potential, ``bed=``) against what must hold: still water
at rest, the water kept to round-off and the energy against the piston's work converging, a bed given as
flat points equal to the flat run, the compiled path equal to the reference path, the Laplace solve exact
for a harmonic field whose bed is a streamline, and the refusals of a bed the model cannot hold."""

import dataclasses

import numpy as np
import pytest

from labwave.errors import ConfigError
from labwave.twin.potential import PotentialFlume, run_potential
from labwave.twin.sgn import SmoothBed
from labwave.twin.verification.wavemaker import SinePiston

DEPTH = 0.3
LENGTH = 4.0
SLOPE = ((0.0, 0.0), (1.0, 0.0), (2.5, 0.075))     # 1:20 from 1 m to 2.5 m, then a shelf at 0.75 d to the wall


class SmoothStroke:
    """X = S (p − sin(2πp)/(2π)), p = t/T clipped to [0, 1]: a stroke S in T whose velocity and acceleration
    start and end at 0 (the piston's power then has no kink for the RK4 weights to miss)."""

    def __init__(self, stroke, duration):
        self.s, self.T = float(stroke), float(duration)

    def _p(self, t):
        return np.clip(np.asarray(t, dtype=float) / self.T, 0.0, 1.0)

    def position(self, t):
        p = self._p(t)
        return self.s * (p - np.sin(2.0 * np.pi * p) / (2.0 * np.pi))

    def velocity(self, t):
        return self.s / self.T * (1.0 - np.cos(2.0 * np.pi * self._p(t)))

    def acceleration(self, t):
        return 2.0 * np.pi * self.s / self.T ** 2 * np.sin(2.0 * np.pi * self._p(t))


def _sloped(nodes, levels=6, paddle=None, compiled=True, points=SLOPE):
    paddle = paddle if paddle is not None else SinePiston(0.0, 1.0)
    return PotentialFlume(LENGTH, DEPTH, nodes, levels, paddle, bed=SmoothBed(points, DEPTH, LENGTH),
                          compiled=compiled)


def test_still_water_over_a_slope_stays_at_rest_to_round_off():
    for compiled in (True, False):
        f = _sloped(41, compiled=compiled)
        assert f.first_level == 0                            # the bed's level is in the banded system
        for _ in range(25):
            f.step(0.02)
        assert np.max(np.abs(f.eta)) < 1e-14 and np.max(np.abs(f.phis)) < 1e-14


def _driven(nodes, compiled=True, steps=None, seconds=2.0, bed=SLOPE):
    """A stroke of 3 cm in 1 s, then at rest to ``seconds``, in the tank over ``bed`` (None: flat; the
    wave's crest is on the slope's top at 2 s): (flume, water at the start)."""
    f = PotentialFlume(LENGTH, DEPTH, nodes, 6, SmoothStroke(0.03, 1.0), compiled=compiled,
                       bed=None if bed is None else SmoothBed(bed, DEPTH, LENGTH))
    water = f.water()
    dt = 0.5 * (LENGTH / (nodes - 1)) / np.sqrt(9.81 * DEPTH)
    n = int(np.ceil(seconds / dt)) if steps is None else steps
    for _ in range(n):
        f.step(seconds / n)
    return f, water


def test_the_water_is_kept_to_round_off_and_the_bed_adds_nothing_to_the_energys_error():
    """∫(h + η) dx by the model's quadrature is what the face's flux correction keeps (the column
    ℓ (h + η) with the grid's ℓ h_x ẋ). In this short tank the energy against the piston's work is off
    by the flat run's own 1.7e-3 at 4 points per depth; over the slope it is the same to 5e-5 (measured
    1.5e-5). Its convergence over a bed is the slow test below."""
    f, water = _driven(54)
    flat, _ = _driven(54, bed=None)
    assert abs(f.water() / water - 1.0) < 1e-14
    assert np.max(f.eta) > 0.008 and f.x_of(int(np.argmax(f.eta))) > 2.0      # the crest is on the slope
    assert np.max(np.abs(f.eta - flat.eta)) > 5e-4                           # and the bed changed the wave
    assert abs(f.energy() / f.work - flat.energy() / flat.work) < 5e-5


@pytest.mark.slow
def test_over_the_bed_models_slope_the_energy_converges_to_the_work_and_the_water_is_kept():
    """The bed_models study's scene (1:20 to a shelf at 0.625 d, ε = 0.1), the model's run at 4 and 8
    points per depth: energy against work 9.5e-5 and 3.0e-6 (measured; the wrong σ_x above gave 1.2e-3
    and 1.4e-3), the water to round-off."""
    from benchmarks.studies.bed_models import slope_scene

    runs = [run_potential(slope_scene(), ppd, progress=False) for ppd in (4.0, 8.0)]
    errors = [abs(ds.attrs["energy_error"]) for ds in runs]
    assert all(abs(ds.attrs["volume_error"]) < 1e-14 for ds in runs)
    assert errors[0] < 3e-4 and errors[0] / errors[1] > 8.0


def test_a_bed_given_as_flat_points_equals_the_flat_run():
    """The bed's path (level 0 in the band, the bed row with its Φ_ξ term, the column ℓ (h + η)) with
    h_x = 0 against the flat path, both with the boundary layers: the same state to round-off."""
    from labwave.twin.losses import BoundaryLayer

    states = []
    for bed in (None, SmoothBed(((0.0, 0.0), (2.0, 0.0)), DEPTH, LENGTH)):
        f = PotentialFlume(LENGTH, DEPTH, 41, 6, SinePiston(0.02, 3.0), bed=bed)
        f.set_losses(boundary_layer=BoundaryLayer.for_step(1e-6, 0.5, 0.01))
        assert f.first_level == (1 if bed is None else 0)
        for _ in range(60):
            f.step(0.01)
        states.append((f.eta.copy(), f.phis.copy(), f.work, f.dissipated))
    flat, bed = states
    assert np.max(np.abs(bed[0] - flat[0])) < 1e-14 and np.max(np.abs(bed[1] - flat[1])) < 1e-14
    assert bed[2] == pytest.approx(flat[2], rel=1e-12) and bed[3] == pytest.approx(flat[3], rel=1e-11)
    assert flat[3] > 0.0


def test_the_compiled_path_is_the_reference_path_over_a_slope():
    """60 steps of the stroke: the envelope LU and the compiled step against LAPACK and the Python step
    (measured 8.7e-14, 1.8e-14 and 1.2e-14 apart in η, φ̃ and the work)."""
    fast, _ = _driven(41, compiled=True, steps=60, seconds=1.5)
    ref, _ = _driven(41, compiled=False, steps=60, seconds=1.5)
    assert np.max(np.abs(fast.eta - ref.eta)) < 1e-12 * np.max(np.abs(ref.eta))
    assert np.max(np.abs(fast.phis - ref.phis)) < 1e-12 * np.max(np.abs(ref.phis))
    assert fast.work == pytest.approx(ref.work, rel=1e-12)


def test_the_laplace_solve_is_exact_for_a_field_whose_bed_is_a_streamline():
    """φ = U x + V z is harmonic, and its bed condition φ_x h_x + φ_z = U h_x + V = 0 holds on a bed of
    one slope, h_x = −V/U: here 1:20 through the whole tank (its kinks 10 m before it and 2 m beyond).
    Under a surface η = a ξ (1 − ξ), Φ(ξ, σ) = U x + V (σ (h + η) − h) is a polynomial of degree 2 in ξ
    and 1 in σ, which the 4th-order differences and the Chebyshev levels hold exactly: the solve must
    give it to round-off (σ_x's bed term, σ_xx's h_xx, the bed row's Φ_ξ and the walls all count)."""
    slope, d = 0.05, 1.0                               # h = d − b: 0.5 m at the paddle, 0.3 m at the wall
    bed = SmoothBed(((-10.0, 0.0), (LENGTH + 2.0, (LENGTH + 12.0) * slope)), d, 50.0)
    f = PotentialFlume(LENGTH, d, 41, 8, SinePiston(0.0, 1.0), bed=bed)
    h, h_x, _ = f.still_depth(0.0)
    assert h_x == pytest.approx(np.full(f.nodes, -slope), abs=1e-15)
    u, v = 0.1, 0.1 * slope
    eta = 0.02 * f.xi * (1.0 - f.xi)
    x = f.xi * LENGTH
    surface = u * x + v * eta
    factors, (depth, _, _) = f._factorise(eta, LENGTH)
    phi = f._solve(factors, f._rhs(factors, surface, u, u)[:, None], surface[None, :])[0]
    exact = u * x[:, None] + v * (-h[:, None] + f.sigma[None, :] * depth[:, None])
    assert np.max(np.abs(phi - exact)) < 1e-12


def _scene(bed, length=7.5):
    from labwave.flume import load_flume
    from labwave.twin.scene import make_scene

    flume = dataclasses.replace(load_flume("iitb_hr_wallingford"), length=length, bed=bed)
    return make_scene(flume, "rayleigh", "gm", DEPTH, 0.1, gauges=(("G1", 1.0), ("G2", 2.6)))


def test_a_bed_that_is_not_flat_under_the_pistons_travel_is_refused_naming_x_the_value_and_why():
    with pytest.raises(ConfigError, match=r"iitb_hr_wallingford\.toml: key 'tank\.bed': potential model over a "
                                          r"bed: the bed at x = [-0-9.]+ m, under the piston's travel .* is .* m "
                                          r"high with slope .*; the model needs it at the paddle's level and flat "
                                          r"there \(the piston's condition takes the depth d over its face\)"):
        run_potential(_scene(((0.0, 0.0), (0.05, 0.0), (2.0, 0.1))), 2.0, progress=False)


def test_still_water_with_a_slope_up_to_the_far_wall_stays_at_rest():
    f = _sloped(41, points=((0.0, 0.0), (1.0, 0.0), (LENGTH, 0.15)))
    assert f.still_depth(0.0)[1][-1] == pytest.approx(-0.05)       # the slope runs into the wall
    for _ in range(25):
        f.step(0.02)
    assert np.max(np.abs(f.eta)) < 1e-14 and np.max(np.abs(f.phis)) < 1e-14


@pytest.mark.slow
def test_a_slope_up_to_the_far_wall_converges():
    """1:40 from 3 m to the wall at 7.5 m, ε = 0.1, the run-up on the wall included: energy against work
    1.9e-4, 2.5e-5, 1.2e-6 at 2, 4, 8 points per depth (measured), the face's flux correction 1.2e-3,
    5.3e-5, 4.0e-6 m/s (order 4), the water to round-off, and the gauges' maxima 4 against 8 within
    2.4e-4."""
    scene = _scene(((0.0, 0.0), (3.0, 0.0), (7.5, 0.1125)))
    runs = [run_potential(scene, ppd, progress=False) for ppd in (2.0, 4.0, 8.0)]
    energy = [abs(ds.attrs["energy_error"]) for ds in runs]
    flux = [ds.attrs["face_flux_correction"] for ds in runs]
    assert all(abs(ds.attrs["volume_error"]) < 1e-14 for ds in runs)
    crest = [ds["eta"].max("time").values for ds in runs]
    assert energy[1] < 5e-5 and energy[0] / energy[1] > 5.0 and energy[1] / energy[2] > 10.0
    assert flux[0] / flux[1] > 10.0 and flux[1] / flux[2] > 8.0
    assert np.max(np.abs(crest[1] / crest[2] - 1.0)) < 1e-3


def test_the_layers_and_the_leak_run_over_a_bed_and_the_water_with_the_leaked_is_kept():
    """The bed_models scene with a 3 mm gap (the leak model at the face, where the bed is flat) and the
    walls' boundary layers over the local depth: the water less the leaked volume is kept to round-off
    (measured 3.5e-16), the layers dissipate and the leak moves water."""
    from benchmarks.studies.bed_models import slope_scene

    ds = run_potential(dataclasses.replace(slope_scene(), gap=0.003), 2.0, progress=False, losses="walls",
                       leak=True)
    assert ds.attrs["losses"] == "walls" and "variable bed" in ds.attrs["equations"]
    assert abs(ds.attrs["volume_error"]) < 1e-14
    assert ds.attrs["dissipated"] > 0.0 and abs(ds.attrs["leaked_volume"]) > 1e-3


def test_a_crest_past_the_highest_wave_on_the_local_depth_stops_the_run_naming_the_place():
    """Over a bed the crest's limit is the highest solitary wave on the still depth under it, h(x): a crest
    of 0.70 d (below 0.833 of the paddle's depth d) on the shelf at 0.75 d is 0.933 h, past it: the model
    stops at once with the cause, the crest's x and h. The same crest over the flat bed, and one of 0.60 d
    (0.8 h) on the shelf, run on; 0.86 d over the flat bed stops as before, by η/d."""
    from labwave.errors import SimulationError

    def crest(flume, height):
        x = flume.x_of(np.arange(flume.nodes))
        flume.set_state(height * np.exp(-0.5 * ((x - 2.9) / 0.2) ** 2), np.zeros(flume.nodes))
        flume.current_rates()

    f = _sloped(81)
    h = f.still_depth(0.0)[0][np.argmin(np.abs(f.x_of(np.arange(f.nodes)) - 2.9))]
    assert h == pytest.approx(DEPTH - SLOPE[-1][1], abs=1e-6)          # the shelf's 0.225 m
    for compiled in (True, False):
        with pytest.raises(SimulationError, match=r"the crest reached η/h = 0\.933 at x = 2\.900 m over a still "
                                                  r"depth h = 0\.2250 m, past the highest solitary wave on that "
                                                  r"depth"):
            crest(_sloped(81, compiled=compiled), 0.70 * DEPTH)
    crest(_sloped(81), 0.60 * DEPTH)                                  # 0.8 h: below the limit
    flat = PotentialFlume(LENGTH, DEPTH, 81, 6, SinePiston(0.0, 1.0))
    crest(flat, 0.70 * DEPTH)                                         # 0.7 d over the flat bed
    with pytest.raises(SimulationError, match=r"the crest reached η/d = 0\.860 at x = 2\.900 m, past the highest "
                                              r"solitary wave \(ε"):
        crest(PotentialFlume(LENGTH, DEPTH, 81, 6, SinePiston(0.0, 1.0)), 0.86 * DEPTH)


def test_the_local_crest_limit_stops_a_run_over_a_shelf():
    """The compiled step loop judges the crest on the local depth too: a wave of ε = 0.3 at the paddle run
    up 1:5 onto a shelf at d/3 stops where its crest passes 0.833 h, on the slope's top, naming the x and
    the still depth there; that crest is far below 0.833 d, which stopped no such run before."""
    from labwave.errors import SimulationError
    from labwave.flume import load_flume
    from labwave.twin.scene import make_scene

    flume = dataclasses.replace(load_flume("iitb_hr_wallingford"), length=8.0,
                                bed=((0.0, 0.0), (1.5, 0.0), (2.5, 0.2)))
    scene = make_scene(flume, "rayleigh", "gm", DEPTH, 0.3, gauges=(("G1", 1.0), ("G2", 4.0)))
    with pytest.raises(SimulationError, match="past the highest solitary wave on that depth") as caught:
        run_potential(scene, 2.0, progress=False)
    message = str(caught.value)
    ratio = float(message.split("η/h = ")[1].split(" ")[0])
    x = float(message.split(" at x = ")[1].split(" m")[0])
    h = float(message.split("still depth h = ")[1].split(" m")[0])
    assert 1.5 < x < 3.0 and h == pytest.approx(DEPTH - float(flume.bed_height(x)), abs=0.01)
    assert 0.833 < ratio and ratio * h < 0.5 * DEPTH                   # past 0.833 h, not near 0.833 d
    assert caught.value.partial is not None
