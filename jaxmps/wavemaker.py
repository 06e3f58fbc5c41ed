"""Wavemaker: the paddle's prescribed motion as a traced function of time and stroke gain.

Owns the paddle kinematics (piston first or second order after Madsen 1971, flap first order)
and the raised-cosine ramp; must not touch fluid particles. The paddle is a dynamic boundary:
its wall and dummy particles take the prescribed positions and velocities every step.

x from the paddle's mean face, z = 0 at the bed (metres). Displacement X(t) > 0 moves the paddle
towards the waves. With X = (S0/2) sin(omega t) the elevation at the paddle is
eta = (H/2) cos(k x - omega t): in phase with the paddle velocity.
"""

from __future__ import annotations

from dataclasses import dataclass

import jax.numpy as jnp
from jax import Array

from jaxmps import wavetheory
from jaxmps.scene import Scene

__all__ = ["Paddle", "make_paddle"]


@dataclass(frozen=True)
class Paddle:
    """Paddle motion constants (numpy floats) and the jittable motion function."""

    kind: str
    omega: float
    amp1: float  # first-harmonic amplitude at gain 1 (m; at the still-water level for a flap)
    amp2: float  # second-harmonic amplitude at gain 1 (m), piston order 2 only
    ramp_time: float  # s
    depth: float  # m, flap hinge-to-SWL distance

    @property
    def max_travel(self) -> float:
        """Largest excursion (m) at gain 1.5 (room for calibration)."""
        return 1.5 * self.amp1 + 2.25 * abs(self.amp2)

    def signal(self, t: Array, gain: Array) -> tuple[Array, Array]:
        """Paddle displacement X(t) (m) and velocity dX/dt (m/s) at the still-water level."""
        w = self.omega
        s = gain * self.amp1 * jnp.sin(w * t) + gain**2 * self.amp2 * jnp.sin(2 * w * t)
        ds = gain * self.amp1 * w * jnp.cos(w * t) + gain**2 * self.amp2 * 2 * w * jnp.cos(
            2 * w * t)
        if self.ramp_time <= 0:
            return s, ds
        tr = self.ramp_time
        ph = jnp.clip(t / tr, 0.0, 1.0)
        ramp = 0.5 - 0.5 * jnp.cos(jnp.pi * ph)
        dramp = jnp.where(t < tr, 0.5 * jnp.pi / tr * jnp.sin(jnp.pi * ph), 0.0)
        return ramp * s, dramp * s + ramp * ds

    def place(self, base: Array, t: Array, gain: Array) -> tuple[Array, Array]:
        """Positions and velocities (M, 2) of paddle particles with rest positions ``base``."""
        x, dx = self.signal(t, gain)
        if self.kind == "piston":
            pos = base + jnp.stack([x, 0.0 * x])[None, :]
            vel = jnp.broadcast_to(jnp.stack([dx, 0.0 * dx]), base.shape)
            return pos, vel
        # Flap hinged at the bed (0, 0): rotation angle theta with tan(theta) = X / h.
        theta = jnp.arctan(x / self.depth)
        dtheta = dx / self.depth / (1.0 + (x / self.depth) ** 2)
        c, s = jnp.cos(theta), jnp.sin(theta)
        px = base[:, 0] * c + base[:, 1] * s
        pz = -base[:, 0] * s + base[:, 1] * c
        pos = jnp.stack([px, pz], axis=1)
        vel = dtheta * jnp.stack([pz, -px], axis=1)
        return pos, vel


def make_paddle(scene: Scene) -> Paddle:
    """Paddle of a flume scene from its wave keys (theoretical stroke at gain 1)."""
    case = wavetheory.describe(scene["wave.height"], scene["wave.period"], scene.water_depth,
                               g=scene["physics.g"])
    kind = scene["wavemaker.kind"]
    if kind == "piston":
        amp1 = 0.5 * case.stroke_piston
        amp2 = case.madsen_x2 if scene["wave.order"] == 2 else 0.0
    else:
        amp1, amp2 = 0.5 * wavetheory.flap_stroke(case), 0.0
    return Paddle(kind=kind, omega=float(case.omega), amp1=float(amp1), amp2=float(amp2),
                  ramp_time=float(scene["wave.ramp_periods"] * scene["wave.period"]),
                  depth=float(scene.water_depth))


