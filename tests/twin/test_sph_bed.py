"""SPH over a bed that is not flat (labwave.twin.sph.geometry.flume_layout with ``bed``): the layout
follows the bed and keeps the flat flume's particles on a flat bed, still water stays still over a
slope as over a flat bed, a wave shoals onto a shelf, and a bed the particles cannot hold is refused."""

import dataclasses
import hashlib
import math

import numpy as np
import pytest

from labwave.constants import GRAVITY
from labwave.errors import ConfigError
from labwave.twin.models import MODELS
from labwave.twin.scene import make_scene
from labwave.twin.sph import SPHOptions, run_sph
from labwave.twin.sph import integrate as itg
from labwave.twin.sph.geometry import MIN_WATER_LAYERS, flume_layout
from labwave.twin.sph.pairforces import FLUID
from labwave.twin.verification.still_water import sph_still_water

D = 0.1
SLOPE = ((0.0, 0.0), (0.5, 0.0), (1.5, 0.05))      # 1:20 from 5 d to 15 d, then a shelf at d/2


def _polyline_integral(points, x0, x1):
    """∫ (D − b) dx from x0 to x1 over the polyline bed (flat beyond its ends), exact [m²]."""
    xs, zs = (np.array(v, dtype=float) for v in zip(*points))
    knots = np.unique(np.clip(np.concatenate([[x0, x1], xs]), x0, x1))
    b = np.interp(knots, xs, zs)
    return float(np.sum(np.diff(knots) * (D - 0.5 * (b[1:] + b[:-1]))))


def test_a_flat_bed_lays_out_the_flat_flumes_particles_bit_for_bit():
    """A bed whose points are all at height 0 is the flat bed: the same particles, bit for bit, as
    without a bed; the pinned hash is a regression pin of the flat layout as it was before beds."""
    for gap, pin in ((0.0, "5e4846de93f087be"), (0.005, "3646d0e56fd061bd")):
        plain = flume_layout(-0.1, 2.0, 0.3, 8, stroke=0.2, gap=gap, c_s=20.0)
        flat = flume_layout(-0.1, 2.0, 0.3, 8, stroke=0.2, gap=gap, c_s=20.0, bed=((0.0, 0.0), (5.0, 0.0)))
        assert np.array_equal(plain.S, flat.S) and np.array_equal(plain.kind, flat.kind)
        assert hashlib.sha256(plain.S.tobytes() + plain.kind.tobytes()).hexdigest()[:16] == pin


def test_the_layout_follows_the_bed_and_holds_the_water_over_it_exactly():
    ny = 8
    dp = D / ny
    lay = flume_layout(-0.05, 2.5, D, ny, stroke=0.1, c_s=10.0, bed=SLOPE)
    x, y, kind = lay.S[itg.X], lay.S[itg.Y], lay.kind
    b = np.interp(x, *lay.bed_face)
    fluid = kind == FLUID
    x_far = lay.faces[1]
    # fluid only above the bed, walls (but the far wall's and the piston's) below its face
    assert np.min(y[fluid] - b[fluid]) > 0.3 * dp
    bed_walls = ~fluid & (x > 0.0) & (x < x_far)
    assert np.all(y[bed_walls] < b[bed_walls])
    # the still surface is level at y = d: each column's top particle half its spacing below d
    for xc in np.unique(x[fluid]):
        col = np.sort(y[fluid & (x == xc)])
        spacing = col[1] - col[0]
        assert col[-1] + 0.5 * spacing == pytest.approx(D, abs=1e-12)
        assert col[0] - 0.5 * spacing == pytest.approx(np.interp(xc, *lay.bed_face), abs=1e-12)
    # the water's volume Σ m/ρ is the bed's exact ∫ (d − b) dx (midpoint columns: exact but at the kinks)
    volume = np.sum(lay.S[itg.MASS, fluid] / lay.S[itg.RHO, fluid])
    assert volume == pytest.approx(_polyline_integral(SLOPE, -0.05, x_far), rel=2e-4)
    assert lay.n_fluid < flume_layout(-0.05, 2.5, D, ny, stroke=0.1, c_s=10.0).n_fluid


def _still(bed, seconds=1.5, settle=0.5, ny=8):
    opts = SPHOptions()
    c_s = opts.cs_floor * math.sqrt(GRAVITY * D)
    lay = flume_layout(0.0, 2.0, D, ny, stroke=0.1, c_s=c_s, bed=bed)   # piston face at 0: no trajectory
    r = sph_still_water(lay, opts, c_s, [0.3, 1.0, 1.8], D, seconds, settle)
    return r["vmax_over_sqrt_gd"], r["eta_max_over_dp"], r["volume_change"], r["kept"], r["particles"]


