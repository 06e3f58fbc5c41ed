"""Analytical wave theory for the flume: dispersion, wavemaker transfer, Stokes II, validity.

This module owns the closed-form references the simulation is compared against
(REFERENCE.md section 7): the linear dispersion relation, the Biesel piston and flap
transfer functions, the Madsen (1971) second-order piston signal, the Stokes second-order
elevation and velocity field, and the breaking / validity criteria (Miche, McCowan, Ursell).

Conventions (all SI: m, s, rad, m/s):

* x is measured from the paddle's mean face, positive away from the paddle.
* z = 0 at still water level (SWL) in this module, bed at z = -h.
* Phase: theta = k x - omega t. Paddle displacement
  X(t) = (S0/2) sin(omega t) + X2 sin(2 omega t); elevation
  eta(x, t) = a1 cos(theta) + a2 cos(2 theta), so the elevation at the paddle (x = 0) is in
  phase with the paddle velocity.
* g defaults to 9.807 m/s^2 (seed value) and is always a keyword.

Plain numpy only; inputs may be floats or numpy arrays (they broadcast).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.typing import ArrayLike

__all__ = [
    "G_SEED",
    "MADSEN_URSELL_LIMIT",
    "MCCOWAN_LIMIT",
    "MICHE_COEFF",
    "WaveCase",
    "biesel_flap",
    "biesel_piston",
    "check_breaking",
    "describe",
    "evanescent_wavenumbers",
    "flap_stroke",
    "free_second_harmonic_beat_length",
    "madsen_ok",
    "max_paddle_travel",
    "piston_displacement",
    "piston_near_field",
    "piston_velocity",
    "standing_wave_velocity",
    "stokes2_elevation",
    "stokes2_velocity",
    "validity",
    "wavenumber",
]

G_SEED: float = 9.807
"""Gravitational acceleration of the seed, m/s^2."""

MADSEN_URSELL_LIMIT: float = 8.0 * math.pi**2 / 3.0
"""Ursell number H L^2 / h^3 below which Madsen's second-order piston theory holds (26.32)."""

MICHE_COEFF: float = 0.142
"""Miche breaking limit: H/L < 0.142 tanh(kh)."""

MCCOWAN_LIMIT: float = 0.78
"""McCowan breaking limit (solitary wave): H/h < 0.78."""


def wavenumber(period: float, depth: float, g: float = G_SEED) -> float:
    """Solve the linear dispersion relation omega^2 = g k tanh(k h) for k.

    Args:
        period: wave period T, s (> 0).
        depth: still-water depth h, m (> 0).
        g: gravitational acceleration, m/s^2.

    Returns:
        Wavenumber k, rad/m, converged by Newton iteration to 1e-12 relative.

    The initial guess is the explicit approximation of Fenton & McKee (1990),
    k0 = (omega^2/g) / tanh((omega sqrt(h/g))^(3/2))^(2/3), accurate to ~1.5 % for all kh,
    so Newton converges in a few iterations.
    """
    period = float(period)
    depth = float(depth)
    g = float(g)
    if not (period > 0.0 and depth > 0.0 and g > 0.0):
        raise ValueError(f"period, depth and g must be positive (got {period}, {depth}, {g})")
    omega = 2.0 * math.pi / period
    k_deep = omega * omega / g
    k = k_deep / math.tanh((omega * math.sqrt(depth / g)) ** 1.5) ** (2.0 / 3.0)
    for _ in range(100):
        kh = k * depth
        th = math.tanh(kh)
        f = g * k * th - omega * omega
        # d/dk [g k tanh(kh)] = g (tanh kh + kh sech^2 kh); sech^2 = 1 - tanh^2 (no overflow)
        df = g * (th + kh * (1.0 - th * th))
        step = f / df
        k -= step
        if abs(step) <= 1e-12 * abs(k):
            break
    else:  # pragma: no cover - Newton from this guess always converges
        raise RuntimeError("wavenumber: Newton iteration did not converge")
    return k


