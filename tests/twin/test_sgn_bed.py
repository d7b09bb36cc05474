"""SGN over a variable bed (labwave.twin.sgn.SGNBedFlume) against what must hold: still water at rest,
the volume and the columnar flow's energy conserved as a wave shoals, Green's law on a gentle slope,
Rayleigh's exact wave on a flat bed, and the flat-bed twin unchanged."""

import dataclasses

import numpy as np
import pytest

from labwave.theory import get_theory
from labwave.twin.scene import make_scene
from labwave.twin.sgn import SGNBedFlume, SmoothBed, run_sgn

DEPTH = 0.3
SLOPE_1_20 = ((0.0, 0.0), (6.0, 0.0), (9.0, 0.15))   # 1:20 from 20 d to 30 d, then a shelf at d/2


def _closed_tank(points, length, cells, depth=DEPTH):
    return SGNBedFlume(length, depth, cells, bed=SmoothBed(points, depth, length))


def test_the_smooth_bed_is_the_profiles_lines_away_from_the_kinks_and_its_derivatives_agree():
    bed = SmoothBed(SLOPE_1_20, DEPTH, 15.0)
    x = np.array([0.0, 3.0, 7.5, 12.0])                   # flat, flat, mid-slope, shelf
    b, bx, bxx = bed(x)
    assert b == pytest.approx([0.0, 0.0, 0.075, 0.15], abs=1e-9)
    assert bx == pytest.approx([0.0, 0.0, 0.05, 0.0], abs=1e-9)
    # b_x and b_xx are b's own derivatives (central differences)
    xs, e = np.linspace(5.0, 10.0, 51), 1e-5
    assert bed(xs)[1] == pytest.approx((bed(xs + e)[0] - bed(xs - e)[0]) / (2 * e), abs=1e-8)
    assert bed(xs)[2] == pytest.approx((bed(xs + e)[1] - bed(xs - e)[1]) / (2 * e), abs=1e-5)
    # a kink at the far wall is not rounded: the slope runs on to it
    wall = SmoothBed(((0.0, 0.0), (2.0, 0.0), (4.0, 0.1)), DEPTH, 4.0)
    assert wall(np.array([3.9]))[0] == pytest.approx([0.095], abs=1e-12)


def test_still_water_over_a_slope_stays_at_rest_to_round_off():
    f = _closed_tank(SLOPE_1_20, 15.0, 300)
    f.run(5.0, 0.01)
    assert np.max(np.abs(f.eta)) < 1e-14 and np.max(np.abs(f.velocity())) < 1e-14


SHOAL_BED = ((0.0, 0.0), (11.0, 0.0), (14.0, 0.15))   # 1:20 from 11 m to 14 m, then a shelf at d/2, to 20 m


def _shoal(cells):
    """A Rayleigh wave, ε = 0.1, from 6 m (its tail at the wall below 1e-4 A) up 1:20 onto the shelf, closed
    tank, 6 s: (largest energy drift, largest volume drift, highest crest sampled / A)."""
    f = _closed_tank(SHOAL_BED, 20.0, cells)
    wave = get_theory("rayleigh").from_epsilon(DEPTH, 0.1)
    eta = wave.eta(f.nodes() - 6.0)
    f.set_state(eta, wave.celerity * eta / (DEPTH + eta))
    e0, v0 = f.energy(), f.volume()
    dt = 0.4 * (20.0 / cells) / wave.celerity
    out = np.array(f.run(6.0, dt, every=int(round(0.25 / dt)),
                         sample=lambda s: (s.energy() / e0 - 1.0, s.volume() / v0 - 1.0, float(np.max(s.eta)))))
    return np.max(np.abs(out[:, 0])), np.max(np.abs(out[:, 1])), np.max(out[:, 2]) / wave.amplitude


def test_a_shoaling_wave_keeps_its_volume_and_its_energy_converges():
    """The energy of the columnar flow w = u b_x − (z − b) u_x, which the Green–Naghdi equations over a bed
    conserve: its drift falls with the grid (measured 1.8e-6, 1.3e-7 at 400, 800 cells; dropping the bed
    terms of the dispersive operator or flipping b_xx's sign in Q1 gives 1e-3 and more)."""
    coarse, fine = _shoal(400), _shoal(800)
    assert coarse[2] > 1.1 and fine[2] > 1.1          # the wave did climb onto the shelf
    assert coarse[1] < 1e-8 and fine[1] < 1e-8          # volume (measured 3.4e-9)
    assert coarse[0] < 5e-6 and coarse[0] / fine[0] > 8.0


