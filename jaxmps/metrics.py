"""Post-processing metrics for wave-gauge time series (plain numpy).

This module owns the scores of REFERENCE.md section 10: Pearson R and RMSE over a time window,
zero-down-crossing wave heights and periods, least-squares harmonic fits, and reflection analysis
by the two-gauge (Goda & Suzuki 1976) and least-squares three-gauge (Mansard & Funke 1980)
methods. All inputs are 1-D numpy arrays (or anything ``np.asarray`` accepts); units are SI
(t in s, elevation in m, x in m, k in rad/m, omega in rad/s).

Phase convention (shared with :mod:`jaxmps.wavetheory`): waves are written with
theta = k x - omega t, x positive away from the paddle. At one frequency a gauge series is
represented by its complex amplitude Z, eta(t) = Re[Z exp(+i omega t)]; an incident wave
a_I cos(k x - omega t + e_I) then has Z = A exp(-i k x) with A = a_I exp(-i e_I), and a reflected
wave a_R cos(k x + omega t + e_R) has Z = B exp(+i k x) with B = a_R exp(+i e_R).
"""

from __future__ import annotations

import math
import warnings

import numpy as np
from numpy.typing import ArrayLike

__all__ = [
    "gauge_scores",
    "harmonic_fit",
    "incident_decay_fit",
    "mean_wave_height",
    "mean_wave_period",
    "pearson_r",
    "reflection_three_gauge",
    "reflection_two_gauge",
    "rmse",
    "window_mask",
    "zero_down_crossing_heights",
    "zero_down_crossing_times",
]


