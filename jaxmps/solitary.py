"""Solitary waves: the first-order (Boussinesq) wave and Goring's (1978) piston path.

Owns the closed-form solitary wave the flume is compared against (REFERENCE.md section 16), the
piston trajectory that generates it, tabulated once at setup for the traced paddle signal
(``wavemaker.signal = 'solitary'`` in :mod:`jaxmps.wavemaker`), and the crest and pulse-arrival
measurements of a gauge record; must not touch JAX, particles or scenes (numpy only; the scene
layer builds a :class:`Solitary` from ``wave.height`` and the simulated ``flume.depth``).

Coordinates and units (SI: m, s, m/s): x from the paddle's mean face, positive towards the
waves; z up with z = 0 at the bed, so the still water is at z = h; t from the start of the
paddle's motion.

Theory (first order, Boussinesq; Goring 1978, REFERENCE 16), epsilon = H/h:

* eta(x, t) = H sech^2(K (x - c t - x0)), K = sqrt(3 H / (4 h^3)) (1/m),
* c = sqrt(g (h + H)) (m/s): the celerity Goring's paddle uses and the one this module calls
  ``c``. The third-order celerity c^2 = g h (1 + eps - eps^2/20 - 3 eps^3/70) (Grimshaw 1971;
  Fenton 1972) is :func:`celerity_third_order`; it is not in REFERENCE 16 (its coefficients
  are the solitary limit of Fenton's series as recalled, checked against the m -> 1 limit of a
  public fifth-order cnoidal code) and serves only as a second reference for the measured
  celerity (0.2 % below sqrt(g (h + H)) at eps = 0.3),
* the depth-averaged velocity u = c eta / (h + eta) (m/s), from mass conservation of a wave of
  permanent form, and the volume per metre of width 2 H / K (m^2).

Goring's piston: the paddle moves with the water, dX/dt = c eta(X, t) / (h + eta(X, t)).
With theta = K (c t - X - lambda) this is dX/dtheta = eta / (K h), solved exactly:
X = (H / (K h)) (tanh theta + tanh K lambda), the infinite stroke 2 H / (K h) =
sqrt(16 H h / 3). A finite generation runs over theta in [-theta_b, theta_b]
(:data:`THETA_EDGE`) and follows the law for the wave lowered by its edge value,
eta_b = H (sech^2 theta - sech^2 theta_b), so that the paddle starts at rest at X = 0 and ends
at rest at X = S:

    X(theta) = (H / (K h)) [tanh theta + tanh theta_b - (theta + theta_b) sech^2 theta_b],
    t(theta) = (theta / K + lambda + X(theta)) / c,  lambda = theta_b / K,
    dX/dt = c eta_b / (h + eta_b),

S = (2 H / (K h)) (tanh theta_b - theta_b sech^2 theta_b) (0.25 % under sqrt(16 H h / 3) at
theta_b = 4.5), duration T = (2 / (K c)) (theta_b + eps (tanh theta_b - theta_b sech^2
theta_b)) (Goring's (2/(K c)) (3.8 + H/h) with 3.8 -> theta_b). X(t) at given times is the
root of the implicit relation theta + K X(theta) = K (c t - lambda), found by Newton's method
(the derivative 1 + eps (sech^2 theta - sech^2 theta_b) >= 1). The generated crest passes the
paddle when theta = 0, at t0 = (lambda + S / 2) / c, and the theory's wave is
eta(x, t) = H sech^2(K (x - c t + lambda)) (x0 = -lambda).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

__all__ = [
    "MAX_RELATIVE_HEIGHT",
    "THETA_EDGE",
    "Solitary",
    "celerity_third_order",
    "crest",
    "crests",
    "pulse",
]

THETA_EDGE: float = 4.5
"""theta_b: the generation covers K (c t - X - lambda) in [-theta_b, theta_b]. At 4.5 the
stroke is 0.25 % under the infinite stroke sqrt(16 H h / 3) and the paddle law is changed by
sech^2(4.5) = 4.9e-4 of the crest's elevation (Goring's 3.8 would change it by 2e-3 and the
stroke by 0.9 % with the same start and end at rest)."""

MAX_RELATIVE_HEIGHT: float = 0.6
"""The largest H/h the scene accepts: first-order theory is poor beyond it (McCowan's
breaking limit is 0.78)."""


def _sech2(x: ArrayLike) -> np.ndarray:
    """sech^2 x without overflow (x any float array)."""
    a = np.exp(-2.0 * np.abs(np.asarray(x, float)))
    return 4.0 * a / (1.0 + a) ** 2


def celerity_third_order(height: float, depth: float, g: float = 9.807) -> float:
    """Third-order solitary-wave celerity (m/s): c^2 = g h (1 + eps - eps^2/20 - 3 eps^3/70),
    eps = H/h (Grimshaw 1971; Fenton 1972; see the module docstring for its provenance)."""
    e = height / depth
    return math.sqrt(g * depth * (1.0 + e - e**2 / 20.0 - 3.0 * e**3 / 70.0))


@dataclass(frozen=True)
class Solitary:
    """A first-order solitary wave of height H (m) on depth h (m) under gravity g (m/s^2), and
    Goring's piston path that generates it over theta in [-theta_edge, theta_edge]."""

    height: float
    depth: float
    g: float = 9.807
    theta_edge: float = THETA_EDGE

    def __post_init__(self) -> None:
        for name in ("height", "depth", "g", "theta_edge"):
            value = float(getattr(self, name))
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"Solitary.{name} must be positive and finite, got {value}")
            object.__setattr__(self, name, value)

    # --- the wave ------------------------------------------------------------------------
    @property
    def eps(self) -> float:
        """H/h (-)."""
        return self.height / self.depth

    @property
    def K(self) -> float:
        """Decay rate K = sqrt(3 H / (4 h^3)) (1/m)."""
        return math.sqrt(3.0 * self.height / (4.0 * self.depth**3))

    @property
    def c(self) -> float:
        """Celerity c = sqrt(g (h + H)) (m/s): Goring's, first order in H/h."""
        return math.sqrt(self.g * (self.depth + self.height))

    @property
    def c_third_order(self) -> float:
        """Third-order celerity (m/s), :func:`celerity_third_order`."""
        return celerity_third_order(self.height, self.depth, self.g)

    @property
    def volume(self) -> float:
        """Volume above the still water per metre of width, integral of eta dx = 2 H / K
        (m^2)."""
        return 2.0 * self.height / self.K

    @property
    def u_max(self) -> float:
        """Largest depth-averaged velocity (at the crest) and paddle speed, c H / (h + H)
        (m/s)."""
        return self.c * self.height / (self.depth + self.height)

    @property
    def half_length(self) -> float:
        """Distance (m) from the crest to where eta = H / 100: arccosh(10) / K."""
        return math.acosh(10.0) / self.K

    @property
    def lam(self) -> float:
        """lambda = theta_edge / K (m): the theory's crest is at x = c t - lambda."""
        return self.theta_edge / self.K

    def elevation(self, x: ArrayLike, t: ArrayLike) -> np.ndarray:
        """eta(x, t) = H sech^2(K (x - c t + lambda)) (m); x (m) and t (s) broadcast."""
        x, t = np.asarray(x, float), np.asarray(t, float)
        return self.height * _sech2(self.K * (x - self.c * t + self.lam))

    def velocity(self, x: ArrayLike, t: ArrayLike) -> np.ndarray:
        """Depth-averaged horizontal velocity u = c eta / (h + eta) (m/s) of the theory's wave."""
        eta = self.elevation(x, t)
        return self.c * eta / (self.depth + eta)

    def crest_time(self, x: ArrayLike) -> np.ndarray:
        """Time (s) at which the theory's crest passes x (m): (x + lambda) / c."""
        return (np.asarray(x, float) + self.lam) / self.c

    # --- Goring's piston ------------------------------------------------------------------
    @property
    def _edge(self) -> float:
        """sech^2 theta_b (-)."""
        return float(_sech2(self.theta_edge))

    def _x_of_theta(self, theta: np.ndarray) -> np.ndarray:
        """X (m) at the paddle phase theta (-), theta in [-theta_b, theta_b]."""
        tb = self.theta_edge
        return self.height / (self.K * self.depth) * (
            np.tanh(theta) + math.tanh(tb) - (theta + tb) * self._edge)

    def _t_of_theta(self, theta: np.ndarray) -> np.ndarray:
        """Time (s) at the paddle phase theta."""
        return (theta / self.K + self.lam + self._x_of_theta(theta)) / self.c

    @property
    def stroke(self) -> float:
        """The paddle's stroke S (m): X at the end of the generation."""
        return float(self._x_of_theta(np.asarray(self.theta_edge)))

    @property
    def stroke_infinite(self) -> float:
        """Goring's closed-form stroke of an endless generation, 2 H / (K h) =
        sqrt(16 H h / 3) (m)."""
        return math.sqrt(16.0 * self.height * self.depth / 3.0)

    @property
    def duration(self) -> float:
        """Duration T (s) of the paddle's motion: from rest at X = 0 (t = 0) to rest at
        X = S."""
        return float(self._t_of_theta(np.asarray(self.theta_edge)))

    @property
    def crest_at_paddle(self) -> float:
        """Time t0 (s) at which the generated crest leaves the paddle (theta = 0), when the
        paddle is at S / 2."""
        return float(self._t_of_theta(np.asarray(0.0)))

    def paddle_phase(self, t: ArrayLike, tol: float = 1e-13, max_iter: int = 60
                     ) -> np.ndarray:
        """theta(t) (-): the root of theta + K X(theta) = K (c t - lambda) by Newton's method,
        clipped to [-theta_b, theta_b] (the paddle rests before and after its motion)."""
        t = np.asarray(t, float)
        tb, e, edge = self.theta_edge, self.eps, self._edge
        rhs = self.K * (self.c * t - self.lam)
        # theta + eps tanh theta - eps theta edge = rhs - eps (tanh tb - tb edge)
        target = rhs - e * (math.tanh(tb) - tb * edge)
        theta = np.clip(target / (1.0 - e * edge), -tb, tb)
        for _ in range(max_iter):
            f = theta + e * (np.tanh(theta) - theta * edge) - target
            step = f / (1.0 + e * (_sech2(theta) - edge))
            theta = np.clip(theta - step, -tb, tb)
            if np.all(np.abs(step) < tol):
                break
        return theta

    def paddle(self, t: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Paddle displacement X (m) and velocity dX/dt (m/s) at times t (s), any shape: 0 and
        0 before the motion, S and 0 after it."""
        t = np.asarray(t, float)
        theta = self.paddle_phase(t)
        s = self.height * (_sech2(theta) - self._edge)
        u = np.where((t > 0.0) & (t < self.duration), self.c * s / (self.depth + s), 0.0)
        x = np.where(t <= 0.0, 0.0, np.where(t >= self.duration, self.stroke,
                                               self._x_of_theta(theta)))
        return x, u

    def paddle_table(self, dt: float, min_points: int = 2000
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The paddle path tabulated for the traced signal: times (s), X (m), dX/dt (m/s),
        shape (M,), at t_j = j dt / m (m the smallest whole number giving at least
        ``min_points`` points over the motion), from 0 to past the end of the motion: every
        time step k dt is a node, so the interpolated signal is exact at the step's times."""
        if not dt > 0.0:
            raise ValueError(f"dt: {dt!r} s; allowed: > 0")
        sub = max(1, math.ceil(min_points * dt / self.duration))
        h = dt / sub
        n = math.ceil(self.duration / h) + 2
        t = np.arange(n + 1) * h
        x, u = self.paddle(t)
        return t, x, u


def crest(t: np.ndarray, eta: np.ndarray, half_width: int = 3) -> tuple[float, float]:
    """The crest of a gauge record: (time s, elevation m) of the parabola fitted by least
    squares to the 2 half_width + 1 samples around the largest sample of ``eta`` (shape (T,),
    m) at times ``t`` (shape (T,), s, uniform). The fit is refused (ValueError) when the
    largest sample is within ``half_width`` samples of the record's ends."""
    t, eta = np.asarray(t, float), np.asarray(eta, float)
    i = int(np.argmax(eta))
    if i < half_width or i > len(eta) - 1 - half_width:
        raise ValueError(f"crest: the largest sample (t = {t[i]:.4g} s) is at the record's "
                         "edge; the crest did not pass within the record")
    sl = slice(i - half_width, i + half_width + 1)
    tau = t[sl] - t[i]
    a, b, c0 = np.polyfit(tau, eta[sl], 2)
    if a >= 0.0:  # not a peak: take the sample
        return float(t[i]), float(eta[i])
    tau_c = float(np.clip(-b / (2.0 * a), tau[0], tau[-1]))
    return float(t[i] + tau_c), float(c0 + b * tau_c + a * tau_c**2)


PULSE_LEVEL = 0.5
"""The part of a gauge record :func:`pulse` fits: the contiguous samples around the largest one
that stand above this fraction of it (the pulse's top half)."""


def pulse(t: np.ndarray, eta: np.ndarray, level: float = PULSE_LEVEL,
          iterations: int = 30) -> tuple[float, float, float]:
    """The whole pulse of a gauge record: (centre s, amplitude m, rate 1/s) of the least-squares
    fit eta ~ A sech^2(w (t - t_c)) to the contiguous samples around the largest sample of
    ``eta`` (shape (T,), m; times ``t`` (T,) s) that exceed ``level`` times it.

    The crest of :func:`crest` reads seven samples at the top; on a particle record whose flat
    top carries noise of a few per cent of H it can jump by a tenth of a second between
    neighbouring gauges. This fit weighs the whole top half of the pulse, both flanks, so its
    centre is the arrival of the pulse. Gauss-Newton from the centroid of the top half; refused
    (ValueError) when the top half reaches the record's ends or holds fewer than 5 samples."""
    t, eta = np.asarray(t, float), np.asarray(eta, float)
    if not np.all(np.isfinite(eta)):
        raise ValueError("pulse: the record holds non-finite samples")
    i = int(np.argmax(eta))
    top = eta[i]
    if not top > 0.0:
        raise ValueError("pulse: the record has no positive elevation")
    lo, hi = i, i
    while lo > 0 and eta[lo - 1] > level * top:
        lo -= 1
    while hi < len(eta) - 1 and eta[hi + 1] > level * top:
        hi += 1
    if lo == 0 or hi == len(eta) - 1:
        raise ValueError(f"pulse: the top of the pulse (t = {t[i]:.4g} s) reaches the record's "
                         "edge; the pulse did not pass within the record")
    if hi - lo + 1 < 5:
        raise ValueError(f"pulse: only {hi - lo + 1} samples above {level:g} of the largest; "
                         "the record is too coarse for the pulse")
    ts, es = t[lo:hi + 1], eta[lo:hi + 1]
    wgt = es - level * top
    tc = float(np.sum(ts * wgt) / np.sum(wgt))
    amp = float(top)
    # sech^2(w tau) = level at the half-width of the selected samples
    rate = float(np.arccosh(1.0 / math.sqrt(level)) / (0.5 * (ts[-1] - ts[0])))
    p = np.array([tc, amp, rate])
    for _ in range(iterations):
        tau = ts - p[0]
        s2 = 1.0 / np.cosh(p[2] * tau) ** 2
        th = np.tanh(p[2] * tau)
        r = es - p[1] * s2
        jac = np.stack([2.0 * p[1] * p[2] * s2 * th, s2, -2.0 * p[1] * tau * s2 * th], axis=1)
        step, *_ = np.linalg.lstsq(jac, r, rcond=None)
        p = p + step
        if abs(step[0]) < 1e-9 and abs(step[1]) < 1e-9 * abs(p[1]):
            break
    if not (ts[0] <= p[0] <= ts[-1] and p[1] > 0.0 and p[2] > 0.0):
        raise ValueError(f"pulse: the sech^2 fit left the pulse (t_c = {p[0]:.4g} s, "
                         f"A = {p[1]:.3g} m, w = {p[2]:.3g} 1/s)")
    return float(p[0]), float(p[1]), float(p[2])


def _line(wave: Solitary, used: list[dict], key: str) -> dict | None:
    if len(used) < 2:
        return None
    slope, _ = np.polyfit([r[key] for r in used], [r["x"] for r in used], 1)
    return {"celerity": float(slope), "celerity_error": float(slope / wave.c - 1.0),
            "celerity_error_third_order": float(slope / wave.c_third_order - 1.0),
            "gauges": len(used), "x_range": [used[0]["x"], used[-1]["x"]]}


def crests(wave: Solitary, x: ArrayLike, t: np.ndarray, eta: np.ndarray,
           fit_from: float = 0.0) -> dict:
    """Crests of gauge records against the theory of ``wave``.

    ``x`` (G,) m: the gauges; ``t`` (T,) s; ``eta`` (T, G) m. Returns ``gauges``: per gauge x,
    t_crest (s, :func:`crest`), t_theory (s, :meth:`Solitary.crest_time`), height (m, the
    crest's elevation), height_error (relative to H), or a note where no crest passed; and
    ``fit``: the celerity (m/s) of the least-squares line x = c t + b through the crests of
    the gauges at x >= ``fit_from`` (m), its error relative to sqrt(g (h + H)) and to the
    third-order celerity, and the number of gauges (None with fewer than two).

    Each gauge also carries the whole pulse of :func:`pulse`: t_pulse (s), height_pulse (m,
    its fitted amplitude) and height_pulse_error, or pulse_note where the fit is refused; and
    ``fit_pulse`` is the same line through the pulse centres (the arrival of the whole pulse,
    less sensitive to noise on a flat crest than the crest's sample maximum)."""
    x = np.atleast_1d(np.asarray(x, float))
    eta = np.asarray(eta, float).reshape(len(t), len(x))
    rows: list[dict] = []
    for g, xg in enumerate(x):
        try:
            tc, hc = crest(t, eta[:, g])
        except ValueError as err:
            rows.append({"x": float(xg), "t_crest": None, "height": None, "note": str(err),
                         "t_pulse": None})
            continue
        row = {"x": float(xg), "t_crest": tc, "t_theory": float(wave.crest_time(xg)),
               "height": hc, "height_error": hc / wave.height - 1.0}
        try:
            tp, hp, _ = pulse(t, eta[:, g])
            row.update(t_pulse=tp, height_pulse=hp, height_pulse_error=hp / wave.height - 1.0)
        except ValueError as err:
            row.update(t_pulse=None, pulse_note=str(err))
        rows.append(row)
    used = [r for r in rows if r["t_crest"] is not None and r["x"] >= fit_from]
    used_p = [r for r in used if r["t_pulse"] is not None]
    return {"gauges": rows, "fit": _line(wave, used, "t_crest"),
            "fit_pulse": _line(wave, used_p, "t_pulse")}
