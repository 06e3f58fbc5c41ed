"""Calibration problems: fit traced ``Params`` to gauge targets through the rollout.

Owns the ready-made problems (their residuals, ensembles, defaults and input checks) and
:func:`calibrate`, the loop's entry point by method name; must not implement an optimisation
loop (:mod:`jaxmps.optimize`), an estimator (:mod:`jaxmps.estimators`) or the command line
(:mod:`jaxmps.cli`), and must not import the chunked driver (:mod:`jaxmps.simulate`).

Both problems are least squares solved by Gauss-Newton (:class:`jaxmps.optimize.GaussNewton`)
in u = log p:

- :func:`calibrate_stroke`: the ``stroke_gain`` for which a wave height at a gauge (or the
  incident height of a gauge array, or an ensemble's mean height) equals a target; residual
  log H(g) - log H_target, nearly linear in log g because the height is nearly proportional to
  the stroke.
- :func:`calibrate_delta`: ``delta`` from a reference elevation series (T, G) by the
  normalised misfit sum (eta - eta_ref)^2 / sum eta_ref^2.

The estimators (:func:`harmonic_height`, :func:`wave_height`, :func:`incident_height`,
:func:`height_window`) live in :mod:`jaxmps.estimators` and are importable from here too.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
from jax import Array

from jaxmps.estimators import harmonic_height, height_window, incident_height, wave_height
from jaxmps.optimize import Calibration, GaussNewton, Gradient, minimize
from jaxmps.rollout import make_rollout, size_capacity
from jaxmps.scene import Scene
from jaxmps.state import Params
from jaxmps.step import default_params

__all__ = [
    "Calibration",
    "calibrate",
    "calibrate_delta",
    "calibrate_stroke",
    "member_factors",
    # re-exported from jaxmps.estimators
    "harmonic_height",
    "height_window",
    "incident_height",
    "wave_height",
]


def calibrate(
    make_loss: Callable[[int], Any],
    params0: Params,
    fit: Sequence[str],
    *,
    capacity: int,
    optimizer: Any = None,
    iterations: int = 10,
    stop: Callable[[float, dict[str, float]], bool] | None = None,
    xtol: float | None = None,
    progress: Callable[[dict[str, Any]], None] | None = None,
    resize: Callable[[Params], int] | None = None,
    method: str = "gradient",
    max_backtracks: int = 4,
    retries: int = 2,
) -> Calibration:
    """Minimise a rollout loss over the ``fit`` fields of ``params0`` (in log space) with optax.

    ``method="gradient"`` (:class:`jaxmps.optimize.Gradient`): ``make_loss(capacity)``
    returns ``loss(params) -> (scalar, aux dict)`` or ``(forward, objective)`` with
    ``forward(params) -> series`` (the rollout) and ``objective(series) -> (scalar, aux)``;
    ``optimizer`` (default ``optax.sgd(1.0)``) receives the gradient in log p; optimisers that
    take extra arguments (L-BFGS) get ``value``, ``grad`` and ``value_fn``.

    ``method="gauss-newton"`` (:class:`jaxmps.optimize.GaussNewton`): ``make_loss(capacity)``
    returns ``(forward, residual)`` with ``residual(series) -> (r, aux)`` and loss = sum r^2;
    ``optimizer`` receives H^-1 g (H = 2 J^T J, J the series' Jacobian in forward mode), so the
    default ``optax.sgd(1.0)`` takes the Gauss-Newton step. A step that does not lower the loss
    is rejected (``accepted`` False) and halved, at most ``max_backtracks`` times in a row; the
    loop then stops unconverged. (That halving is the line search: optax line-search
    optimisers, which need a loss function, are not for this method.)

    At most ``iterations`` evaluations after the first, rejected ones included;
    ``stop(loss, aux)`` ends the loop early (``converged``), as does a proposed update smaller
    than ``xtol`` in every log parameter. A rollout's neighbour overflow rebuilds the loss with
    a larger capacity (at least ``resize(params)``), up to ``retries`` times, and repeats the
    evaluation. ``progress(row)`` sees every history row (:class:`Calibration`). Raises
    ValueError for an unknown ``method`` or ``fit`` name or a non-positive start.
    """
    if method == "gradient":
        rule: Gradient | GaussNewton = Gradient()
    elif method == "gauss-newton":
        rule = GaussNewton(max_backtracks=max_backtracks)
    else:
        raise ValueError(f"method: {method!r}; allowed: 'gradient' or 'gauss-newton'")
    return minimize(make_loss, params0, fit, rule=rule, capacity=capacity, optimizer=optimizer,
                    iterations=iterations, stop=stop, xtol=xtol, progress=progress,
                    resize=resize, retries=retries)


def member_factors(members: int, spread: float) -> np.ndarray:
    """Stroke-gain factors of an ensemble, shape (members,): exp(e_j) with e_j evenly spaced
    over [-spread, +spread] (1.0 alone for one member). Symmetric in log, so for a height
    proportional to the stroke the members' mean height is that of the unperturbed gain to
    O(spread^2)."""
    if members == 1:
        return np.ones(1)
    return np.exp(np.linspace(-spread, spread, members))


def _gauge_xs(scene: Scene) -> list[float]:
    cfg = scene.compile()
    if cfg.gauges is None:
        raise ValueError(f"gauges.x: scene {scene.name!r} has no gauges; a calibration needs "
                         "at least one")
    return list(cfg.gauges.x)


def _gauge_index(scene: Scene, gauge: float | int) -> int:
    xs = _gauge_xs(scene)
    if isinstance(gauge, int) and not isinstance(gauge, bool) and 0 <= gauge < len(xs):
        return gauge
    hits = [i for i, x in enumerate(xs) if abs(x - float(gauge)) < 1e-9]
    if not hits:
        raise ValueError(f"gauge: {gauge!r} is not a gauge of the scene; allowed: an x in "
                         f"gauges.x = {xs!r} (m) or an index 0..{len(xs) - 1}")
    return hits[0]


def calibrate_stroke(
    scene: Scene,
    gauge: float | int | Sequence[float],
    target_height: float | None = None,
    *,
    start_gain: float = 1.0,
    params0: Params | None = None,
    iterations: int = 10,
    tol: float = 0.005,
    truncate: float | None = 1.0,
    height: str = "harmonic",
    members: int = 1,
    spread: float = 0.05,
    optimizer: Any = None,
    capacity: int | None = None,
    margin: float = 1.25,
    progress: Callable[[dict[str, Any]], None] | None = None,
) -> Calibration:
    """Fit ``stroke_gain`` so the wave height at ``gauge`` equals ``target_height``.

    Arguments:

    - ``scene``: a flume scene with a wavemaker; ``gauge``: an x (m from the paddle's mean
      face) in ``gauges.x`` or an index, or for ``height="incident"`` a sequence of three or
      more distinct gauges.
    - ``target_height`` (m): default the scene's ``wave.height``.
    - ``start_gain``: the first ``stroke_gain``; ``params0``: the other parameters (default
      the scene's, :func:`jaxmps.step.default_params`, whose dtype is the fit's).
    - ``height``: the estimator over the whole periods of the steady window
      (:func:`height_window`): ``"harmonic"`` (default, :func:`harmonic_height`, 2 |a1|),
      ``"max_min"`` (:func:`wave_height`) or ``"incident"`` (:func:`incident_height` over the
      window of the farthest gauge, with the wavenumber of the scene's wave at the simulated
      depth, ``Config.wave.case.k``).
    - ``members``, ``spread``: fit the mean height of an ensemble, one vmapped batch of
      ``members`` rollouts at the gains g exp(e_j), e_j evenly spaced over [-spread, +spread]
      (:func:`member_factors`; spread in [0, 0.1], relative gain in log).
    - ``truncate`` (s): differentiate through at most this much of the past (the state's
      derivative is stopped every ``truncate`` s, :func:`jaxmps.rollout.make_rollout`'s
      ``truncate_samples``); None for the exact derivative.
    - ``iterations``, ``tol``: stop when |H / H_target - 1| <= ``tol`` or after ``iterations``
      evaluations after the first.
    - ``optimizer``: receives the Gauss-Newton direction (default ``optax.sgd(1.0)``).
    - ``capacity``: the neighbour capacity (default sized by a forward run at the ensemble's
      largest gain, times ``margin``); ``progress(row)`` sees every history row.

    Loss (log H - log H_target)^2, H the (ensemble-mean) height, by Gauss-Newton
    (:func:`calibrate` ``method="gauss-newton"``). History rows carry ``aux`` = {``height``
    (the fitted estimator, m), ``height_error`` (relative to the target), ``height_harmonic``
    and ``height_max_min`` (m, at ``gauge``; for ``"incident"`` at the array's middle gauge),
    ``height_sd`` (the members' relative standard deviation) and ``height_se`` (its standard
    error, height_sd / sqrt(members))}, ``accepted`` and ``step``. Raises ValueError for bad
    input, before any rollout.
    """
    cfg = scene.compile()
    if cfg.type != "flume" or cfg.wavemaker is None:
        raise ValueError(f"scene: {scene.name!r} has no wavemaker; stroke calibration needs a "
                         "flume scene with a wavemaker")
    if height not in ("harmonic", "max_min", "incident"):
        raise ValueError(f"height: {height!r}; allowed: 'harmonic', 'max_min' or 'incident'")
    if isinstance(members, bool) or not isinstance(members, int) or members < 1:
        raise ValueError(f"members: {members!r}; allowed: an integer >= 1")
    if not (isinstance(spread, (int, float)) and 0 <= spread <= 0.1):
        raise ValueError(f"spread: {spread!r}; allowed: a number in [0, 0.1] (relative gain)")
    xs = _gauge_xs(scene)
    if height == "incident":
        if np.ndim(gauge) != 1 or len(gauge) < 3:
            raise ValueError(f"gauge: {gauge!r}; with height='incident' allowed: a sequence of "
                             f">= 3 gauges of gauges.x = {xs!r} (m)")
        arr = [_gauge_index(scene, x) for x in gauge]
        if len(set(arr)) != len(arr):
            raise ValueError(f"gauge: {gauge!r} repeats a gauge; allowed: distinct gauges")
        g = arr[len(arr) // 2]
        x_arr = [xs[i] for i in arr]
        window = height_window(cfg, max(x_arr))
        k_wave = cfg.wave.case.k
    else:
        if np.ndim(gauge) != 0:
            raise ValueError(f"gauge: {gauge!r}; allowed: one x in gauges.x = {xs!r} (m) or "
                             "an index (a sequence only with height='incident')")
        g = _gauge_index(scene, gauge)
    target = float(cfg.wave.height if target_height is None else target_height)
    if not target > 0:
        raise ValueError(f"target_height: {target!r} must be > 0 m")
    first, per, periods = height_window(cfg, xs[g])
    k_trunc = None
    if truncate is not None:
        if not truncate > 0:
            raise ValueError(f"truncate: {truncate!r}; allowed: > 0 s or None")
        k_trunc = max(1, round(truncate / cfg.gauges.interval))
    p0 = params0 if params0 is not None else default_params(scene)
    dtype = jnp.asarray(p0.delta).dtype
    p0 = p0.replace(stroke_gain=jnp.asarray(start_gain, dtype))
    factors = jnp.asarray(member_factors(members, spread), dtype)

    def size(params: Params) -> int:
        # The ensemble's largest stroke compresses the most.
        return size_capacity(scene, params.replace(stroke_gain=params.stroke_gain * factors[-1]),
                             margin)

    cap = capacity if capacity is not None else size(p0)
    log_t = math.log(target)

    def heights(eta: Array):
        """Per member: (fitted estimator, harmonic, max - min) at the gauge; eta (T, G)."""
        h1 = harmonic_height(eta[:, g], first, per, periods)
        hm = wave_height(eta[:, g], first, per, periods)
        if height == "incident":
            h = incident_height(eta[:, arr], x_arr, k_wave, *window)
        else:
            h = h1 if height == "harmonic" else hm
        return h, h1, hm

    def residual(eta: Array):
        if members == 1:
            hs = tuple(v[None] for v in heights(eta))
        else:
            hs = jax.vmap(heights)(eta)
        h, h1, hm = (jnp.mean(v) for v in hs)
        sd = (jnp.std(hs[0], ddof=1) / h) if members > 1 else jnp.zeros((), h.dtype)
        return (jnp.log(h) - log_t)[None], {
            "height": h, "height_error": h / target - 1, "height_harmonic": h1,
            "height_max_min": hm, "height_sd": sd, "height_se": sd / math.sqrt(members)}

    def make_loss(cap: int):
        run = make_rollout(scene, cap, truncate_samples=k_trunc)
        if members == 1:
            return run, residual
        batched = jax.vmap(run)

        def forward(params: Params) -> Array:
            return batched(params.replace(
                stroke_gain=params.stroke_gain * factors,
                delta=jnp.broadcast_to(params.delta, factors.shape)))

        return forward, residual

    def stop(_loss, aux):
        return abs(aux["height_error"]) <= tol

    return calibrate(make_loss, p0, ("stroke_gain",), capacity=cap, optimizer=optimizer,
                     iterations=iterations, stop=stop, progress=progress, resize=size,
                     method="gauss-newton")


def calibrate_delta(
    scene: Scene,
    reference: Array | np.ndarray,
    *,
    start_delta: float,
    params0: Params | None = None,
    first_sample: int = 0,
    iterations: int = 20,
    tol: float | None = None,
    xtol: float | None = 1e-3,
    optimizer: Any = None,
    capacity: int | None = None,
    margin: float = 1.25,
    progress: Callable[[dict[str, Any]], None] | None = None,
) -> Calibration:
    """Fit ``delta`` to a reference elevation series ``reference`` (T, G) m (the rollout's
    samples, t = k * gauges.interval, k = 1..T) from ``start_delta``.

    Loss: sum over samples from ``first_sample`` and gauges of (eta - ref)^2 / sum ref^2,
    minimised by Gauss-Newton (:func:`calibrate` ``method="gauss-newton"``: the series'
    derivative in forward mode, a step that does not lower the misfit is halved; ``optimizer``
    receives the Gauss-Newton direction, default ``optax.sgd(1.0)``). Stops when the loss is
    <= ``tol`` (if given), when the Gauss-Newton step is below ``xtol`` in log delta (the
    predicted relative distance to the minimum), or after ``iterations`` evaluations after the
    first. ``params0``, ``capacity``, ``margin`` and ``progress`` as for
    :func:`calibrate_stroke`. History rows carry ``aux`` = {misfit (relative RMS)},
    ``accepted`` and ``step``. Raises ValueError for a reference of the wrong shape.
    """
    n_gauges = len(_gauge_xs(scene))
    ref = jnp.asarray(reference)
    if ref.ndim != 2 or ref.shape[1] != n_gauges:
        raise ValueError(f"reference: shape {tuple(ref.shape)}; allowed: (T, {n_gauges}) "
                         "gauge elevations")
    p0 = params0 if params0 is not None else default_params(scene)
    dtype = jnp.asarray(p0.delta).dtype
    p0 = p0.replace(delta=jnp.asarray(start_delta, dtype))

    def size(params: Params) -> int:
        return size_capacity(scene, params, margin)

    cap = capacity if capacity is not None else size(p0)
    ref = ref.astype(dtype)
    n = ref.shape[0]
    scale = jnp.sqrt(jnp.sum(ref[first_sample:] ** 2))

    def residual(eta: Array):
        r = ((eta[first_sample:] - ref[first_sample:]) / scale).reshape(-1)
        return r, {"misfit": jnp.sqrt(jnp.sum(r * r))}

    def make_loss(cap: int):
        return make_rollout(scene, cap, n_samples=n), residual

    stop = None if tol is None else (lambda loss, _aux: loss <= tol)
    return calibrate(make_loss, p0, ("delta",), capacity=cap, optimizer=optimizer,
                     iterations=iterations, stop=stop, xtol=xtol, progress=progress,
                     resize=size, method="gauss-newton")
