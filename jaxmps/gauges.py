"""Gauges: free-surface elevation and pressure probes, recorded inside the scan.

Owns the estimators; must not change the state.

- Column-mass gauge (default, smooth in particle positions, so gradients reach it):
  reading(x_g) = sum_j K(x_j - x_g) l0^2 over fluid particles, with
  K(s) = 35/(32 b) (1 - (s/b)^2)^3 for |s| < b (unit integral, C2, b = ``gauges.width`` l0).
  It measures the water column's volume per unit length at rest spacing, so weak compression
  does not bias it; the driver removes the still-water offset: eta = reading(t) - reading(0).
- Pressure probe: the w-weighted mean pressure of pressure particles within re of the point.
x from the left wall's inner face / paddle mean face, z = 0 at the bed (m); pressure in Pa.
"""

from __future__ import annotations

import jax.numpy as jnp
from jax import Array

__all__ = ["column_mass", "probe_pressure"]


def column_mass(position: Array, fluid: Array, xg: Array, l0: float, width: float) -> Array:
    """Column-mass readings (G,) in m at gauge positions ``xg`` (G,); ``width`` b in m."""
    s = (position[None, :, 0] - xg[:, None]) / width
    k = jnp.where(jnp.abs(s) < 1.0, (1.0 - s * s) ** 3, 0.0) * (35.0 / (32.0 * width))
    return jnp.sum(jnp.where(fluid[None, :], k, 0.0), axis=1) * (l0 * l0)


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
