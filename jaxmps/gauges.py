"""Gauges: free-surface elevation and pressure probes, recorded inside the scan.

Owns the estimators; must not change the state.

- Column-mass gauge (default, smooth in particle positions, so gradients reach it):
  reading(x_g) = sum_j K(x_j - x_g) l0^2 over fluid particles, with
  K(s) = 35/(32 b) (1 - (s/b)^2)^3 for |s| < b (unit integral, C2, b = ``gauges.width`` l0).
  It measures the water column's volume per unit length at rest spacing, so weak compression
  does not bias it; the driver removes the still-water offset: eta = reading(t) - reading(0).
- Max-z gauge: the highest fluid particle within l0/2 of x_g, plus l0/2 (not smooth; for
  comparison).
- Pressure probe: the w-weighted mean pressure of pressure particles within re of the point.
x from the left wall's inner face / paddle mean face, z = 0 at the bed (m); pressure in Pa.
"""

from __future__ import annotations

import jax.numpy as jnp
from jax import Array

__all__ = ["column_mass", "max_z", "probe_pressure"]


def column_mass(position: Array, fluid: Array, xg: Array, l0: float, width: float) -> Array:
    """Column-mass readings (G,) in m at gauge positions ``xg`` (G,); ``width`` b in m."""
    s = (position[None, :, 0] - xg[:, None]) / width
    k = jnp.where(jnp.abs(s) < 1.0, (1.0 - s * s) ** 3, 0.0) * (35.0 / (32.0 * width))
    return jnp.sum(jnp.where(fluid[None, :], k, 0.0), axis=1) * (l0 * l0)


def max_z(position: Array, fluid: Array, xg: Array, l0: float) -> Array:
    """Highest fluid particle within l0/2 of each gauge, plus l0/2 (m); shape (G,)."""
    near = fluid[None, :] & (jnp.abs(position[None, :, 0] - xg[:, None]) < 0.5 * l0)
    z = jnp.where(near, position[None, :, 1], -jnp.inf)
    return jnp.max(z, axis=1) + 0.5 * l0


def probe_pressure(position: Array, pressure: Array, has_pressure: Array, points: Array,
                   re: float) -> Array:
    """Weighted mean pressure (P,) in Pa around each probe point (P, 2)."""
    d = position[None, :, :] - points[:, None, :]
    r2 = jnp.sum(d * d, axis=-1)
    ok = has_pressure[None, :] & (r2 < re * re) & (r2 > 0)
    r = jnp.sqrt(jnp.where(ok, r2, 1.0))
    w = jnp.where(ok, re / r - 1.0, 0.0)
    total = jnp.sum(w, axis=1)
    return jnp.sum(w * pressure[None, :], axis=1) / jnp.where(total > 0, total, 1.0)
