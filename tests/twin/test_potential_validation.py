"""The potential-flow twin's validation targets (slow: minutes; benchmarks/studies/potential_validation.py
prints the same figures): the exact solitary wave over 80 d, Biesel's wavemaker theory, SGN where SGN is
right (the celerity; the amplitude differs by the two models' difference, which vanishes as ε falls), and the
seed's scene converged."""

import numpy as np
import pytest

from labwave.analysis import analyse
from labwave.theory import get_theory
from labwave.twin.potential import run_potential
from labwave.twin.scene import make_scene
from labwave.twin.sgn import run_sgn
from labwave.twin.verification.propagation import propagation_test
from labwave.twin.verification.wavemaker import wavemaker_test

pytestmark = pytest.mark.slow


@pytest.mark.parametrize("epsilon,points_per_depth", [(0.3, 4.0), (0.6, 8.0)])
def test_exact_wave_over_80_depths(epsilon, points_per_depth):
    """The steeper ε = 0.6 wave needs 8 points per depth (at 4 it settles 0.5 % lower in its first
    5 d: the sampled exact wave is not the grid's own solitary wave)."""
    r = propagation_test(epsilon, points_per_depth=points_per_depth)
    assert abs(r.amplitude_change) < 1e-3
    assert abs(r.celerity_error) < 5e-4
    assert abs(r.volume_error) < 1e-11      # round-off: measured 4e-15 (ε = 0.3) and 2e-14 (ε = 0.6)


def test_exact_wave_converges_at_a_measured_order():
    changes = [abs(propagation_test(0.3, points_per_depth=n).amplitude_change) for n in (3.0, 4.5)]
    order = np.log(changes[0] / changes[1]) / np.log(4.5 / 3.0)
    assert order > 3.0


@pytest.mark.parametrize("kd", [0.5, 1.0, 2.0])
def test_small_strokes_follow_biesel(kd):
    r = wavemaker_test(kd)
    assert abs(r.relative_error) < 0.01


@pytest.fixture(scope="module")
def small_amplitude(flume):
    scene = make_scene(flume, "rayleigh", "gm", 0.3, 0.1)
    return (analyse(run_potential(scene, resolution=4.0, progress=False)),
            analyse(run_sgn(scene, resolution=16.0, progress=False)))


def test_celerity_agrees_with_sgn_at_small_amplitude(small_amplitude):
    pot, sgn = small_amplitude
    assert abs(pot.runs[0]["celerity_m_s"] / sgn.runs[0]["celerity_m_s"] - 1.0) < 0.001


def test_amplitude_above_sgn_by_a_model_difference_that_vanishes_as_epsilon_falls(small_amplitude, flume):
    """Potential flow's wave is 1.0 % above SGN's at ε = 0.1, more than 0.5 %, and that is physics,
    not error: Rayleigh's wave is exact only in SGN, and the GM paddle delivers
    the Rayleigh wave's volume, from which potential flow makes a higher wave — at most the exact
    (Euler) wave of that volume, 2.6 % higher at ε = 0.1 — and trailing waves. The difference
    vanishes as ε falls (as ε^1.5): at ε = 0.05 it is within the 0.5 % (0.33 % measured;
    docs/validation/potential_validation.md)."""
    pot, sgn = small_amplitude
    excess = float(pot.gauges["amplitude_m"].iloc[-1]) / float(sgn.gauges["amplitude_m"].iloc[-1]) - 1.0
    rayleigh = get_theory("rayleigh").from_epsilon(0.3, 0.1)
    same_volume = get_theory("exact").from_volume(0.3, rayleigh.volume).amplitude / rayleigh.amplitude - 1.0
    assert 0.0 < excess < same_volume
    scene = make_scene(flume, "rayleigh", "gm", 0.3, 0.05)
    a_p = float(analyse(run_potential(scene, resolution=4.0, progress=False)).gauges["amplitude_m"].iloc[-1])
    a_s = float(analyse(run_sgn(scene, resolution=16.0, progress=False)).gauges["amplitude_m"].iloc[-1])
    assert 0.0 < a_p / a_s - 1.0 < min(0.005, 0.5 * excess)


def test_seed_scene_converged_at_the_sized_resolution(flume):
    """At the resolution its stored law sizes for 1e-3 the 80 d amplitude is within 0.1 % of the finest
    run's (potential_refinement.csv); the volume is the piston's to round-off, and the amplitude lies
    between the target's and that of the exact wave holding the Rayleigh wave's whole volume. How long
    the run takes is the benchmark's figure (benchmarks/studies/potential_refinement.py), not a test's."""
    from pathlib import Path

    import pandas as pd

    from labwave.twin.sizing import size_for_tolerance

    runs = Path(__file__).resolve().parents[2] / "docs" / "validation" / "potential_refinement.csv"
    finest = pd.read_csv(runs).sort_values("points_per_depth").iloc[-1]
    scene = make_scene(flume, "rayleigh", "gm", 0.3, 0.3, tolerance=1e-3)     # its levels and CFL sized for 1e-3 too
    ppd = size_for_tolerance("potential", 1e-3, scene)
    assert ppd < finest["points_per_depth"]
    ds = run_potential(scene, resolution=ppd, progress=False)
    a80 = float(analyse(ds).gauges["amplitude_m"].iloc[-1]) / scene.wave.amplitude
    # regression pin: the finest stored run (8 points per depth) is the code's own earlier output
    assert abs(a80 / finest["A_80d_over_target"] - 1.0) < 1e-3
    # independent: ∫η dx = d ΔX_p exactly, and the GM paddle's Rayleigh volume makes a wave above the
    # target (Rayleigh's is no solitary wave in potential flow) but below the exact wave of all that volume
    assert abs(ds.attrs["volume_error"]) < 1e-10
    same_volume = get_theory("exact").from_volume(0.3, scene.wave.volume).amplitude / scene.wave.amplitude
    assert 1.0 < a80 < same_volume
