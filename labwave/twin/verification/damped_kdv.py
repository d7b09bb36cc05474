"""A solitary wave under laminar boundary-layer damping in the KdV equation: an independent check of Keulegan's law.

For right-going long waves in a channel of depth d and width B, the momentum sink
−(1 + 2d/B) √ν ∂ₜ^½ u of the fast models (:mod:`labwave.twin.losses`), with the
right-going relation u = (c₀/d) η, gives the damped KdV equation (Ott & Sudan 1970;
Knickerbocker & Newell 1980, J. Fluid Mech. 98)::

    η_t + c₀ η_x + (3c₀/2d) η η_x + (c₀ d²/6) η_xxx = −α ∂ₜ^½ η,   α = (1 + 2d/B) √ν / (2d)

(from the linear system η_t + d u_x = 0, u_t + g η_x = −(K/d) √ν ∂ₜ^½ u: its
dispersion relation ω² (1 + (K√ν/d)(−iω)^(−½)) = g d k² gives, to first order in ν,
ω = c₀k − i α (−iω)^½, which is the right-hand side above.)

It is solved here pseudo-spectrally on a periodic domain in the frame ξ = x − c₀t
moving at c₀, by ETDRK4 (Cox & Matthews 2002, with Kassam & Trefethen's contour
integrals), 2/3-rule dealiasing, and a sponge at the left end that takes the
dispersive radiation before it wraps round. The half-derivative is taken two ways:

* ``frame``: ∂ₜ ≈ −c₀ ∂_ξ, the multiplier (−i c₀ k)^½ applied exactly in Fourier
  space (the Ott–Sudan form);
* ``memory``: the half-derivative in time at a fixed place x, by the same sum of
  exponentials as the fast models (:class:`labwave.twin.losses.BoundaryLayer`), its
  fields advected with the frame (∂_τ z_k = c₀ ∂_ξ z_k − s_k z_k + η) and started
  from the steady history of the placed wave (:func:`labwave.twin.losses.steady_history`).

The adiabatic (slowly varying sech²) limit of the ``frame`` form is
:func:`adiabatic_rate`: (A/d)^(−1/4) grows by that much per unit c₀t/d (per distance
travelled, 1/(1 + ε/2) of it, as the crest moves at c = c₀(1 + ε/2)). For c = c₀ it is
1.0062 × Keulegan's k of eq. 32 (:func:`labwave.theory.damping.keulegan_rate`, per depth
travelled, whose 1/12 is this coefficient rounded).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.special import gamma, zeta

from labwave.constants import GRAVITY
from labwave.errors import ConfigError
from labwave.theory.base import sech2

HALF_DERIVATIVES = ("frame", "memory")
"""How :func:`damped_kdv_soliton` takes ∂ₜ^½: the Fourier multiplier in the moving frame, or the
exponential sum in time."""


def adiabatic_coefficient() -> float:
    """The exact coefficient c in d(A/d)^(−1/4)/d(c₀t/d) = c (1 + 2d/B) √(ν/(g^½ d^(3/2))) for damped KdV [-].

    From the energy balance d/dt ∫η² = −2α ∫η (−c₀∂ₓ)^½η dx on η = A sech²(κx),
    κ = √(3A/4d³)::

        c = (3/4)^(1/4) / (2 √2 π) · (2/π)^(3/2) · 2^(−3/2) Γ(7/2) ζ(5/2) = 0.083851…

    Keulegan's eq. 32 has 1/12 = 0.083333 (0.62 % less), per x/d: the two compare for c = c₀.
    """
    integral = 2.0 ** -1.5 * gamma(3.5) * zeta(2.5)          # ∫₀^∞ q^(5/2) / sinh²q dq
    shape = 4.0 * (2.0 / math.pi) ** 1.5 * integral / (math.pi * math.sqrt(2.0))
    return float((0.75) ** 0.25 * shape / 8.0)


def adiabatic_rate(depth: float, width: float, nu: float, g: float = GRAVITY) -> float:
    """Growth of (A/d)^(−1/4) per unit c₀t/d for a slowly damped KdV soliton [-] (:func:`adiabatic_coefficient`).

    Per distance travelled the growth is this over 1 + ε/2 (the crest moves at c = c₀(1 + ε/2)); for
    c = c₀ it is 1.0062 × :func:`labwave.theory.damping.keulegan_rate`.

    Parameters
    ----------
    depth, width : float
        d and B [m] (``inf``: the bed alone).
    nu, g : float
        Kinematic viscosity [m²/s] and gravity [m/s²].
    """
    if not (depth > 0 and width > 0 and nu >= 0):
        raise ConfigError(f"damped KdV needs depth > 0, width > 0, nu >= 0; got d = {depth}, B = {width}, nu = {nu}")
    return adiabatic_coefficient() * (1.0 + 2.0 * depth / width) * math.sqrt(nu / (math.sqrt(g) * depth ** 1.5))


def left_going_offset(epsilon: float, depth: float, width: float, nu: float, g: float = GRAVITY) -> float:
    """The crest a two-way model keeps above the damped KdV's: the left-going wave the wall stress sheds [-, of A].

    A stress F on the momentum of linear long waves (u_t + g η_x = −F) forces the right-going part
    R = (η + (d/c₀)u)/2 by −(d/c₀)F/2 — the damped KdV's term — and the left-going part
    L = (η − (d/c₀)u)/2 by +(d/c₀)F/2. L runs back through the crest at 2c₀ relative to it; once
    steady, under the crest it is L = (d/4c₀²) ∫_crest^∞ F dξ, with F = (K√ν/d) ∂ₜ^½u and u = c₀η/d.
    A model that carries the stress on the momentum (SGN, potential flow) and starts from a pure
    right-going wave builds this L under its crest over the first pulse width, so its crest loses
    L/A less than the damped KdV's, once. Evaluated on η = A sech²(κx) with ∂ₜ^½ → (−c₀∂ₓ)^½, in
    closed form: by Parseval with sech²'s transform πk/(κ² sinh(πk/2κ)),
    ∫₀^∞ (−c₀∂ₓ)^½η dx = √c₀ A (2κ/π)^(3/2) I/(√2 κ²) with I = ∫₀^∞ √q/sinh q dq
    = 2(1 − 2^(−3/2)) Γ(3/2) ζ(3/2).

    Parameters
    ----------
    epsilon : float
        A/d [-].
    depth, width, nu, g : float
        d [m], B [m] (``inf``: the bed alone), ν [m²/s], gravity [m/s²].

    Returns
    -------
    float
        L at the crest over A [-].
    """
    if not (epsilon > 0 and depth > 0 and width > 0 and nu >= 0):
        raise ConfigError(f"left_going_offset needs epsilon, depth, width > 0 and nu >= 0; got epsilon = {epsilon}, "
                          f"d = {depth} m, B = {width} m, nu = {nu} m2/s")
    c0 = math.sqrt(g * depth)
    amp = epsilon * depth
    kappa = math.sqrt(3.0 * amp / (4.0 * depth ** 3))
    integral = 2.0 * (1.0 - 2.0 ** -1.5) * gamma(1.5) * zeta(1.5)
    ahead = math.sqrt(c0) * amp * (2.0 * kappa / math.pi) ** 1.5 * integral / (math.sqrt(2.0) * kappa ** 2)
    factor = 1.0 + 2.0 * depth / width
    return factor * math.sqrt(nu) / (4.0 * c0 * depth) * ahead / amp


@dataclass(frozen=True)
class KdVDampingResult:
    """A damped KdV soliton's crest along the tank.

    Attributes
    ----------
    epsilon : float
        A/d placed [-].
    depth, width, nu : float
        d [m], B [m], ν [m²/s].
    half_derivative : str
        ``frame`` or ``memory``.
    distance : numpy.ndarray
        Distance the crest has travelled in the tank (lab frame) at each record [m].
    amplitude : numpy.ndarray
        Crest height at each record [m].
    energy_amplitude : numpy.ndarray
        The amplitude of the sech² soliton with the same ∫η² dx (outside the sponge) at each record [m].
    shelf : numpy.ndarray
        Mean η from 8/κ to 12/κ behind the crest at each record (the shelf of Knickerbocker & Newell) [m].
    dt : float
        Time step [s].
    cells_per_depth : float
        Grid points per depth [-].
    """

    epsilon: float
    depth: float
    width: float
    nu: float
    half_derivative: str
    distance: np.ndarray
    amplitude: np.ndarray
    energy_amplitude: np.ndarray
    shelf: np.ndarray
    dt: float
    cells_per_depth: float

    def loss(self, depths: float) -> float:
        """1 − A(x)/A(0) at x = ``depths`` × d (interpolated between records) [-]."""
        a = np.interp(depths * self.depth, self.distance, self.amplitude)
        return float(1.0 - a / self.amplitude[0])

    def slope(self, start_depths: float, end_depths: float, *, energy: bool = False) -> float:
        """Least-squares slope of (A/d)^(−1/4) against x/d over the records in [start, end] depths [-].

        With ``energy``, A is :attr:`energy_amplitude` instead of the crest.
        """
        x = self.distance / self.depth
        sel = (x >= start_depths - 1e-9) & (x <= end_depths + 1e-9)
        a = self.energy_amplitude if energy else self.amplitude
        return float(np.polyfit(x[sel], (a[sel] / self.depth) ** -0.25, 1)[0])


def _etd_coefficients(lin: np.ndarray, h: float, points: int = 64):
    """ETDRK4 coefficients for the diagonal operator ``lin`` and step ``h`` (Kassam & Trefethen 2005)."""
    e = np.exp(lin * h)
    e2 = np.exp(lin * h / 2.0)
    r = np.exp(2j * math.pi * (np.arange(1, points + 1) - 0.5) / points)      # the whole circle: lin is complex
    lr = h * lin[..., None] + r
    q = h * np.mean((np.exp(lr / 2.0) - 1.0) / lr, axis=-1)
    f1 = h * np.mean((-4.0 - lr + np.exp(lr) * (4.0 - 3.0 * lr + lr ** 2)) / lr ** 3, axis=-1)
    f2 = h * np.mean((2.0 + lr + np.exp(lr) * (-2.0 + lr)) / lr ** 3, axis=-1)
    f3 = h * np.mean((-4.0 - 3.0 * lr - lr ** 2 + np.exp(lr) * (4.0 - lr)) / lr ** 3, axis=-1)
    return e, e2, q, f1, f2, f3


def _crest(k: np.ndarray, eta_hat: np.ndarray, x: np.ndarray, eta: np.ndarray, n: int) -> tuple[float, float]:
    """Crest position and height of the Fourier series (Newton on its derivative from the highest node)."""
    j = int(np.argmax(eta))
    xc = float(x[j])
    scale = np.full(eta_hat.shape, 2.0 / n)
    scale[0] = 1.0 / n
    if n % 2 == 0:
        scale[-1] = 1.0 / n
    c = eta_hat * scale
    for _ in range(8):
        ph = np.exp(1j * k * (xc - x[0]))
        d1 = float(np.real(np.sum(1j * k * c * ph)))
        d2 = float(np.real(np.sum(-(k ** 2) * c * ph)))
        if d2 >= 0:
            break
        step = d1 / d2
        xc -= step
        if abs(step) < 1e-12:
            break
    ph = np.exp(1j * k * (xc - x[0]))
    return xc, float(np.real(np.sum(c * ph)))


def damped_kdv_soliton(epsilon: float, depth: float = 0.3, width: float = 1.0, *, nu: float = 1.0e-6,
                       distance_depths: float = 80.0, half_derivative: str = "frame",
                       cells_per_depth: float = 8.0, dt: float | None = None, records: int = 41,
                       behind_depths: float | None = None, ahead_depths: float = 160.0,
                       sponge_depths: float = 30.0, stiff_limit: float | None = None,
                       g: float = GRAVITY) -> KdVDampingResult:
    """Propagate a KdV soliton of A = ε d through the damped KdV equation; its crest along the tank.

    Parameters
    ----------
    epsilon : float
        A/d of the soliton placed at t = 0 [-] (η = A sech²(κ(x − x₀)), κ = √(3A/4d³)).
    depth, width : float
        d and B [m] (``math.inf``: the bed alone).
    nu : float
        Kinematic viscosity [m²/s] (0: the undamped KdV).
    distance_depths : float
        Distance (lab frame) the crest travels [-, in depths].
    half_derivative : {'frame', 'memory'}
        See the module docstring.
    cells_per_depth : float
        Grid points per depth [-] (the domain has a power-of-two number of points).
    dt : float, optional
        Time step [s] (default 0.12 d / c₀ capped by the nonlinear CFL 0.3 Δx/(1.5 ε c₀)).
    records : int
        Crest records, equally spaced in time, including the start and the end.
    behind_depths, ahead_depths, sponge_depths : float
        Room behind the soliton's path (default 240 d plus its travel in the frame), ahead of its
        start, and the sponge at the left end [-, in depths]. The half-derivative's kernel decays as
        |x|^(−3/2), so the periodic domain's length matters: at ε = 0.05 the 80 d loss changes by
        0.15 % (of itself) when both are doubled from the defaults, 1.2 % from 40 d / 40 d.
    stiff_limit : float, optional
        ``memory`` only: the fastest rate kept is ``stiff_limit`` / dt (default
        :data:`labwave.twin.losses.STIFF_LIMIT`, as the fast models; ETDRK4 is stable for any).
    g : float
        Gravity [m/s²].

    Returns
    -------
    KdVDampingResult
    """
    if half_derivative not in HALF_DERIVATIVES:
        raise ConfigError(f"half_derivative = {half_derivative!r}: expected one of {', '.join(HALF_DERIVATIVES)}")
    if not (epsilon > 0 and depth > 0 and width > 0 and nu >= 0 and distance_depths > 0):
        raise ConfigError(f"damped_kdv_soliton needs epsilon, depth, width, distance > 0 and nu >= 0; got "
                          f"epsilon = {epsilon}, d = {depth} m, B = {width} m, nu = {nu} m2/s, "
                          f"distance = {distance_depths} d")
    from labwave.twin.losses import STIFF_LIMIT, BoundaryLayer, steady_history

    d = float(depth)
    c0 = math.sqrt(g * d)
    amp = epsilon * d
    kappa = math.sqrt(3.0 * amp / (4.0 * d ** 3))
    celerity = c0 * (1.0 + 0.5 * epsilon)
    t_end = distance_depths * d / celerity
    frame_travel = 0.5 * epsilon * distance_depths / (1.0 + 0.5 * epsilon)       # in depths
    behind = (240.0 + frame_travel) if behind_depths is None else float(behind_depths)
    length_d = sponge_depths + behind + frame_travel + ahead_depths
    n = 1 << int(math.ceil(math.log2(length_d * cells_per_depth)))
    length = n / cells_per_depth * d
    dx = length / n
    x = np.arange(n) * dx
    x0 = (sponge_depths + behind) * d
    k = 2.0 * math.pi * np.fft.rfftfreq(n, dx)
    keep = k < (2.0 / 3.0) * k[-1]
    if dt is None:
        dt = min(0.12 * d / c0, 0.3 * dx / (1.5 * epsilon * c0))
    steps = int(math.ceil(t_end / dt))
    dt = t_end / steps
    alpha = (1.0 + 2.0 * d / width) * math.sqrt(nu) / (2.0 * d)
    beta = 3.0 * c0 / (2.0 * d)
    lin_eta = 1j * (c0 * d * d / 6.0) * k ** 3
    # sponge at the left end: a smooth rate rising to 1/(2 d/c0) over its width
    s_ramp = np.clip((sponge_depths * d - x) / (sponge_depths * d), 0.0, 1.0)
    sponge = (c0 / (2.0 * d)) * np.sin(0.5 * math.pi * s_ramp) ** 2
    eta0 = amp * sech2(kappa * (x - x0))
    eta_hat = np.fft.rfft(eta0)

    if half_derivative == "frame":
        lin = (lin_eta - alpha * np.sqrt(-1j * c0 * k + 0j))[None, :]
        state = eta_hat[None, :]
        rates = weights = None
    else:
        layer = BoundaryLayer.for_step(max(nu, 1e-30), width, dt * (STIFF_LIMIT / (stiff_limit or STIFF_LIMIT)))
        rates, weights = layer.rates, layer.weights
        lin = np.vstack([lin_eta[None, :], 1j * c0 * k[None, :] - rates[:, None]])
        z0 = steady_history(x, eta0, x0, celerity, rates)                      # the wave's steady past
        state = np.vstack([eta_hat[None, :], np.fft.rfft(z0, axis=0).T])

    def rhs(u):
        e_hat = u[0] * keep
        eta = np.fft.irfft(e_hat, n)
        out = np.zeros_like(u)
        out[0] = -0.5j * beta * k * np.fft.rfft(eta * eta) - np.fft.rfft(sponge * eta)
        if rates is not None:
            # α ∂ₜ^½ η = α Σ w_j (η − s_j z_j); z_j at a fixed place:
            # ∂_τ z_j = c₀ ∂_ξ z_j − s_j z_j + η
            out[0] -= alpha * (weights.sum() * e_hat - (weights * rates) @ (u[1:] * keep))
            out[1:] = e_hat[None, :]
        return out * keep

    e, e2, q, f1, f2, f3 = _etd_coefficients(lin, dt)
    marks = np.unique(np.round(np.linspace(0, steps, records)).astype(int))
    dist, amps, energy, shelf = [], [], [], []
    xc_start = None
    outside = x >= sponge_depths * d
    kappa1 = math.sqrt(3.0 / (4.0 * d ** 3))
    for step in range(steps + 1):
        if step in marks:
            u0 = state[0] * keep
            eta = np.fft.irfft(u0, n)
            xc, ac = _crest(k, u0, x, eta, n)
            if xc_start is None:
                xc_start = xc
            dist.append(xc - xc_start + c0 * step * dt)
            amps.append(ac)
            # ∫η² = (4/3) A^(3/2)/κ₁
            energy.append((0.75 * kappa1 * np.sum(eta[outside] ** 2) * dx) ** (2.0 / 3.0))
            pulse_width = 1.0 / math.sqrt(3.0 * max(ac, 1e-12) / (4.0 * d ** 3))     # 1/κ [m]
            behind_sel = (x > xc - 12.0 * pulse_width) & (x < xc - 8.0 * pulse_width)
            shelf.append(float(np.mean(eta[behind_sel])) if behind_sel.any() else float("nan"))
        if step == steps:
            break
        nu_ = rhs(state)
        a = e2 * state + q * nu_
        na = rhs(a)
        b = e2 * state + q * na
        nb = rhs(b)
        c = e2 * a + q * (2.0 * nb - nu_)
        nc = rhs(c)
        state = e * state + f1 * nu_ + 2.0 * f2 * (na + nb) + f3 * nc
    return KdVDampingResult(epsilon=float(epsilon), depth=d, width=float(width), nu=float(nu),
                            half_derivative=half_derivative, distance=np.array(dist), amplitude=np.array(amps),
                            energy_amplitude=np.array(energy), shelf=np.array(shelf),
                            dt=float(dt), cells_per_depth=float(cells_per_depth))
