"""Estimators: differentiable wave heights of gauge series (jnp), for losses and their checks.

Owns the estimators a calibration loss is built from and the sample window they read
(:func:`height_window`); must not run a simulation or optimise (the series come from
:mod:`jaxmps.rollout`, the fits are :mod:`jaxmps.calibrate`'s). Pure ``jax.numpy``: every
estimator is differentiable (almost everywhere for :func:`wave_height`) and works under
``jax.jit``, ``jax.vmap`` and forward or reverse mode; numpy arrays are accepted as input.

Each estimator reads ``periods`` whole periods of ``per`` samples from index ``first`` of a
uniformly sampled series (m), as :func:`height_window` returns them. Over whole periods the
Fourier basis is orthogonal, so the first-harmonic estimators are projections, free of the
mean and of the higher harmonics.

The numpy scores of :mod:`jaxmps.metrics` are their general-purpose twins, by least squares on
arbitrary sample times: :func:`harmonic_height` is ``metrics.harmonic_fit(...)["height_first"]``
and :func:`incident_height` is ``2 * metrics.reflection_three_gauge(...)["a_incident"]`` over
whole periods (equal to round-off, not bit for bit). :func:`wave_height` (max - min per period)
differs from the zero-crossing height of :func:`jaxmps.metrics.mean_wave_height`, which counts
only the waves whose two down-crossings fall inside the window.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

import jax.numpy as jnp
from jax import Array

from jaxmps.config import Config

if TYPE_CHECKING:
    from jaxmps.scene import Scene

__all__ = ["harmonic_height", "height_window", "incident_height", "wave_height"]


def height_window(scene: Scene | Config, x: float,
                  n_samples: int | None = None) -> tuple[int, int, int]:
    """Sample indices of the steady window at gauge ``x`` (m) for the estimators.

    The rollout's samples are at t = k * ``time.sample_interval``, k = 1..T (T = ``n_samples``,
    default the scene's ``time.n_samples``). The window starts where
    :func:`jaxmps.analysis.window` does (ramp, front and two periods passed) and holds as many
    whole periods as the record allows. Returns (first index, samples per period, periods).
    Raises ValueError if the sampling does not divide the period into at least 8 whole samples
    or the record leaves no whole period.
    """
    from jaxmps.analysis import window

    cfg = scene if isinstance(scene, Config) else scene.compile()
    if cfg.wave is None or cfg.gauges is None:
        raise ValueError(f"scene: {cfg.name!r}: a wave height window needs a flume scene with "
                         "gauges")
    interval = cfg.time.sample_interval
    if n_samples is None:
        n_samples = cfg.time.n_samples
    period = cfg.wave.period
    per = round(period / interval)
    if per < 8 or abs(per * interval - period) > 1e-6 * period:
        raise ValueError(f"gauges.interval: {cfg.gauges.interval!r} must divide "
                         f"wave.period = {period!r} s into at least 8 whole samples")
    t0, _ = window(cfg, x, n_samples * interval)
    i0 = max(0, math.ceil(t0 / interval - 1e-9) - 1)
    periods = (n_samples - i0) // per
    if periods < 1:
        raise ValueError(
            f"time.duration: {cfg.time.duration!r} s leaves no whole period at gauge "
            f"x = {x!r} m after t = {t0:.2f} s (ramp, front and two periods); allowed: "
            f">= {(i0 + per + 1) * interval:.2f} s")
    return i0, per, periods


def wave_height(eta: Array, first: int, per: int, periods: int) -> Array:
    """Mean crest-to-trough height (m) of ``eta`` (T,): the mean of max - min over each of
    ``periods`` whole periods of ``per`` samples from index ``first``; differentiable almost
    everywhere. A single spurious sample moves it by up to 1/``periods`` of its size."""
    seg = eta[first:first + per * periods].reshape(periods, per)
    return jnp.mean(jnp.max(seg, axis=1) - jnp.min(seg, axis=1))


def _fundamental(seg: Array, per: int) -> tuple[Array, Array]:
    """Cosine and sine coefficients (m) of the fundamental of ``seg`` (n,) or (n, G), n a
    whole number of periods of ``per`` samples: eta ~ c cos(theta) + s sin(theta)."""
    n = seg.shape[0]
    theta = 2.0 * jnp.pi * jnp.arange(n, dtype=seg.dtype) / per
    cos, sin = jnp.cos(theta), jnp.sin(theta)
    if seg.ndim == 2:
        cos, sin = cos[:, None], sin[:, None]
    return 2.0 / n * jnp.sum(seg * cos, axis=0), 2.0 / n * jnp.sum(seg * sin, axis=0)


def harmonic_height(eta: Array, first: int, per: int, periods: int) -> Array:
    """First-harmonic height 2 |a1| (m) of ``eta`` (T,) over ``periods`` whole periods of
    ``per`` samples from index ``first``: the least-squares amplitude of the fundamental.

    For a second-order Stokes wave, whose second harmonic is bound and in phase, it equals the
    crest-to-trough height. Linear in the series up to the final modulus, so as smooth in the
    parameters as the series itself; one spurious sample moves it by at most
    4/(``per`` ``periods``) of its size.
    """
    a, b = _fundamental(eta[first:first + per * periods], per)
    return 2.0 * jnp.sqrt(a * a + b * b)


def incident_height(eta: Array, xs: Sequence[float], k: float, first: int, per: int,
                    periods: int) -> Array:
    """Incident first-harmonic height 2 |A| (m) from three or more gauges.

    ``eta`` (T, G) holds the gauge series at ``xs`` (G,) m from the paddle's mean face (x away
    from the paddle); ``k`` is the fundamental's wavenumber (1/m). Each gauge's complex
    amplitude Z_j at the fundamental is taken over ``periods`` whole periods of ``per``
    samples from index ``first`` (as :func:`harmonic_height`), then A and B minimise
    sum_j |A exp(-i k x_j) + B exp(i k x_j) - Z_j|^2 (Mansard & Funke's separation at the
    fundamental): the height of the wave travelling away from the paddle, without the
    reflected wave a single gauge reads on top of it. Linear in the series up to the final
    modulus, so differentiable. Raises ValueError unless G = len(xs) >= 3.
    """
    xs_a = jnp.asarray(xs, dtype=eta.dtype)
    if eta.ndim != 2 or eta.shape[1] != xs_a.shape[0] or xs_a.shape[0] < 3:
        raise ValueError(f"incident_height: eta of shape {tuple(eta.shape)} and "
                         f"{xs_a.shape[0]} gauge positions; allowed: (T, G) with G = len(xs) "
                         ">= 3")
    c, s = _fundamental(eta[first:first + per * periods], per)
    z = c - 1j * s  # eta_j ~ Re[z_j exp(i theta)]
    m = jnp.stack([jnp.exp(-1j * k * xs_a), jnp.exp(1j * k * xs_a)], axis=1)
    mh = jnp.conj(m).T
    coef = jnp.linalg.solve(mh @ m, mh @ z)
    return 2.0 * jnp.abs(coef[0])