def _x_over_sinh(x: ArrayLike) -> np.ndarray:
    """x / sinh x for x > 0 without overflow: 2 x e^-x / (1 - e^-2x)."""
    x = np.asarray(x, dtype=float)
    return 2.0 * x * np.exp(-x) / -np.expm1(-2.0 * x)


def _csch(x: ArrayLike) -> np.ndarray:
    """1 / sinh x for x > 0 without overflow."""
    x = np.asarray(x, dtype=float)
    return 2.0 * np.exp(-x) / -np.expm1(-2.0 * x)


def _sech(x: ArrayLike) -> np.ndarray:
    """1 / cosh x without overflow."""
    x = np.abs(np.asarray(x, dtype=float))
    return 2.0 * np.exp(-x) / (1.0 + np.exp(-2.0 * x))


def biesel_piston(kh: ArrayLike) -> np.ndarray | float:
    """Biesel first-order piston transfer function H/S (wave height over stroke, peak to peak).

    H/S = 4 sinh^2 kh / (sinh 2kh + 2kh) = 2 tanh kh / (1 + 2kh / sinh 2kh) (the latter is
    evaluated: no overflow in deep water). Limits: kh (shallow), 2 (deep). kh dimensionless.
    """
    kh = np.asarray(kh, dtype=float)
    out = 2.0 * np.tanh(kh) / (1.0 + _x_over_sinh(2.0 * kh))
    return out if out.ndim else float(out)


def biesel_flap(kh: ArrayLike) -> np.ndarray | float:
    """Biesel first-order transfer function H/S for a flap hinged at the bed.

    H/S = (4 sinh kh / kh)(kh sinh kh - cosh kh + 1) / (sinh 2kh + 2kh), S the stroke
    (peak to peak) at the still-water level; evaluated as
    (2/kh)(kh tanh kh - 1 + sech kh) / (1 + 2kh / sinh 2kh). Limits: kh/2 (shallow), 2 (deep).
    """
    kh = np.asarray(kh, dtype=float)
    num = kh * np.tanh(kh) - 1.0 + _sech(kh)
    out = (2.0 / kh) * num / (1.0 + _x_over_sinh(2.0 * kh))
    return out if out.ndim else float(out)


