"""A 2-D fully nonlinear potential-flow (FNPF) flume driven by a piston.

Equations. Inviscid, irrotational water over a flat bed (or a bed, below), between the piston
face X_p(t) and a far wall L: a velocity potential φ(x, z, t) with ∇²φ = 0,
φ_z = 0 on the bed, φ_x = Ẋ_p on the piston face, φ_x = 0 on the far wall,
and on the free surface z = η(x, t), in Zakharov's variables η and the surface
potential φ̃(x, t) = φ(x, η, t) (with w = φ_z there)::

    η_t = −η_x φ̃_x + w (1 + η_x²)
    φ̃_t = −g η − ½ φ̃_x² + ½ w² (1 + η_x²)

Nothing in them is approximated: the only errors are the discretisation's.

Moving piston. As in the SGN model (:mod:`labwave.twin.sgn`), the water is
mapped onto a fixed rectangle: ξ = (x − X_p)/ℓ with ℓ = L − X_p(t), and
σ = (z + d)/(d + η) ∈ [0, 1] (σ-transform), so no mass crosses either wall and
the full stroke is held (S/d ≈ 1.4 at ε = 0.3; no small-stroke expansion). In
the moving frame the surface equations gain the grid speed ẋ = (1 − ξ) Ẋ_p:
∂_t|ξ = ∂_t|x + ẋ ∂_x.

Discretisation (the σ-transformed finite-difference formulation of
Engsig-Karup, Bingham & Lindberg 2009, J. Comput. Phys. 228, with a spectral
vertical):

* ξ: equally spaced nodes, 4th-order finite differences (central 5-point
  stencils, one-sided at the walls; :mod:`labwave.twin.fd`);
* σ: Chebyshev–Gauss–Lobatto collocation with ``levels`` points (spectral: a
  long wave's vertical structure is a low-degree polynomial; a scene's run takes the
  levels sized with its grid and time step, :func:`labwave.twin.sizing.potential_settings`;
  short waves, kd > 1, take 12 in the verification cases);
* the transformed Laplace equation, with the two wall conditions and the bed
  condition, is one banded matrix (unknowns ordered column by column); the
  surface's Φ is given and the bed's follows from the levels above it (the bed
  row), so both are taken out and the matrix solved holds the inner levels only
  (4 of 6 on the seed's grid at 1 %: 1 344 unknowns and 16 diagonals on either
  side), filled by a compiled kernel (:mod:`labwave.twin._potential_kernels`) and
  factorised at every Runge–Kutta stage by an LU without row swaps within the band's
  envelope (:func:`~labwave.twin._potential_kernels.envelope_factor`: a column reaches
  two nodes' levels, the band's 16 diagonals are the walls' one-sided stencils; 124 000
  multiply-adds at 1 % against 688 000 for LAPACK's dgbtrf with partial pivoting). A pivot
  below 1 % of the largest entry under it in its column (threshold pivoting's test) sends
  that stage to partial pivoting (dgbtf2 in numba); on the seed's drive that is 0 of 2 940
  stages at 1 %, 22 of 5 140 at 1e-3 and 66 of 7 808 at ε = 0.6, and the solutions without
  swaps are LAPACK's to 3.4e-14 (``python -m benchmarks.studies.potential_envelope_lu``).
  The potential and the unit face response are one two-column back-substitution, φ_t a
  third, and the surface's rates with the face's flux correction, the losses, the piston's
  power and the RK4 update are compiled with it: a whole run's steps, the gauges' sampling
  and the diagnostics are one call (:meth:`PotentialFlume.advance`). The Python path
  (``PotentialFlume(..., compiled=False)``: LAPACK's dgbtrf/dgbtrs, numpy) is kept as the
  reference the tests compare it with (the seed's gauges 1e-11 A apart). Keeping one LU for a
  whole step, as the preconditioner of defect correction, does not pay here: the
  matrix moves by 2.3e-3 in half a step, a stage's potential needs 3–8 iterations
  (median 5) for a residual of 1e-12 (``python -m benchmarks.studies.potential_lu_reuse``),
  and a back-substitution costs a fifth of the factorisation without swaps;
* classical 4-stage Runge–Kutta in time, Δt = CFL · Δx / √(g(d + A)) at most (a scene's
  run takes the CFL sized with its grid and levels by its measured time error,
  :func:`labwave.twin.sizing.potential_settings`, ``python -m
  benchmarks.studies.potential_time_step``), not tied to the DAQ rate: gauges are
  read at the DAQ times by cubic Hermite interpolation in time (values and rates at
  the step ends) and 6-point Lagrange interpolation in space.

Why this method. A boundary-element tank (Grilli & Svendsen 1990) needs dense
solves of the boundary's size and careful corner treatment; conformal mapping
with a moving wall (Akselsen 2025) is elegant but young. The σ-transform keeps
the moving piston a coordinate line, reuses the SGN model's paddle-following
grid and stencils, and with a spectral vertical the whole Laplace problem of
the seed's scene is a banded system of a few thousand unknowns: a factorisation of
a tenth of a millisecond, so the seed's scene runs in 0.7 s of CPU time at 1 %
(``python -m benchmarks.potential_speed``).

Diagnostics, recorded at every DAQ sample (dataset variables over ``time``):

* ``volume`` ∫η dx [m²] (per unit width) — equals the volume the piston has
  displaced, d (X_p(t) − X_p(0)), in exact flow;
* ``energy`` [J/m], kinetic plus gravitational potential energy relative to
  the still tank before the stroke: ½ρ∮φ ∂φ/∂n ds + ½ρg∫η² dx + ½ρg d² (X_p − X_p(0));
* ``piston_work`` [J/m], ∫∫ p Ẋ_p dz dt over the piston face, with p from
  Bernoulli's equation and φ_t from a second Laplace solve with the same
  factorisation (φ_t = −gη − ½|∇φ|² on the surface, ∂φ_t/∂x = Ẍ_p + Ẋ_p φ_zz
  on the piston), integrated with the same Runge–Kutta weights as the state.

In exact inviscid flow energy and piston work are equal; their difference,
``energy_error`` (relative to the work done), is the model's own error.
``volume_error`` is ∫η dx against d (X_p − X_p(0)) relative to the still tank's water
d (L − X_p(0)) (the twin models' common diagnostic, :mod:`labwave.twin.models`).

The face's flux correction keeps the volume to round-off. The collocated Laplace solve keeps
no discrete divergence theorem at the paddle: left alone, the surface's uptake ℓ∫η_t dξ
misses the inflow Ẋ_p ∫(d + η) dξ by a truncation error, which after the seed's stroke
leaves ∫η dx off d S by 6.3e-4 at 2 points per depth, 6.7e-5 at 4 and 7.7e-6 at 8. So
every stage also solves for the potential of a unit face velocity under a still surface
(a second back-substitution with the same LU) and adds it, times the one factor c that
makes the uptake equal the inflow (the leak's q included); the face's velocity is then
Ẋ_p + c, and the piston's work counts it. The surface is stepped as the water column
ℓ (d + η), whose rate is linear in the RK stages, so the volume is kept through whole steps.
c is a truncation error too: its largest value is the dataset's ``face_flux_correction``
[m/s], 0.9 % of the peak paddle speed on the seed's drive at 2 points per depth, 0.07 % at
4 and 0.006 % at 8 (order 3.4–3.8; docs/validation/potential_validation.md).

Over a bed (the profile's ``tank.bed``; ``PotentialFlume(..., bed=)``). The still depth is h(x) = d − b(x),
b the profile's lines with each kink rounded by a Gaussian of half the local depth (SGN's
:class:`~labwave.twin.sgn.SmoothBed`, evaluated in the compiled kernels:
:func:`~labwave.twin._potential_kernels.bed_depth`), and σ = (z + h)/D with D = h + η. The transformed
Laplacian keeps its seven coefficient kinds with

    σ_x = (h_x − σ D_x)/D,    σ_xx = (h_xx − σ D_xx)/D − 2 σ_x D_x/D

(on a flat bed σ_x = −σ η_x/D). The bed's condition φ_z + h_x φ_x = 0 on z = −h, with
φ_x = Φ_ξ/ℓ + σ_x Φ_σ and σ_x = h_x/D there, is

    Φ_σ (1 + h_x²)/D + h_x Φ_ξ/ℓ = 0,   solved as   Φ_σ/D² + h_x Φ_ξ/((1 + h_x²) ℓ D) = 0

(the row scaled as its column's Laplace rows, whose Φ_σσ/D² reach the bed's level: the LU without row
swaps keeps its pivots; scaled by D/(1 + h_x²) instead, a 1:20 slope sent every stage to partial
pivoting, 2.6 times the cost), which couples the bed's level across columns, so over a bed that level
stays in the banded system
(levels 0 … nz − 2: one more unknown per column, the band reaching as many columns: 20 diagonals
on either side at 6 levels against 16). The grid follows the piston over
a fixed bed, so a node's still depth changes as it moves: the stepped water column is ℓ (h + η), whose
rate gains ℓ h_x ẋ, and the face's flux correction makes the surface take up Ẋ_p ∫(h + η) dξ − ℓ ∫h_x ẋ dξ
(the volume through the face, Ẋ_p D at the face, in the moving frame): the water ∫(h + η) dx is kept to
round-off (``volume_error`` is its change, relative to the still tank's water ∫h dx). The energy, the
piston's work and its pressure are as on a flat bed because the bed must be flat (at the paddle's level)
under the piston's travel (:func:`check_bed` refuses it otherwise with the x, the height and slope and
why). A slope may run to the far wall (the wall's φ_x = 0 and the bed's condition meet at the corner,
where the flow stagnates): with 1:40 to the wall the energy meets the work to 1.9e-4, 2.5e-5 and 1.2e-6
at 2, 4 and 8 points per depth, the face's correction falling at order 4 (the slow test). The boundary
layers take the velocity at the bed and the depth-mean over the local depth D; the leak works at the
face, where the bed is flat. Checks (tests/twin/test_potential_bed.py): still water
over a slope stays at rest to round-off; a harmonic field whose bed is a streamline is solved exactly;
a bed given as flat points runs the bed's path to the flat run's answer to round-off; the compiled path is
the reference path's to 1e-13; on the bed_models study's scene (1:20 to a shelf at 0.625 d, ε = 0.1)
the energy meets the piston's work to 9.5e-5 and 3.0e-6 at 4 and 8 points per depth, and the crests
agree with SGN's (``python -m benchmarks.studies.bed_models``, docs/validation/bed_models.md). The sizing
laws are measured on a flat bed; the bed's effect on the error is measured by that study only.

Losses (optional, :mod:`labwave.twin.losses`; :meth:`PotentialFlume.set_losses`): the bed's
and side walls' laminar boundary layers as a depth-uniform body force −∂ₓΨ in the surface
condition (φ̃_t gains −Ψ), booked as ``dissipated``, and a leak q through the piston face
(φ_x = Ẋ_p + q/h there). Without them the inviscid path runs unchanged.

Where it fails, it says so: in the open tank (farther than
:data:`WALL_RUNUP_DEPTHS` from a wall, where run-up is no breaking) a crest
steepening towards overturning (surface slope past :data:`MAX_SLOPE`) or a crest
past the highest solitary wave (η/d past :data:`labwave.constants.HIGHEST_WAVE_EPSILON`; over a bed η/h, h the
still depth under the crest); anywhere, a trough touching the bed or a state
that is no longer finite raise
:class:`~labwave.errors.SimulationError` with the step, time and cause, and
the gauges recorded until then (``.partial``).
"""

