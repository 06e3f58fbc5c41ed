"""Rollout: the simulation as a pure function of the traced ``Params``, for ``jax.grad``,
``jax.jacfwd``, ``jax.vmap`` and ``jax.jit``.

Owns the differentiable driver; must not do I/O. The same step as the command line runs in a
nested scan: the outer scan over gauge samples, the inner ``sample_every`` steps wrapped in
``jax.checkpoint``, so reverse mode stores one carry per sample, not per step (``levels=2``
adds a checkpointed level of about sqrt(T) samples per block: memory grows as sqrt(T)); the
recomputation keeps each step's PPE solution rather than solving again (``save_pressure``).
The neighbour capacity is fixed before tracing (by default from a forward run at the given
parameters, with margin); an overflow inside a traced rollout cannot re-allocate, so it raises
an error naming the capacity to use instead of returning a silently wrong value or gradient.

Output: gauge elevations (T, G) in m, offset removed, at t = k * gauges.interval (k = 1..T) —
the values the command line writes to ``/gauges/eta`` after its first row (t = 0).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from functools import partial

import jax
import jax.numpy as jnp
import numpy as np
from jax import Array

from jaxmps.scene import Scene
from jaxmps.state import Params
from jaxmps.step import Model, make_model

__all__ = ["make_rollout", "rollout", "RolloutOverflowError"]


class RolloutOverflowError(RuntimeError):
    """The neighbour list overflowed inside a traced rollout."""


_MODELS: dict[str, Model] = {}


def _cached_model(scene: Scene) -> Model:
    """One compiled model per resolved scene (keyed by its TOML text)."""
    key = scene.to_toml()
    if key not in _MODELS:
        _MODELS[key] = make_model(scene)
    return _MODELS[key]


def is_overflow_error(err: BaseException) -> bool:
    """Whether ``err`` is a rollout's neighbour overflow (raised in a callback, XLA may wrap it
    in its own runtime error, which keeps the message)."""
    return isinstance(err, RolloutOverflowError) or "neighbour list overflowed" in str(err)


def _raise_overflow(flag, capacity: int) -> None:
    if np.any(np.asarray(flag)):  # one flag, or one per member under vmap
        raise RolloutOverflowError(
            f"neighbour list overflowed during a rollout with capacity {capacity}: pass a "
            "larger capacity= to make_rollout/rollout (or run jaxmps.simulate once to size it)")


def make_rollout(scene: Scene, capacity: int, n_samples: int | None = None,
                 model: Model | None = None, *, levels: int = 1,
                 save_pressure: bool = True,
                 truncate_samples: int | None = None) -> Callable[[Params], Array]:
    """A pure function ``params -> eta (T, G)`` with a fixed neighbour ``capacity``.

    ``n_samples`` defaults to the scene's duration in gauge samples. Reverse-mode memory and
    cost are set by two switches (forward values are identical for every choice):

    - ``levels=1``: one carry (state and neighbour list) stored per gauge sample; the steps
      between samples are recomputed in the backward pass. Memory grows linearly with T.
    - ``levels=2``: samples are grouped into blocks of about sqrt(T) samples and each block is
      checkpointed as well: one carry per block is stored, and during the backward pass one
      block's sample carries at a time. Memory grows as sqrt(T), for one more forward pass.
    - ``save_pressure``: the recomputation keeps each step's PPE solution (N floats per step,
      named ``ppe_pressure`` in the step) instead of solving the PPE again; with
      ``levels=2`` only within the block being differentiated.
    - ``truncate_samples=K``: truncated back-propagation. The state's gradient is stopped
      every K samples, so a reading's gradient accounts for the parameters' effect over at
      most the last K samples (the paddle moves with the traced gain throughout). The
      particle dynamics amplify perturbations (``experiments/horizon_smoothness.py``): beyond
      a second or two the exact gradient of a gauge series is dominated by that growth and
      can even have the wrong sign, while the truncated one keeps the direct response.
      Forward values are unchanged. Only with ``levels=1``.
    """
    if not scene.has_gauges:
        raise ValueError("gauges.x: a rollout needs at least one gauge")
    if levels not in (1, 2):
        raise ValueError(f"levels: {levels!r}; allowed: 1 or 2")
    if truncate_samples is not None and (levels != 1 or int(truncate_samples) < 1):
        raise ValueError(f"truncate_samples: {truncate_samples!r}; allowed: an integer >= 1, "
                         "with levels=1")
    m = model if model is not None else _cached_model(scene)
    step, sample = m.make_step(), m.make_sample()
    se = m.sample_every
    if n_samples is None:
        n_samples = max(1, int(round(scene["time.duration"] / (se * m.dt))))
    pos0 = m.particles.position
    nbrs0 = m.plan.allocate(jnp.asarray(pos0, m.dtype))
    k = int(capacity)
    extra = k - nbrs0.max_occupancy
    if extra < 0:
        nbrs0 = nbrs0.set(idx=nbrs0.idx[:, :k], max_occupancy=k)
    else:
        nbrs0 = m.plan.allocate(jnp.asarray(pos0, m.dtype), extra_capacity=extra)
    policy = (jax.checkpoint_policies.save_only_these_names("ppe_pressure")
              if save_pressure else None)
    if levels == 2:
        per_block = max(1, int(math.ceil(math.sqrt(n_samples))))
        n_blocks, rest = divmod(n_samples, per_block)
    else:
        per_block, n_blocks, rest = 1, n_samples, 0

    def run(params: Params) -> Array:
        state = m.initial_state(params, nbrs=nbrs0)
        raw0 = sample(state)["gauges"]

        @partial(jax.checkpoint, policy=policy)
        def steps(carry):
            def inner(c, _):
                s, nb = c
                s, nb, _ = step(s, params, nb)
                return (s, nb), None

            carry, _ = jax.lax.scan(inner, carry, None, length=se)
            return carry

        def one_sample(carry, _):
            carry = steps(carry)
            return carry, sample(carry[0])["gauges"]

        def samples(carry, length: int):
            return jax.lax.scan(one_sample, carry, None, length=length)

        carry = (state, nbrs0)
        if truncate_samples is not None:
            kk = int(truncate_samples)
            n_tb, rest_t = divmod(n_samples, kk)

            def tblock(c, _):
                c = (jax.lax.stop_gradient(c[0]), c[1])
                return samples(c, kk)

            carry, readings = jax.lax.scan(tblock, carry, None, length=n_tb)
            readings = readings.reshape(n_tb * kk, -1)
            if rest_t:
                carry = (jax.lax.stop_gradient(carry[0]), carry[1])
                carry, tail = samples(carry, rest_t)
                readings = jnp.concatenate([readings, tail])
        elif levels == 1:
            carry, readings = samples(carry, n_samples)
        else:
            block = jax.checkpoint(lambda c, _: samples(c, per_block))
            carry, readings = jax.lax.scan(block, carry, None, length=n_blocks)
            readings = readings.reshape(n_blocks * per_block, -1)
            if rest:
                carry, tail = samples(carry, rest)
                readings = jnp.concatenate([readings, tail])
        jax.debug.callback(_raise_overflow, carry[1].did_buffer_overflow, capacity=k)
        return readings - raw0[None, :]

    return run


def rollout(scene: Scene, params: Params, capacity: int | None = None,
            margin: float = 1.25) -> Array:
    """Gauge elevations (T, G) in m for ``params``; differentiable in every Params leaf.

    Without ``capacity`` a forward run (outside any trace, so ``params`` must be concrete)
    sizes the neighbour list: its largest occupancy times ``margin``.
    """
    if capacity is None:
        from jaxmps.simulate import Runner

        res = Runner(_cached_model(scene)).run(params)
        capacity = int(res.capacity * margin) + 2
    return make_rollout(scene, capacity)(params)
