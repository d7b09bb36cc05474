"""The exact solitary wave of the Euler equations (irrotational, inviscid, constant depth).

Method (after Clamond & Dutykh 2013, *Physica D* 262; Dutykh & Clamond 2014, *Wave
Motion* 51): in the frame of the wave the fluid domain −d ≤ y ≤ η(x) is the conformal
image of the strip −d ≤ σ ≤ 0 of the complex plane ζ = α + iσ, chosen so that the
complex potential is −cζ (the strip has exactly the still-water depth, because the
flow is uniform far away). On the surface σ = 0 write Y(α) = η(X(α)). With d = g = 1,
and the Fourier multiplier 𝒞 of symbol k coth k (𝒞 of a constant is the constant),

    X(α) = α + 𝒯{Y},   𝒯 of symbol −i coth k   (so X_α = 1 + 𝒞Y),

and Bernoulli's condition on the surface becomes Babenko's equation

    F² 𝒞Y − Y − Y 𝒞Y − ½ 𝒞{Y²} = 0,        F = c/√(gd).

labwave solves it for a given crest height Y(0) = ε (not for a given F: F(ε) has a
maximum near ε ≈ 0.796, ε is a good parameter up to the highest wave):

* Y is even, sampled on α_j = j L/M, j = 0…M, of a period 2L long enough that the
  tail is below rounding (L = 42/κ_R, κ_R = √(3ε/(1+ε)) Rayleigh's decay), and 𝒞 is
  applied by a type-1 cosine transform (the FFT of the even extension):
  pseudo-spectral, exponentially accurate. :func:`default_modes` picks M.
* The unknowns (Y_0…Y_M, F²) solve the M + 1 collocation equations and Y_0 = ε by
  Newton's method; each Newton step is solved by GMRES (matrix-free Jacobian,
  right-preconditioned by the approximate inverse (𝒞 − 1/F²)⁻¹ (F² − 2Y)⁻¹ of its
  leading part, so GMRES needs a few tens of iterations even near the highest wave,
  where the coefficient F² − 2Y of the leading term almost vanishes at the crest).
* Start: a sech² wave mapped to the conformal variable (:func:`_guess`), solved at an
  eighth of the modes; then a coarse-to-fine ladder (M/8 → M/4 → M/2 → M, each level
  starting from the previous one interpolated spectrally), so that only two or three
  Newton steps run at full resolution. Should Newton fail from the guess (not seen
  for ε ≤ 0.825 at the default resolutions), it restarts from the secant through the
  waves at ε − 0.02 and ε − 0.01.
* Clamond & Dutykh iterate Petviashvili's scheme at fixed F; it converges but slows
  down badly towards the fastest wave. :func:`petviashvili` is kept as an independent
  check; Newton–GMRES converges quadratically at any ε.

**Convergence criterion.** Newton stops when its last correction is at most
``TOLERANCE`` = 1e-12 in both ‖δY‖∞/ε and |δF²|/F². Newton converges quadratically
and the GMRES tolerance is chosen so that the linear-solve error is below 1e-4 × a
correction that small (:func:`_linear_tolerance`), so the error left after that
correction is at rounding level. The result is then checked: the collocation residual
relative to the largest term, ‖R‖∞/(F²‖𝒞Y‖∞), must be below 1e-9 and the crest must
be at ε to 1e-12. If any of this fails within 30 Newton steps (or an iterate is not
finite, or F² − 2Y turns negative: stagnation at the crest, no wave),
:class:`~labwave.errors.ConvergenceError` is raised: an unconverged wave is never
returned. Resolution is a separate question: the size of the last 10 % of the cosine
coefficients (``spectral_tail``, relative to ε) says how well M modes resolve the
wave; a :class:`~labwave.errors.LabwaveWarning` is issued above 1e-9.

Derived quantities (ρ = g = d = 1, exactly as in ``tests/data/reference/exact_solitary_wave.csv``):

* mass M = ∫η dx = ∫ Y X_α dα,
* potential energy PE = ½ ∫η² dx = ½ ∫ Y² X_α dα,
* kinetic energy KE = ½ ∫∫ |∇φ|² = ½ F² ∫ Y 𝒞Y dα (the lab-frame potential is
  c (X − α) on the surface, its stream function c Y),
* decay κ: far from the crest η ∝ exp(−κ|x|) with F² = tan κ / κ,

all integrals spectrally exact (trapezoidal rule on the periodic grid). They satisfy
F² = 1 + 3 PE/M, which the tests use as a check. η(x) between the nodes is a piecewise
quintic Hermite interpolant in x built on the nodes X(α_j) (upsampled spectrally to
twice the modes, up to 32768, and a spacing of at most 0.01/κ_R) with their exact first and second derivatives, so that
it agrees with the spectral solution to ~1e-12 ε and its integral is the volume to
~1e-12; beyond the computed domain η continues as the exponential tail.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from functools import cached_property, lru_cache

import numpy as np
from scipy import optimize
from scipy.fft import dct, idct, irfft, rfft
from scipy.interpolate import BPoly

from labwave.constants import HIGHEST_WAVE_EPSILON, WATER_DENSITY
from labwave.errors import ConfigError, ConvergenceError, LabwaveWarning
from labwave.theory.base import SolitaryWave, Validity

#: Newton tolerance on the last correction, relative (see the module docstring).
TOLERANCE = 1e-12
#: Largest accepted relative collocation residual of a converged wave.
RESIDUAL_LIMIT = 1e-9
#: Smallest and largest ε the solver is asked for [-]. Above MAX_EPSILON the crest is
#: so close to Stokes's 120° corner that no affordable number of modes resolves it.
MIN_EPSILON = 1e-4
MAX_EPSILON = 0.825
#: spectral tail (relative to ε) above which the wave is flagged as under-resolved.
TAIL_WARNING = 1e-9

_MAX_ITERATIONS = 30
_MIN_MODES = 256


# ---- the discrete operators ---------------------------------------------------------
def _rayleigh_decay(eps: float) -> float:
    return math.sqrt(3.0 * eps / (1.0 + eps))


def half_length(epsilon: float) -> float:
    """Half-period L of the computational domain in the conformal variable [d].

    L = 42/κ_R with Rayleigh's decay κ_R = √(3ε/(1+ε)), which is within 10 % of the
    exact κ: exp(−κL) is below 1e-16, so the periodic images of the wave do not
    touch it to rounding.
    """
    return 42.0 / _rayleigh_decay(float(epsilon))


def default_modes(epsilon: float) -> int:
    """Number of cosine modes M that resolves the wave at ε to rounding (a power of two).

    The Fourier coefficients of Y decay like exp(−kδ), δ the distance of the nearest
    singularity from the real axis; δ ≈ π/κ for small waves and shrinks towards zero
    at the highest wave (Stokes's corner). The table was measured with
    ``python -m benchmarks.exact_speed --modes``: the smallest power of two whose last 10 %
    of coefficients are below 1e-15 ε.
    """
    eps = float(epsilon)
    for top, modes in ((0.12, 256), (0.35, 512), (0.52, 1024), (0.64, 2048), (0.725, 4096),
                       (0.775, 8192), (0.80, 16384), (0.815, 32768)):
        if eps <= top:
            return modes
    return 65536


def _symbols(modes: int, length: float):
    """Wavenumbers k_m = π m/L and the symbol k coth k of 𝒞 (1 at k = 0)."""
    k = np.pi * np.arange(modes + 1) / length
    sym = np.ones(modes + 1)
    sym[1:] = k[1:] / np.tanh(k[1:])
    return k, sym


def _apply(sym: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Apply the even Fourier multiplier ``sym`` to the even samples y_0…y_M."""
    return idct(sym * dct(y, type=1), type=1)


def _even_extension(y: np.ndarray) -> np.ndarray:
    return np.concatenate([y, y[-2:0:-1]])


def _resample(y: np.ndarray, modes: int) -> np.ndarray:
    """Spectral interpolation of even samples y_0…y_M' to M + 1 nodes on the same period."""
    m_old = len(y) - 1
    if m_old == modes:
        return y.copy()
    amp = dct(y, type=1) / m_old          # y(α) = Σ amp_m cos(k_m α), ends halved below
    amp[0] *= 0.5
    amp[-1] *= 0.5
    new = np.zeros(modes + 1)
    n = min(m_old, modes) + 1
    new[:n] = amp[:n]
    new *= modes
    new[0] *= 2.0
    new[-1] *= 2.0
    return idct(new, type=1)


def residual(eta: np.ndarray, froude2: float, sym: np.ndarray) -> np.ndarray:
    """Babenko's equation F²𝒞Y − Y − Y𝒞Y − ½𝒞Y² at the nodes (dimensionless)."""
    c_eta = _apply(sym, eta)
    return froude2 * c_eta - eta - eta * c_eta - 0.5 * _apply(sym, eta * eta)


# ---- Newton–GMRES -----------------------------------------------------------------
def _gmres(matvec, precond, b: np.ndarray, rtol: float, restart: int = 60, cycles: int = 5):
    """Right-preconditioned restarted GMRES for A x = b; returns (x, Jacobian products).

    Stops when ‖b − A x‖₂ ≤ rtol ‖b‖₂ or after ``cycles`` restarts (Newton's own
    criterion then decides). Written out (modified Gram–Schmidt with ``einsum``, Givens
    rotations) rather than taken from SciPy so that no multi-threaded BLAS call sits in
    the inner loop: on a loaded machine those made a solve 10× slower.
    """
    n = len(b)
    x = np.zeros(n)
    beta0 = math.sqrt(float(np.einsum("i,i->", b, b)))
    if beta0 == 0.0:
        return x, 0
    target = rtol * beta0
    products = 0
    r = b
    for _ in range(cycles):
        beta = math.sqrt(float(np.einsum("i,i->", r, r)))
        if beta <= target:
            break
        basis = np.empty((restart + 1, n))
        basis[0] = r / beta
        hess = np.zeros((restart + 1, restart))
        cs, sn = np.zeros(restart), np.zeros(restart)
        g = np.zeros(restart + 1)
        g[0] = beta
        z_store = []
        j_end = 0
        for j in range(restart):
            z = precond(basis[j])
            z_store.append(z)
            w = matvec(z)
            products += 1
            for i in range(j + 1):      # modified Gram-Schmidt
                hij = float(np.einsum("i,i->", w, basis[i]))
                hess[i, j] = hij
                w = w - hij * basis[i]
            hnext = math.sqrt(float(np.einsum("i,i->", w, w)))
            hess[j + 1, j] = hnext
            if hnext > 0.0:
                basis[j + 1] = w / hnext
            for i in range(j):          # apply the previous rotations to the new column
                hi, hk = hess[i, j], hess[i + 1, j]
                hess[i, j] = cs[i] * hi + sn[i] * hk
                hess[i + 1, j] = -sn[i] * hi + cs[i] * hk
            rho = math.hypot(hess[j, j], hess[j + 1, j])
            cs[j], sn[j] = (hess[j, j] / rho, hess[j + 1, j] / rho) if rho > 0 else (1.0, 0.0)
            hess[j, j] = rho
            hess[j + 1, j] = 0.0
            g[j + 1] = -sn[j] * g[j]
            g[j] = cs[j] * g[j]
            j_end = j + 1
            if abs(g[j + 1]) <= target or hnext == 0.0:
                break
        y = np.linalg.solve(np.triu(hess[:j_end, :j_end]), g[:j_end]) if j_end else np.zeros(0)
        for i in range(j_end):
            x = x + y[i] * z_store[i]
        r = b - matvec(x)
        products += 1
    return x, products


def _linear_tolerance(previous: float) -> float:
    """GMRES relative tolerance for a Newton step, from the size of the previous correction.

    Far from the solution (previous > 1e-3) a rough step is enough; close to it
    (previous ≤ 1e-8, so that this correction is predicted below ~1e-14) a 1e-4
    accurate step leaves an error of 1e-4 × the correction, far below rounding; in
    between the step is solved to 1e-10.
    """
    if previous > 1e-3 or previous <= 1e-8:
        return 1e-4
    return 1e-10


def _newton(eps: float, eta: np.ndarray, froude2: float, sym: np.ndarray, guess_error: float = 1.0,
            tol: float = TOLERANCE, max_iterations: int = _MAX_ITERATIONS):
    """Solve Babenko's equation with Y_0 = ε from (eta, froude2).

    Returns (eta, F², Newton iterations, Jacobian products).
    """
    m = len(eta) - 1
    last = (math.inf, math.inf)
    previous = guess_error
    products = 0
    for it in range(1, max_iterations + 1):
        c_eta = _apply(sym, eta)
        res = froude2 * c_eta - eta - eta * c_eta - 0.5 * _apply(sym, eta * eta)
        rhs = -np.concatenate([res, [eta[0] - eps]])
        if not np.all(np.isfinite(rhs)):
            break
        weight = froude2 - 2.0 * eta
        if np.min(weight) <= 0.0:   # past stagnation at the crest: no wave here
            break
        pre_sym = sym - 1.0 / froude2

        def jac(v, eta=eta, c_eta=c_eta, froude2=froude2):
            d, df2 = v[:-1], v[-1]
            c_d = _apply(sym, d)
            jd = froude2 * c_d - d - d * c_eta - eta * c_d - _apply(sym, eta * d) + df2 * c_eta
            return np.concatenate([jd, [d[0]]])

        def pre(v, weight=weight, pre_sym=pre_sym):
            return np.concatenate([idct(dct(v[:-1] / weight, type=1) / pre_sym, type=1), [v[-1]]])

        step, count = _gmres(jac, pre, rhs, rtol=_linear_tolerance(previous))
        products += count
        if not np.all(np.isfinite(step)):
            break
        eta = eta + step[:-1]
        froude2 = froude2 + step[-1]
        last = (float(np.max(np.abs(step[:-1]))) / eps, abs(float(step[-1])) / froude2)
        previous = max(last)
        if last[0] <= tol and last[1] <= tol:
            return eta, froude2, it, products
    raise ConvergenceError(
        f"exact solitary wave: Newton did not converge at ε = {eps:.6g} with M = {m} modes "
        f"after {it} iterations (last correction ‖δY‖/ε = {last[0]:.3g}, |δF²|/F² = {last[1]:.3g}; "
        f"tolerance {tol:g})")


def _guess(eps: float, modes: int, length: float):
    """Starting point for Newton: a sech² wave, mapped to the conformal variable.

    η = ε sech²(κx/2) with F² from Grimshaw's third-order celerity and κ from
    tan κ/κ = F²; the conformal abscissa of x is α ≈ x − ∫₀ˣ η (X_α ≈ 1 + η for long
    waves), i.e. α = x − (2ε/κ) tanh(κx/2). Newton converges from it in 4–8 steps for
    every ε up to 0.825 at a modest resolution.
    """
    froude2 = 1.0 + eps - eps**2 / 20.0 - 3.0 * eps**3 / 70.0
    kap = _decay_from_froude(froude2)
    x = np.linspace(0.0, 1.5 * length, 20 * modes + 1)
    alpha_of_x = x - (2.0 * eps / kap) * np.tanh(0.5 * kap * x)
    alpha = np.arange(modes + 1) * (length / modes)
    eta = np.interp(alpha, alpha_of_x, eps / np.cosh(0.5 * kap * x) ** 2)
    return eta, froude2


def _coarse_modes(eps: float) -> int:
    """Resolution at which ε is first solved from :func:`_guess` (an eighth of the default)."""
    return max(_MIN_MODES, default_modes(eps) // 8)


@lru_cache(maxsize=128)
def _discrete(eps: float, modes: int):
    """Converged (Y nodes, F², Newton iterations, Jacobian products) at (ε, M), cached.

    At or below the coarse level of ε, Newton starts from :func:`_guess`, or, should
    that fail, from the secant through the waves at ε − 0.02 and ε − 0.01 (same M).
    Above it, from the converged wave at half the modes, interpolated spectrally (its
    error is about that level's spectral tail, which sets the first GMRES tolerance).
    """
    length = half_length(eps)
    _, sym = _symbols(modes, length)
    coarse = _coarse_modes(eps)
    if modes > coarse:
        lower = _discrete(eps, max(coarse, modes // 2))
        eta0 = _resample(lower[0], modes)
        coeffs = np.abs(dct(lower[0], type=1))
        guess_error = float(np.max(coeffs[int(0.9 * (len(coeffs) - 1)):])) / (len(coeffs) - 1) / eps
        eta, froude2, its, products = _newton(eps, eta0, lower[1], sym, guess_error=guess_error)
    else:
        try:
            eta, froude2, its, products = _newton(eps, *_guess(eps, modes, length), sym)
        except ConvergenceError:
            if eps < 0.5:
                raise
            lo, hi = _discrete(eps - 0.02, modes), _discrete(eps - 0.01, modes)
            # the neighbours' domains are 1 % longer: extrapolate node by node (same α/L)
            eta0 = 2.0 * hi[0] - lo[0]
            eta, froude2, its, products = _newton(eps, eta0 * (eps / eta0[0]), 2.0 * hi[1] - lo[1], sym)
    eta.setflags(write=False)
    return eta, float(froude2), its, products


# ---- the converged wave -------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class ExactSolution:
    """A converged exact solitary wave in units d = g = ρ = 1.

    Attributes
    ----------
    epsilon : float
        Crest height A/d [-].
    froude : float
        c/√(gd) [-].
    modes : int
        Number of cosine modes M (nodes α_j = j L/M, j = 0…M).
    length : float
        Half-period L of the conformal domain [d].
    alpha, x, eta : numpy.ndarray
        Conformal abscissa α_j, physical abscissa X(α_j) and elevation Y(α_j) at the nodes [d].
    mass, kinetic_energy, potential_energy : float
        ∫η dx [d²], KE and PE per unit width [ρ g d³].
    decay : float
        κ of the tail η ∝ exp(−κ|x|), F² = tan κ/κ [1/d].
    iterations : int
        Newton iterations at the finest level.
    residual : float
        ‖R‖∞ / (F²‖𝒞Y‖∞), the relative collocation residual [-].
    spectral_tail : float
        Largest of the last 10 % of cosine coefficients, relative to ε [-].
    """

    epsilon: float
    froude: float
    modes: int
    length: float
    alpha: np.ndarray = field(repr=False)
    x: np.ndarray = field(repr=False)
    eta: np.ndarray = field(repr=False)
    mass: float = 0.0
    kinetic_energy: float = 0.0
    potential_energy: float = 0.0
    decay: float = 0.0
    iterations: int = 0
    residual: float = 0.0
    spectral_tail: float = 0.0

    @property
    def energy(self) -> float:
        """KE + PE [ρ g d³]."""
        return self.kinetic_energy + self.potential_energy

    @cached_property
    def _table(self):
        poly = _profile_interpolant(self)
        x_end = float(poly.x[-1])
        return poly, poly.antiderivative(), x_end, float(poly(x_end))

    def profile(self, x):
        """η(x) [d] at distance x [d] from the crest (even; exponential tail outside the domain)."""
        x = np.abs(np.asarray(x, dtype=float))
        poly, _, x_end, eta_end = self._table
        out = poly(np.minimum(x, x_end))
        return np.where(x > x_end, eta_end * np.exp(-self.decay * (x - x_end)), out)

    def surface_potential(self, x):
        """Lab-frame velocity potential on the surface [d √(gd)] at distance x [d] from the crest.

        In the lab frame the surface potential is F (X − α) at the node of abscissa X
        (the wave travels towards +x); it is odd in x and constant in the still tails.
        Interpolated by a cubic spline through the nodes; beyond the computed domain
        the water is at rest and the potential keeps its last node's value.
        """
        x = np.asarray(x, dtype=float)
        spline, x_end, tail = self._potential_table
        return np.sign(x) * np.where(np.abs(x) > x_end, tail, spline(np.minimum(np.abs(x), x_end)))

    @cached_property
    def _potential_table(self):
        from scipy.interpolate import CubicSpline

        x = np.asarray(self.x, dtype=float)
        values = self.froude * (x - np.asarray(self.alpha, dtype=float))
        # odd about the crest: extend to negative x so that the spline's slope at 0 is free
        spline = CubicSpline(np.concatenate([-x[:0:-1], x]), np.concatenate([-values[:0:-1], values]))
        return spline, float(x[-1]), float(values[-1])

    def cumulative_mass(self, x):
        """∫ from −∞ to x of η [d²], for x [d] scalar or array."""
        x = np.asarray(x, dtype=float)
        _, anti, x_end, eta_end = self._table
        ax = np.abs(x)
        tail_total = eta_end / self.decay
        half = anti(np.minimum(ax, x_end)) + np.where(
            ax > x_end, tail_total * -np.expm1(-self.decay * (ax - x_end)), 0.0)
        half_total = float(anti(x_end)) + tail_total
        return half_total + np.sign(x) * half


def _profile_interpolant(sol: ExactSolution) -> BPoly:
    """Quintic Hermite η(x) on [0, X(L)] from spectrally exact values and x-derivatives."""
    m, length = sol.modes, sol.length
    fine = 2 * m if m <= 16384 else m       # above, the nodes are already < 0.002 d apart
    while length / fine > 0.01 / _rayleigh_decay(sol.epsilon):
        fine *= 2
    y = _resample(np.asarray(sol.eta), fine)
    n = 2 * fine
    k = np.pi * np.arange(fine + 1) / length          # rfft wavenumbers of the 2L period
    spec = rfft(_even_extension(y))
    y_a = irfft(1j * k * spec, n)[: fine + 1]
    y_aa = irfft(-(k**2) * spec, n)[: fine + 1]
    coth = np.zeros_like(k)
    coth[1:] = 1.0 / np.tanh(k[1:])
    mean = spec[0].real / n
    alpha = np.arange(fine + 1) * (length / fine)
    x = alpha * (1.0 + mean) + irfft(-1j * coth * spec, n)[: fine + 1]
    x_a = 1.0 + mean + irfft(k * coth * spec, n)[: fine + 1]
    x_aa = irfft(1j * k**2 * coth * spec, n)[: fine + 1]
    x[0] = 0.0
    d1 = y_a / x_a
    d2 = (y_aa * x_a - y_a * x_aa) / x_a**3
    h = np.diff(x)
    c = np.empty((6, fine))
    c[0] = y[:-1]
    c[1] = y[:-1] + h * d1[:-1] / 5.0
    c[2] = y[:-1] + 2.0 * h * d1[:-1] / 5.0 + h**2 * d2[:-1] / 20.0
    c[3] = y[1:] - 2.0 * h * d1[1:] / 5.0 + h**2 * d2[1:] / 20.0
    c[4] = y[1:] - h * d1[1:] / 5.0
    c[5] = y[1:]
    return BPoly(c, x)


def _decay_from_froude(froude2: float) -> float:
    """κ in (0, π/2) with tan κ/κ = F² [1/d]."""
    if froude2 <= 1.0:
        return 0.0
    lo = 1e-9
    return float(optimize.brentq(lambda k: math.tan(k) - froude2 * k, lo, 0.5 * math.pi - 1e-12,
                                 xtol=1e-15, rtol=1e-15, maxiter=200))


def _check_epsilon(epsilon) -> float:
    eps = float(epsilon)
    if not (math.isfinite(eps) and MIN_EPSILON <= eps <= MAX_EPSILON):
        raise ConfigError(f"exact solitary wave: ε = {epsilon!r} is outside the solver's range "
                          f"[{MIN_EPSILON:g}, {MAX_EPSILON:g}] (the highest wave is ε ≈ "
                          f"{HIGHEST_WAVE_EPSILON})")
    return eps


def solve(epsilon: float, modes: int | None = None) -> ExactSolution:
    """The exact solitary wave of crest height ε = A/d, in units d = g = ρ = 1.

    Parameters
    ----------
    epsilon : float
        Relative amplitude A/d [-], in [1e-4, 0.825].
    modes : int, optional
        Number of cosine modes M (resolution); default :func:`default_modes` (ε).

    Returns
    -------
    ExactSolution
        Cached: repeated calls with the same (ε, M) return the same object.

    Raises
    ------
    ConfigError
        ε outside the solver's range.
    ConvergenceError
        Newton's iteration did not meet the convergence criterion (module docstring).
    """
    eps = _check_epsilon(epsilon)
    m = default_modes(eps) if modes is None else int(modes)
    if m < 16:
        raise ConfigError(f"exact solitary wave: modes = {modes!r} is too few (at least 16)")
    return _solution(eps, m)


@lru_cache(maxsize=64)
def _solution(eps: float, modes: int) -> ExactSolution:
    eta, froude2, its, _ = _discrete(eps, modes)
    length = half_length(eps)
    _, sym = _symbols(modes, length)
    c_eta = _apply(sym, eta)
    res = residual(eta, froude2, sym)
    rel = float(np.max(np.abs(res)) / (froude2 * np.max(np.abs(c_eta))))
    if rel > RESIDUAL_LIMIT or abs(eta[0] - eps) > 1e-12 * eps:
        raise ConvergenceError(f"exact solitary wave: converged Newton iterate fails the check at "
                               f"ε = {eps:.6g}, M = {modes}: relative residual {rel:.3g} "
                               f"(limit {RESIDUAL_LIMIT:g}), crest {eta[0]:.15g}")
    h = length / modes
    w = np.full(modes + 1, h)
    w[0] = w[-1] = 0.5 * h
    x_a = 1.0 + c_eta
    mass = 2.0 * float(np.sum(w * eta * x_a))
    pe = float(np.sum(w * eta**2 * x_a))
    ke = froude2 * float(np.sum(w * eta * c_eta))
    coeffs = np.abs(dct(eta, type=1)) / modes
    tail = float(np.max(coeffs[int(0.9 * modes):])) / eps
    alpha = np.arange(modes + 1) * h
    x = alpha * (1.0 + float(np.sum(w * eta)) / length) + _apply_t(eta, length)
    for arr in (alpha, x):
        arr.setflags(write=False)
    sol = ExactSolution(epsilon=eps, froude=math.sqrt(froude2), modes=modes, length=length,
                        alpha=alpha, x=x, eta=eta, mass=mass, kinetic_energy=ke,
                        potential_energy=pe, decay=_decay_from_froude(froude2), iterations=its,
                        residual=rel, spectral_tail=tail)
    if tail > TAIL_WARNING:
        warnings.warn(f"exact solitary wave at ε = {eps:.6g}: M = {modes} modes resolve it only to "
                      f"{tail:.1e} (spectral tail; {TAIL_WARNING:g} wanted): use more modes",
                      LabwaveWarning, stacklevel=3)
    return sol


def _apply_t(eta: np.ndarray, length: float) -> np.ndarray:
    """The periodic part of X − α: 𝒯Y without its mean term, at the nodes [d]."""
    m = len(eta) - 1
    n = 2 * m
    k = np.pi * np.arange(m + 1) / length
    coth = np.zeros_like(k)
    coth[1:] = 1.0 / np.tanh(k[1:])
    return irfft(-1j * coth * rfft(_even_extension(eta)), n)[: m + 1]


def petviashvili(froude: float, modes: int, length: float, max_iterations: int = 2000,
                 tol: float = 1e-13) -> np.ndarray:
    """Petviashvili's iteration for Babenko's equation at a given F (Clamond & Dutykh 2013).

    An independent (slower, fixed-F) solver used to check :func:`solve`: with
    L = F²𝒞 − 1 and N(Y) = Y𝒞Y + ½𝒞Y², iterate Y ← S² L⁻¹N(Y) with the stabilising
    factor S = ⟨Y, LY⟩/⟨Y, N(Y)⟩, until the update is below ``tol`` relative.

    Parameters
    ----------
    froude : float
        c/√(gd) [-], between 1 and the fastest wave's.
    modes : int
        Cosine modes M.
    length : float
        Half-period L [d].

    Returns
    -------
    numpy.ndarray
        Y at α_j = j L/M, j = 0…M [d] (its crest Y_0 is the amplitude ε).
    """
    f2 = froude**2
    _, sym = _symbols(modes, length)
    lin = f2 * sym - 1.0
    alpha = np.arange(modes + 1) * (length / modes)
    eps0 = f2 - 1.0
    eta = eps0 / np.cosh(0.5 * _rayleigh_decay(eps0) * alpha) ** 2
    for _ in range(max_iterations):
        c_eta = _apply(sym, eta)
        nonlin = eta * c_eta + 0.5 * _apply(sym, eta * eta)
        stab = float(np.dot(eta, _apply(lin, eta)) / np.dot(eta, nonlin))
        new = stab**2 * idct(dct(nonlin, type=1) / lin, type=1)
        change = float(np.max(np.abs(new - eta)) / np.max(np.abs(new)))
        eta = new
        if change < tol:
            return eta
    raise ConvergenceError(f"Petviashvili's iteration did not converge at F = {froude} "
                           f"(M = {modes}) in {max_iterations} iterations (last change {change:.3g})")


def fastest_wave(xtol: float = 1e-6, modes: int = 8192) -> tuple[float, float]:
    """The fastest solitary wave: (ε, F) where F(ε) = c/√(gd) is largest.

    Brent's method on −F(ε) over the bracket 0.785 < 0.796 < 0.805 (the waves are
    cached, so a second call is free).

    Parameters
    ----------
    xtol : float
        Relative tolerance on ε [-]. F is flat at its maximum (F'' ≈ −8): an error
        δε in ε costs only about 4 δε² in F.
    modes : int
        Resolution of every wave: 8192 modes give F to about 1e-11 there.

    Returns
    -------
    (float, float)
        ε of the fastest wave [-] and its Froude number [-].
    """
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", LabwaveWarning)
        res = optimize.minimize_scalar(lambda e: -solve(e, modes).froude, bracket=(0.785, 0.796, 0.805),
                                       method="brent", options={"xtol": xtol})
    return float(res.x), float(-res.fun)


# ---- the theory -------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class Exact(SolitaryWave):
    """The exact (Euler) solitary wave, computed to rounding (module docstring).

    Parameters
    ----------
    depth : float
        Still-water depth d [m].
    amplitude : float
        Crest height above still water A [m]; ε = A/d in [1e-4, 0.825].
    g : float, optional
        Gravitational acceleration [m/s²].
    modes : int, optional
        Number of cosine modes (default :func:`default_modes` (ε)).
    """

    modes: int | None = None

    name = "exact"
    label = "Exact"

    @cached_property
    def solution(self) -> ExactSolution:
        """The dimensionless converged wave (cached across instances)."""
        return solve(self.epsilon, self.modes)

    def _celerity(self):
        return self.solution.froude * math.sqrt(self.g * self.depth)

    def _decay(self):
        return self.solution.decay / self.depth

    def _eta(self, theta):
        return self.depth * self.solution.profile(np.asarray(theta, dtype=float) / self.depth)

    def _volume(self):
        return self.solution.mass * self.depth**2

    def _cumulative_volume(self, theta):
        return self.depth**2 * self.solution.cumulative_mass(np.asarray(theta, dtype=float) / self.depth)

    def surface_potential(self, theta):
        """Velocity potential on the surface φ̃ [m²/s] at θ = c t − x [m] (0 at the crest).

        The lab-frame potential of the wave travelling towards +x, so that with
        :meth:`eta` it places the wave in a potential-flow tank (:mod:`labwave.twin.potential`).
        """
        theta = np.asarray(theta, dtype=float)
        scale = self.depth * math.sqrt(self.g * self.depth)
        return scale * self.solution.surface_potential(-theta / self.depth)

    @property
    def kinetic_energy(self) -> float:
        """Kinetic energy per unit crest width ½ρ∫∫|∇φ|² [J/m]."""
        return WATER_DENSITY * self.g * self.depth**3 * self.solution.kinetic_energy

    @property
    def potential_energy(self) -> float:
        """Potential energy per unit crest width ½ρg∫η² dx [J/m]."""
        return WATER_DENSITY * self.g * self.depth**3 * self.solution.potential_energy

    @property
    def energy(self) -> float:
        """Total energy per unit crest width, kinetic + potential [J/m] (ρ = 1000 kg/m³)."""
        return self.kinetic_energy + self.potential_energy

    def validity(self) -> Validity:
        """As :meth:`SolitaryWave.validity`, and refused above the solver's range (ε > 0.825)."""
        if MAX_EPSILON < self.epsilon < HIGHEST_WAVE_EPSILON:
            return Validity(False, reason=(f"exact: ε = {self.epsilon:.4g} is between the solver's "
                                           f"limit {MAX_EPSILON} and the highest wave "
                                           f"(ε ≈ {HIGHEST_WAVE_EPSILON}); not computed"))
        if self.epsilon < MIN_EPSILON:
            return Validity(False, reason=(f"exact: ε = {self.epsilon:.4g} is below the solver's "
                                           f"range (ε ≥ {MIN_EPSILON:g})"))
        return super().validity()
