"""Calibration: fit traced ``Params`` to gauge targets by gradient descent through the rollout.

Owns the calibration losses, the optimiser loop (optax) and its per-iteration history; the
derivatives come from :mod:`jaxmps.rollout` (forward or reverse mode through the whole
simulation, the PPE by its implicit adjoint). Parameters are fitted in log space, u = log p,
because both ``stroke_gain`` and ``delta`` are positive scale factors.

Two ready-made problems, both least squares solved by Gauss-Newton (:func:`calibrate`
``method="gauss-newton"``: the series' derivative in forward mode, one tangent per parameter;
the step H^-1 g with the positive curvature H = 2 J^T J handed to ``optax.sgd(1.0)``; a step
that does not lower the loss is halved):

- :func:`calibrate_stroke`: find the ``stroke_gain`` for which the mean wave height at a gauge
  equals a target (by default the scene's ``wave.height``); residual log H(g) - log H_target.
  The height is nearly proportional to the stroke, so in u = log g the residual is nearly
  linear and a Gauss-Newton step lands close to the answer. With the default truncated
  derivative (1 s; see :func:`calibrate_stroke`) the slope is under-estimated, the full step
  overshoots, and the halving takes it back.
- :func:`calibrate_delta`: recover ``delta`` from a reference elevation series (T, G) by the
  normalised least-squares misfit sum (eta - eta_ref)^2 / sum eta_ref^2.

Wave heights (both over the whole periods of the steady window; :func:`height_window`):
:func:`harmonic_height` (2 |a1|, the least-squares amplitude of the fundamental; the default
of :func:`calibrate_stroke`) and :func:`wave_height` (the mean of max - min per period). Both
equal the crest-to-trough height of a regular second-order wave; the first is linear in the
series, so a single spurious sample barely moves it, while max - min takes it whole. Neither
makes a rough flow smooth: on ``small_flume`` both jumped by several % between nearby gains
(:func:`calibrate_stroke`). The command line reports the zero-crossing height of
:func:`jaxmps.metrics.mean_wave_height`, which averages only the waves whose two down-crossings
fall inside the window: on ``small_flume`` at 5.2 s (two periods, waves of 0.0631 and
0.0569 m) max - min gave 0.0600 m, the zero-crossing mean 0.0574 m (one wave) and 2 |a1|
0.0593 m for the same series. Use a record long enough for several waves when they must agree.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
from jax import Array

from jaxmps import wavetheory
from jaxmps.rollout import is_overflow_error, make_rollout
from jaxmps.scene import Scene
from jaxmps.state import Params
from jaxmps.step import default_params

__all__ = [
    "Calibration",
    "calibrate",
    "calibrate_delta",
    "calibrate_stroke",
    "harmonic_height",
    "height_window",
    "incident_height",
    "member_factors",
    "wave_height",
]

_FITTABLE = ("stroke_gain", "delta")


@dataclass
class Calibration:
    """Result of a calibration: fitted ``params`` and one history row per evaluation.

    Each row: ``iteration`` (0 = the starting point), ``loss``, ``params`` (name -> value),
    ``grad`` (name -> d loss / d param in natural units), ``grad_norm`` (of d loss / d log p),
    ``wall_s`` (since the start, compile included) and the problem's own figures (``aux``).
    """

    params: Params
    history: list[dict[str, Any]] = field(default_factory=list)
    converged: bool = False
    capacity: int = 0

    def to_dict(self) -> dict[str, Any]:
        return {"params": {k: float(getattr(self.params, k)) for k in _FITTABLE},
                "converged": self.converged, "iterations": len(self.history) - 1,
                "capacity": self.capacity, "history": self.history}


def height_window(scene: Scene, x: float, n_samples: int | None = None) -> tuple[int, int, int]:
    """Sample indices of the steady window at gauge x for :func:`wave_height`.

    The rollout's samples are at t = k * gauges.interval, k = 1..T. The window starts where
    :func:`jaxmps.analysis.window` does (ramp, front and two periods passed) and holds as many
    whole periods as the record allows. Returns (first index, samples per period, periods).
    """
    from jaxmps.analysis import window

    interval = scene["gauges.interval"]
    dt = scene["time.dt"]
    interval = max(1, round(interval / dt)) * dt
    if n_samples is None:
        n_samples = max(1, round(scene["time.duration"] / interval))
    period = scene["wave.period"]
    per = round(period / interval)
    if per < 8 or abs(per * interval - period) > 1e-6 * period:
        raise ValueError(f"gauges.interval: {scene['gauges.interval']!r} must divide "
                         f"wave.period = {period!r} s into at least 8 whole samples")
    t0, _ = window(scene, x, n_samples * interval)
    i0 = max(0, math.ceil(t0 / interval - 1e-9) - 1)
    periods = (n_samples - i0) // per
    if periods < 1:
        raise ValueError(
            f"time.duration: {scene['time.duration']!r} s leaves no whole period at gauge "
            f"x = {x!r} m after t = {t0:.2f} s (ramp, front and two periods); allowed: "
            f">= {(i0 + per + 1) * interval:.2f} s")
    return i0, per, periods


def wave_height(eta: Array, first: int, per: int, periods: int) -> Array:
    """Mean crest-to-trough height (m) of ``eta`` (T,) over ``periods`` whole periods of
    ``per`` samples from index ``first``; differentiable almost everywhere."""
    seg = eta[first:first + per * periods].reshape(periods, per)
    return jnp.mean(jnp.max(seg, axis=1) - jnp.min(seg, axis=1))


def harmonic_height(eta: Array, first: int, per: int, periods: int) -> Array:
    """First-harmonic height 2 |a1| (m) of ``eta`` (T,) over ``periods`` whole periods of
    ``per`` samples from index ``first``: the least-squares amplitude of the fundamental
    (over whole periods the Fourier basis is orthogonal, so the mean and the higher harmonics
    drop out). For a second-order Stokes wave, whose second harmonic is bound and in phase,
    crest-to-trough height is exactly 2 a1. Linear in the series, so as smooth in the
    parameters as the series itself, and every sample counts: one spurious sample (a splash
    particle in the gauge column) moves it by at most 4/(per periods) of its size, where it
    can move the max - min height by 1/periods of it.
    """
    n = per * periods
    seg = eta[first:first + n]
    theta = 2.0 * jnp.pi * jnp.arange(n, dtype=seg.dtype) / per
    a = 2.0 / n * jnp.sum(seg * jnp.cos(theta))
    b = 2.0 / n * jnp.sum(seg * jnp.sin(theta))
    return 2.0 * jnp.sqrt(a * a + b * b)


def incident_height(eta: Array, xs: Sequence[float], k: float, first: int, per: int,
                    periods: int) -> Array:
    """Incident first-harmonic height 2 |A| (m) from three or more gauges.

    ``eta`` (T, G) holds the gauge series at ``xs`` (G,) m from the paddle's mean face (x away
    from the paddle); ``k`` is the fundamental's wavenumber (1/m). Each gauge's complex
    amplitude Z_j at the fundamental is taken over ``periods`` whole periods of ``per``
    samples from index ``first`` (as :func:`harmonic_height`), then A and B minimise
    sum_j |A exp(-i k x_j) + B exp(i k x_j) - Z_j|^2 (Mansard & Funke's separation at the
    fundamental, :func:`jaxmps.metrics.reflection_three_gauge` in numpy): the height of the
    wave travelling away from the paddle, without the reflected wave that a single gauge
    reads on top of it. Linear in the series up to the final modulus, so differentiable.
    """
    xs_a = jnp.asarray(xs, dtype=eta.dtype)
    if eta.ndim != 2 or eta.shape[1] != xs_a.shape[0] or xs_a.shape[0] < 3:
        raise ValueError(f"incident_height: eta of shape {tuple(eta.shape)} and "
                         f"{xs_a.shape[0]} gauge positions; allowed: (T, G) with G = len(xs) "
                         ">= 3")
    n = per * periods
    seg = eta[first:first + n]
    theta = 2.0 * jnp.pi * jnp.arange(n, dtype=seg.dtype) / per
    c = 2.0 / n * jnp.sum(seg * jnp.cos(theta)[:, None], axis=0)
    s = 2.0 / n * jnp.sum(seg * jnp.sin(theta)[:, None], axis=0)
    z = c - 1j * s  # eta_j ~ Re[z_j exp(i theta)]
    m = jnp.stack([jnp.exp(-1j * k * xs_a), jnp.exp(1j * k * xs_a)], axis=1)
    mh = jnp.conj(m).T
    coef = jnp.linalg.solve(mh @ m, mh @ z)
    return 2.0 * jnp.abs(coef[0])


def member_factors(members: int, spread: float) -> np.ndarray:
    """Stroke-gain factors of an ensemble, shape (members,): exp(e_j) with e_j evenly spaced
    over [-spread, +spread] (1.0 alone for one member). Symmetric in log, so for a height
    proportional to the stroke the members' mean height is that of the unperturbed gain to
    O(spread^2) (spread = 0.05: 4e-4 for uniform offsets)."""
    if members == 1:
        return np.ones(1)
    return np.exp(np.linspace(-spread, spread, members))


def _to_u(params: Params, fit: Sequence[str]) -> dict[str, Array]:
    return {k: jnp.log(jnp.asarray(getattr(params, k))) for k in fit}


def _from_u(params: Params, u: dict[str, Array]) -> Params:
    return params.replace(**{k: jnp.exp(v) for k, v in u.items()})


def _resized_capacity(err: Exception, resize, params: Params, capacity: int) -> int:
    """The capacity to rebuild the loss with after ``err``; re-raises ``err`` unless it is a
    rollout's neighbour overflow that ``resize`` can answer."""
    if not is_overflow_error(err) or resize is None:
        raise err
    return max(resize(params), capacity + 2)