def test_greens_law_on_a_gentle_slope():
    """A long, low pulse (Gaussian, σ = 10 d, A = 1e-4 d) up 1:100 to a shelf at d/4: Green's law gives
    A_shelf/A = 4^(1/4) = 1.414; an abrupt step would pass 2/(1 + √(1/4)) = 1.333 of it."""
    from benchmarks.studies.sgn_bed_checks import SHELF_RATIO as ratio
    from benchmarks.studies.sgn_bed_checks import greens_law

    gain = greens_law(0.01)
    green = ratio ** -0.25
    # measured 1.4002, 1.3999 (1.0 % below Green's law; 1.6 % at 1:50, 0.8 % at 1:200)
    assert np.all(np.abs(gain / green - 1.0) < 0.015)
    assert np.all(gain > 2.0 / (1.0 + ratio**0.5) + 0.04)


def test_the_bed_flume_on_a_flat_bed_carries_rayleighs_exact_wave():
    """An independent check of the variable-bed equations on a flat bed: Rayleigh's wave is exact for
    SGN; the bed flume (state h, h u; the solve for the acceleration) must keep it over 40 d."""
    length, cells = 70 * DEPTH, 700
    f = SGNBedFlume(length, DEPTH, cells, bed=SmoothBed(((0.0, 0.0), (10.0, 0.0)), DEPTH, length))
    wave = get_theory("rayleigh").from_epsilon(DEPTH, 0.3)
    x0 = 15 * DEPTH
    eta = wave.eta(f.nodes() - x0)
    f.set_state(eta, wave.celerity * eta / (DEPTH + eta))
    t_end = 40 * DEPTH / wave.celerity
    f.run(t_end, 0.4 * (length / cells) / wave.celerity)
    x = f.nodes()
    exact = wave.eta(x - x0 - wave.celerity * f.t)
    away = x > 30 * DEPTH          # clear of what the tail cut at the paddle's wall sends out
    assert np.max(np.abs(f.eta - exact)[away]) < 2e-3 * wave.amplitude


def test_a_flat_bed_runs_the_flat_flume_unchanged(flume):
    """A profile whose bed points are all at height 0 is a flat bed: the same model, bit for bit."""
    scene = make_scene(flume, "rayleigh", "gm", 0.3, 0.3)
    flat_points = make_scene(dataclasses.replace(flume, bed=((0.0, 0.0), (40.0, 0.0))), "rayleigh", "gm", 0.3, 0.3)
    a = run_sgn(scene, 2.0, progress=False)
    b = run_sgn(flat_points, 2.0, progress=False)
    assert np.array_equal(a["eta"].values, b["eta"].values) and "bed_smoothing" not in b.attrs


def test_a_beach_scene_runs_on_sgn_to_the_profiles_wall(flume):
    """The twin on a 1:50 beach: SGN (forced: at 1 % the chooser takes the potential model, SGN's model error
    being past it) runs to the flume's own wall; the wave grows as it shoals."""
    from labwave.twin import run_twin
    from labwave.twin.run import plan_twin

    beach = dataclasses.replace(flume, length=30.0, bed=((0.0, 0.0), (16.0, 0.0), (26.0, 0.2)))
    scene = make_scene(beach, "rayleigh", "gm", 0.3, 0.1)
    assert plan_twin(scene).model == "potential"
    plan = plan_twin(scene, "sgn")
    assert plan.model == "sgn" and plan.domain_length == 30.0
    assert "the flat law read at the shallowest still depth on the wave's path" in plan.sizing
    ds = run_twin(scene, "sgn", progress=False, resolution=3.0)
    assert ds.attrs["bed_smoothing"] == 0.5 and abs(ds.attrs["volume_error"]) < 1e-6
    crest = ds["eta"].max("time").values
    assert crest[-1] > 1.2 * crest[0]              # WG4 at 24 m stands in 0.14 m of water


def test_a_bed_flume_whose_bed_reaches_the_water_is_refused():
    from labwave.errors import ConfigError

    with pytest.raises(ConfigError, match=r"the bed reaches 0.3 m at x = 1 m, at or above the still water \(0.3 m deep"):
        SmoothBed(((0.0, 0.0), (1.0, 0.3)), 0.3, 2.0)