from __future__ import annotations

import math
import time as _time
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy.linalg import lapack

from labwave.constants import GRAVITY, HIGHEST_WAVE_EPSILON, WATER_DENSITY
from labwave.errors import ConfigError, SimulationError
from labwave.twin.fd import derivative_matrix, lagrange_sample
from labwave.twin.losses import attach_losses
from labwave.twin.sizing import potential_settings, size_for_tolerance

DEFAULT_LEVELS = 8
"""Chebyshev levels over the depth of the verification cases and the refinement studies (a scene's run
takes the levels sized with its grid and time step, :func:`labwave.twin.sizing.potential_settings`)."""

DEFAULT_CFL = 0.5
"""Courant number of the time step against the long-wave speed √(g(d + A)) [-] of the verification cases
and the refinement studies: the grid law was measured at it (a scene's run takes the CFL sized with its
grid, :func:`labwave.twin.sizing.potential_settings`)."""

MAX_SLOPE = 1.0
"""Largest surface slope |η_x| [-] (45°) before the run is stopped as overturning: the
highest solitary wave's steepest slope is 30° (tan 30° = 0.58)."""

WALL_RUNUP_DEPTHS = 3.0
"""Distance from either wall, in depths, inside which a high crest is taken for run-up on the wall [-]."""

RATES_SLOT = 4
"""The compiled record's slot that :meth:`PotentialFlume.rates` writes (0–3 are a step's stages)."""

MIN_DEPTH_FRACTION = 0.05
"""Smallest local water depth (d + η)/d [-] before the run is stopped (the surface touches the bed)."""

WALL_RUNUP_EPSILON = 0.5
"""Highest ε = A/d whose run-up on a vertical wall the σ-grid carries [-]. Measured: the exact solitary
wave's run-up (``python -m benchmarks.studies.potential_wall_runup``, d = 0.3 m, 8 levels) is Su & Mirie's
third-order R/d within 0.9 % at ε ≤ 0.45 (4 and 8 points per depth), +2.5 / +1.1 % at ε = 0.5, +10 /
+3.5 % at 0.55 (not converged) and diverges at 0.6 (2.06 / 1.88 d at the wall a step before); Rayleigh's
wave by GM (a 12 m tank, its wave higher than its target by the wall) runs up 1.52 / 1.44 d at ε = 0.5
at 3 / 6 points per depth and diverges at ε = 0.55 and 0.6 at 3 and 6, with 6, 8 or 10 levels and at
CFL 0.25 as at 0.5 (the crest at the wall, not the step or the grid). Above it the far wall is put
beyond the crest's reach wherever its reflection would reach no gauge during the run
(:func:`wall_beyond_flume`)."""