def _history_row(it: int, loss: float, p: Params, g, aux, fit: Sequence[str],
                 t_start: float) -> dict[str, Any]:
    """One history row (see :class:`Calibration`); raises on a non-finite loss or gradient.
    ``g`` holds d loss / d log p per fitted name."""
    row = {
        "iteration": it, "loss": loss,
        "params": {k: float(getattr(p, k)) for k in fit},
        "grad": {k: float(g[k]) / float(getattr(p, k)) for k in fit},
        "grad_norm": float(math.sqrt(sum(float(g[k]) ** 2 for k in fit))),
        "wall_s": time.perf_counter() - t_start,
        "aux": {k: float(v) for k, v in aux.items()},
    }
    if not all(math.isfinite(x) for x in (loss, row["grad_norm"])):
        raise FloatingPointError(f"calibration: non-finite loss or gradient at "
                                 f"iteration {it}: {row}")
    return row


def calibrate(
    make_loss: Callable[[int], Callable[[Params], tuple[Array, dict[str, Array]]]],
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
) -> Calibration:
    """Minimise a rollout loss over the ``fit`` fields of ``params0`` (in log space) with optax.

    ``make_loss(capacity)`` returns ``loss(params) -> (scalar, aux dict)`` or a pair
    ``(forward, objective)`` with ``forward(params) -> series`` (the rollout) and
    ``objective(series) -> (scalar, aux dict)``; it is rebuilt with
    a larger capacity (from ``resize(params)``) when a rollout's neighbour list overflows, and
    the iteration is repeated, so an overflow never yields a wrong step. ``optimizer`` is an
    optax ``GradientTransformation`` (default ``optax.sgd(1.0)``); L-BFGS-style optimisers that
    need ``value`` / ``value_fn`` get them. At most ``iterations`` updates; ``stop(loss, aux)``
    ends the loop early (``converged``), as does an update smaller than ``xtol`` in every
    log parameter (relative change). ``progress(row)`` sees every history row.

    ``method="gauss-newton"`` is for least-squares losses: ``make_loss(capacity)`` returns
    ``(forward, residual)`` with ``residual(series) -> (r, aux)`` and loss = sum r^2. Each
    evaluation takes the rollout's Jacobian in forward mode (``jax.jacfwd``: one tangent per
    fitted parameter, no reverse-mode memory), the gradient g = 2 J^T r and the Gauss-Newton
    curvature H = 2 J^T J (positive by construction, where the secant curvature of L-BFGS can
    be negative on a rough loss), and hands optax the preconditioned gradient H^-1 g, so
    ``optax.sgd(1.0)`` (the default) takes the Gauss-Newton step. A step that does not lower
    the loss is rejected (its row has ``accepted`` False) and halved, at most
    ``max_backtracks`` times in a row; the loop then stops unconverged. Every evaluation,
    accepted or not, counts towards ``iterations``. (That halving is the line search: optax
    line-search optimisers, which need a loss function, are not for this method.)
    """
    import optax

    bad = [k for k in fit if k not in _FITTABLE]
    if bad or not fit:
        raise ValueError(f"fit: {list(fit)!r}; allowed: a non-empty subset of {_FITTABLE}")
    if method not in ("gradient", "gauss-newton"):
        raise ValueError(f"method: {method!r}; allowed: 'gradient' or 'gauss-newton'")
    for k in fit:
        if not float(getattr(params0, k)) > 0:
            raise ValueError(f"{k}: {float(getattr(params0, k))!r} must be > 0 to calibrate")
    opt = optimizer if optimizer is not None else optax.sgd(1.0)
    needs_value = isinstance(opt, optax.GradientTransformationExtraArgs)
    if method == "gauss-newton":
        return _gauss_newton(make_loss, params0, tuple(fit), capacity=capacity, opt=opt,
                             iterations=iterations, stop=stop, xtol=xtol,
                             progress=progress, resize=resize, max_backtracks=max_backtracks)

    def build(cap: int):
        made = make_loss(cap)
        if isinstance(made, tuple):
            # (forward, objective): the loss is objective(forward(params)). Evaluated in two
            # passes: the forward series, the objective's value and its cotangent on the
            # series, then the rollout's vector-Jacobian product with that cotangent (one
            # more forward inside the backward pass). One jitted value_and_grad of the whole
            # loss returned an exact zero gradient for the windowed height loss at 2,600
            # steps (float32 and float64), while jax.grad of the same series' samples was
            # right; the two-pass form is what the gradient checks measure.
            forward, objective = made
            fwd_u = jax.jit(lambda u: forward(_from_u(params0, u)))
            obj = jax.jit(jax.value_and_grad(objective, has_aux=True))
            lin = jax.jit(jax.grad(
                lambda u, ct: jnp.sum(ct * forward(_from_u(params0, u)))))

            def vg(u):
                series = fwd_u(u)
                (val, aux), ct = obj(series)
                return (val, aux), lin(u, ct)

            def f_u(u):
                return objective(forward(_from_u(params0, u)))
        else:
            def f_u(u):
                return made(_from_u(params0, u))

            vg = jax.jit(jax.value_and_grad(f_u, has_aux=True))
        value_fn = (lambda u: f_u(u)[0]) if needs_value else None
        upd = jax.jit(lambda g, s, u, v: opt.update(g, s, u, value=v, grad=g,
                                                      value_fn=value_fn)
                      if needs_value else opt.update(g, s, u))
        return vg, upd

    vg, upd = build(capacity)
    u = _to_u(params0, fit)
    state = opt.init(u)
    result = Calibration(params=params0, capacity=capacity)
    t_start = time.perf_counter()
    it, small_step = 0, False
    while True:
        try:
            (loss, aux), g = vg(u)
            loss = float(loss)
        except Exception as err:  # noqa: BLE001 - re-raised unless it is an overflow
            capacity = _resized_capacity(err, resize, _from_u(params0, u), capacity)
            result.capacity = capacity
            vg, upd = build(capacity)
            continue
        p = _from_u(params0, u)
        row = _history_row(it, loss, p, g, aux, fit, t_start)
        result.history.append(row)
        result.params = p
        if progress is not None:
            progress(row)
        if small_step or (stop is not None and stop(loss, row["aux"])):
            result.converged = True
            break
        if it == iterations:
            break
        updates, state = upd(g, state, u, loss)
        u = optax.apply_updates(u, updates)
        it += 1
        small_step = xtol is not None and max(abs(float(v)) for v in updates.values()) < xtol
    return result


