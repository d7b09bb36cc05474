"""2-D weakly-compressible SPH twin of the wave flume (seed §5).

``run_sph(scene)`` → GaugeDataset (``source = "sph"``). The numba kernels are in
:mod:`.kernels` (Wendland C2, Tait), :mod:`.pairlist` (Verlet lists, each fluid
pair once), :mod:`.pairforces` (the pair loops over them, eqs. 23–30),
:mod:`.integrate` (symplectic time loop, failure checks) and :mod:`.surface`
(gauges); the
Python orchestration is :mod:`.solver`; particle layouts are :mod:`.geometry`.
"""

from labwave.twin.sph.solver import SPHOptions, Simulation, run_sph

__all__ = ["run_sph", "SPHOptions", "Simulation"]
