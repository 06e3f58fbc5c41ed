"""Absorbers at the far end of a flume: relaxation zone and damping zone (velocity only).

Owns the zone weight functions and their application to fluid velocities; must not touch
positions or pressure. x from the paddle's mean face (m); the zone spans
[x_end - length, x_end].

- ``damping`` (Altomare et al. 2017): u <- u max(0, 1 - dt beta_d f^2), f = min(1, dist/L_d),
  beta_d = ``absorber.strength`` (1/s).
- ``relaxation`` (Altomare et al. 2018, the DualSPHysics profile): xi = (x - x_c)/(W/2),
  f(xi) = [tanh((xi + psi) b) - tanh((xi - psi) b) - f_sub] / f_div with psi = 0.9, b = 1, and
  u <- f_x u_target + (1 - f_x) u with f_x = min(1, f strength dt), u_target = 0 (absorption).
"""

from __future__ import annotations

import math

import jax.numpy as jnp
from jax import Array

from jaxmps.registry import Registry

__all__ = ["ABSORBER", "make_absorber"]

ABSORBER = Registry(
    "absorber.kind",
    "velocity factor of a far-end zone: fn(x0 (m, zone start), length (m), strength (1/s), "
    "dt (s)) -> factor(x (N,)) -> (N,) in [0, 1]", extra=("none",))


def _relaxation_profile(xi: Array, psi: float = 0.9, b: float = 1.0) -> Array:
    f_sub = math.tanh((1 + psi) * b) - math.tanh((1 - psi) * b)
    f_div = 2 * math.tanh(psi * b) - f_sub
    f = (jnp.tanh((xi + psi) * b) - jnp.tanh((xi - psi) * b) - f_sub) / f_div
    return jnp.clip(f, 0.0, 1.0)


@ABSORBER.register("relaxation")
def _relaxation(x0: float, length: float, strength: float, dt: float):
    xc = x0 + 0.5 * length

    def factor(x):
        xi = (x - xc) / (0.5 * length)
        f = jnp.where(jnp.abs(xi) <= 1.0, _relaxation_profile(xi), 0.0)
        # Beyond the centre the zone stays fully on up to the end wall.
        f = jnp.where(xi > 0.0, 1.0, f)
        return 1.0 - jnp.minimum(1.0, f * strength * dt)

    return factor


@ABSORBER.register("damping")
def _damping(x0: float, length: float, strength: float, dt: float):
    def factor(x):
        f = jnp.clip((x - x0) / length, 0.0, 1.0)
        return jnp.maximum(0.0, 1.0 - dt * strength * f * f)

    return factor


def make_absorber(kind: str, x_end: float, length: float, strength: float, dt: float):
    """Return absorb(position (N, 2), velocity (N, 2), fluid (N,) bool) -> velocity for the
    zone [x_end - length, x_end] (m) of the registered ``kind``."""
    if kind not in ABSORBER or kind in ABSORBER.extra:
        names = ", ".join(repr(n) for n in ABSORBER if n not in ABSORBER.extra)
        raise ValueError(f"absorber.kind: {kind!r} is not one of {names}")
    x0 = x_end - length
    factor = ABSORBER[kind](x0, length, strength, dt)

    def absorb(position: Array, velocity: Array, fluid: Array) -> Array:
        fac = jnp.where(fluid & (position[:, 0] > x0), factor(position[:, 0]), 1.0)
        return velocity * fac[:, None]

    return absorb