def _gauss_newton(make_loss, params0: Params, fit: tuple[str, ...], *, capacity: int, opt,
                  iterations: int, stop, xtol, progress, resize,
                  max_backtracks: int) -> Calibration:
    """The ``method="gauss-newton"`` loop of :func:`calibrate` (see there)."""
    import optax

    def build(cap: int):
        made = make_loss(cap)
        if not (isinstance(made, tuple) and len(made) == 2):
            raise TypeError("make_loss: with method='gauss-newton' it must return "
                            "(forward, residual)")
        forward, residual = made

        def fwd_u(u):
            series = forward(_from_u(params0, u))
            return series, series

        jac = jax.jit(jax.jacfwd(fwd_u, has_aux=True))

        def evaluate(series, tangents):
            (r, aux) = residual(series)
            jr = {k: jax.jvp(lambda s: residual(s)[0], (series,), (tangents[k],))[1]
                  for k in fit}
            loss = jnp.sum(r * r)
            g = {k: 2.0 * jnp.sum(r * jr[k]) for k in fit}
            h = jnp.stack([jnp.stack([2.0 * jnp.sum(jr[a] * jr[b]) for b in fit])
                           for a in fit])
            return loss, aux, g, h

        ev = jax.jit(evaluate)

        def value(u):
            tangents, series = jac(u)
            return ev(series, tangents)

        return value

    value = build(capacity)
    state = opt.init({k: jnp.zeros(()) for k in fit})
    result = Calibration(params=params0, capacity=capacity)
    t_start = time.perf_counter()
    u = _to_u(params0, fit)
    best = None  # (loss, u) of the last accepted point
    step = None  # the update proposed from it (halved after each rejection)
    it, rejected = 0, 0
    while True:
        try:
            loss, aux, g, h = value(u)
            loss = float(loss)
        except Exception as err:  # noqa: BLE001 - re-raised unless it is an overflow
            capacity = _resized_capacity(err, resize, _from_u(params0, u), capacity)
            result.capacity = capacity
            value = build(capacity)
            continue
        p = _from_u(params0, u)
        g_n = [float(g[k]) for k in fit]
        accepted = best is None or loss < best[0]
        row = _history_row(it, loss, p, g, aux, fit, t_start)
        row["accepted"] = accepted
        result.history.append(row)
        if progress is not None:
            progress(row)
        if accepted:
            rejected = 0
            best = (loss, u)
            result.params = p
            if stop is not None and stop(loss, row["aux"]):
                result.converged = True
                break
            hm = np.asarray(h, dtype=np.float64)
            if not float(np.trace(hm)) > 0:
                raise FloatingPointError(
                    f"calibration: the loss does not depend on {list(fit)} at iteration {it} "
                    f"(zero derivative of the residual): {row}")
            ridge = 1e-12 * float(np.trace(hm))
            d = np.linalg.solve(hm + ridge * np.eye(len(fit)), np.asarray(g_n))
            pre = {k: jnp.asarray(d[i], u[k].dtype) for i, k in enumerate(fit)}
            updates, state = (opt.update(pre, state, u, value=jnp.asarray(loss))
                              if isinstance(opt, optax.GradientTransformationExtraArgs)
                              else opt.update(pre, state, u))
            step = {k: updates[k] for k in fit}
            # The Gauss-Newton step is the predicted distance to the minimum (in log p):
            # below xtol the point is converged without another evaluation.
            row["step"] = {k: float(v) for k, v in step.items()}
            if xtol is not None and max(abs(v) for v in row["step"].values()) < xtol:
                result.converged = True
                break
        else:
            rejected += 1
            if rejected > max_backtracks:
                break
            step = {k: 0.5 * v for k, v in step.items()}
        if it == iterations:
            break
        u = optax.apply_updates(best[1], step)
        it += 1
    return result


