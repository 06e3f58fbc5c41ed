"""Neighbours: a thin wrapper around jax-md's dense cell-list neighbour list.

Owns the shift into jax-md's positive box, the pair mask (dummy particles are never centres) and
the rebuild decision; must not compute physics.

jax-md stores pairs with |r| < cutoff + skin; the physics masks r < re itself. The list stays
valid while every particle has moved less than skin/2 from the positions of the last build.
Because one step moves particles again after the check (predictor, corrector), the rebuild is
forced early: when max |r - r_ref| + 2 dt (max |u| + g dt) >= skin/2.

Batches: under ``jax.vmap`` a ``lax.cond`` with a batched predicate becomes a select that
evaluates both branches, so every member would rebuild every step (jax-md's own update does
this). The rebuild decision is therefore a :func:`jax.custom_batching.custom_vmap` function
whose batching rule takes one decision for the whole batch: all members rebuild together when
any member needs it, and none otherwise. A rebuild that a member did not need is harmless (its
list still holds every pair within the cutoff), so batched results equal single runs.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
from jax import Array
from jax.custom_batching import custom_vmap


def _import_partition_and_space():
    """jax_md.partition and jax_md.space without running jax_md/__init__, which imports every
    jax-md module (energy, nn, rigid_body: 11 s of every start on this 2-core CPU, beside one
    other job) where these two need only jax_md.util and jax_md.dataclasses. A stand-in
    package object is put in sys.modules while they load and removed after, so a later
    ``import jax_md`` runs the real __init__ (which finds these submodules already loaded,
    the same module objects)."""
    import importlib
    import importlib.util
    import sys
    import types

    names = ("jax_md.partition", "jax_md.space")
    if "jax_md" in sys.modules:
        return tuple(importlib.import_module(n) for n in names)
    spec = importlib.util.find_spec("jax_md")
    stand_in = types.ModuleType("jax_md")
    stand_in.__path__ = list(spec.submodule_search_locations)
    stand_in.__spec__ = spec
    sys.modules["jax_md"] = stand_in
    try:
        return tuple(importlib.import_module(n) for n in names)
    finally:
        if sys.modules.get("jax_md") is stand_in:
            del sys.modules["jax_md"]


partition, space = _import_partition_and_space()

__all__ = ["NeighborPlan", "make_plan"]


@dataclass(frozen=True)
class NeighborPlan:
    """Static neighbour-list settings and the jax-md functions built from them."""

    cutoff: float
    skin: float
    origin: np.ndarray
    box: np.ndarray
    fns: Any
    maybe_rebuild: Any

    def allocate(self, position: Array | np.ndarray, extra_capacity: int = 0):
        """Allocate a list (not jittable: reads occupancy into Python ints)."""
        return self.fns.allocate(jnp.asarray(position) - self.origin,
                                 extra_capacity=extra_capacity)

    def update(self, position: Array, nbrs, velocity_bound: Array, dt: float):
        """Update (jittable); rebuilds when the displacement criterion above says so.

        Returns (nbrs, rebuilt) with ``rebuilt`` a bool scalar (per member under vmap; the
        batch rebuilds when any member's flag is set). No gradient flows through the list.
        """
        shifted = jax.lax.stop_gradient(position) - self.origin
        disp = jnp.max(jnp.sum((shifted - nbrs.reference_position) ** 2, axis=1))
        need = jnp.sqrt(disp) + 2.0 * jax.lax.stop_gradient(dt * velocity_bound) >= 0.5 * self.skin
        return self.maybe_rebuild(need, shifted, nbrs), need


def _make_maybe_rebuild(update_fn):
    """``maybe_rebuild(need, shifted, nbrs) -> nbrs`` with the batch-wide decision under vmap."""

    def rebuild(shifted: Array, nbrs):
        # jax-md rebuilds when the reference positions are far from the current ones.
        return update_fn(shifted, nbrs.set(reference_position=nbrs.reference_position + 1e6))

    @custom_vmap
    def maybe_rebuild(need, shifted, nbrs):
        return jax.lax.cond(need, lambda nb: rebuild(shifted, nb), lambda nb: nb, nbrs)

    @maybe_rebuild.def_vmap
    def batched(axis_size, in_batched, need, shifted, nbrs):
        def bcast(x, is_batched):
            return x if is_batched else jnp.broadcast_to(x, (axis_size, *jnp.shape(x)))

        need, shifted, nbrs = jax.tree_util.tree_map(bcast, (need, shifted, nbrs),
                                                     tuple(in_batched))
        out = jax.lax.cond(jnp.any(need), lambda nb: jax.vmap(rebuild)(shifted, nb),
                           lambda nb: nb, nbrs)
        return out, jax.tree_util.tree_map(lambda _: True, out)

    return maybe_rebuild


def make_plan(
    cutoff: float,
    skin: float,
    bounds: tuple[float, float, float, float],
    centre_mask: np.ndarray,
    capacity_multiplier: float = 1.3,
) -> NeighborPlan:
    """Plan a dense neighbour list for ``cutoff`` (m) with ``skin`` (m) over ``bounds`` (m).

    ``centre_mask`` (N,) bool: particles whose rows are needed (dummies are not); rows of the
    others are emptied, which keeps their pairs out of every sweep.
    """
    x_min, z_min, x_max, z_max = bounds
    cell = cutoff + skin
    origin = np.array([x_min - cell, z_min - cell])
    box = np.array([x_max - x_min + 2 * cell, z_max - z_min + 2 * cell])
    box = np.maximum(box, 3.5 * cell)  # fewer than 3 cells silently disables the cell list
    n = len(centre_mask)
    drop_row = jnp.asarray(~np.asarray(centre_mask, bool))

    def mask_fn(idx):
        return jnp.where(drop_row[:, None], n, idx)

    displacement, _ = space.free()
    fns = partition.neighbor_list(
        displacement,
        jnp.asarray(box),
        cutoff,
        dr_threshold=skin,
        capacity_multiplier=capacity_multiplier,
        format=partition.Dense,
        custom_mask_function=mask_fn,
    )
    return NeighborPlan(cutoff=cutoff, skin=skin, origin=origin, box=box, fns=fns,
                        maybe_rebuild=_make_maybe_rebuild(fns.update))
