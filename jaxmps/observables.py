"""Observables: quantities of the state recorded inside the scan, chosen by name.

Owns the registry :data:`OBSERVABLE` (``output.observables``) and its entries; must not change
the state. An entry is a factory ``fn(model) -> observe(state) -> Array`` of a fixed shape; the
model (:class:`jaxmps.step.Model`) supplies the static masks and constants. The driver records
each named observable at every sample into ``/observables/<name>`` of the run's file (``t`` (T,)
s and ``value`` (T, ...)), :func:`jaxmps.trajectory.trajectory` takes any such function as its
``observe``. Units SI, per metre of width (the flume is 2-D); x from the paddle's mean face,
z = 0 at the bed.

Loads (``body_loads``, ``wall_loads``; :func:`panel_loads`): the force and moment of the
fluid's pressure on a solid, integrated over its face panels (:class:`jaxmps.bodies.Panels`):
F = -sum_s p_s n_s ds_s and M = sum_s (r_s - r_ref) x (-p_s n_s ds_s), anticlockwise positive
with x to the right and z up (M = sum (x - x_ref) F_z - (z - z_ref) F_x), per metre of width.
p_s is the pressure of the wall particle that carries segment s, taken to the segment's
midpoint r_s (l0/2 away on the face) along the hydrostatic gradient: p_s = P_i - rho g (z_s -
z_i) where P_i > 0 (floored at 0 there: a wet particle loads its face with at most its own
pressure), P_i itself where P_i <= 0 (dry, or suction where the PPE keeps negative
pressures). With the midpoint rule this integral is exact for a hydrostatic pressure on every
segment that is entirely wet or dry; a segment the waterline cuts is off by at most
rho g ds^2 / 8.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
from jax import Array

from jaxmps.registry import Registry

__all__ = ["OBSERVABLE", "panel_loads", "panels_of"]

OBSERVABLE = Registry(
    "output.observables",
    "a quantity recorded at every sample: fn(model) -> observe(state) -> Array (fixed shape)")


@OBSERVABLE.register("energy")
def energy(model):
    """Fluid kinetic and potential energy [E_k, E_p] (J/m): E_k = 1/2 rho l0^2 sum |u|^2 and
    E_p = rho g l0^2 sum z over fluid particles (each carries the mass rho l0^2 per metre)."""
    fluid = jnp.asarray(model.fluid_np)
    ph = model.config.physics
    mass = ph.rho * model.particles.l0**2

    def observe(state) -> Array:
        u2 = jnp.sum(state.velocity**2, axis=1)
        ek = 0.5 * mass * jnp.sum(jnp.where(fluid, u2, 0.0))
        ep = mass * ph.g * jnp.sum(jnp.where(fluid, state.position[:, 1], 0.0))
        return jnp.stack([ek, ep])

    return observe


def panels_of(model, which: str = "panels"):
    """The model's :class:`~jaxmps.bodies.Panels`: ``which`` = 'panels' (the bodies) or
    'wall_panels' (the bed or floor, the left wall or paddle, the end wall)."""
    pan = getattr(model.particles, which)
    if pan is None:
        raise ValueError(f"the model's particles carry no {which} (made without a geometry "
                         "build)")
    return pan


def panel_loads(position: Array, pressure: Array, panels, rho: float, g: float) -> Array:
    """Loads [F_x N/m, F_z N/m, M N m/m] (G, 3) on the panels' groups from the particles'
    positions (N, 2) m and pressures (N,) Pa (module docstring); differentiable in both."""
    dtype = pressure.dtype
    idx = jnp.asarray(panels.index)
    ds = jnp.asarray(panels.length, dtype)
    nrm = jnp.asarray(panels.normal, dtype)
    off = jnp.asarray(panels.offset, dtype)
    ref = jnp.asarray(panels.reference, dtype)[jnp.asarray(panels.group)]
    p = pressure[idx]
    face = position[idx] + off
    p_s = jnp.where(p > 0, jnp.maximum(p - rho * g * off[:, 1], 0.0), p)
    f = -(p_s * ds)[:, None] * nrm
    arm = face - ref
    m = arm[:, 0] * f[:, 1] - arm[:, 1] * f[:, 0]
    rows = jnp.concatenate([f, m[:, None]], axis=1)
    return jax.ops.segment_sum(rows, jnp.asarray(panels.group), num_segments=panels.n_groups)


def _loads(model, which: str):
    pan = panels_of(model, which)
    ph = model.config.physics

    def observe(state) -> Array:
        return panel_loads(state.position, state.pressure, pan, ph.rho, ph.g)

    return observe


@OBSERVABLE.register("body_loads")
def body_loads(model):
    """Loads on each fixed body (``bodies``, in their order): (B, 3) rows [F_x, F_z, M] in
    N/m and N m/m, the moment about the body's first point (module docstring)."""
    return _loads(model, "panels")


@OBSERVABLE.register("wall_loads")
def wall_loads(model):
    """Loads on the flume's or tank's own boundaries: (3, 3) rows [F_x, F_z, M] (N/m, N m/m)
    on the bed (or floor; moment about (0, 0)), the left wall or paddle (about (0, 0); a
    flap's panels keep their rest normals) and the end wall (about (length, 0))."""
    return _loads(model, "wall_panels")