def _forward_capacity(scene: Scene, margin: float) -> Callable[[Params], int]:
    from jaxmps.rollout import size_capacity

    def size(params: Params) -> int:
        return size_capacity(scene, params, margin)

    return size


def _gauge_index(scene: Scene, gauge: float | int) -> int:
    xs = list(scene["gauges.x"])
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
    """Fit ``stroke_gain`` so the wave height at ``gauge`` (an x in m from the paddle's mean
    face, or an index) equals ``target_height`` (m; default the scene's ``wave.height``).

    ``height``: the estimator over the whole periods of the steady window,
    ``"harmonic"`` (default, :func:`harmonic_height`, 2 |a1|), ``"max_min"``
    (:func:`wave_height`), or ``"incident"`` (:func:`incident_height`: the incident height
    separated from the reflected wave; ``gauge`` is then a sequence of three or more gauge x,
    over the window of the farthest). History rows carry the harmonic and max - min heights at
    ``gauge`` (for ``"incident"``: at the middle gauge of the array) whichever is fitted.

    ``members``: fit the mean height of an ensemble, one vmapped batch of ``members``
    rollouts at the gains g exp(e_j), e_j evenly spaced over [-``spread``, +``spread``]
    (:func:`member_factors`). The particle dynamics amplify any perturbation
    (``experiments/horizon_smoothness.py``), so at the end of a record of several periods the
    wave height of one run is a draw: on ``small_flume`` gains 0.2 % apart give heights at
    x = 0.6 m that scatter by 2.3-3.4 % rms, at the scene's spacing and at half of it
    (``experiments/stroke_landscape.py``). One run's height is then rough in the gain and a
    target tighter than that scatter is met by luck; the ensemble's mean is that of the
    typical run, with a standard error of the scatter over sqrt(members), reported per row
    (``height_se``, with ``height_sd`` the members' relative standard deviation), as far as
    the members are independent draws. The mean height of members spread symmetrically in log
    is that of g to O(spread^2) (the height is about proportional to the stroke), so a wide
    ``spread`` costs no accuracy and buys independence. Measured on ``small_flume`` (float32,
    7.2 s, incident height, six members over +-1 %): the fit reached +0.65 % +- 0.90 %, but an
    independent five-member check at that gain read +3.77 % +- 0.85 % and the fit's
    neighbouring ensembles +2.7 to +4.5 %: the runs' noise is correlated over about 1 % of
    gain, so members 0.4 % apart are not independent draws. Hence the default +-5 % (members
    2 % apart for six). Six independent members still give a standard error of about 1.3 %
    there; a 1 % fit needs tens (README).

    Stops when |H / H_target - 1| <= ``tol`` or after ``iterations`` evaluations. Loss
    (log H - log H_target)^2, H the (ensemble-mean) height, by Gauss-Newton
    (:func:`calibrate` ``method="gauss-newton"``; ``optimizer`` receives the Gauss-Newton
    direction, default ``optax.sgd(1.0)``). History rows carry ``aux`` = {height (the fitted
    estimator, m), height_error (relative), height_harmonic, height_max_min (m), height_sd,
    height_se}, ``accepted`` and ``step``.

    ``truncate`` (s): differentiate through at most this much of the past (the state's
    derivative is stopped every ``truncate`` seconds, :func:`jaxmps.rollout.make_rollout`'s
    ``truncate_samples``; the forward-mode tangent stops where a cotangent would); None for
    the exact derivative. Measured on ``small_flume`` in float64: the exact gradient of the
    steady-window height at 5.2 s had the wrong sign (d log H / d log g = -0.83, where the
    height grows with the stroke), so the default keeps 1 s, over which the gauges respond
    linearly to the parameters. The truncated slope came out 0.44-0.49 where the heights scale
    about 1:1 with the gain, so a full step overshoots about twice and is halved.
    """
    if scene.type != "flume" or not scene.has_wavemaker:
        raise ValueError(f"scene: {scene.name!r} has no wavemaker; stroke calibration needs a "
                         "flume scene with a wavemaker")
    if height not in ("harmonic", "max_min", "incident"):
        raise ValueError(f"height: {height!r}; allowed: 'harmonic', 'max_min' or 'incident'")
    if isinstance(members, bool) or not isinstance(members, int) or members < 1:
        raise ValueError(f"members: {members!r}; allowed: an integer >= 1")
    if not (isinstance(spread, (int, float)) and 0 <= spread <= 0.1):
        raise ValueError(f"spread: {spread!r}; allowed: a number in [0, 0.1] (relative gain)")
    xs = list(scene["gauges.x"])
    if height == "incident":
        if np.ndim(gauge) != 1 or len(gauge) < 3:
            raise ValueError(f"gauge: {gauge!r}; with height='incident' allowed: a sequence of "
                             f">= 3 gauges of gauges.x = {xs!r} (m)")
        arr = [_gauge_index(scene, x) for x in gauge]
        if len(set(arr)) != len(arr):
            raise ValueError(f"gauge: {gauge!r} repeats a gauge; allowed: distinct gauges")
        g = arr[len(arr) // 2]
        x_arr = [xs[i] for i in arr]
        window = height_window(scene, max(x_arr))
        k_wave = wavetheory.wavenumber(scene["wave.period"], scene["flume.depth"],
                                       g=scene["physics.g"])
    else:
        if np.ndim(gauge) != 0:
            raise ValueError(f"gauge: {gauge!r}; allowed: one x in gauges.x = {xs!r} (m) or "
                             "an index (a sequence only with height='incident')")
        g = _gauge_index(scene, gauge)
    target = float(scene["wave.height"] if target_height is None else target_height)
    if not target > 0:
        raise ValueError(f"target_height: {target!r} must be > 0 m")
    first, per, periods = height_window(scene, xs[g])
    p0 = params0 if params0 is not None else default_params(scene)
    dtype = jnp.asarray(p0.delta).dtype
    p0 = p0.replace(stroke_gain=jnp.asarray(start_gain, dtype))
    factors = jnp.asarray(member_factors(members, spread), dtype)
    size0 = _forward_capacity(scene, margin)

    def size(params: Params) -> int:
        # The ensemble's largest stroke compresses the most.
        return size0(params.replace(stroke_gain=params.stroke_gain * factors[-1]))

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

    k_trunc = None
    if truncate is not None:
        if not truncate > 0:
            raise ValueError(f"truncate: {truncate!r}; allowed: > 0 s or None")
        k_trunc = max(1, round(truncate / scene["gauges.interval"]))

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
    predicted relative distance to the minimum), or after ``iterations`` evaluations.
    History rows carry ``aux`` = {misfit (relative RMS)}, ``accepted`` and ``step``.

    Why not L-BFGS: measured on ``small_flume`` (float64, 1 s), the misfit is smooth in delta
    but its gradient is noisy at the 30 % level near the minimum, and from 0.0025 the secant
    curvature of two nearby points came out negative: L-BFGS stepped away, to 0.00304, and
    stalled there (experiments/results/calibrate_delta.json before this change).
    """
    ref = jnp.asarray(reference)
    if ref.ndim != 2 or ref.shape[1] != len(scene["gauges.x"]):
        raise ValueError(f"reference: shape {tuple(ref.shape)}; allowed: (T, "
                         f"{len(scene['gauges.x'])}) gauge elevations")
    p0 = params0 if params0 is not None else default_params(scene)
    dtype = jnp.asarray(p0.delta).dtype
    p0 = p0.replace(delta=jnp.asarray(start_delta, dtype))
    size = _forward_capacity(scene, margin)
    cap = capacity if capacity is not None else size(p0)
    ref = ref.astype(dtype)
    n = ref.shape[0]
    norm = jnp.sum(ref[first_sample:] ** 2)

    scale = jnp.sqrt(norm)

    def residual(eta: Array):
        r = ((eta[first_sample:] - ref[first_sample:]) / scale).reshape(-1)
        return r, {"misfit": jnp.sqrt(jnp.sum(r * r))}

    def make_loss(cap: int):
        return make_rollout(scene, cap, n_samples=n), residual

    stop = None if tol is None else (lambda loss, _aux: loss <= tol)
    return calibrate(make_loss, p0, ("delta",), capacity=cap, optimizer=optimizer,
                     iterations=iterations, stop=stop, xtol=xtol, progress=progress,
                     resize=size, method="gauss-newton")


# -- command line: ``jaxmps calibrate`` (arguments declared in jaxmps.cli) ------------------------
def cli_main(args) -> int:
    """Run ``jaxmps calibrate``; returns the exit status (2 for bad input, before any work)."""
    import json
    import sys
    from pathlib import Path

    from jaxmps.scene import SceneError, load_scene, parse_override

    def fail(msg: str) -> int:
        print(f"jaxmps: error: {msg}", file=sys.stderr)
        return 2

    try:
        scene = load_scene(args.scene, dict(parse_override(s) for s in args.sets))
    except SceneError as err:
        return fail(str(err))
    if scene.type != "flume" or not scene.has_wavemaker:
        return fail(f"scene: {scene.name!r} has no wavemaker; calibrate needs a flume scene")
    xs = list(scene["gauges.x"])
    gauge = xs[0] if args.gauge is None else args.gauge
    if not any(abs(gauge - x) < 1e-9 for x in xs):
        return fail(f"--gauge: {gauge!r} is not a gauge of the scene; allowed: one of "
                    f"gauges.x = {xs!r} (m)")
    for name, v, ok, allowed in (
            ("--start-gain", args.start_gain, args.start_gain > 0, "> 0"),
            ("--iterations", args.iterations, args.iterations >= 1, ">= 1"),
            ("--tol", args.tol, 0 < args.tol < 1, "in (0, 1)"),
            ("--members", args.members, args.members >= 1, "an integer >= 1"),
            ("--spread", args.spread, 0 <= args.spread <= 0.1, "in [0, 0.1]"),
            ("--target-height", args.target_height,
             args.target_height is None or args.target_height > 0, "> 0 m")):
        if not ok:
            return fail(f"{name}: {v!r}; allowed: {allowed}")
    out = Path(args.out) if args.out else None
    if out is not None and out.exists() and not args.force:
        return fail(f"--out: {str(out)!r} exists (use --force to overwrite)")
    if out is not None and not out.parent.exists():
        return fail(f"--out: directory {str(out.parent)!r} does not exist")
    try:
        height_window(scene, gauge)
    except ValueError as err:
        return fail(str(err))
    for w in scene.warnings:
        print(f"jaxmps: warning: {w}", file=sys.stderr)
    if scene["solver.dtype"] == "float64":
        jax.config.update("jax_enable_x64", True)
    target = scene["wave.height"] if args.target_height is None else args.target_height

    def show(row: dict) -> None:
        if args.quiet:
            return
        a = row["aux"]
        note = "" if row.get("accepted", True) else "  rejected: loss rose, step halved"
        se = f" +- {100 * a['height_se']:.2f}" if args.members > 1 else ""
        print(f"iteration {row['iteration']:2d}: stroke_gain = "
              f"{row['params']['stroke_gain']:.5f}  H = {a['height']:.5f} m "
              f"({100 * a['height_error']:+.2f}{se} %)  loss = {row['loss']:.3e}  "
              f"|grad| = {row['grad_norm']:.3e}  ({row['wall_s']:.1f} s){note}", flush=True)

    res = calibrate_stroke(scene, gauge, target, start_gain=args.start_gain,
                           iterations=args.iterations, tol=args.tol, progress=show,
                           members=args.members, spread=args.spread)
    last = [r for r in res.history if r.get("accepted", True)][-1]  # the fitted point
    n_it = res.history[-1]["iteration"]
    status = (f"converged in {n_it} iterations" if res.converged
              else f"not converged after {n_it} iterations")
    print(f"{scene.name}: stroke_gain = {float(res.params.stroke_gain):.5f} gives "
          f"H = {last['aux']['height']:.5f} m at x = {gauge:g} m (target {target:g} m, "
          f"{100 * last['aux']['height_error']:+.2f} %): {status}")
    if out is not None:
        doc = {"scene": scene.name, "gauge_x": gauge, "target_height": target,
               "tol": args.tol, "start_gain": args.start_gain, "members": args.members,
               "spread": args.spread, **res.to_dict()}
        tmp = out.with_name(out.name + ".tmp")
        tmp.write_text(json.dumps(doc, indent=2) + "\n")
        tmp.replace(out)  # never a half-written file
    return 0 if res.converged else 1
