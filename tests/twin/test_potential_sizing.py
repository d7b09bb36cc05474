"""The potential model's sizing against finer runs, at scenes other than the seed's (another depth,
ε = 0.1 and 0.6): the run sized for the default tolerance (its grid, its levels over the depth and its
time step, sized together) lands within the error the sizing predicts of a run with twice the points per
depth, 8 levels and CFL 0.5 (an independent, finer run: not one the laws were fitted to, whose levels'
error is below 1e-4), and so does the run sized for 1e-3 at the two scenes where the finer run is
affordable (at ε = 0.6 the 1e-3 run has 18 points per depth, its finer one 36). Slow: several minutes
on two shared cores, most of it the ε = 0.6 finer run."""

import pytest

from labwave.analysis import analyse
from labwave.twin.potential import DEFAULT_CFL, run_potential
from labwave.twin.scene import make_scene
from labwave.twin.sizing import potential_settings, sized_resolution

pytestmark = pytest.mark.slow


@pytest.mark.parametrize("depth, epsilon, tolerance", [(0.25, 0.3, 1e-2), (0.3, 0.1, 1e-2), (0.3, 0.6, 1e-2),
                                                      (0.25, 0.3, 1e-3), (0.3, 0.1, 1e-3)])
def test_sized_run_is_within_its_predicted_error_of_a_finer_run(flume, depth, epsilon, tolerance):
    scene = make_scene(flume, "rayleigh", "gm", depth, epsilon, tolerance=tolerance)
    ppd, _, predicted = sized_resolution("potential", scene.tolerance, scene)
    sized = run_potential(scene, progress=False)
    assert sized.attrs["points_per_depth"] == ppd
    chosen = potential_settings(scene.tolerance, scene)
    assert (sized.attrs["levels"], sized.attrs["cfl"]) == (chosen.levels, chosen.cfl) and chosen.levels <= 8
    finer = run_potential(scene, resolution=2.0 * ppd, levels=8, cfl=DEFAULT_CFL, progress=False)
    a_sized, a_finer = (float(analyse(ds).gauges["amplitude_m"].iloc[-1]) for ds in (sized, finer))
    error = abs(a_sized / a_finer - 1.0)
    print(f"d {depth:g} eps {epsilon:g} tol {tolerance:g}: {ppd:g} ppd × {sized.attrs['levels']} levels, "
          f"CFL {chosen.cfl:g} "
          f"against {2 * ppd:g} × 8: error {error:.2e}, predicted {predicted:.2e}")
    assert error < predicted