@dataclass(frozen=True)
class WaveCase:
    """A regular wave case and its derived linear / second-order quantities.

    Fields (SI): height H (m), period T (s), depth h (m), g (m/s^2). All other attributes are
    derived properties (the wavenumber is solved once and cached).
    """

    height: float
    period: float
    depth: float
    g: float = G_SEED

    def __post_init__(self) -> None:
        for name in ("height", "period", "depth", "g"):
            value = float(getattr(self, name))
            if not value > 0.0:
                raise ValueError(f"WaveCase.{name} must be positive, got {value}")
            object.__setattr__(self, name, value)

    # --- linear kinematics -------------------------------------------------------------
    @property
    def omega(self) -> float:
        """Angular frequency 2 pi / T, rad/s."""
        return 2.0 * math.pi / self.period

    @cached_property
    def k(self) -> float:
        """Wavenumber from the linear dispersion relation, rad/m."""
        return wavenumber(self.period, self.depth, g=self.g)

    @property
    def L(self) -> float:
        """Wavelength 2 pi / k, m."""
        return 2.0 * math.pi / self.k

    @property
    def kh(self) -> float:
        """Relative depth k h, dimensionless."""
        return self.k * self.depth

    @property
    def c(self) -> float:
        """Phase celerity omega / k, m/s."""
        return self.omega / self.k

    @property
    def cg(self) -> float:
        """Group velocity c (1 + 2kh / sinh 2kh) / 2, m/s."""
        return 0.5 * self.c * (1.0 + float(_x_over_sinh(2.0 * self.kh)))

    # --- wavemaker -----------------------------------------------------------------------
    @property
    def biesel_piston(self) -> float:
        """Piston transfer function H/S0 (first order, Biesel), dimensionless."""
        return float(biesel_piston(self.kh))

    @property
    def biesel_flap(self) -> float:
        """Bed-hinged flap transfer function H/S (S at SWL), dimensionless."""
        return float(biesel_flap(self.kh))

    @property
    def stroke_piston(self) -> float:
        """Piston stroke S0 = H / (H/S0), peak to peak, m."""
        return self.height / self.biesel_piston

    @property
    def stroke_flap(self) -> float:
        """Flap stroke at the still-water level, peak to peak, m."""
        return self.height / self.biesel_flap

    @property
    def m1(self) -> float:
        """Madsen's m1 = H / S0 (equal to the Biesel piston function), dimensionless."""
        return self.biesel_piston

    @property
    def madsen_x2(self) -> float:
        """Madsen (1971) second-harmonic piston amplitude X2, m.

        X2 = (H^2 / (32 h)) (3 cosh kh / sinh^3 kh - 2 / m1); the paddle signal is
        X(t) = (S0/2) sin(omega t) + X2 sin(2 omega t). Suppresses the free second harmonic.
        """
        kh = self.kh
        cosh_over_sinh3 = float(_csch(kh)) ** 2 / math.tanh(kh)
        return self.height**2 / (32.0 * self.depth) * (3.0 * cosh_over_sinh3 - 2.0 / self.m1)

    # --- Stokes second order -------------------------------------------------------------
    @property
    def a1(self) -> float:
        """First-harmonic elevation amplitude H/2, m."""
        return 0.5 * self.height

    @property
    def a2(self) -> float:
        """Stokes bound second-harmonic amplitude (k H^2/16)(3 coth^3 kh - coth kh), m."""
        coth = 1.0 / math.tanh(self.kh)
        return self.k * self.height**2 / 16.0 * (3.0 * coth**3 - coth)

    @property
    def crest(self) -> float:
        """Crest elevation max(a1 cos th + a2 cos 2th) = a1 + a2, m above SWL."""
        return self.a1 + self.a2

    @property
    def trough(self) -> float:
        """Trough elevation min(a1 cos th + a2 cos 2th), m (negative, below SWL).

        Equals a2 - a1 while a2 <= a1/4; beyond that the profile has a secondary crest in the
        trough and the minimum is -a2 - a1^2/(8 a2), at cos th = -a1/(4 a2).
        """
        a1, a2 = self.a1, self.a2
        if a2 <= 0.25 * a1:
            return a2 - a1
        return -a2 - a1 * a1 / (8.0 * a2)

    @property
    def surface_orbital_velocity(self) -> float:
        """Linear horizontal orbital velocity amplitude at SWL, a1 omega coth kh, m/s."""
        return self.a1 * self.omega / math.tanh(self.kh)

    @property
    def return_current(self) -> float:
        """Depth-uniform mean return current in a closed flume, -g H^2 / (8 c h), m/s."""
        return -self.g * self.height**2 / (8.0 * self.c * self.depth)

    # --- validity ------------------------------------------------------------------------
    @property
    def steepness(self) -> float:
        """Wave steepness H/L, dimensionless."""
        return self.height / self.L

    @property
    def relative_height(self) -> float:
        """Relative wave height H/h, dimensionless."""
        return self.height / self.depth

    @property
    def ursell(self) -> float:
        """Ursell number H L^2 / h^3, dimensionless."""
        return self.height * self.L**2 / self.depth**3

    @property
    def madsen_limit(self) -> float:
        """Ursell limit of Madsen's second-order theory, 8 pi^2 / 3 (about 26.32)."""
        return MADSEN_URSELL_LIMIT

    @property
    def miche_limit(self) -> float:
        """Miche breaking steepness 0.142 tanh kh, as H/L."""
        return MICHE_COEFF * math.tanh(self.kh)

    @property
    def mccowan_limit(self) -> float:
        """McCowan breaking limit 0.78, as H/h."""
        return MCCOWAN_LIMIT

    def as_dict(self) -> dict[str, float]:
        """All scalar quantities of the case as a plain dict (SI units), e.g. for logging."""
        names = (
            "height", "period", "depth", "g", "omega", "k", "L", "kh", "c", "cg",
            "biesel_piston", "biesel_flap", "stroke_piston", "stroke_flap", "madsen_x2",
            "a1", "a2", "crest", "trough", "surface_orbital_velocity", "return_current",
            "steepness", "relative_height", "ursell", "madsen_limit", "miche_limit",
            "mccowan_limit",
        )
        return {name: float(getattr(self, name)) for name in names}