@lru_cache(maxsize=16)
def chebyshev(levels: int):
    """Chebyshev–Gauss–Lobatto nodes σ on [0, 1] (σ = 0 the bed), d/dσ and Clenshaw–Curtis weights.

    Parameters
    ----------
    levels : int
        Number of nodes (≥ 3).

    Returns
    -------
    (numpy.ndarray, numpy.ndarray, numpy.ndarray)
        σ_k increasing, shape (levels,); the derivative matrix, shape (levels, levels);
        quadrature weights q_k with Σ q_k f(σ_k) ≈ ∫₀¹ f dσ.
    """
    n = levels - 1
    k = np.arange(levels)
    s = np.cos(np.pi * k / n)                        # 1 … −1
    c = np.where((k == 0) | (k == n), 2.0, 1.0) * (-1.0) ** k
    diff = s[:, None] - s[None, :]
    dmat = (c[:, None] / c[None, :]) / (diff + np.eye(levels))
    dmat -= np.diag(dmat.sum(axis=1))
    theta = np.pi * k / n
    w = np.ones(levels)                              # Clenshaw–Curtis on [−1, 1]
    v = np.ones(n - 1)
    inner = slice(1, n)
    if n % 2 == 0:
        w[0] = w[n] = 1.0 / (n * n - 1)
        for j in range(1, n // 2):
            v -= 2.0 * np.cos(2 * j * theta[inner]) / (4 * j * j - 1)
        v -= np.cos(n * theta[inner]) / (n * n - 1)
    else:
        w[0] = w[n] = 1.0 / (n * n)
        for j in range(1, (n - 1) // 2 + 1):
            v -= 2.0 * np.cos(2 * j * theta[inner]) / (4 * j * j - 1)
    w[inner] = 2.0 * v / n
    # σ = (1 − s)/2 increases with k; d/dσ = −2 d/ds; ∫₀¹ dσ = ½ ∫₋₁¹ ds
    return (1.0 - s) / 2.0, -2.0 * dmat, w / 2.0


GREGORY_COEFFICIENTS = (1.0 / 12.0, 1.0 / 24.0, 19.0 / 720.0, 3.0 / 160.0, 863.0 / 60480.0, 275.0 / 24192.0)
"""Gregory's end-correction coefficients γ₁ … γ₆ (of the k-th forward/backward differences at the ends)."""


def gregory_weights(nodes: int, corrections: int = 2) -> np.ndarray:
    """Gregory quadrature weights on ``nodes`` unit-spaced nodes: the trapezoid rule with ``corrections``
    end-difference terms, exact for polynomials of degree ≤ 2⌊``corrections``/2⌋ + 1.

    The default (2) is the 4th-order rule the model uses, weights 3/8, 7/6, 23/24 at each end;
    0 is the trapezoid rule and 6 is exact to degree 7 (the volume diagnosis of
    ``benchmarks/studies/potential_validation.py``, part ``stroke``, compares them).

    Parameters
    ----------
    nodes : int
        Number of nodes (at least 8 and 2 ``corrections`` + 2).
    corrections : int, optional
        End-difference terms, 0 … ``len(GREGORY_COEFFICIENTS)``.

    Returns
    -------
    numpy.ndarray
        Weights for unit spacing [-] (multiply by the spacing for an integral).
    """
    if not 0 <= corrections <= len(GREGORY_COEFFICIENTS):
        raise ConfigError(f"Gregory quadrature: 0 … {len(GREGORY_COEFFICIENTS)} corrections, got {corrections}")
    if nodes < 8 or nodes < 2 * corrections + 2:
        raise ConfigError(f"potential flume: at least {max(8, 2 * corrections + 2)} nodes are needed for "
                          f"{corrections} Gregory corrections, got {nodes}")
    w = np.ones(nodes)
    if corrections == 2:                              # the model's rule, in exact fractions
        ends = np.array([3.0 / 8.0, 7.0 / 6.0, 23.0 / 24.0])
        w[:3] = ends
        w[-3:] = ends[::-1]
        return w
    w[0] = w[-1] = 0.5
    for k, gamma in enumerate(GREGORY_COEFFICIENTS[:corrections], start=1):
        # −γ_k (∇^k f_end + (−1)^k Δ^k f_start): both ends get γ_k C(k, j) (−1)^(j+1) on node j from them
        c = np.array([math.comb(k, j) * (-1.0) ** (j + 1) for j in range(k + 1)]) * gamma
        w[:k + 1] += c
        w[-1:-k - 2:-1] += c
    return w

class PotentialFlume:
    """The FNPF flume between a moving piston and a far wall (see the module docstring).

    Parameters
    ----------
    length : float
        Far wall's distance from mid-stroke L [m].
    depth : float
        Still-water depth d [m].
    nodes : int
        Nodes along the tank (ξ), walls included [-].
    levels : int
        Chebyshev levels over the depth (σ), bed and surface included [-].
    paddle : object
        ``position(t)`` [m], ``velocity(t)`` [m/s] and ``acceleration(t)`` [m/s²] of the piston face.
    g : float
        Gravitational acceleration [m/s²].
    rho : float
        Water density [kg/m³] (energy and work only).
    compiled : bool
        Step and evaluate the rates by the compiled kernels (:func:`labwave.twin._potential_kernels.rk4_step`:
        one call per step, the envelope LU); False runs the Python reference path (:meth:`_rates_reference`,
        LAPACK's dgbtrf/dgbtrs), which the tests compare the compiled path against.
    bed : labwave.twin.sgn.SmoothBed, optional
        A bed b(x) [m above the bed at the paddle] (module docstring, "Over a bed"): the still depth is
        h(x) = d − b(x), and the bed's level joins the banded system. None: the flat bed, whose path is
        the one without a bed (a flat :class:`~labwave.twin.sgn.SmoothBed` runs the bed's path with
        h_x = 0: the tests' check of it). The bed must be flat under the piston's travel: this class
        does not check it (it does not know the run's time); :func:`run_potential` refuses such a bed
        (:func:`scene_bed`, :func:`check_bed`) before it builds the flume.
    """

    def __init__(self, length: float, depth: float, nodes: int, levels: int, paddle, *,
                 g: float = GRAVITY, rho: float = WATER_DENSITY, compiled: bool = True, bed=None):
        if levels < 4:
            raise ConfigError(f"potential flume: at least 4 levels over the depth, got {levels}")
        x0 = float(paddle.position(0.0))
        if not length > x0:
            raise ConfigError(f"potential flume: far wall L = {length} m must lie beyond the paddle at {x0} m")
        self.length, self.depth, self.g, self.rho = float(length), float(depth), float(g), float(rho)
        self.nodes, self.levels = int(nodes), int(levels)
        self.paddle = paddle
        self.x_paddle0 = x0
        self.xi = np.linspace(0.0, 1.0, self.nodes)
        self.dxi = 1.0 / (self.nodes - 1)
        self.d1 = derivative_matrix(self.nodes, 1) / self.dxi
        self.d2 = derivative_matrix(self.nodes, 2) / self.dxi ** 2
        self.quad_x = gregory_weights(self.nodes) * self.dxi
        self.sigma, self.dsig, self.quad_z = chebyshev(self.levels)
        self.dsig2 = self.dsig @ self.dsig
        self.bed = bed
        self.first_level = 1 if bed is None else 0                     # the lowest level of the banded system
        if bed is None:
            self._bed_arrays = (np.zeros(0), np.zeros(0), np.zeros(0))
        else:
            self._bed_arrays = tuple(np.ascontiguousarray(v, dtype=float) for v in (bed.x_kink, bed.jump, bed.sigma))
        from labwave.twin import _potential_kernels   # numba, loaded when a flume is built

        self._kernels = _potential_kernels
        self.compiled = bool(compiled)
        self.pivot_threshold = _potential_kernels.PIVOT_THRESHOLD     # a pivot below it: LU with row swaps (read at the first compiled step)
        self._check_out = np.empty(7)
        self._step_start_eta = None                                    # η at the start of the step being checked
        self._compiled = None                                          # _compiled_setup
        self._pattern()
        self._paddle_cache = {}
        self._paddle_known = {}                                        # preload_paddle
        self.t = 0.0
        self.steps = 0
        self.eta = np.zeros(self.nodes)
        self.phis = np.zeros(self.nodes)
        self.work = 0.0
        self._rates = None
        self.boundary_layer = None
        self.leak = None
        self.aux = None
        self.dissipated = 0.0
        self.leaked = 0.0

    def set_losses(self, boundary_layer=None, leak=None) -> None:
        """Add the walls' boundary layers and/or a leak past the paddle (:mod:`labwave.twin.losses`).

        The layers' stress acts on the depth-integrated momentum as a depth-uniform body force
        F = (τ[u_bed] + (2h/B) τ[ū]) / (ρ h) (bed layer from the velocity at the bed, side walls' from
        the depth-mean velocity), which is irrotational in 2-D: F = −∂ₓΨ, and the surface condition
        gains −Ψ (Ψ = 0 at the piston's face). The leak q sets the face's condition
        φ_x = Ẋ_p + q/h. Memory fields and the back reservoir's level start at 0 (water at rest);
        their state is :attr:`aux` = (z_bed, z_mean, η_back), advanced in the same RK4 steps.
        """
        self.boundary_layer = boundary_layer
        self.leak = leak
        self._rates = None
        self._compiled = None                                          # the compiled step reads them anew
        if boundary_layer is None and leak is None:
            self.aux = None
            return
        k = boundary_layer.modes if boundary_layer is not None else 0
        self.aux = (np.zeros((self.nodes, k)), np.zeros((self.nodes, k)), 0.0)

    def set_memory(self, z_bed, z_mean) -> None:
        """Set the boundary layers' memory fields, after :meth:`set_losses` (e.g. a placed wave's
        steady past, :func:`labwave.twin.losses.steady_history`, instead of water at rest).

        Parameters
        ----------
        z_bed, z_mean : numpy.ndarray
            Memory z_k [m] of the bed's layer (from the velocity at the bed) and of the side walls'
            (from the depth-mean velocity), shape (nodes, modes); the back reservoir's level is kept.

        Raises
        ------
        ConfigError
            No boundary layer was set, or a field's shape is not (nodes, modes).
        """
        if self.boundary_layer is None:
            raise ConfigError("potential flume: set_memory needs the boundary layers of set_losses first")
        shape = (self.nodes, self.boundary_layer.modes)
        z_bed, z_mean = np.array(z_bed, dtype=float), np.array(z_mean, dtype=float)
        for name, z in (("z_bed", z_bed), ("z_mean", z_mean)):
            if z.shape != shape:
                raise ConfigError(f"potential flume: set_memory's {name} has shape {z.shape}, expected {shape} "
                                  f"(nodes, modes)")
        self.aux = (z_bed, z_mean, self.aux[2])
        self._rates = None

    # ---- the Laplace problem ------------------------------------------------------
    def _pattern(self) -> None:
        """Sparsity of the Laplace matrix and, per entry, its weight and which coefficient scales it; then
        the inner levels' banded system and the surface coupling that the entries are summed into.

        Coefficient kinds: 0 one, 1 1/ℓ, 2 σ_x, 3 1/ℓ², 4 2σ_x/ℓ, 5 σ_x² + 1/D², 6 σ_xx; over a bed also
        7 h_x / ((1 + h_x²) ℓ D) and 8 1/D², the bed row's Φ_ξ and Φ_σ coefficients (module docstring,
        "Over a bed").
        """
        nx, nz = self.nodes, self.levels
        levels = np.arange(nz)
        d1, d2 = self.d1.tocsr(), self.d2.tocsr()                    # d/dξ, d²/dξ²
        rows, cols, weights, kinds, counts = [], [], [], [], []
        one = np.ones(1)

        def add(row, col, weight, kind):                              # entries in this order, joined below
            rows.append(row)
            cols.append(col)
            weights.append(weight)
            kinds.append(kind)
            counts.append(col.size)

        for i in range(nx):
            base = i * nz
            j1 = d1.indices[d1.indptr[i]:d1.indptr[i + 1]]
            w1 = d1.data[d1.indptr[i]:d1.indptr[i + 1]]
            if self.bed is None:
                add(base, base + levels, self.dsig[0], 0)             # bed: Φ_σ = 0
            else:                                                     # Φ_σ/D² + h_x Φ_ξ/((1 + h_x²) ℓ D) = 0
                add(base, base + levels, self.dsig[0], 8)
                add(base, j1 * nz, w1, 7)
            add(base + nz - 1, np.array([base + nz - 1]), one, 0)     # surface: Φ = φ̃
            for k in range(1, nz - 1):
                row = base + k
                if i in (0, nx - 1):                                  # walls: φ_x = Φ_ξ/ℓ + σ_x Φ_σ
                    add(row, j1 * nz + k, w1, 1)
                    add(row, base + levels, self.dsig[k], 2)
                    continue
                j2 = d2.indices[d2.indptr[i]:d2.indptr[i + 1]]
                w2 = d2.data[d2.indptr[i]:d2.indptr[i + 1]]
                add(row, j2 * nz + k, w2, 3)                          # Φ_ξξ / ℓ²
                add(row, (j1[:, None] * nz + levels[None, :]).ravel(),
                    (w1[:, None] * self.dsig[k][None, :]).ravel(), 4)  # 2 σ_x Φ_ξσ / ℓ
                add(row, base + levels, self.dsig2[k], 5)             # (σ_x² + 1/D²) Φ_σσ
                add(row, base + levels, self.dsig[k], 6)              # σ_xx Φ_σ
        rows, kinds = np.repeat(rows, counts), np.repeat(kinds, counts)
        cols, weights = np.concatenate(cols), np.concatenate(weights).astype(float)
        self.unknowns = nx * nz
        self._entries = (rows, cols, weights, kinds)                   # the whole system (tests)
        # The surface's Φ is given and on a flat bed the bed's follows from the levels above it (the bed
        # row, Σ_k D_0k Φ_k = 0, with the same D in every column), so both are taken out: the system
        # solved holds the inner levels 1 … nz − 2 only. An entry on a bed unknown goes, times
        # bed[k], to the inner levels of its column and to the surface; entries on the surface go
        # to the coupling S, with the right-hand side b − S φ̃ (same sparsity, fewer unknowns).
        # Over a bed the bed row couples the columns (Φ_ξ), so the bed's level stays: levels 0 … nz − 2.
        first = self.first_level
        inner = nz - 1 - first
        self._bed = -self.dsig[0, 1:] / self.dsig[0, 0]               # Φ_0 = Σ bed[k−1] Φ_k, k ≥ 1 (flat bed)
        level, col_level, col_node = rows % nz, cols % nz, cols // nz
        kept = (level >= first) & (level < nz - 1)
        reduced_row = (rows // nz) * inner + level - first
        parts = [(kept & (col_level >= first) & (col_level < nz - 1), col_node * inner + col_level - first, 1.0,
                  "band"),
                 (kept & (col_level == nz - 1), col_node, 1.0, "coupling")]
        if first == 1:
            bed = kept & (col_level == 0)
            parts += [(bed, col_node, self._bed[nz - 2], "coupling")]
            parts += [(bed, col_node * inner + k - 1, self._bed[k - 1], "band") for k in range(1, nz - 1)]
        lists = {"band": ([], [], [], []), "coupling": ([], [], [], [])}   # entry, row, column, weight
        for mask, col, factor, destination in parts:
            e = np.flatnonzero(mask)
            for store, values in zip(lists[destination], (e, reduced_row[e], col[e], weights[e] * factor)):
                store.append(values)
        band_e, band_r, band_c, band_w = (np.concatenate(x) for x in lists["band"])
        cup_e, cup_r, cup_c, cup_w = (np.concatenate(x) for x in lists["coupling"])
        self.reduced = nx * inner
        self.kl = int(np.max(band_r - band_c))                        # 4 columns' inner levels
        self.ku = int(np.max(band_c - band_r))
        band_rows = 2 * self.kl + self.ku + 1                         # LAPACK's LU storage
        self._band_size = band_rows * self.reduced
        self._band_shape = (band_rows, self.reduced)
        # the coupling S (reduced equations × nodes) as CSR, its values after the band's
        keys, slot = np.unique(cup_r * nx + cup_c, return_inverse=True)
        self._coupling_indices = (keys % nx).astype(np.int64)
        self._coupling_indptr = np.searchsorted(keys // nx, np.arange(self.reduced + 1)).astype(np.int64)
        self._buffer_size = self._band_size + keys.size
        # per entry: flat position in the buffer (band Fortran-ordered, as dgbtrf reads it), weight
        # and index kind · unknowns + row into the (7, unknowns) coefficient table
        flat = np.concatenate((band_c * band_rows + (self.kl + self.ku + band_r - band_c),
                               self._band_size + slot.ravel()))
        entry = np.concatenate((band_e, cup_e))
        coefficient = kinds[entry] * self.unknowns + rows[entry]
        # entries on the same position with the same coefficient are one (their weights summed):
        # half as many to fill, in the buffer's order
        kinds_total = (7 if self.bed is None else self._kernels.BED_KINDS) * self.unknowns
        merged, which = np.unique(flat.astype(np.int64) * kinds_total + coefficient, return_inverse=True)
        self._flat = merged // kinds_total
        self._coefficient = merged % kinds_total
        self._weights = np.bincount(which.ravel(), weights=np.concatenate((band_w, cup_w)), minlength=merged.size)
        self._table = np.empty(kinds_total)
        # the envelope that an LU without row swaps keeps (_potential_kernels.envelope_factor): per row its
        # first column, per column its first row (the diagonal included); L's column j reaches the last row
        # starting at or before j, U's row j the last column starting at or before j
        n = self.reduced
        first_column = np.arange(n)
        first_row = np.arange(n)
        np.minimum.at(first_column, band_r, band_c)
        np.minimum.at(first_row, band_c, band_r)
        reach = np.full(n, -1)
        np.maximum.at(reach, first_column, np.arange(n))
        self._last_row = np.maximum.accumulate(reach).astype(np.int64)
        reach = np.full(n, -1)
        np.maximum.at(reach, first_row, np.arange(n))
        self._last_column = np.maximum.accumulate(reach).astype(np.int64)
        self._first_row = first_row.astype(np.int64)
        # the same entries in the band without LAPACK's kl rows for row swaps (envelope_factor's storage),
        # in the same order: flat positions of the compact band, then the coupling's
        compact_rows = self.kl + self.ku + 1
        self._compact_size = compact_rows * self.reduced
        in_band = self._flat < self._band_size
        self._flat_compact = np.where(in_band, (self._flat // band_rows) * compact_rows + self._flat % band_rows - self.kl,
                                      self._flat - self._band_size + self._compact_size).astype(np.int64)

    def _factorise(self, eta, ell):
        """LU of the Laplace matrix for surface ``eta`` [m] and tank length ℓ [m]; (factors, geometry).

        The surface's geometry, the band and the surface coupling are filled by one compiled kernel
        (:func:`labwave.twin._potential_kernels.fill`) and the band factorised by LAPACK's
        dgbtrf; the factors are (lu, pivots, the coupling's values), the geometry D = d + η [m],
        η_x [-] and η_x / D [1/m] on every node.
        """
        depth, eta_x, a, b = (np.empty(self.nodes) for _ in range(4))
        buffer = np.empty(self._buffer_size)
        d1, d2 = self.d1, self.d2
        if self.bed is None:
            self._kernels.fill(buffer, self._flat, self._coefficient, self._weights, self._table, self.sigma,
                               np.asarray(eta, dtype=float), self.depth, float(ell), d1.data, d1.indices,
                               d1.indptr, d2.data, d2.indices, d2.indptr, depth, eta_x, a, b)
        else:
            h, h_x, h_xx = self.still_depth(self.length - float(ell))
            self._kernels.fill_bed(buffer, self._flat, self._coefficient, self._weights, self._table, self.sigma,
                                   np.asarray(eta, dtype=float), h, h_x, h_xx, float(ell), d1.data, d1.indices,
                                   d1.indptr, d2.data, d2.indices, d2.indptr, depth, eta_x, a, b)
        lu, piv, info = lapack.dgbtrf(buffer[:self._band_size].reshape(self._band_shape, order="F"),
                                      self.kl, self.ku, overwrite_ab=True)
        if info != 0:
            raise np.linalg.LinAlgError(f"singular Laplace matrix (dgbtrf info {info})")
        return (lu, piv, buffer[self._band_size:]), (depth, eta_x, a)

    def _derivative(self, matrix, values) -> np.ndarray:
        """``matrix @ values`` for the CSR ξ-derivatives (:attr:`d1`, :attr:`d2`) by a compiled product
        (:func:`labwave.twin._potential_kernels.csr_product`), without scipy's dispatch per call."""
        values = np.asarray(values, dtype=float)
        columns = values.reshape(values.shape[0], -1)
        out = np.empty((matrix.shape[0], columns.shape[1]))
        self._kernels.csr_product(matrix.data, matrix.indices, matrix.indptr, columns, out)
        return out.reshape((matrix.shape[0],) + values.shape[1:])

    def _rhs_into(self, rhs, column, factors, surface, wall_paddle, wall_far=0.0) -> None:
        """Column ``column`` of the right-hand side ``rhs`` (reduced, columns) of the inner levels'
        system for the surface's Φ [m²/s] and the x-derivatives at the walls (on the inner levels) [m/s]
        (:func:`labwave.twin._potential_kernels.surface_rhs`; over a bed the bed's rows at the walls are 0)."""
        inner = self.levels - 1 - self.first_level
        wall = np.array(np.broadcast_to(np.asarray(wall_paddle, dtype=float), (self.levels - 2,)))
        if self.first_level == 0:
            wall = np.concatenate(([0.0], wall))
        self._kernels.surface_rhs(rhs, column, factors[2], self._coupling_indices, self._coupling_indptr,
                                  np.broadcast_to(np.asarray(surface, dtype=float), (self.nodes,)), wall,
                                  float(wall_far), inner)
        if self.first_level == 0:                                     # the far wall's bed row is the bed's
            rhs[self.reduced - inner, column] -= float(wall_far)

    def _rhs(self, factors, surface, wall_paddle, wall_far=0.0) -> np.ndarray:
        """Right-hand side of the inner levels' system for the surface's Φ [m²/s] and the
        x-derivatives at the walls (on the inner levels) [m/s], shape (reduced,)."""
        rhs = np.empty((self.reduced, 1), order="F")
        self._rhs_into(rhs, 0, factors, surface, wall_paddle, wall_far)
        return rhs[:, 0]

    def _solve(self, factors, rhs, surfaces) -> np.ndarray:
        """Φ on the grid, shape (columns, nodes, levels), for right-hand sides ``rhs`` (reduced, columns)
        (:meth:`_rhs`) and the surface values of each column."""
        x, info = lapack.dgbtrs(factors[0], self.kl, self.ku, rhs, factors[1])
        first = self.first_level
        phi = np.empty((rhs.shape[1], self.nodes, self.levels))
        phi[:, :, first:-1] = x.T.reshape(rhs.shape[1], self.nodes, self.levels - 1 - first)
        phi[:, :, -1] = surfaces
        if first == 1:
            phi[:, :, 0] = phi[:, :, 1:] @ self._bed
        return phi

    def still_depth(self, xp: float):
        """The still depth h = d − b [m], its slope h_x [-] and curvature h_xx [1/m] on the nodes with the
        piston's face at ``xp`` [m] (d, 0, 0 on a flat bed)."""
        h, h_x, h_xx = np.full(self.nodes, self.depth), np.zeros(self.nodes), np.zeros(self.nodes)
        if self.bed is not None:
            self._kernels.bed_depth(*self._bed_arrays, self.depth, float(xp), self.length - float(xp), self.xi,
                                    h, h_x, h_xx)
        return h, h_x, h_xx

    def water(self) -> float:
        """The water between the piston and the far wall, ∫(h + η) dx [m²] (the still depth h = d on a flat
        bed), by the model's quadrature."""
        xp = self._paddle_at(self.t)[0]
        h = self.still_depth(xp)[0]
        return (self.length - xp) * float(self.quad_x @ (h + self.eta))

    # ---- the evolution ------------------------------------------------------------
    def _uptake(self, phi, phis_x, face_u, eta_x, depth) -> np.ndarray:
        """η_t at fixed x [m/s] from the potential ``phi`` (nodes, levels), the surface's φ̃_x
        [m/s] and the face's velocity φ_x [m/s]: −η_x φ̃_x + w (1 + η_x²), with the walls'
        conditions at the contact points (φ_x = face_u on the face, 0 on the far wall)."""
        w = (phi @ self.dsig[-1]) / depth
        phis_x = phis_x.copy()
        phis_x[0] = face_u + w[0] * eta_x[0]
        phis_x[-1] = w[-1] * eta_x[-1]
        return -eta_x * phis_x + w * (1.0 + eta_x ** 2)

    def rates(self, t: float, eta: np.ndarray, phis: np.ndarray, aux=None):
        """Time derivatives at fixed ξ of η and φ̃, the piston's power [W/m], and the surface fields.

        ``aux`` is the losses' state (:meth:`set_losses`), None without losses. Computed by the
        compiled stage (:func:`labwave.twin._potential_kernels.stage`), or by :meth:`_rates_reference`
        where the flume was built with ``compiled=False``; both return the same things:

        Returns
        -------
        (numpy.ndarray, numpy.ndarray, float, dict)
            dη/dt, dφ̃/dt [m/s, m²/s²], power [W/m], and ``w``, ``eta_x``, ``phis_x``,
            ``eta_t_x`` (η_t at fixed x), ``phi_paddle`` (Φ on the piston face), ``u_face`` (φ_x on
            the face: Ẋ_p, the flux correction and the leak's q/h) and ``face_correction`` (the
            flux correction [m/s]) for the diagnostics;
            with losses also ``aux_rates`` (d/dt of ``aux``), ``dissipation`` [W/m] and ``leak`` q [m²/s].
        """
        if not self.compiled:
            return self._rates_reference(t, eta, phis, aux)
        xp, u_p, a_p = self._paddle_at(t)
        self._stage(RATES_SLOT, xp, u_p, a_p, eta, phis, aux)
        return self._record(RATES_SLOT, u_p, aux)

    def _rates_reference(self, t: float, eta: np.ndarray, phis: np.ndarray, aux=None):
        """:meth:`rates` by the Python path: the same equations step by step, the band factorised and
        solved by LAPACK (dgbtrf, dgbtrs); the reference the compiled stage is tested against."""
        xp, u_p, a_p = self._paddle_at(t)
        ell = self.length - xp
        factors, (depth, eta_x, a) = self._factorise(eta, ell)
        face_u, q = u_p, 0.0
        if self.leak is not None:
            q = self.leak.discharge(float(eta[0]), aux[2])
            face_u = u_p + q / depth[0]
        grid_speed = (1.0 - self.xi) * u_p
        phis = np.asarray(phis, dtype=float)
        phis_x = np.empty(self.nodes)
        self._kernels.csr_vector(self.d1.data, self.d1.indices, self.d1.indptr, phis, ell, phis_x)
        # the potential, and the response to a unit face velocity for the face's flux correction
        first = self.first_level
        inner = self.levels - 1 - first
        face_rows = np.full(inner, 1.0)
        face_rows[:1 - first] = 0.0                                   # over a bed the face's bed row is no face row
        rhs = np.zeros((self.reduced, 2), order="F")                  # LAPACK's layout: no copy
        rhs[:inner, 1] = face_rows
        self._kernels.surface_rhs(rhs, 0, factors[2], self._coupling_indices, self._coupling_indptr, phis,
                                  face_rows * face_u, 0.0, inner)
        x, info = lapack.dgbtrs(factors[0], self.kl, self.ku, rhs, factors[1], overwrite_b=True)
        # the face's flux correction (module docstring): the unit response scaled so that the
        # surface takes up exactly what enters, Ẋ_p ∫(d + η) dξ + q = ℓ ∫η_t|ξ dξ; then φ̃_t and,
        # for the piston's power, φ_t on the surface (Bernoulli), in one compiled pass
        phi, phi_s = np.empty((self.nodes, self.levels)), np.empty((self.nodes, self.levels))
        w, eta_t, phis_t, phi_t_surface = (np.empty(self.nodes) for _ in range(4))
        inflow = u_p * float(self.quad_x @ depth) + q
        if self.bed is not None:                                      # the moving grid carries the still depth
            inflow -= ell * float(self.quad_x @ (self.still_depth(xp)[1] * grid_speed))
        correction = self._kernels.surface_rates(x, phis, phis_x, np.asarray(eta, dtype=float), eta_x, depth,
                                                 grid_speed, self.quad_x, self.dsig, self._bed, face_u, inflow,
                                                 ell, self.g, phi, phi_s, w, eta_t, phis_t, phi_t_surface)
        face_u = face_u + correction
        extra = {}
        if aux is not None:
            bl = self.boundary_layer
            dz = dzm = aux[0]
            dissipation = 0.0
            if bl is not None:
                if self.bed is None:
                    s_x = -self.sigma[None, :] * a[:, None]             # σ_x [1/m]
                else:                                                 # assemble_bed's table: kind 2
                    s_x = self._table[2 * self.unknowns:3 * self.unknowns].reshape(self.nodes, self.levels)
                u_field = self._derivative(self.d1, phi) / ell + s_x * phi_s  # φ_x on every node and level
                u_bed, u_mean = u_field[:, 0], u_field @ self.quad_z
                force = (bl.stress(u_bed, aux[0]) + 2.0 * depth / bl.width * bl.stress(u_mean, aux[1])) / depth
                psi = np.concatenate(([0.0], np.cumsum(0.5 * (force[1:] + force[:-1])))) * (ell * self.dxi)
                phis_t = phis_t - psi
                phi_t_surface = phi_t_surface - psi
                dz = bl.memory_rate(u_bed, aux[0])
                dzm = bl.memory_rate(u_mean, aux[1])
                if u_p != 0.0:
                    dz += grid_speed[:, None] * self._derivative(self.d1, aux[0]) / ell
                    dzm += grid_speed[:, None] * self._derivative(self.d1, aux[1]) / ell
                dissipation = self.rho * ell * float(self.quad_x @ (force * depth * u_mean))
            deb = self.leak.back_rate(q, aux[2], xp, u_p) if self.leak is not None else 0.0
            extra = dict(aux_rates=(dz, dzm, deb), dissipation=dissipation, leak=q)
            if bl is not None:
                extra.update(u_bed=u_bed, u_mean=u_mean)
        w_p = phi_s[0] / depth[0]                                     # φ_z on the face
        phi_zz_p = (phi[0] @ self.dsig2.T) / depth[0] ** 2
        rhs_t = np.empty((self.reduced, 1), order="F")
        self._kernels.surface_rhs(rhs_t, 0, factors[2], self._coupling_indices, self._coupling_indptr,
                                  phi_t_surface, face_rows * (a_p + u_p * phi_zz_p[first:-1]), 0.0, inner)
        x_t, info = lapack.dgbtrs(factors[0], self.kl, self.ku, rhs_t, factors[1], overwrite_b=True)
        phi_t = np.empty(self.levels)                                  # φ_t on the face's column
        phi_t[first:-1] = x_t[:inner, 0]
        phi_t[-1] = phi_t_surface[0]
        if first == 1:
            phi_t[0] = phi_t[1:] @ self._bed
        z = -self.depth + self.sigma * depth[0]
        pressure = -self.rho * (phi_t + 0.5 * (u_p ** 2 + w_p ** 2) + self.g * z)
        power = (u_p + correction) * depth[0] * float(self.quad_z @ pressure)
        fields = dict(w=w, eta_x=eta_x, eta_t_x=eta_t, phi_paddle=phi[0], depth=depth,
                      u_p=u_p, u_face=face_u, face_correction=correction, ell=ell, **extra)
        return eta_t + grid_speed * eta_x, phis_t + grid_speed * phis_x, power, fields

    def _check(self, fields, eta) -> None:
        """Raise SimulationError where the flow leaves what the model holds (the values by
        :func:`labwave.twin._potential_kernels.check_values`)."""
        values = self._check_out
        local = self.still_depth(self._paddle_at(self.t)[0])[0]     # h on the nodes (d on a flat bed)
        self._kernels.check_values(np.asarray(eta, dtype=float), fields["w"], fields["depth"], fields["eta_x"],
                                   float(fields["ell"]), self.xi, self.depth, WALL_RUNUP_DEPTHS, local,
                                   self.bed is not None, values)
        finite, lowest, i_low, slope, i_slope, highest, i_high = values
        if not finite:
            self._fail("the state is no longer finite (diverged)" + self._diverged_where())
        if lowest < MIN_DEPTH_FRACTION:
            i = int(i_low)
            self._fail(f"the surface came within {lowest:.3f} d of the bed at x = {self.x_of(i):.3f} m"
                       if lowest > 0 else "the surface went below the bed (diverged)" + self._diverged_where())
        # a wave running up a wall rises far above the highest solitary wave, and steeply, without
        # breaking: slopes and crests count in the open tank only (a run-up the grid cannot hold
        # shows as a state that is no longer finite)
        if slope > MAX_SLOPE:
            i = int(i_slope)
            self._fail(f"the surface slope reached {slope:.2f} > {MAX_SLOPE:g} at x = {self.x_of(i):.3f} m: "
                       f"a crest steepening towards overturning, which potential flow on a σ-grid cannot hold")
        if highest > HIGHEST_WAVE_EPSILON and self.bed is not None:
            i = int(i_high)
            self._fail(f"the crest reached η/h = {highest:.3f} at x = {self.x_of(i):.3f} m over a still depth "
                       f"h = {local[i]:.4f} m, past the highest solitary wave on that depth "
                       f"(ε = {HIGHEST_WAVE_EPSILON}): the wave must break")
        if highest > HIGHEST_WAVE_EPSILON:
            self._fail(f"the crest reached η/d = {highest:.3f} at x = {self.x_of(int(i_high)):.3f} m, past the "
                       f"highest solitary wave "
                       f"(ε = {HIGHEST_WAVE_EPSILON}): the wave must break")

    def _diverged_where(self) -> str:
        """Where a state that diverged within one step was going wrong: its highest surface at the step's
        start, and the far wall's run-up where that is at the wall (a diverged state's own extremes lie
        anywhere)."""
        eta = self._step_start_eta
        if eta is None or not np.all(np.isfinite(eta)):
            return ""
        i = int(np.argmax(eta))
        x = float(self.x_of(i))
        where = f": a step before, the surface stood highest at x = {x:.3f} m, η = {eta[i] / self.depth:.2f} d"
        if self.length - x <= WALL_RUNUP_DEPTHS * self.depth:
            where += (f", on the far wall: the crest's run-up there, more than the "
                      f"σ-grid holds above ε = {WALL_RUNUP_EPSILON:g}")
        return where

    def _fail(self, cause: str):
        raise SimulationError(f"potential model: {cause}", step=self.steps, time=self.t)

    def x_of(self, i):
        """Physical position [m] of node(s) ``i`` now."""
        xp = float(self.paddle.position(self.t))
        return xp + self.xi[i] * (self.length - xp)

    def _paddle_at(self, t: float):
        """The piston's position [m], velocity [m/s] and acceleration [m/s²] at ``t`` [s], kept for the
        few times a step asks for again."""
        known = self._paddle_known.get(t) or self._paddle_cache.get(t)
        if known is None:
            if len(self._paddle_cache) > 8:
                self._paddle_cache.clear()
            known = self._paddle_cache[t] = (float(self.paddle.position(t)), float(self.paddle.velocity(t)),
                                             float(self.paddle.acceleration(t)))
        return known

    def preload_paddle(self, dt: float, steps: int) -> None:
        """Evaluate the piston's motion at once at every time that ``steps`` steps of ``dt`` [s] from
        the present time will ask for (the stage times of :meth:`step`, with the same arithmetic), and
        keep it for :meth:`_paddle_at`; a time outside them is evaluated when asked, as before."""
        t, wanted = self.t, [self.t]
        for _ in range(int(steps)):
            wanted += [t + 0.5 * dt, t + dt]
            t = t + dt
        times = np.array(wanted)
        motion = (np.asarray(self.paddle.position(times), dtype=float),
                  np.asarray(self.paddle.velocity(times), dtype=float),
                  np.asarray(self.paddle.acceleration(times), dtype=float))
        self._paddle_known = {float(tt): (float(x), float(u), float(a))
                              for tt, x, u, a in zip(times, *motion)}

    def current_rates(self):
        """The rates of the present state (cached between a step's end and the next step's start)."""
        if self._rates is None:
            if self.compiled:
                xp, u_p, a_p = self._paddle_at(self.t)
                self._stage(0, xp, u_p, a_p, self.eta, self.phis, self.aux)
                self._rates = self._record(0, u_p, self.aux)
            else:
                self._rates = self._rates_reference(self.t, self.eta, self.phis, self.aux)
            self._check(self._rates[3], self.eta)
        return self._rates

    # ---- the compiled path (labwave.twin._potential_kernels.stage, rk4_step) --------------------
    def _compiled_setup(self):
        """The compiled kernels' argument tuples (grid, sizes, constants, layer, leak, scratch, record,
        step scratch), built once per flume and losses."""
        if self._compiled is not None:
            return self._compiled
        nx, nz, n = self.nodes, self.levels, self.reduced
        bl, leak = self.boundary_layer, self.leak
        modes = bl.modes if bl is not None else 0
        d1, d2 = self.d1, self.d2
        grid = (self._flat, self._flat_compact, self._coefficient, self._weights, self._table, self.sigma, d1.data, d1.indices,
                d1.indptr, d2.data, d2.indices, d2.indptr, self._coupling_indices, self._coupling_indptr,
                self.quad_x, self.quad_z, np.ascontiguousarray(self.dsig), np.ascontiguousarray(self.dsig2),
                np.ascontiguousarray(self._bed), self.xi, self._last_row, self._last_column, self._first_row,
                *self._bed_arrays)
        sizes = np.array([self.kl, self.ku, self._band_size, n, self._compact_size, self.first_level],
                         dtype=np.int64)
        consts = np.array([self.depth, self.g, self.rho, self.dxi, self.length, self.pivot_threshold])
        if bl is not None:
            layer = (1.0, bl.stress_factor * math.sqrt(bl.nu), float(bl.weight_sum), float(bl.width),
                     np.ascontiguousarray(bl.rate_weights, dtype=float), np.ascontiguousarray(bl.rates, dtype=float))
        else:
            layer = (0.0, 0.0, 0.0, 1.0, np.zeros(0), np.zeros(0))
        if leak is not None:
            leak_values = np.array([1.0, leak.gap, leak.side_gap, leak.width, leak.depth, leak.back_length,
                                    leak.x_start, leak.discharge_coefficient, leak.g])
        else:
            leak_values = np.zeros(9)
        work = (np.empty(self._compact_size + self._buffer_size - self._band_size), np.empty(self._buffer_size),
                np.empty(n, dtype=np.int64), np.empty(max(self.kl, 1)), np.empty((2, n)), np.empty((1, n)),
                *(np.empty(nx) for _ in range(6)), np.empty((nx, nz)), np.empty((nx, nz)),
                *(np.empty(nx) for _ in range(4)), np.empty((nx, nz)), np.empty(nx), np.empty(nz),
                *(np.empty(nx) for _ in range(3)))
        slots = RATES_SLOT + 1
        record = (np.zeros((slots, nx)), np.zeros((slots, nx)), np.zeros((slots, nx, modes)),
                  np.zeros((slots, nx, modes)), np.zeros((slots, self._kernels.SCALARS)),
                  *(np.zeros((slots, nx)) for _ in range(4)), np.zeros((slots, nz)),
                  np.zeros((slots, nx)), np.zeros((slots, nx)))
        stages = (np.empty(nx), np.empty(nx), np.empty((nx, modes)), np.empty((nx, modes)), np.empty(nx),
                  np.empty((4, nx)), np.empty(nx), *(np.empty(nx) for _ in range(3)))
        self._compiled = (grid, sizes, consts, layer, leak_values, work, record, stages)
        return self._compiled

    def _aux_arrays(self, aux):
        """The losses' state as the compiled kernels take it: z_bed, z_mean (nodes, modes) and η_back."""
        if aux is None:
            empty = np.zeros((self.nodes, 0))
            return empty, empty, 0.0
        return (np.ascontiguousarray(aux[0], dtype=float), np.ascontiguousarray(aux[1], dtype=float),
                float(aux[2]))

    def _stage(self, slot, xp, u_p, a_p, eta, phis, aux) -> None:
        """The compiled rates of one state into the record's ``slot``."""
        grid, sizes, consts, layer, leak, work, record, _ = self._compiled_setup()
        z_bed, z_mean, eta_back = self._aux_arrays(aux)
        self._kernels.stage(slot, float(xp), float(u_p), float(a_p), np.ascontiguousarray(eta, dtype=float),
                            np.ascontiguousarray(phis, dtype=float), z_bed, z_mean, eta_back, grid, sizes, consts,
                            layer, leak, work, record)
        if record[4][slot, 7] > 0.0:
            raise np.linalg.LinAlgError(f"singular Laplace matrix (factorisation info {int(record[4][slot, 7])})")

    def _record(self, slot, u_p, aux):
        """:meth:`rates`'s tuple from the compiled record's ``slot`` (copies: the record is reused)."""
        record = self._compiled_setup()[6]
        rate_eta, rate_phis, rate_z_bed, rate_z_mean, scalars = record[:5]
        f_w, f_eta_x, f_eta_t, f_depth, f_phi_paddle, f_u_bed, f_u_mean = record[5:]
        power, dissipation, q, deb, correction, face_u, ell = (float(v) for v in scalars[slot, :7])
        fields = dict(w=f_w[slot].copy(), eta_x=f_eta_x[slot].copy(), eta_t_x=f_eta_t[slot].copy(),
                      phi_paddle=f_phi_paddle[slot].copy(), depth=f_depth[slot].copy(), u_p=u_p, u_face=face_u,
                      face_correction=correction, ell=ell)
        if aux is not None:
            fields.update(aux_rates=(rate_z_bed[slot].copy(), rate_z_mean[slot].copy(), deb),
                          dissipation=dissipation if self.boundary_layer is not None else 0.0, leak=q)
            if self.boundary_layer is not None:
                fields.update(u_bed=f_u_bed[slot].copy(), u_mean=f_u_mean[slot].copy())
        return rate_eta[slot].copy(), rate_phis[slot].copy(), power, fields

    def _step_compiled(self, dt: float) -> None:
        """:meth:`step` by one call of the compiled RK4 step."""
        t = self.t
        self.current_rates()                                           # the record's slot 0 holds them
        grid, sizes, consts, layer, leak, work, record, stages = self._compiled_setup()
        motion = np.array([self._paddle_at(t), self._paddle_at(t + 0.5 * dt), self._paddle_at(t + dt)])
        eta, phis = self.eta.copy(), self.phis.copy()
        self._step_start_eta = self.eta
        z_bed, z_mean, eta_back = self._aux_arrays(self.aux)
        z_bed, z_mean = z_bed.copy(), z_mean.copy()
        totals = np.array([eta_back, self.work, self.dissipated, self.leaked])
        info = self._kernels.rk4_step(float(dt), motion, eta, phis, z_bed, z_mean, totals, grid, sizes, consts,
                                      layer, leak, work, record, stages)
        if info or record[4][0, 7] > 0.0:
            raise np.linalg.LinAlgError(f"singular Laplace matrix (factorisation info {info})")
        self.eta, self.phis, self.work = eta, phis, float(totals[1])
        if self.aux is not None:
            self.aux = (z_bed, z_mean, float(totals[0]))
            self.dissipated, self.leaked = float(totals[2]), float(totals[3])
        self.t = t + dt
        self.steps += 1
        self._rates = self._record(0, self._paddle_at(self.t)[1], self.aux)
        self._check(self._rates[3], self.eta)

    def step(self, dt: float) -> None:
        """Advance by ``dt`` [s] with classical RK4: the state, the piston's work and, with losses,
        their state (:meth:`set_losses`), the dissipated energy and the leaked volume.

        The surface is stepped as the water column ℓ (d + η) at fixed ξ, whose rate
        ℓ η_t|ξ − Ẋ_p (d + η) is linear in the stages, so the face's flux correction keeps
        ∫(d + η) dx − (leaked volume) to round-off through every step, not only within one
        stage.
        """
        if self.compiled:
            try:
                self._step_compiled(dt)
            except np.linalg.LinAlgError:
                self._fail("the Laplace matrix became singular (diverged)")
            return
        t, eta, phis, aux = self.t, self.eta, self.phis, self.aux
        self._step_start_eta = eta
        d = self.depth

        def ell(tt):
            return self.length - self._paddle_at(tt)[0]

        def still(tt):                                                # h [m] and h_x ẋ [m/s] on the nodes
            if self.bed is None:
                return d, 0.0
            xp, u_p, _ = self._paddle_at(tt)
            h, h_x, _ = self.still_depth(xp)
            return h, h_x * (1.0 - self.xi) * u_p

        column = ell(t) * (still(t)[0] + eta)
        times = (t, t + 0.5 * dt, t + 0.5 * dt, t + dt)
        fractions = (0.5 * dt, 0.5 * dt, dt)

        def rk(values):
            return dt / 6.0 * (values[0] + 2.0 * values[1] + 2.0 * values[2] + values[3])

        try:
            k, e = self.current_rates(), eta
            ks, column_rates = [], []
            for s in range(4):
                if s:
                    f, prev = fractions[s - 1], ks[-1]
                    e = (column + f * column_rates[-1]) / ell(times[s]) - still(times[s])[0]
                    a = None if aux is None else tuple(aux[j] + f * prev[3]["aux_rates"][j] for j in range(3))
                    k = self._rates_reference(times[s], e, phis + f * prev[1], a)
                ks.append(k)
                h, carried = still(times[s])
                column_rates.append(ell(times[s]) * (k[0] + carried) - self._paddle_at(times[s])[1] * (h + e))
            self.eta = (column + rk(column_rates)) / ell(t + dt) - still(t + dt)[0]
            self.phis = phis + rk([k[1] for k in ks])
            self.work += rk([k[2] for k in ks])
            if aux is not None:
                self.aux = tuple(aux[j] + rk([k[3]["aux_rates"][j] for k in ks]) for j in range(3))
                self.dissipated += rk([k[3]["dissipation"] for k in ks])
                self.leaked += rk([k[3]["leak"] for k in ks])
            self.t = t + dt
            self.steps += 1
            self._rates = None
            self.current_rates()
        except np.linalg.LinAlgError:
            self._fail("the Laplace matrix became singular (diverged)")

    def advance(self, steps: int, dt: float, times, positions, eta_rec, history, sample, done, bar=None) -> None:
        """``steps`` RK4 steps of ``dt`` [s] recording the gauges and the diagnostics (:func:`run_potential`'s
        loop, compiled: :func:`labwave.twin._potential_kernels.advance`, in chunks where a progress bar
        is shown).

        Parameters
        ----------
        times : numpy.ndarray
            DAQ sample times [s].
        positions : numpy.ndarray
            Fractional node index of each gauge at each sample, shape (samples, gauges).
        eta_rec : numpy.ndarray
            The gauges' record [m], shape (gauges, samples); filled from sample ``sample[0]``.
        history : numpy.ndarray
            Shape (steps + 1, 5), rows from ``done[0]``: t [s], ∫η dx [m²], energy and work [J/m],
            |face flux correction| [m/s] after each step.
        sample, done : list of int
            The next sample and the rows of ``history`` filled, updated.
        bar : optional
            A progress bar (``update(n)``).

        Raises
        ------
        SimulationError
            As :meth:`step` (the gauges and history until the step before are kept).
        """
        if not self.compiled:
            self._advance_reference(steps, dt, times, positions, eta_rec, history, sample, done, bar)
            return
        self.current_rates()
        grid, sizes, consts, layer, leak, work, record, stages = self._compiled_setup()
        limits = np.array([MIN_DEPTH_FRACTION, MAX_SLOPE, HIGHEST_WAVE_EPSILON, WALL_RUNUP_DEPTHS])
        motion = np.empty((int(steps), 3, 3))
        t = self.t
        for s in range(int(steps)):
            motion[s] = (self._paddle_at(t), self._paddle_at(t + 0.5 * dt), self._paddle_at(t + dt))
            t = t + dt
        eta, phis = self.eta.copy(), self.phis.copy()
        z_bed, z_mean, eta_back = self._aux_arrays(self.aux)
        z_bed, z_mean = z_bed.copy(), z_mean.copy()
        totals = np.array([eta_back, self.work, self.dissipated, self.leaked])
        previous = np.empty((2, self.nodes))
        chunk = int(steps) if bar is None else max(1, int(steps) // 50)
        taken = 0
        while taken < steps:
            progress = np.array([done[0] - 1, sample[0], 0, 0], dtype=np.int64)
            n = min(chunk, int(steps) - taken)
            self._kernels.advance(n, float(dt), self.t, motion[taken:], self.x_paddle0, eta, phis, z_bed, z_mean,
                                  totals, grid, sizes, consts, layer, leak, work, record, stages, limits, times,
                                  positions, progress, eta_rec, history, self._check_out, previous)
            moved = int(progress[0]) - (done[0] - 1)                  # steps taken, a failed one included
            recorded = moved - (1 if progress[2] or progress[3] else 0)
            advanced = moved - (1 if progress[2] > 0 else 0)           # a singular stage leaves t as it was
            for _ in range(advanced):                                   # t as step() accumulates it
                self.t = self.t + dt
            self.steps += advanced
            taken += moved
            self.eta, self.phis, self.work = eta.copy(), phis.copy(), float(totals[1])
            if self.aux is not None:
                self.aux = (z_bed.copy(), z_mean.copy(), float(totals[0]))
                self.dissipated, self.leaked = float(totals[2]), float(totals[3])
            done[0] += recorded
            sample[0] = int(progress[1])
            self._rates = None
            if progress[2]:
                self._fail("the Laplace matrix became singular (diverged)")
            self._rates = self._record(0, self._paddle_at(self.t)[1], self.aux)
            if progress[3]:
                self._step_start_eta = previous[0].copy()               # η at the flagged step's start
                self._check(self._rates[3], self.eta)                   # raises, with the cause
            if bar is not None:
                bar.update(moved)

    def _advance_reference(self, steps, dt, times, positions, eta_rec, history, sample, done, bar) -> None:
        """:meth:`advance` by the Python reference path: :meth:`step`, :func:`hermite` and
        :meth:`surfaces_at` step by step."""
        for _ in range(int(steps)):
            t0, eta0, rate0 = self.t, self.eta, self.current_rates()[0]
            self.step(dt)
            t1, eta1, rate1 = self.t, self.eta, self.current_rates()[0]
            k_next = k_stop = sample[0]
            while k_stop < times.size and times[k_stop] <= t1 + 1e-9 * dt:
                k_stop += 1
            if k_stop > k_next:
                theta = np.minimum(1.0, (times[k_next:k_stop] - t0) / (t1 - t0))[:, None]
                etas = hermite(eta0[None, :], eta1[None, :], rate0[None, :], rate1[None, :], t1 - t0, theta)
                out = np.empty((k_stop - k_next, positions.shape[1]))
                self._kernels.sample(np.ascontiguousarray(etas), positions[k_next:k_stop], 6, out)
                eta_rec[:, k_next:k_stop] = out.T
                sample[0] = k_stop
            history[done[0]] = (self.t, self.volume(), self.energy(), self.work,
                                abs(float(self.current_rates()[3]["face_correction"])))
            done[0] += 1
            if bar is not None:
                bar.update(1)

    def set_state(self, eta, phis) -> None:
        """Set η [m] and φ̃ [m²/s] on the nodes (e.g. a wave placed in a still tank)."""
        self.eta = np.array(eta, dtype=float)
        self.phis = np.array(phis, dtype=float)
        self._rates = None

    def place_wave(self, wave, x_crest: float) -> None:
        """Place the exact solitary wave ``wave`` with its crest at ``x_crest`` [m], travelling towards +x.

        Parameters
        ----------
        wave : labwave.theory.exact.Exact
            Needs ``eta(θ)`` and ``surface_potential(θ)`` (θ = c t − x [m]).
        x_crest : float
            Crest position [m].
        """
        theta = x_crest - self.x_of(np.arange(self.nodes))
        self.set_state(wave.eta(theta), wave.surface_potential(theta))

    # ---- diagnostics ----------------------------------------------------------------
    def volume(self) -> float:
        """∫η dx over the tank [m²]."""
        ell = self.length - self._paddle_at(self.t)[0]
        return ell * float(self.quad_x @ self.eta)

    def energy(self) -> float:
        """Kinetic + potential energy relative to the still tank before the stroke [J/m]."""
        fields = self.current_rates()[3]
        ell = fields["ell"]
        surface = ell * float(self.quad_x @ (self.phis * fields["eta_t_x"]))
        face = fields["u_face"] * fields["depth"][0] * float(self.quad_z @ fields["phi_paddle"])
        kinetic = 0.5 * self.rho * (surface - face)
        moved = self._paddle_at(self.t)[0] - self.x_paddle0
        potential = 0.5 * self.rho * self.g * (ell * float(self.quad_x @ self.eta ** 2) + self.depth ** 2 * moved)
        return kinetic + potential

    def surface_at(self, x, t: float | None = None, eta=None) -> np.ndarray:
        """η [m] at physical positions ``x`` [m] (6-point Lagrange interpolation on the nodes).

        ``t`` [s] and ``eta`` (node values at that time) default to the present state.
        """
        t = self.t if t is None else t
        eta = self.eta if eta is None else eta
        xp = float(self.paddle.position(t))
        pos = (np.asarray(x, dtype=float) - xp) / (self.length - xp) / self.dxi
        return lagrange_sample(eta, pos)

    def node_positions(self, x, times) -> np.ndarray:
        """Fractional node index [-] of physical positions ``x`` [m] at each of ``times`` [s] on the
        paddle-following grid; shape (times, positions)."""
        xp = np.asarray(self.paddle.position(np.asarray(times, dtype=float)), dtype=float)[:, None]
        return (np.asarray(x, dtype=float)[None, :] - xp) / (self.length - xp) / self.dxi

    def surfaces_at(self, x, times, etas) -> np.ndarray:
        """η [m] at physical positions ``x`` [m] at each of ``times`` [s], from the node values ``etas``
        at those times (shape (times, nodes)); shape (times, positions)."""
        pos = self.node_positions(x, times)
        out = np.empty(pos.shape)
        self._kernels.sample(np.ascontiguousarray(etas, dtype=float), pos, 6, out)   # as lagrange_sample
        return out


FLAT_UNDER_PISTON = 1e-6
"""Largest bed height [d] and slope [-] under the piston's travel that :func:`check_bed` takes as flat:
the piston's condition, its pressure and the volume's bookkeeping take the still depth d over the face, so
a bed there moves them by this fraction at most."""


def check_bed(bed, depth: float, x_min: float, x_max: float) -> None:
    """Refuse a bed that is not flat, at the paddle's level, under the piston's travel ``x_min`` …
    ``x_max`` [m]: the piston's condition and its pressure take the still depth d over the face.

    Parameters
    ----------
    bed : labwave.twin.sgn.SmoothBed
    depth : float
        Still-water depth at the paddle d [m].

    Raises
    ------
    ConfigError
        Naming the x [m], the bed's height [m] or slope [-] there and why.
    """
    x = np.linspace(float(x_min), float(x_max), 64)
    b, b_x, _ = bed(x)
    for k in np.flatnonzero((np.abs(b) > FLAT_UNDER_PISTON * depth) | (np.abs(b_x) > FLAT_UNDER_PISTON)):
        raise ConfigError(f"potential model over a bed: the bed at x = {x[k]:.4g} m, under the piston's "
                          f"travel ({x_min:.4g} … {x_max:.4g} m), is {b[k]:.3g} m high with slope {b_x[k]:.3g} "
                          f"(limits {FLAT_UNDER_PISTON:g} d and {FLAT_UNDER_PISTON:g}); the model needs it at the "
                          f"paddle's level and flat there (the piston's condition takes the depth d over its "
                          f"face): start the bed's rise further from the paddle")


def scene_bed(scene, length: float, run_time: float):
    """The scene's bed as the potential model runs it (a :class:`labwave.twin.sgn.SmoothBed` over a far
    wall at ``length`` [m]), None on a flat bed; refused (:func:`check_bed`) with the profile's name where
    the model cannot hold it over the piston's travel in ``run_time`` [s]."""
    if scene.flume.flat_bed:
        return None
    from labwave.twin.sgn import SmoothBed

    bed = SmoothBed(scene.flume.bed, scene.depth, length)
    travel = np.asarray(scene.trajectory.position(np.linspace(0.0, run_time, 2001)), dtype=float)
    try:
        check_bed(bed, scene.depth, float(np.min(travel)), float(np.max(travel)))
    except ConfigError as exc:
        raise ConfigError(f"{scene.flume.source}: key 'tank.bed': {exc}") from None
    return bed


def bed_refusal(scene) -> str | None:
    """Why the potential model cannot hold ``scene``'s bed (:func:`scene_bed`), or None where it can
    (the registry's ``refuses``)."""
    if scene.flume.flat_bed:
        return None
    try:
        scene_bed(scene, max(scene.far_wall, float(scene.flume.length)), scene.run_time)
    except ConfigError as exc:
        return str(exc)
    return None


@dataclass(frozen=True)
class PotentialSize:
    """The size of a potential-flow run.

    Attributes
    ----------
    points_per_depth : float
        Grid intervals per depth along the tank [-].
    levels : int
        Chebyshev levels over the depth [-].
    nodes : int
        Nodes along the tank [-].
    length : float
        Far wall's distance from mid-stroke [m].
    dt : float
        Time step [s].
    cfl : float
        Courant number of the longest step allowed, against √(g(d + A)) [-].
    steps : int
    run_time : float
        Simulated time [s].
    """

    points_per_depth: float
    levels: int
    nodes: int
    length: float
    dt: float
    cfl: float
    steps: int
    run_time: float


def wall_beyond_flume(scene, length: float) -> bool:
    """Whether the potential model's far wall goes past the flume's own, to the crest's reach.

    True where all hold: a flat bed; ε above :data:`WALL_RUNUP_EPSILON` (a run-up on the wall the
    σ-grid cannot carry); the flume's real wall farther than the scene needs it
    (:attr:`~labwave.twin.scene.Scene.far_wall` short of ``flume.length``: its reflection would reach no
    gauge before the run ends, so the gauges are those of a tank with the wall anywhere beyond); and the
    crest, at the scene's celerity from mid-stroke at the paddle's crest time, within a half-length of
    the wall at ``length`` [m] when the run ends. A run with the real wall would stop there (a lab
    record of ε = 0.6 on the bundled 50 m flume that lasts until the crest reaches its wall).
    """
    flume, wave = scene.flume, scene.wave
    if not flume.flat_bed or wave.epsilon <= WALL_RUNUP_EPSILON or not scene.far_wall < float(flume.length):
        return False
    crest = wave.celerity * (scene.run_time - float(scene.trajectory.crest_time))
    return crest + wave.half_length > length


def size_potential(scene, points_per_depth: float, *, levels: int | None = None,
                   cfl: float | None = None) -> PotentialSize:
    """Grid, time step and run length of the potential model for ``scene``.

    ``levels`` (Chebyshev levels over the depth) and ``cfl`` (the Courant number against
    √(g(d + A))), where not given, are those of least cost whose predicted error, with this grid's,
    fits the scene's tolerance (:func:`labwave.twin.sizing.potential_settings`).

    The far wall is at least the scene's :attr:`~labwave.twin.scene.Scene.far_wall`
    (its reflection reaches no gauge before the run ends) and, within the flume's
    real length, far enough that the crest does not reach it before the run ends:
    a steep wave's run-up on a vertical wall is more than the σ-grid holds. Beyond the
    flume's length where :func:`wall_beyond_flume` says so (ε above :data:`WALL_RUNUP_EPSILON`,
    whose run-up diverges, and a real wall whose reflection would reach no gauge during the run).
    """
    if not points_per_depth > 0:
        raise ConfigError(f"potential resolution: points per depth must be positive, got {points_per_depth}")
    if levels is None or cfl is None:
        chosen = potential_settings(scene.tolerance, scene, resolution=points_per_depth, levels=levels, cfl=cfl)
        levels, cfl = chosen.levels, chosen.cfl
    d, wave = scene.depth, scene.wave
    x_start = float(scene.trajectory.position(0.0))
    reach = x_start + 1.05 * wave.celerity * scene.run_time + wave.half_length
    length = max(scene.far_wall, min(reach, float(scene.flume.length)))
    if wall_beyond_flume(scene, length):
        length = reach
    scene_bed(scene, length, scene.run_time)                  # a bed it cannot hold is refused here
    nodes = max(12, int(math.ceil((length - x_start) / d * points_per_depth))) + 1
    dx = (length - float(scene.trajectory.x_end)) / (nodes - 1)
    speed = math.sqrt(wave.g * (d + wave.amplitude))
    steps = max(1, int(math.ceil(scene.run_time / (cfl * dx / speed))))
    return PotentialSize(points_per_depth=float(points_per_depth), levels=int(levels), nodes=nodes,
                         length=length, dt=scene.run_time / steps, cfl=float(cfl), steps=steps,
                         run_time=float(scene.run_time))


def hermite(y0, y1, f0, f1, dt, theta):
    """Cubic Hermite interpolation at θ ∈ [0, 1] between values y0, y1 with rates f0, f1 over ``dt``."""
    h00 = (1.0 + 2.0 * theta) * (1.0 - theta) ** 2
    h10 = theta * (1.0 - theta) ** 2
    h01 = theta ** 2 * (3.0 - 2.0 * theta)
    h11 = theta ** 2 * (theta - 1.0)
    return h00 * y0 + h10 * dt * f0 + h01 * y1 + h11 * dt * f1


def _interpolate(t_known, values, t):
    """Values at the step ends carried to times ``t`` [s]: a cubic spline (linear through < 4 points)."""
    if len(t_known) < 4:
        return np.interp(t, t_known, values)
    from scipy.interpolate import CubicSpline

    return CubicSpline(t_known, values)(np.clip(t, t_known[0], t_known[-1]))


def run_potential(scene, resolution: float | None = None, *, levels: int | None = None,
                  cfl: float | None = None, progress: bool = True, checkpoint_path=None,
                  resume: bool = False, losses: str = "none", leak: bool = False,
                  discharge_coefficient: float | None = None, wall_width: float | None = None):
    """Run the potential-flow twin on ``scene``; gauges at the flume's DAQ rate.

    Called as every twin model is (:mod:`labwave.twin.models`).

    Parameters
    ----------
    scene : labwave.twin.scene.Scene
    resolution : float, optional
        Points per depth: grid intervals per still-water depth along the tank [-]; default
        ``scene.resolution``, else sized from ``scene.tolerance`` by
        :func:`labwave.twin.sizing.size_for_tolerance`.
    levels : int, optional
        Chebyshev levels over the depth [-]; default sized with the grid and the time step for
        ``scene.tolerance`` (:func:`size_potential`).
    cfl : float, optional
        Courant number against √(g(d + A)) [-]; default sized so (:func:`size_potential`).
    progress : bool or None
        Show a tqdm bar; None: only when stderr is a terminal.
    checkpoint_path, resume : optional
        Accepted as by every twin model and ignored: a potential-flow run takes well under a
        minute and keeps no checkpoint, so a run asked to resume runs from the start (the result
        a resumed run gives).
    losses, leak, discharge_coefficient, wall_width
        The boundary layers and the leak model, as in :func:`labwave.twin.sgn.run_sgn`.

    Returns
    -------
    xarray.Dataset
        A GaugeDataset with ``source = "potential"``, ``paddle_x``, the diagnostics
        ``volume`` [m²], ``energy`` and ``piston_work`` [J/m] over time, and attributes
        ``nodes``, ``levels``, ``points_per_depth``, ``steps``, ``dt``, ``wall_s``,
        ``domain_length``, ``volume_error`` (the twin models' common diagnostic,
        :mod:`labwave.twin.models`: here ∫η dx against d ΔX_p plus the leaked volume at the end,
        relative to the still tank's d (L − X_p(0))), ``face_flux_correction`` (the largest flux correction of the
        face's velocity at a step end [m/s], module docstring), ``energy_error`` (energy plus the boundary layers' dissipation
        against work, relative to the work; with a leak the energy carried to the back water is
        not counted), and the losses' attributes as :func:`labwave.twin.sgn.run_sgn` has them
        (``losses``, ``kinematic_viscosity``, ``wall_width``; ``gap``, ``discharge_coefficient``,
        ``back_length``, ``leaked_volume``; ``dissipated`` [J/m]).

    Raises
    ------
    SimulationError
        The flow left what the model holds (see the module docstring); ``.partial``
        holds the gauges recorded until then.
    """
    from labwave.gauges.schema import make_gauge_dataset

    if resolution is None:
        resolution = scene.resolution
    if resolution is None:
        resolution = size_for_tolerance("potential", scene.tolerance, scene)
    size = size_potential(scene, resolution, levels=levels, cfl=cfl)
    bed = scene_bed(scene, size.length, size.run_time)
    bed_attrs = {} if bed is None else {"bed_smoothing": bed.smoothing,
                                        "equations": "FNPF over a variable bed: σ = (z + h(x))/(h(x) + η)"}
    flume = PotentialFlume(size.length, scene.depth, size.nodes, size.levels, scene.trajectory,
                           g=scene.wave.g, bed=bed)
    loss_attrs = attach_losses(flume, scene, losses, size.dt, discharge_coefficient, wall_width, leak=leak,
                               model="potential")
    gx = np.asarray(scene.gauge_x, dtype=float)
    fs = float(scene.sample_rate)
    n_samples = int(math.floor(size.run_time * fs + 1e-9)) + 1
    times = np.arange(n_samples) / fs
    eta_rec = np.full((gx.size, n_samples), np.nan)
    history = np.full((size.steps + 1, 5), np.nan)  # (t, volume, energy, work, |face correction|) at step ends
    done = [0]                                      # rows of history filled
    start = _time.perf_counter()

    def dataset(k_done, **extra):
        sel = slice(0, k_done + 1)
        steps = history[:done[0]].T
        paddle = np.asarray(scene.trajectory.position(times[sel]), dtype=float)
        diag = [_interpolate(steps[0], steps[j], times[sel]) for j in (1, 2, 3)]
        # the volume as the displaced d ΔX_p, exact at the samples, plus its interpolated remainder
        # (a spline through d X_p(t) itself would add its own error, 5e-7 of d S after the stroke)
        displaced = scene.depth * (np.asarray(scene.trajectory.position(steps[0]), dtype=float) - flume.x_paddle0)
        diag[0] = _interpolate(steps[0], steps[1] - displaced, times[sel]) + scene.depth * (paddle - flume.x_paddle0)
        ds = make_gauge_dataset(
            eta_rec[:, sel], times[sel], scene.gauge_names, gx, depth=scene.depth, sample_rate_hz=fs,
            source="potential", theory=scene.wave.name, method=scene.method, epsilon=scene.wave.epsilon,
            flume=scene.flume.name, paddle_x=paddle, model="potential",
            scheme="FNPF: σ-transform, 4th-order finite differences along the tank, Chebyshev over the "
                   "depth, banded LU, RK4",
            nodes=size.nodes, levels=size.levels, points_per_depth=float(size.points_per_depth),
            steps=flume.steps, dt=size.dt, cfl=size.cfl, wall_s=float(_time.perf_counter() - start),
            domain_length=size.length,
            face_flux_correction=float(np.max(steps[4])), **loss_attrs, **bed_attrs, **extra)
        for j, (name, units, long_name) in enumerate((
                ("volume", "m2", "water volume above still water per unit width, ∫η dx"),
                ("energy", "J m-1", "kinetic + potential energy relative to the still tank"),
                ("piston_work", "J m-1", "work done by the piston, ∫∫ p u dz dt"))):
            ds[name] = ("time", diag[j], {"units": units, "long_name": long_name})
        return ds

    from labwave._progress import progress_bar
    bar = progress_bar(size.steps, enabled=progress, desc=f"potential {size.nodes}×{size.levels}", unit="step",
                       leave=False)
    sample = [1]                                    # the next DAQ sample to record
    flume.preload_paddle(size.dt, size.steps)
    water_start = flume.water()
    try:
        flume.current_rates()
        eta_rec[:, 0] = flume.surface_at(gx, times[0], flume.eta)
        history[0] = (flume.t, flume.volume(), flume.energy(), flume.work,
                      abs(float(flume.current_rates()[3]["face_correction"])))
        done[0] = 1
        positions = flume.node_positions(gx, times)
        flume.advance(size.steps, size.dt, times, positions, eta_rec, history, sample, done, bar)
    except SimulationError as exc:
        exc.partial = dataset(max(sample[0] - 1, 0), complete=0, failure=str(exc))
        raise
    finally:
        if bar is not None:
            bar.close()
    t_end, volume, energy, work = history[done[0] - 1, :4]
    moved = float(scene.trajectory.position(t_end)) - float(scene.trajectory.position(0.0))
    still = scene.depth * (size.length - flume.x_paddle0)      # the still tank's water [m²]
    if bed is not None:                                          # the water itself: ∫(h + η) dx, its quadrature's
        leaked = flume.leaked if flume.aux is not None else 0.0
        volume_error = (flume.water() - water_start - leaked) / water_start
        energy_error = (energy + flume.dissipated - work) / work if work else 0.0
        extra = dict(dissipated=float(flume.dissipated), leaked_volume=float(flume.leaked)) if flume.aux is not None \
            else {}
        return dataset(n_samples - 1, volume_error=float(volume_error), energy_error=float(energy_error), **extra)
    if flume.aux is not None:
        volume_error = (volume - scene.depth * moved - flume.leaked) / still
        energy_error = (energy + flume.dissipated - work) / work if work else 0.0
        return dataset(n_samples - 1, volume_error=float(volume_error), energy_error=float(energy_error),
                       dissipated=float(flume.dissipated), leaked_volume=float(flume.leaked))
    volume_error = (volume - scene.depth * moved) / still
    energy_error = (energy - work) / work if work else 0.0
    return dataset(n_samples - 1, volume_error=float(volume_error), energy_error=float(energy_error))