def _pair_1d(a: ArrayLike, b: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    if a.ndim != 1 or a.shape != b.shape:
        raise ValueError(f"expected two 1-D arrays of equal length, got {a.shape} and {b.shape}")
    if a.size == 0:
        raise ValueError("empty arrays")
    return a, b


def pearson_r(a: ArrayLike, b: ArrayLike) -> float:
    """Pearson correlation of two 1-D arrays of shape (n,); nan if either is constant."""
    a, b = _pair_1d(a, b)
    da = a - a.mean()
    db = b - b.mean()
    denom = math.sqrt(float(np.dot(da, da)) * float(np.dot(db, db)))
    if denom == 0.0:
        return float("nan")
    return float(np.dot(da, db) / denom)


def rmse(a: ArrayLike, b: ArrayLike) -> float:
    """Root-mean-square difference of two 1-D arrays of shape (n,), in their units."""
    a, b = _pair_1d(a, b)
    return float(np.sqrt(np.mean((a - b) ** 2)))


def window_mask(t: ArrayLike, t0: float, t1: float) -> np.ndarray:
    """Boolean mask, shape of ``t``, selecting samples with t0 <= t <= t1 (s, both inclusive)."""
    t = np.asarray(t, dtype=float)
    if t1 < t0:
        raise ValueError(f"window end {t1} before start {t0}")
    return (t >= t0) & (t <= t1)


def _prepare_series(t: ArrayLike, eta: ArrayLike, remove_mean: bool) -> tuple[np.ndarray, ...]:
    t, eta = _pair_1d(t, eta)
    if t.size > 1 and np.any(np.diff(t) <= 0.0):
        raise ValueError("t must be strictly increasing")
    if remove_mean:
        eta = eta - eta.mean()
    return t, eta


def _down_crossings(t: np.ndarray, e: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Indices i with e[i] >= 0 > e[i+1], and the linearly interpolated crossing times."""
    idx = np.nonzero((e[:-1] >= 0.0) & (e[1:] < 0.0))[0]
    e0, e1 = e[idx], e[idx + 1]
    tc = t[idx] + (t[idx + 1] - t[idx]) * e0 / (e0 - e1)
    return idx, tc


def _parabolic_peak(t: np.ndarray, e: np.ndarray, m: int) -> float:
    """Extremum of the parabola through samples m-1, m, m+1 (any spacing); e[m] at the ends."""
    if m <= 0 or m >= e.size - 1:
        return float(e[m])
    x0, x2 = t[m - 1] - t[m], t[m + 1] - t[m]
    y0, y1, y2 = e[m - 1] - e[m], 0.0, e[m + 1] - e[m]
    det = x0 * x2 * (x0 - x2)
    a = (y0 * x2 - y2 * x0) / det
    b = (y2 * x0 * x0 - y0 * x2 * x2) / det
    if a == 0.0:
        return float(e[m])
    xv = -b / (2.0 * a)
    if not (x0 <= xv <= x2):
        return float(e[m])
    return float(e[m] + y1 - b * b / (4.0 * a))


def zero_down_crossing_times(
    t: ArrayLike, eta: ArrayLike, remove_mean: bool = True
) -> np.ndarray:
    """Times (s) of the zero down-crossings of ``eta`` (shape (n,)), linearly interpolated.

    A down-crossing is between samples i and i+1 with eta[i] >= 0 > eta[i+1] (after removing
    the mean when ``remove_mean``). Returns shape (n_crossings,).
    """
    t, e = _prepare_series(t, eta, remove_mean)
    return _down_crossings(t, e)[1]


def zero_down_crossing_heights(
    t: ArrayLike, eta: ArrayLike, remove_mean: bool = True, refine: bool = True
) -> np.ndarray:
    """Heights (m) of the individual waves between successive zero down-crossings.

    Args:
        t: sample times, s, shape (n,), strictly increasing (need not be uniform).
        eta: elevation, m, shape (n,).
        remove_mean: subtract the series mean first (the zero line is then the mean level).
        refine: refine each wave's crest and trough by a 3-point parabola through the extreme
            sample and its neighbours (removes the O((omega dt)^2) sampling bias).

    Returns:
        Array of shape (n_crossings - 1,): crest minus trough of each complete wave; only waves
        bounded by two down-crossings are counted (partial waves at the ends are dropped).
    """
    t, e = _prepare_series(t, eta, remove_mean)
    idx, _ = _down_crossings(t, e)
    heights = np.empty(max(idx.size - 1, 0))
    for j in range(idx.size - 1):
        lo, hi = idx[j] + 1, idx[j + 1] + 1  # samples strictly inside the wave, both crossings
        seg = e[lo:hi]
        m_max = lo + int(np.argmax(seg))
        m_min = lo + int(np.argmin(seg))
        if refine:
            crest = _parabolic_peak(t, e, m_max)
            trough = _parabolic_peak(t, e, m_min)
        else:
            crest, trough = float(e[m_max]), float(e[m_min])
        heights[j] = crest - trough
    return heights


def mean_wave_height(
    t: ArrayLike, eta: ArrayLike, remove_mean: bool = True, refine: bool = True
) -> float:
    """Mean zero-down-crossing wave height, m; nan if no complete wave (see
    :func:`zero_down_crossing_heights` for the arguments)."""
    h = zero_down_crossing_heights(t, eta, remove_mean=remove_mean, refine=refine)
    return float(h.mean()) if h.size else float("nan")


def mean_wave_period(t: ArrayLike, eta: ArrayLike, remove_mean: bool = True) -> float:
    """Mean zero-down-crossing wave period, s; nan if fewer than two down-crossings."""
    tc = zero_down_crossing_times(t, eta, remove_mean=remove_mean)
    if tc.size < 2:
        return float("nan")
    return float((tc[-1] - tc[0]) / (tc.size - 1))


def harmonic_fit(
    t: ArrayLike, eta: ArrayLike, omega: float, n_harmonics: int = 2
) -> dict[str, object]:
    """Least-squares fit eta ~ mean + sum_n [a_n cos(n omega t) + b_n sin(n omega t)].

    Args:
        t: sample times, s, shape (n,).
        eta: elevation, m, shape (n,).
        omega: fundamental angular frequency, rad/s.
        n_harmonics: number of harmonics N >= 1.

    Returns:
        dict with (arrays of shape (N,), index 0 the fundamental):

        * ``mean`` (m), ``a`` and ``b`` (cos / sin coefficients, m);
        * ``amplitudes`` A_n = sqrt(a_n^2 + b_n^2) (m) and ``phases`` phi_n = atan2(b_n, a_n)
          (rad, in (-pi, pi]), so that each harmonic is A_n cos(n omega t - phi_n);
        * ``complex`` Z_n = a_n - i b_n, so each harmonic is Re[Z_n exp(i n omega t)];
        * ``height``: crest-to-trough height of the fitted periodic signal (m, over one period
          sampled at 2048 points), the harmonic-fit wave-height estimate;
          ``height_first``: 2 A_1 (m);
        * ``residual_rms`` (m) and ``fitted`` (shape (n,), the model at ``t``).
    """
    t, eta = _pair_1d(t, eta)
    if n_harmonics < 1:
        raise ValueError("n_harmonics must be >= 1")
    if t.size < 2 * n_harmonics + 1:
        raise ValueError("too few samples for the requested number of harmonics")
    n = np.arange(1, n_harmonics + 1)
    phase = omega * t[:, None] * n[None, :]
    design = np.concatenate([np.ones((t.size, 1)), np.cos(phase), np.sin(phase)], axis=1)
    coef, *_ = np.linalg.lstsq(design, eta, rcond=None)
    mean = float(coef[0])
    a = coef[1:1 + n_harmonics]
    b = coef[1 + n_harmonics:]
    fitted = design @ coef
    tau = np.linspace(0.0, 2.0 * math.pi, 2048, endpoint=False)
    one_period = np.cos(tau[:, None] * n) @ a + np.sin(tau[:, None] * n) @ b
    return {
        "mean": mean,
        "a": a,
        "b": b,
        "amplitudes": np.hypot(a, b),
        "phases": np.arctan2(b, a),
        "complex": a - 1j * b,
        "height": float(one_period.max() - one_period.min()),
        "height_first": float(2.0 * np.hypot(a[0], b[0])),
        "residual_rms": float(np.sqrt(np.mean((eta - fitted) ** 2))),
        "fitted": fitted,
    }


def _reflection_result(a_inc: complex, b_ref: complex, **extra: object) -> dict[str, object]:
    ai, ar = abs(a_inc), abs(b_ref)
    out: dict[str, object] = {
        "Kr": ar / ai if ai > 0.0 else float("nan"),
        "a_incident": ai,
        "a_reflected": ar,
        "A": a_inc,
        "B": b_ref,
        "phase": float(np.angle(b_ref / a_inc)) if ai > 0.0 else float("nan"),
    }
    out.update(extra)
    return out


def reflection_two_gauge(
    t: ArrayLike,
    eta1: ArrayLike,
    eta2: ArrayLike,
    dx: float,
    k: float,
    omega: float,
    n_harmonics: int = 2,
) -> dict[str, object]:
    """Incident / reflected separation at the fundamental from two gauges (Goda & Suzuki 1976).

    Gauge 1 is at x = 0 and gauge 2 at x = dx (m, positive away from the paddle, i.e. in the
    incident direction). Each series (shape (n,), m, on the common times ``t`` in s) is
    harmonic-fitted (``n_harmonics`` harmonics, the higher ones only to reduce leakage) to get its
    complex amplitude Z_j at ``omega`` (rad/s). With Z(x) = A exp(-i k x) + B exp(+i k x)
    (module convention, theta = k x - omega t):

        A = (Z2 - Z1 exp(i k dx)) / (-2 i sin k dx),  B = Z1 - A.

    Returns:
        dict with ``Kr`` = |B|/|A|, ``a_incident`` = |A| (m), ``a_reflected`` = |B| (m), the
        complex ``A`` and ``B`` (referred to gauge 1), and ``phase`` = arg(B/A) (rad) at gauge 1.

    The method is singular when dx is a multiple of L/2; a warning is issued outside
    0.05 < (dx/L mod 0.5) < 0.45 (Goda & Suzuki's recommended range).
    """
    s = math.sin(k * dx)
    frac = (k * dx / (2.0 * math.pi)) % 0.5
    if abs(s) < 1e-9:
        raise ValueError("two-gauge method singular: k dx is a multiple of pi (dx = n L/2)")
    if not 0.05 < frac < 0.45:
        warnings.warn(
            f"two-gauge spacing dx/L mod 1/2 = {frac:.3f} outside (0.05, 0.45): ill-conditioned",
            stacklevel=2,
        )
    z1 = complex(harmonic_fit(t, eta1, omega, n_harmonics)["complex"][0])
    z2 = complex(harmonic_fit(t, eta2, omega, n_harmonics)["complex"][0])
    a_inc = (z2 - z1 * np.exp(1j * k * dx)) / (-2j * s)
    b_ref = z1 - a_inc
    return _reflection_result(complex(a_inc), complex(b_ref))


def reflection_three_gauge(
    t: ArrayLike,
    etas: ArrayLike,
    xs: ArrayLike,
    k: float,
    omega: float,
    n_harmonics: int = 2,
) -> dict[str, object]:
    """Least-squares incident / reflected separation from three (or more) gauges.

    Mansard & Funke (1980) style, at the fundamental only: each gauge series (``etas`` of shape
    (G, n), m, G >= 3, on the common times ``t`` in s) is harmonic-fitted to get its complex
    amplitude Z_j at ``omega`` (rad/s); then A and B minimise
    sum_j |A exp(-i k x_j) + B exp(+i k x_j) - Z_j|^2, with ``xs`` (shape (G,), m) the gauge
    positions measured positive away from the paddle (module convention theta = k x - omega t).

    Returns:
        dict with ``Kr`` = |B|/|A|, ``a_incident`` = |A| (m), ``a_reflected`` = |B| (m), the
        complex ``A`` and ``B`` (referred to x = 0), ``phase`` = arg(B/A) (rad) at x = 0,
        ``residual`` (relative misfit ||M c - Z|| / ||Z||, Mansard & Funke's epsilon analogue)
        and ``cond`` (condition number of the 2-column system; large means bad spacing).
    """
    etas = np.asarray(etas, dtype=float)
    xs = np.asarray(xs, dtype=float)
    if etas.ndim != 2 or etas.shape[0] != xs.size or xs.size < 3:
        raise ValueError(f"need etas of shape (G, n) with G = len(xs) >= 3, got {etas.shape}")
    z = np.array([complex(harmonic_fit(t, e, omega, n_harmonics)["complex"][0]) for e in etas])
    m = np.stack([np.exp(-1j * k * xs), np.exp(1j * k * xs)], axis=1)
    coef, *_ = np.linalg.lstsq(m, z, rcond=None)
    resid = float(np.linalg.norm(m @ coef - z) / max(np.linalg.norm(z), 1e-300))
    return _reflection_result(
        complex(coef[0]), complex(coef[1]), residual=resid, cond=float(np.linalg.cond(m))
    )


def incident_decay_fit(
    xs: ArrayLike,
    z: ArrayLike,
    k: float,
    mu_range: tuple[float, float] = (-0.02, 0.15),
    n_mu: int = 171,
    k_tolerance: float = 0.05,
    n_k: int = 41,
) -> dict[str, float]:
    """Fit first-harmonic complex amplitudes along a flume to a decaying incident wave plus a
    reflected one: Z(x) ~ A exp(-(mu + i k') x) + B exp(i k' x).

    ``z`` (G,) are the gauges' complex first harmonics (``harmonic_fit(...)["complex"][0]``, so
    an incident wave is Re[A exp(-i k x) exp(i omega t)]) at positions ``xs`` (G,) m, G >= 5.
    A and B are solved by least squares on a grid of the spatial decay rate mu (1/m, ``n_mu``
    values over ``mu_range``) and the wavenumber k' (``n_k`` values within ``k_tolerance`` of
    ``k``, 1/m); the best grid point is returned, so mu is resolved to the grid step
    (0.001 1/m by default).

    Returns:
        dict with ``mu`` (1/m), ``k`` (1/m), ``a_incident`` = |A| (m, at x = 0),
        ``a_reflected`` = |B| (m), ``Kr`` = |B|/|A| and ``residual`` (rms misfit over |A|).
    """
    xs = np.asarray(xs, dtype=float)
    z = np.asarray(z, dtype=complex)
    if xs.ndim != 1 or z.shape != xs.shape or xs.size < 5:
        raise ValueError(f"need xs and z of the same shape (G,), G >= 5; got {xs.shape}, "
                         f"{z.shape}")
    best = None
    for mu in np.linspace(mu_range[0], mu_range[1], n_mu):
        for kk in np.linspace((1.0 - k_tolerance) * k, (1.0 + k_tolerance) * k, n_k):
            m = np.stack([np.exp(-(mu + 1j * kk) * xs), np.exp(1j * kk * xs)], axis=1)
            coef, *_ = np.linalg.lstsq(m, z, rcond=None)
            res = float(np.sum(np.abs(m @ coef - z) ** 2))
            if best is None or res < best[0]:
                best = (res, float(mu), float(kk), coef)
    res, mu, kk, coef = best
    a, b = float(abs(coef[0])), float(abs(coef[1]))
    return {"mu": mu, "k": kk, "a_incident": a, "a_reflected": b, "Kr": b / a,
            "residual": float(np.sqrt(res / xs.size)) / a}


def gauge_scores(
    t: ArrayLike,
    eta_sim: ArrayLike,
    eta_ref: ArrayLike,
    window: tuple[float, float],
) -> dict[str, float | int]:
    """Scores of a simulated gauge series against a reference over a time window.

    Args:
        t: common sample times, s, shape (n,).
        eta_sim: simulated elevation, m, shape (n,).
        eta_ref: reference (target) elevation, m, shape (n,).
        window: (t0, t1), s, inclusive; choose it after the ramp and wave front and before
            reflections return (REFERENCE.md section 10).

    Returns:
        dict with ``R`` (Pearson), ``RMSE`` (m), ``height`` and ``height_ref`` (mean
        zero-down-crossing heights in the window, m, mean removed), ``height_error``
        ((height - height_ref) / height_ref), ``n_waves`` and ``n_waves_ref`` (complete waves
        counted), ``n_samples``, ``t0`` and ``t1``.
    """
    t, sim = _pair_1d(t, eta_sim)
    _, ref = _pair_1d(t, eta_ref)
    t0, t1 = float(window[0]), float(window[1])
    mask = window_mask(t, t0, t1)
    if mask.sum() < 2:
        raise ValueError(f"window ({t0}, {t1}) holds fewer than 2 samples")
    tw, sw, rw = t[mask], sim[mask], ref[mask]
    h_sim = zero_down_crossing_heights(tw, sw)
    h_ref = zero_down_crossing_heights(tw, rw)
    height = float(h_sim.mean()) if h_sim.size else float("nan")
    height_ref = float(h_ref.mean()) if h_ref.size else float("nan")
    err = (height - height_ref) / height_ref if height_ref and h_ref.size else float("nan")
    return {
        "R": pearson_r(sw, rw),
        "RMSE": rmse(sw, rw),
        "height": height,
        "height_ref": height_ref,
        "height_error": float(err),
        "n_waves": int(h_sim.size),
        "n_waves_ref": int(h_ref.size),
        "n_samples": int(mask.sum()),
        "t0": t0,
        "t1": t1,
    }