def describe(height: float, period: float, depth: float, g: float = G_SEED) -> WaveCase:
    """Build a :class:`WaveCase` (H in m, T in s, h in m, g in m/s^2)."""
    return WaveCase(height=height, period=period, depth=depth, g=g)


def _check_order(order: int) -> int:
    if order not in (1, 2):
        raise ValueError(f"order must be 1 or 2, got {order!r}")
    return order


def piston_displacement(t: ArrayLike, case: WaveCase, order: int = 2) -> np.ndarray:
    """Piston paddle displacement X(t), m, about its mean position.

    X(t) = (S0/2) sin(omega t) [+ X2 sin(2 omega t) for order 2, Madsen 1971]. No ramp.

    Args:
        t: time, s, any shape.
        case: the wave case.
        order: 1 (Biesel) or 2 (Madsen).

    Returns:
        Array of the shape of ``t``.
    """
    _check_order(order)
    wt = case.omega * np.asarray(t, dtype=float)
    x = 0.5 * case.stroke_piston * np.sin(wt)
    if order == 2:
        x = x + case.madsen_x2 * np.sin(2.0 * wt)
    return x


def piston_velocity(t: ArrayLike, case: WaveCase, order: int = 2) -> np.ndarray:
    """Piston paddle velocity dX/dt, m/s (analytical derivative of :func:`piston_displacement`).

    Returns an array of the shape of ``t`` (s).
    """
    _check_order(order)
    w = case.omega
    wt = w * np.asarray(t, dtype=float)
    u = 0.5 * case.stroke_piston * w * np.cos(wt)
    if order == 2:
        u = u + 2.0 * w * case.madsen_x2 * np.cos(2.0 * wt)
    return u


def flap_stroke(case: WaveCase) -> float:
    """Stroke (peak to peak) at the still-water level of a bed-hinged flap, m: H / (H/S)_flap."""
    return case.stroke_flap


def max_paddle_travel(amp1: float, amp2: float = 0.0, correction: float = 0.0) -> float:
    """Largest paddle excursion (m) from its mean face: first- and second-harmonic amplitudes
    ``amp1``, ``amp2`` (m, at stroke gain 1) at gain 1.5 (room for calibration; the second
    harmonic scales with the gain squared), plus ``correction`` (m), the active absorption's
    largest displacement."""
    return 1.5 * amp1 + 2.25 * abs(amp2) + correction


def standing_wave_velocity(x: ArrayLike, z: ArrayLike, amplitude: float, k: float, depth: float,
                           g: float = G_SEED) -> tuple[np.ndarray, np.ndarray]:
    """Linear standing wave's velocity (u, w) in m/s at its zero crossing (eta = 0 everywhere).

    eta(x, t) = a cos(k x) sin(omega t), omega^2 = g k tanh(k h); at t = 0:
    u = -(a g k / omega) cosh(k (z + h)) / cosh(k h) sin(k x),
    w = (a g k / omega) sinh(k (z + h)) / cosh(k h) cos(k x),
    x (m) from the left wall (k = n pi / L for mode n of a tank of length L), z (m) from the
    still water level (bed at z = -h). The field is a potential flow: divergence-free, w = 0 at
    the bed, u = 0 at x = 0 and L, and w = d eta / dt at the surface.
    """
    omega = math.sqrt(g * k * math.tanh(k * depth))
    amp = amplitude * g * k / omega / math.cosh(k * depth)
    x = np.asarray(x, dtype=float)
    zb = np.asarray(z, dtype=float) + depth
    return -amp * np.cosh(k * zb) * np.sin(k * x), amp * np.sinh(k * zb) * np.cos(k * x)


