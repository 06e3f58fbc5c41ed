"""Optimisation: the one loop that fits traced ``Params`` to a rollout loss, and its step rules.

Owns the iteration (parameters in log space, the stop rules, the rejection and halving of a step
that raises the loss, one history row per evaluation), the overflow retry of each evaluation
(through :func:`jaxmps.rollout.with_capacity`) and the step rules :class:`Gradient` and
:class:`GaussNewton`; must not build a problem's loss, read a scene or run a simulation itself
(the problems are :mod:`jaxmps.calibrate`'s, the derivatives come from :mod:`jaxmps.rollout`).

Parameters are fitted in u = log p, because ``stroke_gain`` and ``delta`` are positive scale
factors. A step rule turns ``make_loss(capacity)`` into an evaluation u -> (loss, aux, gradient
in u, curvature) and the evaluation into the direction handed to the optax optimiser:

- :class:`Gradient`: any loss, reverse mode; the direction is the gradient (with
  ``optax.sgd(1.0)`` a plain gradient step, or any optax optimiser, L-BFGS included).
- :class:`GaussNewton`: least squares loss = sum r^2; the series' Jacobian in forward mode (one
  tangent per fitted parameter), gradient g = 2 J^T r and curvature H = 2 J^T J (positive by
  construction); the direction is H^-1 g, so ``optax.sgd(1.0)`` takes the Gauss-Newton step. A
  step that does not lower the loss is rejected and halved.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from jax import Array

from jaxmps.rollout import with_capacity
from jaxmps.state import Params

__all__ = ["FITTABLE", "Calibration", "Evaluation", "GaussNewton", "Gradient", "minimize"]

FITTABLE = ("stroke_gain", "delta")
"""The ``Params`` fields a calibration can fit."""


@dataclass
class Calibration:
    """Result of a calibration: fitted ``params`` and one history row per evaluation.

    Each row: ``iteration`` (0 = the starting point), ``loss``, ``params`` (name -> value),
    ``grad`` (name -> d loss / d param in natural units), ``grad_norm`` (of d loss / d log p),
    ``wall_s`` (since the start, compile included), the problem's own figures (``aux``),
    ``accepted`` (False for a rejected step) and, from an accepted point, the ``step`` proposed
    from it (name -> change of log p). ``capacity``: the neighbour capacity last used.
    """

    params: Params
    history: list[dict[str, Any]] = field(default_factory=list)
    converged: bool = False
    capacity: int = 0

    def to_dict(self) -> dict[str, Any]:
        return {"params": {k: float(getattr(self.params, k)) for k in FITTABLE},
                "converged": self.converged, "iterations": len(self.history) - 1,
                "capacity": self.capacity, "history": self.history}


class Evaluation(NamedTuple):
    """One evaluation at u = log p: the loss, the problem's figures, d loss / d u per fitted
    name and the curvature (fit x fit, in u; None for :class:`Gradient`)."""

    loss: Array
    aux: dict[str, Array]
    grad: dict[str, Array]
    curvature: Array | None


def _from_u(params: Params, u: dict[str, Array]) -> Params:
    return params.replace(**{k: jnp.exp(v) for k, v in u.items()})


@dataclass(frozen=True)
class Gradient:
    """The gradient as the direction. ``make_loss(capacity)`` returns ``loss(params) ->
    (scalar, aux)`` or ``(forward, objective)`` with ``forward(params) -> series`` and
    ``objective(series) -> (scalar, aux)``. No step is rejected."""

    monotone = False
    max_backtracks = 0

    def build(self, made, params0: Params, fit: tuple[str, ...]):
        """``(evaluate(u) -> Evaluation, value_fn(u) -> loss)`` for ``made = make_loss(cap)``."""
        if isinstance(made, tuple):
            # The loss is objective(forward(params)), evaluated in two passes: the series, the
            # objective's value and its cotangent on the series, then the rollout's
            # vector-Jacobian product with that cotangent. One jitted value_and_grad of the
            # whole loss returned an exact zero gradient for the windowed height loss at 2,600
            # steps (float32 and float64), while jax.grad of the same series' samples was
            # right; the two-pass form is what the gradient checks measure.
            forward, objective = made
            fwd_u = jax.jit(lambda u: forward(_from_u(params0, u)))
            obj = jax.jit(jax.value_and_grad(objective, has_aux=True))
            lin = jax.jit(jax.grad(lambda u, ct: jnp.sum(ct * forward(_from_u(params0, u)))))

            def evaluate(u):
                (val, aux), ct = obj(fwd_u(u))
                return Evaluation(val, aux, lin(u, ct), None)

            def f_u(u):
                return objective(forward(_from_u(params0, u)))
        else:
            def f_u(u):
                return made(_from_u(params0, u))

            vg = jax.jit(jax.value_and_grad(f_u, has_aux=True))

            def evaluate(u):
                (val, aux), g = vg(u)
                return Evaluation(val, aux, g, None)

        return evaluate, (lambda u: f_u(u)[0])

    def direction(self, ev: Evaluation, fit: tuple[str, ...], row: dict[str, Any]):
        """The direction (name -> d u) handed to the optimiser: the gradient."""
        return ev.grad


@dataclass(frozen=True)
class GaussNewton:
    """The Gauss-Newton direction H^-1 g for least squares. ``make_loss(capacity)`` returns
    ``(forward, residual)`` with ``residual(series) -> (r, aux)``; loss = sum r^2. A step that
    does not lower the loss is halved, at most ``max_backtracks`` times in a row, after which
    the loop stops unconverged."""

    max_backtracks: int = 4
    monotone = True

    def build(self, made, params0: Params, fit: tuple[str, ...]):
        """``(evaluate(u) -> Evaluation, None)`` for ``made = make_loss(cap)``."""
        if not (isinstance(made, tuple) and len(made) == 2):
            raise TypeError("make_loss: with method='gauss-newton' it must return "
                            "(forward, residual)")
        forward, residual = made

        def fwd_u(u):
            series = forward(_from_u(params0, u))
            return series, series

        jac = jax.jit(jax.jacfwd(fwd_u, has_aux=True))

        def combine(series, tangents):
            r, aux = residual(series)
            jr = {k: jax.jvp(lambda s: residual(s)[0], (series,), (tangents[k],))[1]
                  for k in fit}
            g = {k: 2.0 * jnp.sum(r * jr[k]) for k in fit}
            h = jnp.stack([jnp.stack([2.0 * jnp.sum(jr[a] * jr[b]) for b in fit])
                           for a in fit])
            return Evaluation(jnp.sum(r * r), aux, g, h)

        combine_jit = jax.jit(combine)

        def evaluate(u):
            tangents, series = jac(u)
            return combine_jit(series, tangents)

        return evaluate, None

    def direction(self, ev: Evaluation, fit: tuple[str, ...], row: dict[str, Any]):
        """The direction (name -> d u) handed to the optimiser: H^-1 g (float64, with a ridge
        of 1e-12 trace H); raises FloatingPointError where H = 0."""
        hm = np.asarray(ev.curvature, dtype=np.float64)
        if not float(np.trace(hm)) > 0:
            raise FloatingPointError(
                f"calibration: the loss does not depend on {list(fit)} at iteration "
                f"{row['iteration']} (zero derivative of the residual): {row}")
        ridge = 1e-12 * float(np.trace(hm))
        d = np.linalg.solve(hm + ridge * np.eye(len(fit)),
                            np.asarray([float(ev.grad[k]) for k in fit]))
        return {k: d[i] for i, k in enumerate(fit)}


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


def minimize(
    make_loss: Callable[[int], Any],
    params0: Params,
    fit: Sequence[str],
    *,
    rule: Gradient | GaussNewton,
    capacity: int,
    optimizer: Any = None,
    iterations: int = 10,
    stop: Callable[[float, dict[str, float]], bool] | None = None,
    xtol: float | None = None,
    progress: Callable[[dict[str, Any]], None] | None = None,
    resize: Callable[[Params], int] | None = None,
    retries: int = 2,
) -> Calibration:
    """Minimise the loss of ``make_loss(capacity)`` over the ``fit`` fields of ``params0`` (in
    log space) by the directions of ``rule`` handed to ``optimizer`` (an optax
    ``GradientTransformation``, default ``optax.sgd(1.0)``; one that takes extra arguments gets
    ``value``, ``grad`` and, for :class:`Gradient`, ``value_fn``).

    Each evaluation runs at the current neighbour ``capacity``; on a rollout's neighbour
    overflow :func:`jaxmps.rollout.with_capacity` rebuilds the loss with a larger one (at least
    ``resize(params)`` when given), up to ``retries`` times, and repeats the evaluation, so an
    overflow never yields a wrong step. At most ``iterations`` evaluations after the first
    (rejected steps count); ``stop(loss, aux)`` at an accepted point ends the loop
    (``converged``), as does a proposed update smaller than ``xtol`` in every log parameter
    (the point it would leave is returned, without evaluating the update). ``progress(row)``
    sees every history row.
    """
    import optax

    fit = tuple(fit)
    bad = [k for k in fit if k not in FITTABLE]
    if bad or not fit:
        raise ValueError(f"fit: {list(fit)!r}; allowed: a non-empty subset of {FITTABLE}")
    for k in fit:
        if not float(getattr(params0, k)) > 0:
            raise ValueError(f"{k}: {float(getattr(params0, k))!r} must be > 0 to calibrate")
    opt = optimizer if optimizer is not None else optax.sgd(1.0)
    extra_args = isinstance(opt, optax.GradientTransformationExtraArgs)
    built: dict[int, tuple[Callable, Callable]] = {}

    def compiled(cap: int):
        """(evaluate, update) of the loss at capacity ``cap`` (the last one kept)."""
        if cap not in built:
            built.clear()
            evaluate, value_fn = rule.build(make_loss(cap), params0, fit)
            if extra_args:
                upd = jax.jit(lambda d, s, u, v: opt.update(d, s, u, value=v, grad=d,
                                                            value_fn=value_fn))
            else:
                upd = jax.jit(lambda d, s, u, v: opt.update(d, s, u))
            built[cap] = (evaluate, upd)
        return built[cap]

    result = Calibration(params=params0, capacity=int(capacity))

    def evaluate_at(u) -> Evaluation:
        p = _from_u(params0, u)
        used = [result.capacity]

        def run_at(cap: int) -> Evaluation:
            if cap != result.capacity:  # a retry after an overflow
                cap = max(cap, used[0] + 2, resize(p) if resize is not None else 0)
            used[0] = cap
            return compiled(cap)[0](u)

        ev, _ = with_capacity(run_at, result.capacity, retries=retries)
        result.capacity = used[0]
        return ev

    u = {k: jnp.log(jnp.asarray(getattr(params0, k))) for k in fit}
    state = opt.init(u)
    t_start = time.perf_counter()
    best = None  # (loss, u) of the last accepted point
    step = None  # the update proposed from it (halved after each rejection)
    it, rejected = 0, 0
    while True:
        ev = evaluate_at(u)
        loss = float(ev.loss)
        p = _from_u(params0, u)
        row = _history_row(it, loss, p, ev.grad, ev.aux, fit, t_start)
        accepted = not rule.monotone or best is None or loss < best[0]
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
            d = {k: jnp.asarray(v, u[k].dtype) for k, v in rule.direction(ev, fit, row).items()}
            step, state = compiled(result.capacity)[1](d, state, u, jnp.asarray(loss))
            row["step"] = {k: float(step[k]) for k in fit}
            if xtol is not None and max(abs(v) for v in row["step"].values()) < xtol:
                result.converged = True
                break
        else:
            rejected += 1
            if rejected > rule.max_backtracks:
                break
            step = {k: 0.5 * v for k, v in step.items()}
        if it == iterations:
            break
        u = optax.apply_updates(best[1], step)
        it += 1
    return result
