"""The potential model's far wall at ε = 0.6: the crest's run-up on it, and the wall put beyond it.

A steep crest (ε above WALL_RUNUP_EPSILON) that reaches the far wall during a run diverges on the
σ-grid as its run-up passes about 1.9 d (module docstring of labwave.twin.potential). The scenes: the
bundled flume cut to 12 m, Rayleigh's ε = 0.6 by GM at d = 0.3 m, one gauge at 3 m, 3 points per depth.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from labwave.errors import SimulationError
from labwave.flume import load_flume
from labwave.twin.potential import WALL_RUNUP_EPSILON, run_potential, size_potential, wall_beyond_flume
from labwave.twin.scene import make_scene

SHORT_FLUME = 12.0  # [m]
GAUGE = 3.0         # [m]
RESOLUTION = 3.0    # points per depth


def scene_until(run_time: float, epsilon: float = 0.6):
    """The short flume's scene whose run lasts ``run_time`` [s]."""
    flume = dataclasses.replace(load_flume("iitb_hr_wallingford"), length=SHORT_FLUME)
    scene = make_scene(flume, "rayleigh", "gm", 0.3, epsilon, gauges=[("G1", GAUGE)])
    crest_at_gauge = scene.trajectory.crest_time + GAUGE / scene.wave.celerity
    tail = (run_time - crest_at_gauge) * scene.wave.celerity / scene.wave.half_length
    return dataclasses.replace(scene, tail_lengths=tail)


@pytest.fixture(scope="module")
def beyond():
    """8 s: the crest passes the 12 m wall before the run ends, but no reflection could reach G1 by then."""
    scene = scene_until(8.0)
    return scene, run_potential(scene, RESOLUTION, progress=False)


@pytest.fixture(scope="module")
def real_wall():
    """14 s: the 12 m wall's reflection reaches G1 before the run ends, so the wall is the flume's."""
    scene = scene_until(14.0)
    with pytest.raises(SimulationError) as info:
        run_potential(scene, RESOLUTION, progress=False)
    return scene, info.value


def test_the_wall_goes_past_the_flume_only_where_its_run_up_would_diverge_and_cannot_matter(beyond):
    scene, ds = beyond
    assert scene.far_wall < SHORT_FLUME                          # the real wall's reflection reaches no gauge
    assert ds.attrs["domain_length"] > SHORT_FLUME + scene.wave.half_length
    assert wall_beyond_flume(scene, SHORT_FLUME)
    # not where the run-up is carried (ε at the limit), nor where the reflection matters
    assert not wall_beyond_flume(dataclasses.replace(scene, wave=make_scene(
        scene.flume, "rayleigh", "gm", 0.3, WALL_RUNUP_EPSILON).wave), SHORT_FLUME)
    assert size_potential(scene_until(14.0), RESOLUTION).length == SHORT_FLUME
    # nor on the seed's scenes of the full flume (their runs unchanged): the crest is short of its wall
    flume = load_flume("iitb_hr_wallingford")
    for eps in (0.1, 0.3, 0.45, 0.6):
        assert size_potential(make_scene(flume, "rayleigh", "gm", 0.3, eps), 2.0).length == flume.length


def test_a_crest_past_the_flume_length_completes_and_conserves(beyond):
    """Failed before the wall was put beyond: the run stopped at 6.9 s, diverging at the 12 m wall."""
    scene, ds = beyond
    assert np.all(np.isfinite(ds["eta"].values))
    assert abs(ds.attrs["volume_error"]) < 1e-10                 # the piston's volume, to round-off
    assert abs(ds.attrs["energy_error"]) < 5e-3                  # energy against the piston's work


def test_where_the_real_wall_matters_the_run_up_stops_naming_the_far_wall(real_wall):
    scene, exc = real_wall
    message = str(exc)
    assert "on the far wall" in message and f"x = {SHORT_FLUME:.3f} m" in message, message
    assert 6.5 < exc.time < 7.5                                  # the crest reaches 12 m at about 6.9 s
    assert exc.partial is not None


def test_the_tank_beyond_the_wall_changes_nothing_at_the_gauge_before_the_run_up(beyond, real_wall):
    """The gauge of the run with the 12 m wall (until it stopped) and of the run with the wall beyond it:
    the same water until the wall's effect could reach the gauge, different grids and steps."""
    _, ds = beyond
    _, exc = real_wall
    part = exc.partial
    t = part["time"].values
    keep = t < 6.0
    a = ds["eta"].sel(gauge="G1").values[: t.size][keep]
    b = part["eta"].sel(gauge="G1").values[keep]
    amplitude = float(np.nanmax(b))
    assert amplitude > 0.15                                      # the crest passed the gauge
    assert float(np.nanmax(np.abs(a - b))) < 2e-3 * amplitude