def stokes2_elevation(x: ArrayLike, t: ArrayLike, case: WaveCase, order: int = 2) -> np.ndarray:
    """Free-surface elevation eta(x, t), m above SWL, Stokes first or second order.

    eta = a1 cos(theta) [+ a2 cos(2 theta)], theta = k x - omega t.

    Args:
        x: distance from the paddle's mean face, m; broadcasts with ``t``.
        t: time, s.
        case: the wave case.
        order: 1 (linear) or 2 (Stokes II).
    """
    _check_order(order)
    theta = case.k * np.asarray(x, dtype=float) - case.omega * np.asarray(t, dtype=float)
    eta = case.a1 * np.cos(theta)
    if order == 2:
        eta = eta + case.a2 * np.cos(2.0 * theta)
    return eta


def stokes2_velocity(
    x: ArrayLike, z: ArrayLike, t: ArrayLike, case: WaveCase, order: int = 2
) -> tuple[np.ndarray, np.ndarray]:
    """Orbital velocity (u, w), m/s, Stokes first or second order (no return current).

    u = a1 omega cosh k(h+z)/sinh kh cos th + (3/4)(pi H/L)^2 c cosh 2k(h+z)/sinh^4 kh cos 2th
    w = a1 omega sinh k(h+z)/sinh kh sin th + (3/4)(pi H/L)^2 c sinh 2k(h+z)/sinh^4 kh sin 2th
    with theta = k x - omega t.

    Args:
        x: distance from the paddle, m.
        z: vertical coordinate, m, z = 0 at SWL, bed at z = -h (values above SWL are
            evaluated by extrapolation, as is usual for Stokes theory).
        t: time, s. ``x``, ``z`` and ``t`` broadcast together.
        case: the wave case.
        order: 1 or 2.

    Returns:
        (u, w), each of the broadcast shape.
    """
    _check_order(order)
    k, h, w_ = case.k, case.depth, case.omega
    x = np.asarray(x, dtype=float)
    zeta = k * (h + np.asarray(z, dtype=float))
    theta = k * x - w_ * np.asarray(t, dtype=float)
    sh = math.sinh(case.kh)
    amp1 = case.a1 * w_ / sh
    u = amp1 * np.cosh(zeta) * np.cos(theta)
    w = amp1 * np.sinh(zeta) * np.sin(theta)
    if order == 2:
        amp2 = 0.75 * (math.pi * case.height / case.L) ** 2 * case.c / sh**4
        u = u + amp2 * np.cosh(2.0 * zeta) * np.cos(2.0 * theta)
        w = w + amp2 * np.sinh(2.0 * zeta) * np.sin(2.0 * theta)
    return u, w


def madsen_ok(case: WaveCase) -> bool:
    """True when the Ursell number is below Madsen's limit 8 pi^2/3 (second-order theory holds)."""
    return case.ursell < MADSEN_URSELL_LIMIT


def validity(case: WaveCase) -> list[str]:
    """Human-readable warnings / violations of the theory's validity; empty when all hold.

    Checks: Miche (H/L < 0.142 tanh kh), McCowan (H/h < 0.78), Madsen / Ursell
    (H L^2/h^3 < 8 pi^2/3) and the Stokes II profile (a2 < a1/4, no secondary crest).
    """
    msgs: list[str] = []
    if case.steepness >= case.miche_limit:
        msgs.append(
            f"Miche breaking: H/L = {case.steepness:.4g} >= 0.142 tanh kh = "
            f"{case.miche_limit:.4g}"
        )
    if case.relative_height >= MCCOWAN_LIMIT:
        msgs.append(f"McCowan breaking: H/h = {case.relative_height:.4g} >= {MCCOWAN_LIMIT}")
    if not madsen_ok(case):
        msgs.append(
            f"Madsen/Ursell: Ursell H L^2/h^3 = {case.ursell:.4g} >= 8 pi^2/3 = "
            f"{MADSEN_URSELL_LIMIT:.4g}; second-order piston theory (and Stokes II) invalid, "
            "use cnoidal / stream-function theory"
        )
    if case.a2 >= 0.25 * case.a1:
        msgs.append(
            f"Stokes II: a2/a1 = {case.a2 / case.a1:.4g} >= 1/4; the second-order profile "
            "develops a secondary crest in the trough"
        )
    return msgs


