"""Free-surface detection by number density with an auxiliary neighbour-count criterion.

Owns the surface test; must not change pressures. A pressure particle (fluid or wall) is on the
free surface (Dirichlet P = 0) when n*_i < beta n0 (Koshizuka & Oka 1996) and, unless
``count_ratio`` is 0, its neighbour count within re is below count_ratio N0 (Tanaka & Masunaga
2010): the count test keeps interior particles with a momentarily low n* out of the surface.

On the initial square lattice (re = 2.1 l0, beta = 0.97, count_ratio = 0.85) this flags exactly
the top fluid row (8 of the 12 lattice neighbours remain, n = 0.71 n0), and wall particles
above the water (their neighbourhood lacks the fluid side).
"""

from __future__ import annotations

import jax.numpy as jnp
from jax import Array

__all__ = ["free_surface"]


def free_surface(w_n: Array, has_pressure: Array, n0: float, count0: int, beta: float = 0.97,
                 count_ratio: float = 0.85) -> tuple[Array, Array]:
    """Surface flags (N,) bool from weights w_n (N, K) at radius re; also returns n (N,)."""
    n = jnp.sum(w_n, axis=1)
    surface = n < beta * n0
    if count_ratio > 0:
        surface = surface & (jnp.sum(w_n > 0, axis=1) < count_ratio * count0)
    return surface & has_pressure, n
