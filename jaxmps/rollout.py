"""Rollout: the simulation as a pure function of the traced ``Params``, for ``jax.grad``,
``jax.jacfwd``, ``jax.vmap`` and ``jax.jit``.

Owns the differentiable driver, the neighbour capacity of traced runs and the one overflow-retry
policy of traced runs (:func:`with_capacity`); must not do I/O. The same step as the command line
runs in :func:`jaxmps.trajectory.trajectory`, with its reverse-mode memory strategy (``levels``,
``save_pressure``, ``truncate_samples``; see :mod:`jaxmps.trajectory`).

The neighbour capacity is fixed before tracing: by default from a forward run outside any trace
(at the given parameters when they are concrete, at the scene's default parameters when they are
traced, e.g. under ``jax.grad`` or ``jax.vmap``), with a margin. An overflow inside a traced
rollout cannot re-allocate, so it raises an error naming the capacity to use instead of
returning a silently wrong value or gradient. A pressure solve that stops at
``solver.cg_maxiter`` is reported too: a warning (or, with ``solver.nonconverged = 'error'``,
an error) from the run, and in the :class:`RolloutInfo` of ``return_info=True``.

Output: gauge elevations (T, G) in m, offset removed, at t = k * gauges.interval (k = 1..T) —
the values the command line writes to ``/gauges/eta`` after its first row (t = 0).
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from typing import Any, NamedTuple, TypeVar

import jax
import jax.numpy as jnp
import numpy as np
from jax import Array

from jaxmps.pressure import SolverWarning
from jaxmps.scene import Scene
from jaxmps.state import Params
from jaxmps.step import Model, default_params, model_for, static_key
from jaxmps.trajectory import Adjoint, Checkpointed, Truncated, trajectory

__all__ = ["make_rollout", "rollout", "RolloutInfo", "RolloutOverflowError",
           "SolverNotConvergedError", "model_for", "size_capacity", "with_capacity"]

T = TypeVar("T")


class RolloutOverflowError(RuntimeError):
    """The neighbour list overflowed inside a traced rollout."""


class SolverNotConvergedError(RuntimeError):
    """A pressure solve of a rollout stopped at ``solver.cg_maxiter`` above ``solver.cg_tol``
    (raised with ``solver.nonconverged = 'error'``)."""


class RolloutInfo(NamedTuple):
    """What a rollout's steps report (per member under vmap): steps whose CG solve did not
    converge, the largest true relative residual of any solve, the count of bad (non-finite or
    escaped) particle-steps, and whether the neighbour list overflowed."""

    cg_nonconverged: Array
    cg_max_residual: Array
    n_bad: Array
    overflow: Array


def is_overflow_error(err: BaseException) -> bool:
    """Whether ``err`` is a rollout's neighbour overflow (raised in a callback, XLA may wrap it
    in its own runtime error, which keeps the message)."""
    return isinstance(err, RolloutOverflowError) or "neighbour list overflowed" in str(err)


def with_capacity(run_at: Callable[[int], T], capacity: int, retries: int = 2,
                  grow: float = 1.5) -> tuple[T, int]:
    """Call ``run_at(capacity)``; on a neighbour overflow, again with ``grow`` x the capacity,
    up to ``retries`` times. Returns the result and the capacity that worked. Every traced
    driver (rollout sizing, batches, calibrations) uses this one policy."""
    cap = int(capacity)
    for attempt in range(retries + 1):
        try:
            out = run_at(cap)
            jax.block_until_ready(out)
            return out, cap
        except Exception as err:  # noqa: BLE001 - re-raised unless it is an overflow
            if not is_overflow_error(err) or attempt == retries:
                raise
            cap = int(cap * grow) + 2
    raise AssertionError("unreachable")


def _raise_overflow(flag, capacity: int) -> None:
    if np.any(np.asarray(flag)):  # one flag, or one per member under vmap
        raise RolloutOverflowError(
            f"neighbour list overflowed during a rollout with capacity {capacity}: pass a "
            "larger capacity= to make_rollout/rollout (or leave it out to size it)")


def _report_solver(count, residual, mode: str, maxiter: int, tol: float) -> None:
    count = np.asarray(count)
    if not np.any(count > 0):
        return
    msg = (f"{int(count.sum())} pressure solve(s) of a rollout stopped at solver.cg_maxiter = "
           f"{maxiter} above solver.cg_tol = {tol:g} (largest relative residual "
           f"{float(np.max(residual)):.3g})")
    if mode == "error":
        raise SolverNotConvergedError(msg + " (solver.nonconverged = 'error')")
    warnings.warn(msg + "; raise solver.cg_maxiter", SolverWarning, stacklevel=2)


def make_rollout(scene: Scene, capacity: int, n_samples: int | None = None,
                 model: Model | None = None, *, levels: int = 1,
                 save_pressure: bool = True,
                 truncate_samples: int | None = None,
                 adjoint: Adjoint | None = None,
                 return_info: bool = False) -> Callable[[Params], Any]:
    """A pure function ``params -> eta (T, G)`` with a fixed neighbour ``capacity``
    (``-> (eta, RolloutInfo)`` with ``return_info=True``).

    ``n_samples`` defaults to the scene's duration in gauge samples. Reverse-mode memory and
    cost: ``adjoint`` (a :mod:`jaxmps.trajectory` strategy), or the shorthands ``levels`` (1 or
    2) and ``save_pressure`` (:class:`~jaxmps.trajectory.Checkpointed`) and
    ``truncate_samples=K`` (:class:`~jaxmps.trajectory.Truncated`: the state's gradient
    stopped every K samples; only with ``levels=1``). Forward values are identical for every
    choice.
    """
    m = model if model is not None else model_for(scene)
    cfg = m.config
    if cfg.gauges is None:
        raise ValueError("gauges.x: a rollout needs at least one gauge")
    if adjoint is None:
        if levels not in (1, 2):
            raise ValueError(f"levels: {levels!r}; allowed: 1 or 2")
        if truncate_samples is not None:
            if levels != 1 or isinstance(truncate_samples, bool) or int(truncate_samples) < 1:
                raise ValueError(f"truncate_samples: {truncate_samples!r}; allowed: an integer "
                                 ">= 1, with levels=1")
            adjoint = Truncated(int(truncate_samples), save_pressure)
        else:
            adjoint = Checkpointed(levels, save_pressure)
    step, sample = m.make_step(), m.make_sample()
    se = m.sample_every
    if n_samples is None:
        n_samples = scene.compile().time.n_samples  # the scene's own: models share durations
    k = int(capacity)
    with jax.ensure_compile_time_eval():  # allocation is not traceable; also inside a trace
        pos0 = jnp.asarray(m.particles.position, m.dtype)
        nbrs0 = m.plan.allocate(pos0)
        extra = k - nbrs0.max_occupancy
        if extra < 0:
            nbrs0 = nbrs0.set(idx=nbrs0.idx[:, :k], max_occupancy=k)
        else:
            nbrs0 = m.plan.allocate(pos0, extra_capacity=extra)
    run_traj = trajectory(step, lambda s: sample(s)["gauges"], n_samples, se, adjoint)
    mode, maxiter, tol = cfg.solver.nonconverged, cfg.solver.cg_maxiter, cfg.solver.cg_tol

    def run(params: Params):
        state = m.initial_state(params, nbrs=nbrs0)
        raw0 = sample(state)["gauges"]
        carry, (readings, diags) = run_traj((state, nbrs0), params)
        overflow = carry[1].did_buffer_overflow
        jax.debug.callback(_raise_overflow, overflow, capacity=k)
        nonconv = jnp.sum(~diags.cg_converged)
        max_res = jnp.max(diags.cg_residual)
        jax.debug.callback(_report_solver, nonconv, max_res, mode=mode, maxiter=maxiter,
                           tol=tol)
        eta = readings - raw0[None, :]
        if return_info:
            return eta, RolloutInfo(cg_nonconverged=nonconv, cg_max_residual=max_res,
                                    n_bad=jnp.sum(diags.n_bad), overflow=overflow)
        return eta

    return run


def _is_traced(tree: Any) -> bool:
    return any(isinstance(x, jax.core.Tracer) for x in jax.tree_util.tree_leaves(tree))


_CAPACITIES: dict[tuple[str, bytes], int] = {}


def size_capacity(scene: Scene, params: Params | None = None, margin: float = 1.25) -> int:
    """A neighbour capacity for rollouts of ``scene``: a forward rollout outside any trace at
    ``params`` (default: the scene's defaults; traced params are replaced by them), grown by
    :func:`with_capacity` until it does not overflow, times ``margin``. Cached per scene and
    parameter values."""
    m = model_for(scene)
    with jax.ensure_compile_time_eval():  # concrete values even when called inside a trace
        if params is None or _is_traced(params):
            params = default_params(m.config, m.dtype)
        leaves = [np.asarray(x) for x in jax.tree_util.tree_leaves(params)]
        key = (static_key(scene) + f"T={scene.compile().time.duration!r}",
               b"".join(x.tobytes() for x in leaves))
        if key not in _CAPACITIES:
            start = m.plan.allocate(jnp.asarray(m.particles.position, m.dtype)).max_occupancy
            _, cap = with_capacity(
                lambda c: jax.jit(make_rollout(scene, c, model=m, adjoint=Checkpointed()))(
                    params), start, retries=6)
            _CAPACITIES[key] = int(cap * margin) + 2
    return _CAPACITIES[key]


def rollout(scene: Scene, params: Params, capacity: int | None = None,
            margin: float = 1.25) -> Array:
    """Gauge elevations (T, G) in m for ``params``; differentiable in every Params leaf and
    usable under ``jax.grad``, ``jax.vmap`` and ``jax.jit`` with or without ``capacity``.

    Without ``capacity``, :func:`size_capacity` sizes the neighbour list from a forward run
    outside the trace (at ``params`` if concrete, else at the scene's defaults) with ``margin``.
    """
    if capacity is None:
        capacity = size_capacity(scene, params, margin)
    return make_rollout(scene, capacity)(params)
