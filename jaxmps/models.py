"""Models: the registries of the step's interchangeable model choices and their entries.

Owns the name -> function maps that the scene keys choose from (``physics.gradient_reference``,
``physics.surface_test``, ``physics.ppe_source``, ``physics.laplacian``, ``physics.av_form``,
``solver.warm_start``); must not hold state or do I/O. Each registry has one signature, stated
below; :mod:`jaxmps.step` calls the entry the config names, and :data:`jaxmps.scene.SCHEMA` uses
the registry for the key's allowed values. Shapes: N particles, K neighbour slots; pressures in
Pa, positions in m (x from the paddle's mean face, z = 0 at the bed).

Adding a variant: write the function with the registry's signature, decorate it with
``@REGISTRY.register("name")`` (here or in your own module, imported before the scene is
loaded), and test it; ``--set physics.<key>=name`` then selects it (``docs/extending.md``).
"""

from __future__ import annotations

import jax.numpy as jnp
from jax import Array

from jaxmps import operators as ops
from jaxmps.pressure import source as kondo_koshizuka_source
from jaxmps.registry import Registry
from jaxmps.surface import free_surface

__all__ = [
    "AV_FORM",
    "GRADIENT_REFERENCE",
    "LAPLACIAN",
    "PPE_SOURCE",
    "SURFACE_TEST",
    "WARM_START",
]

GRADIENT_REFERENCE = Registry(
    "physics.gradient_reference",
    "reference pressure P^_i of the gradient: fn(p (N,), position (N, 2), idx (N, K), w (N, K) "
    "weights of pressure neighbours at re_n, rho_g) -> p_hat (N,)")
SURFACE_TEST = Registry(
    "physics.surface_test",
    "free-surface flags: fn(w_n (N, K) at re_n, has_pressure (N,), n0, count0, beta, "
    "count_ratio) -> (surface (N,) bool, n (N,))")
PPE_SOURCE = Registry(
    "physics.ppe_source",
    "PPE right-hand side (1/s^2): fn(n_star, n_k, n_prev (N,), n0, dt, b_coef, gamma_coef) "
    "-> rhs (N,)")
LAPLACIAN = Registry(
    "physics.laplacian",
    "Laplacian weights (PPE and viscosity; coefficient 2d/(lambda0 n0) applied by the caller): "
    "fn(geom: PairGeometry, re (m)) -> w (N, K)")
AV_FORM = Registry(
    "physics.av_form",
    "artificial viscosity's velocity-difference form: fn(velocity (N, 2), idx, geom, w (N, K) "
    "of fluid neighbours at re_n, n0, det_min) -> grad_u (N, 2, 2) or None (the seed's u_ji)")
WARM_START = Registry(
    "solver.warm_start",
    "CG initial guess: fn(pressure (N,), pressure_prev (N,)) -> guess (N,)")


# -- gradient reference ---------------------------------------------------------------------
@GRADIENT_REFERENCE.register("min")
def _min(p: Array, position: Array, idx: Array, w: Array, rho_g: float) -> Array:
    """The seed's P^_i: the minimum over i and its pressure neighbours."""
    return ops.neighbourhood_min(p, idx, w)


@GRADIENT_REFERENCE.register("self")
def _self(p: Array, position: Array, idx: Array, w: Array, rho_g: float) -> Array:
    """P_i itself (the plain difference form)."""
    return p


@GRADIENT_REFERENCE.register("min_piezometric")
def _min_piezometric(p: Array, position: Array, idx: Array, w: Array, rho_g: float) -> Array:
    """P_i less the neighbourhood's drop in the piezometric pressure P + rho g z."""
    return ops.piezometric_min(p, position[:, 1], rho_g, idx, w)


# -- free surface ---------------------------------------------------------------------------
SURFACE_TEST.register("density_count")(free_surface)

# -- PPE source -----------------------------------------------------------------------------
PPE_SOURCE.register("kondo_koshizuka")(kondo_koshizuka_source)


# -- Laplacian ------------------------------------------------------------------------------
@LAPLACIAN.register("standard")
def _standard_laplacian(geom: ops.PairGeometry, re: float) -> Array:
    """Koshizuka's Laplacian with the kernel w = re / r - 1 (r < re)."""
    return ops.weight(geom, re)


# -- artificial viscosity form ----------------------------------------------------------------
@AV_FORM.register("seed")
def _av_seed(velocity, idx, geom, w, n0, det_min):
    """The seed's term on u_ji itself."""
    return None


@AV_FORM.register("filtered")
def _av_filtered(velocity, idx, geom, w, n0, det_min):
    """On u_ji less its linear part: the corrected velocity gradient of fluid neighbours."""
    return ops.velocity_gradient(velocity, idx, geom, w, n0, det_min)


# -- CG warm start ----------------------------------------------------------------------------
@WARM_START.register("previous")
def _previous(pressure: Array, pressure_prev: Array) -> Array:
    return pressure


@WARM_START.register("extrapolate")
def _extrapolate(pressure: Array, pressure_prev: Array) -> Array:
    """Linear extrapolation from two levels, clipped at zero."""
    return jnp.maximum(2.0 * pressure - pressure_prev, 0.0)