def test_still_water_stays_still_over_a_slope_as_over_a_flat_bed():
    """Still water is hydrostatic whatever the bed: after half a second of settling the fluid's speeds
    stay a small fraction of √(g d) and the surface level, as on the flat bed (measured, ny = 8, to
    1.5 s: slope 0.0058 √(gd), 0.031 λ, volume −1.1e-4; flat 0.0046 √(gd), 0.027 λ, −9.4e-5)."""
    slope, flat = _still(SLOPE), _still(None)
    for v, eta, dvol, kept, n in (slope, flat):
        assert kept == n                             # no particle went through the bed
        assert v < 0.02 and eta < 0.1 and abs(dvol) < 1e-3
    assert slope[0] < 2.0 * flat[0] + 0.002 and slope[1] < 2.0 * flat[1] + 0.02


@pytest.fixture(scope="module")
def shoaling(flume):
    """A Rayleigh wave (ε = 0.1) by GM, up SLOPE onto the shelf and over the flat bed, ny = 8, to 4.5 s
    (the crest passes the shelf's gauge at 3.9 s; the wall's reflection is back there after 6 s)."""
    runs = {}
    for name, bed in (("slope", SLOPE), ("flat", ())):
        beach = dataclasses.replace(flume, length=3.0, bed=bed)
        scene = make_scene(beach, "rayleigh", "gm", D, 0.1, gauges=[("toe", 0.4), ("shelf", 2.0)])
        runs[name] = run_sph(scene, 8, progress=False, until=4.5, device="cpu")
    return runs


def test_a_wave_shoals_onto_the_shelf(shoaling):
    """Before the slope the wave is the flat bed's; on the shelf, where the water is d/2 deep, it is higher
    than over the flat bed at the same x (Green's law: (1/2)^(−1/4) = 1.19; an abrupt step's
    2/(1 + √(1/2)) = 1.17; measured at ny = 8 to 4.5 s: toe 1.037 A on both beds, shelf 1.134 A against
    the flat bed's 1.020 A, a gain of 1.11)."""
    slope, flat = (shoaling[k]["eta"].values for k in ("slope", "flat"))
    a = 0.1 * D
    toe_slope, toe_flat = np.nanmax(slope[0]), np.nanmax(flat[0])
    shelf_slope, shelf_flat = np.nanmax(slope[1]), np.nanmax(flat[1])
    assert toe_slope == pytest.approx(toe_flat, rel=0.05)
    assert shelf_slope > 1.05 * shelf_flat and shelf_slope > 1.05 * a


def test_sph_holds_a_bed_in_the_registry():
    assert all("bed" in MODELS[name].holds for name in ("sgn", "potential", "sph"))


@pytest.mark.parametrize("bed, message", [
    (((0.0, 0.0), (0.5, 0.0), (0.505, 0.01), (1.5, 0.05)),
     r"segment from x = 0.5 m to 0.505 m is 0.005 m long, shorter than the SPH particle spacing λ = 0.0125 m"),
    (((0.0, 0.0), (0.5, 0.0), (0.6, 0.06)),
     r"slope from x = 0.5 m to 0.6 m is 0.6, steeper than SPH's layout takes \(±0.5"),
    (((0.0, 0.0), (0.04, 0.01), (1.0, 0.01)),
     r"the bed at x = 0.04 m is 0.01 m high under the SPH piston's travel"),
    (((0.0, 0.0), (0.5, 0.0), (1.5, 0.07)),
     rf"the water over the bed at x = 1.5 m is 0.03 m deep, less than {MIN_WATER_LAYERS} SPH particle spacings"),
])
def test_a_bed_the_particles_cannot_hold_is_refused_naming_x_and_why(bed, message):
    with pytest.raises(ConfigError, match=message):
        flume_layout(-0.05, 2.5, D, 8, stroke=0.1, c_s=10.0, bed=bed)


def test_a_scenes_bed_refused_names_the_profile(flume):
    step = dataclasses.replace(flume, length=3.0, bed=((0.0, 0.0), (0.5, 0.0), (0.505, 0.01), (1.5, 0.05)))
    scene = make_scene(step, "rayleigh", "gm", D, 0.1, gauges=[("toe", 0.4)])
    with pytest.raises(ConfigError, match=rf"{flume.source}: key 'tank.bed': the bed's segment from x = 0.5 m"):
        run_sph(scene, 8, progress=False, device="cpu")


def test_a_gap_over_a_bed_keeps_the_flat_reservoir_and_follows_the_bed_beyond():
    """With a gap the reservoir behind the piston and the water under it are the flat flume's; the bed
    is followed beyond the piston's travel (not run: a gap over a bed is not measured)."""
    flat = flume_layout(-0.05, 2.5, D, 8, stroke=0.1, gap=0.0125, c_s=10.0)
    sloped = flume_layout(-0.05, 2.5, D, 8, stroke=0.1, gap=0.0125, c_s=10.0, bed=SLOPE)
    behind = lambda lay: lay.S[:, (lay.S[itg.X] < -0.05) & (lay.kind == FLUID)]   # noqa: E731
    assert np.array_equal(behind(flat), behind(sloped))
    x, y = sloped.S[itg.X], sloped.S[itg.Y]
    fluid = sloped.kind == FLUID
    assert np.min(y[fluid] - np.interp(x[fluid], *sloped.bed_face)) > 0.3 * sloped.dp
