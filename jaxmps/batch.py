"""Batches: many parameter sets in one jitted, vmapped rollout, optionally sharded across devices.

Owns batching, padding to the device count and sharding; the physics is :mod:`jaxmps.rollout`
unchanged. The batch axis is sharded with ``NamedSharding(Mesh(devices, ("batch",)),
P("batch"))``: each device runs its slice of members; nothing is exchanged between devices
during the rollout.

Neighbour lists under vmap: a ``lax.cond`` with a batched predicate turns into a select, which
would rebuild every member's list every step. :mod:`jaxmps.neighbors` gives the rebuild
decision a batching rule instead: the whole batch (on each device, its slice) rebuilds when any
member needs it. Members that move alike (one scene, nearby parameters) rebuild together anyway,
so the skin keeps its value (see ``experiments/batch_throughput.py`` for the measurement).

Multi-host: call ``jax.distributed.initialize()`` first in every process (it reads SLURM or
Open MPI variables); ``jax.devices()`` then lists every host's devices and
:func:`batch_rollout` with ``devices=jax.devices()`` shards the batch over all of them. See
docs/gradients.md ("Batches and many devices") for a SLURM launch.
"""

from __future__ import annotations

from collections.abc import Sequence

import jax
import jax.numpy as jnp
import numpy as np
from jax import Array
from jax.sharding import Mesh, NamedSharding
from jax.sharding import PartitionSpec as P

from jaxmps.rollout import make_rollout, size_capacity, with_capacity
from jaxmps.scene import Scene
from jaxmps.state import Params

__all__ = ["batch_params", "batch_rollout", "batch_size"]


def batch_params(base: Params, **fields: Sequence[float] | Array) -> Params:
    """A batch of parameter sets: ``base`` broadcast to the batch, ``fields`` varied.

    Example: ``batch_params(p0, stroke_gain=[0.8, 0.9, 1.0])``. Every given field must have
    the same length B; the result's leaves have shape (B,).
    """
    allowed = ("delta", "stroke_gain")
    bad = [k for k in fields if k not in allowed]
    if bad:
        raise ValueError(f"batch_params: {bad[0]!r} is not a Params field; allowed: {allowed}")
    if not fields:
        raise ValueError("batch_params: give at least one field to vary, e.g. stroke_gain=[...]")
    sizes = {k: len(np.atleast_1d(v)) for k, v in fields.items()}
    if len(set(sizes.values())) != 1:
        raise ValueError(f"batch_params: fields of different lengths {sizes}")
    b = next(iter(sizes.values()))
    dtype = jnp.asarray(base.delta).dtype
    out = {k: jnp.broadcast_to(jnp.asarray(getattr(base, k), dtype), (b,)) for k in allowed}
    out.update({k: jnp.asarray(np.atleast_1d(v), dtype) for k, v in fields.items()})
    return Params(**out)


def batch_size(params: Params) -> int:
    """B of a batch made by :func:`batch_params` (leaves of shape (B,))."""
    shapes = {jnp.shape(x) for x in jax.tree_util.tree_leaves(params)}
    if len(shapes) != 1 or len(next(iter(shapes))) != 1:
        raise ValueError(f"params: leaf shapes {sorted(shapes)}; a batch needs every leaf "
                         "of shape (B,) (use batch_params)")
    return next(iter(shapes))[0]


def _capacity_for(scene: Scene, params: Params, margin: float) -> int:
    """Neighbour capacity from a forward run of the member with the largest stroke (the most
    compression), times ``margin`` (:func:`jaxmps.rollout.size_capacity`)."""
    k = int(np.argmax(np.asarray(params.stroke_gain)))
    member = jax.tree_util.tree_map(lambda x: x[k], params)
    return size_capacity(scene, member, margin)


def batch_rollout(
    scene: Scene,
    params: Params,
    *,
    capacity: int | None = None,
    devices: Sequence[jax.Device] | None = None,
    margin: float = 1.25,
    retries: int = 2,
) -> Array:
    """Gauge elevations (B, T, G) m for a batch of ``params`` (leaves of shape (B,)).

    ``devices``: shard the batch across these devices (default: unsharded, on the default
    device). B is padded to a multiple of the device count with copies of the last member,
    which are dropped from the result. ``capacity`` defaults to a forward run's (see
    :func:`_capacity_for`); if a member overflows it anyway, the batch re-runs with 1.5x the
    capacity, up to ``retries`` times, so an overflow never returns wrong values.
    """
    b = batch_size(params)
    cap = capacity if capacity is not None else _capacity_for(scene, params, margin)
    n_dev = len(devices) if devices else 1
    pad = (-b) % n_dev
    if pad:
        params = jax.tree_util.tree_map(
            lambda x: jnp.concatenate([x, jnp.broadcast_to(x[-1:], (pad,))]), params)
    sharding = None
    if devices:
        mesh = Mesh(np.asarray(list(devices)), ("batch",))
        sharding = NamedSharding(mesh, P("batch"))
        params = jax.device_put(params, sharding)

    def run_at(c: int) -> Array:
        run = make_rollout(scene, c)
        fn = jax.jit(jax.vmap(run), in_shardings=sharding, out_shardings=sharding) \
            if sharding is not None else jax.jit(jax.vmap(run))
        return fn(params)

    out, _ = with_capacity(run_at, cap, retries=retries)
    return out[:b]
