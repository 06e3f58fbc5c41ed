"""Trajectory: the one nested scan every driver runs, with the reverse-mode memory strategy as an
object (in the spirit of jax-cfd's ``trajectory`` and diffrax's adjoints).

Owns the loop structure (an outer scan over samples, an inner scan over the steps between two
samples) and where gradients are checkpointed or stopped; must not do I/O, allocate neighbour
lists or read a scene. ``step(state, params, nbrs) -> (state, nbrs, diagnostics)`` and
``observe(state) -> pytree`` are pure functions (:meth:`jaxmps.step.Model.make_step`,
:meth:`~jaxmps.step.Model.make_sample`, or any observable with that signature: gauges, probes,
energies, body forces).

Adjoint strategies (forward values are identical for every choice):

- :class:`Direct`: plain scans (the command-line driver, which never differentiates).
- :class:`Checkpointed` ``(levels=1)``: the steps between two samples are wrapped in
  ``jax.checkpoint``: reverse mode stores one carry per sample and recomputes the steps.
  ``levels=2`` also checkpoints blocks of about sqrt(T) samples (memory grows as sqrt(T), for
  one more forward pass). ``save_pressure`` keeps each step's PPE solution (the value named
  ``ppe_pressure`` in the step) in the recomputation instead of solving the PPE again.
- :class:`Truncated` ``(every=K)``: as ``Checkpointed(levels=1)``, and the state's gradient is
  stopped every K samples, so a reading's derivative accounts for the parameters' effect over at
  most the last K samples (truncated back-propagation; the paddle still moves with the traced
  gain throughout).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from typing import Any

import jax
import jax.numpy as jnp

__all__ = ["Adjoint", "Checkpointed", "Direct", "Truncated", "trajectory"]


@dataclass(frozen=True)
class Direct:
    """No checkpointing: for forward runs."""


@dataclass(frozen=True)
class Checkpointed:
    """Checkpoint the steps between samples (``levels=1``) and blocks of about sqrt(T) samples
    (``levels=2``); ``save_pressure`` keeps the PPE solutions in the recomputation."""

    levels: int = 1
    save_pressure: bool = True

    def __post_init__(self) -> None:
        if self.levels not in (1, 2):
            raise ValueError(f"levels: {self.levels!r}; allowed: 1 or 2")


@dataclass(frozen=True)
class Truncated:
    """Checkpointed(levels=1) with the state's gradient stopped every ``every`` samples."""

    every: int
    save_pressure: bool = True

    def __post_init__(self) -> None:
        if isinstance(self.every, bool) or not isinstance(self.every, int) or self.every < 1:
            raise ValueError(f"truncate: {self.every!r} samples; allowed: an integer >= 1")


Adjoint = Direct | Checkpointed | Truncated


def _concat(a: Any, b: Any) -> Any:
    return jax.tree_util.tree_map(lambda x, y: jnp.concatenate([x, y]), a, b)


def _flatten_blocks(tree: Any) -> Any:
    """(blocks, per_block, ...) -> (blocks * per_block, ...) on every leaf."""
    return jax.tree_util.tree_map(lambda x: x.reshape((x.shape[0] * x.shape[1],) + x.shape[2:]),
                                  tree)


def trajectory(step: Callable, observe: Callable, n_samples: int, inner_steps: int,
               adjoint: Adjoint = Direct()) -> Callable:
    """``run(carry, params) -> (carry, (observations, diagnostics))``.

    ``carry`` is ``(state, nbrs)``. ``observations`` stacks ``observe(state)`` after each of the
    ``n_samples`` samples (leading axis T); ``diagnostics`` stacks the step's diagnostics with
    shape (T, inner_steps) per field. Static: ``n_samples``, ``inner_steps``, ``adjoint``.
    """
    n_samples, inner_steps = int(n_samples), int(inner_steps)
    save = getattr(adjoint, "save_pressure", False)
    policy = jax.checkpoint_policies.save_only_these_names("ppe_pressure") if save else None

    def run(carry, params):
        def steps(c):
            def inner(c, _):
                s, nb = c
                s, nb, d = step(s, params, nb)
                return (s, nb), d

            return jax.lax.scan(inner, c, None, length=inner_steps)

        if not isinstance(adjoint, Direct):
            steps = partial(jax.checkpoint, policy=policy)(steps)

        def one_sample(c, _):
            c, d = steps(c)
            return c, (observe(c[0]), d)

        def samples(c, length: int):
            return jax.lax.scan(one_sample, c, None, length=length)

        if isinstance(adjoint, Truncated):
            k = adjoint.every
            n_tb, rest = divmod(n_samples, k)

            def tblock(c, _):
                c = (jax.lax.stop_gradient(c[0]), c[1])
                return samples(c, k)

            carry, out = jax.lax.scan(tblock, carry, None, length=n_tb)
            out = _flatten_blocks(out)
            if rest:
                carry = (jax.lax.stop_gradient(carry[0]), carry[1])
                carry, tail = samples(carry, rest)
                out = _concat(out, tail)
            return carry, out
        if isinstance(adjoint, Checkpointed) and adjoint.levels == 2:
            per_block = max(1, int(math.ceil(math.sqrt(n_samples))))
            n_blocks, rest = divmod(n_samples, per_block)
            block = jax.checkpoint(lambda c, _: samples(c, per_block))
            carry, out = jax.lax.scan(block, carry, None, length=n_blocks)
            out = _flatten_blocks(out)
            if rest:
                carry, tail = samples(carry, rest)
                out = _concat(out, tail)
            return carry, out
        return samples(carry, n_samples)

    return run