def check_breaking(case: WaveCase) -> None:
    """Raise ValueError naming the criterion (Miche or McCowan) if the wave would break.

    Miche: H/L >= 0.142 tanh kh; McCowan: H/h >= 0.78.
    """
    problems = []
    if case.steepness >= case.miche_limit:
        problems.append(
            f"Miche limit exceeded: H/L = {case.steepness:.4g} >= 0.142 tanh kh = "
            f"{case.miche_limit:.4g}"
        )
    if case.relative_height >= MCCOWAN_LIMIT:
        problems.append(
            f"McCowan limit exceeded: H/h = {case.relative_height:.4g} >= {MCCOWAN_LIMIT}"
        )
    if problems:
        raise ValueError("breaking wave: " + "; ".join(problems))


def free_second_harmonic_beat_length(case: WaveCase) -> float:
    """Beat length 2 pi / |k2 - 2k|, m, of a spurious free second harmonic against the bound one.

    k2 solves 4 omega^2 = g k2 tanh(k2 h) (the free wave at 2 omega, period T/2).
    """
    k2 = wavenumber(0.5 * case.period, case.depth, g=case.g)
    return 2.0 * math.pi / abs(k2 - 2.0 * case.k)


def evanescent_wavenumbers(case: WaveCase, n_modes: int = 400) -> np.ndarray:
    """Wavenumbers k_n (n_modes,), 1/m, of the evanescent modes: omega^2 = -g k_n tan(k_n h).

    The n-th root has k_n h in ((n - 1/2) pi, n pi); found by bisection (60 halvings).
    """
    w2h = case.omega**2 * case.depth / case.g
    n = np.arange(1, n_modes + 1, dtype=float)
    lo, hi = (n - 0.5) * np.pi + 1e-12, n * np.pi - 1e-12
    for _ in range(60):  # f(q) = q tan q + omega^2 h / g rises from -inf to w2h on (lo, hi)
        mid = 0.5 * (lo + hi)
        neg = mid * np.tan(mid) + w2h < 0.0
        lo, hi = np.where(neg, mid, lo), np.where(neg, hi, mid)
    return 0.5 * (lo + hi) / case.depth


def piston_near_field(case: WaveCase, x: ArrayLike, n_modes: int = 400
                      ) -> tuple[np.ndarray, np.ndarray]:
    """Linear elevation in front of a piston paddle, with its evanescent modes (Havelock 1929).

    For a paddle moving harmonically at the case's frequency with displacement X(t) and velocity
    U(t) = dX/dt (uniform over the depth), the first-order elevation at distance ``x`` (m, from
    the paddle's mean face; any shape) is eta(x, t) = alpha(x) U(t) + beta(x) X(t), with

        alpha = (F / omega) cos(k x),
        beta = F sin(k x) - (omega^2 / g) sum_n sin(k_n h) cos(k_n h) / (k_n^2 N_n) e^{-k_n x},

    F = H/S0 the Biesel piston function and N_n = (2 k_n h + sin 2 k_n h) / (4 k_n). The first
    terms are the progressive wave (H/2) cos(k x - omega t) for X = (S0/2) sin(omega t); the sum
    is the local standing field, in phase with the displacement (a piston pushed forward raises
    the water in front of it), decaying over about h/pi. Returns (alpha (s), beta (-)).
    """
    x = np.asarray(x, dtype=float)
    f = case.biesel_piston
    w = case.omega
    alpha = (f / w) * np.cos(case.k * x)
    kn = evanescent_wavenumbers(case, n_modes)
    q = kn * case.depth
    norm = (2.0 * q + np.sin(2.0 * q)) / (4.0 * kn)
    coef = -(w**2 / case.g) * np.sin(q) * np.cos(q) / (kn**2 * norm)
    beta = f * np.sin(case.k * x) + np.sum(
        coef * np.exp(-np.multiply.outer(x, kn)), axis=-1)
    return alpha, beta
