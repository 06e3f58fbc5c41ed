"""Observables: quantities of the state recorded inside the scan, chosen by name.

Owns the registry :data:`OBSERVABLE` (``output.observables``) and its entries; must not change
the state. An entry is a factory ``fn(model) -> observe(state) -> Array`` of a fixed shape; the
model (:class:`jaxmps.step.Model`) supplies the static masks and constants. The driver records
each named observable at every sample into ``/observables/<name>`` of the run's file (``t`` (T,)
s and ``value`` (T, ...)), :func:`jaxmps.trajectory.trajectory` takes any such function as its
``observe``. Units SI, per metre of width (the flume is 2-D); x from the paddle's mean face,
z = 0 at the bed.
"""

from __future__ import annotations

import jax.numpy as jnp
from jax import Array

from jaxmps.registry import Registry

__all__ = ["OBSERVABLE"]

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
