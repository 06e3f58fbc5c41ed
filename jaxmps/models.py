"""Models: the registries of the step's interchangeable model choices and their entries.

Owns the name -> function maps that the scene keys choose from (``physics.gradient_reference``,
``physics.gradient_form``, ``physics.surface_test``, ``physics.surface_bc``,
``physics.ppe_source``, ``physics.laplacian``, ``physics.av_form``, ``solver.warm_start``);
must not hold state or do I/O. Each registry has one signature, stated below;
:mod:`jaxmps.step` calls the entry the config names, and :data:`jaxmps.scene.SCHEMA` uses the
registry for the key's allowed values. Shapes: N particles, K neighbour slots; pressures in
Pa, positions in m (x from the paddle's mean face, z = 0 at the bed).

Adding a variant: write the function with the registry's signature, decorate it with
``@REGISTRY.register("name")`` (here or in your own module, imported before the scene is
loaded), and test it; ``--set physics.<key>=name`` then selects it (``docs/extending.md``).
"""

from __future__ import annotations

from typing import NamedTuple

import jax.numpy as jnp
import numpy as np
from jax import Array

from jaxmps import operators as ops
from jaxmps.kernel import lattice_constants
from jaxmps.pressure import source as kondo_koshizuka_source
from jaxmps.registry import Registry
from jaxmps.surface import free_surface

__all__ = [
    "AV_FORM",
    "AVConstants",
    "GRADIENT_FORM",
    "GRADIENT_REFERENCE",
    "LAPLACIAN",
    "PPE_SOURCE",
    "SourceContext",
    "SURFACE_BC",
    "SURFACE_TEST",
    "WARM_START",
    "scale_reference",
]

GRADIENT_REFERENCE = Registry(
    "physics.gradient_reference",
    "reference pressure P^_i of the gradient: fn(p (N,), position (N, 2), idx (N, K), w (N, K) "
    "weights of pressure neighbours at re_n, rho_g) -> p_hat (N,)")
SURFACE_TEST = Registry(
    "physics.surface_test",
    "free-surface flags: fn(w_n (N, K) at re_n, has_pressure (N,), n0, count0, beta, "
    "count_ratio) -> (surface (N,) bool, n (N,))")
GRADIENT_FORM = Registry(
    "physics.gradient_form",
    "pressure gradient from P and its reference P^: fn(p, p_hat (N,), idx (N, K), geom at r*, "
    "w (N, K) of pressure neighbours at re_n, n0, correct, det_min) -> grad P (N, 2) Pa/m")
SURFACE_BC = Registry(
    "physics.surface_bc",
    "free-surface pressure condition: fn(idx (N, K), geom at r*, w_lap (N, K), surface (N,), "
    "has_pressure (N,), l0 (m)) -> (active (N,) the PPE's unknowns, extra_diag (N,) weight of "
    "P = 0 images on the diagonal, in units of w_lap, or None)")
PPE_SOURCE = Registry(
    "physics.ppe_source",
    "PPE right-hand side (1/s^2; the PPE is -(1/rho) lap P + alpha/dt^2 P = rhs): "
    "fn(ctx: SourceContext) -> rhs (N,)")
LAPLACIAN = Registry(
    "physics.laplacian",
    "Laplacian weights (PPE and viscosity; coefficient 2d/(lambda0 n0) applied by the caller): "
    "fn(geom: PairGeometry, re (m), l0 (m)) -> w (N, K)")


class SourceContext(NamedTuple):
    """What a PPE source may use. n_star (N,) at r*, n_k at r^k, n_prev = n^{k-1}, all at the
    source radius ``re`` (m, ``re_l0`` in l0); n0 at ``re``; dt (s);
    b_coef (1/s), gamma_coef (1/s^2) the Kondo-Koshizuka coefficients at this dt; rho
    (kg/m^3); u_star (N, 2) predicted velocities with geom_star (pairs at r*); u_k (N, 2)
    velocities at t^k with geom_k (pairs at r^k); idx (N, K)."""

    n_star: Array
    n_k: Array
    n_prev: Array
    n0: float
    dt: float
    b_coef: float
    gamma_coef: float
    rho: float
    re: float
    re_l0: float
    idx: Array
    u_star: Array
    geom_star: ops.PairGeometry
    u_k: Array
    geom_k: ops.PairGeometry


AV_FORM = Registry(
    "physics.av_form",
    "artificial viscosity: fn(velocity (N, 2), idx, geom, w (N, K) of fluid neighbours at "
    "re_n, mask (N, K) of the pairs it acts on, delta, k: AVConstants) -> acceleration "
    "(N, 2) m/s^2")


class AVConstants(NamedTuple):
    """What an artificial-viscosity form may use besides the pairs: radius ``re`` (m), sound
    speed ``c`` (m/s), ``n0`` at re, ``det_min`` of the corrected gradient,
    ``approaching_only``, and the ``fluid`` (N,) mask."""

    re: float
    c: float
    n0: float
    det_min: float
    approaching_only: bool
    fluid: Array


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


def scale_reference(p: Array, p_hat: Array, scale: float) -> Array:
    """``physics.reference_scale``: the reference's offset scaled, P^_i -> P_i - s (P_i - P^_i)
    (s = 1: ``p_hat`` itself, untraced; s = 0: P_i, the consistent difference form)."""
    return p_hat if scale == 1.0 else p - scale * (p - p_hat)


# -- gradient form --------------------------------------------------------------------------
@GRADIENT_FORM.register("seed")
def _gradient_seed(p, p_hat, idx, geom, w, n0, correct, det_min):
    """The seed's C_i^-1 (1/n0) sum_j (P_j - P^_i) r_ij w / r^2 (``physics.gradient_correction``
    and ``physics.det_min`` apply)."""
    return ops.gradient(p, p_hat, idx, geom, w, n0, correct, det_min)


@GRADIENT_FORM.register("cmps")
def _gradient_cmps(p, p_hat, idx, geom, w, n0, correct, det_min):
    """Khayyer & Gotoh (2008) CMPS: (d/n0) sum_j [(P_i + P_j) - (P^_i + P^_j)] r_ij w / r^2,
    no corrective matrix (pair forces equal, opposite, central)."""
    return ops.cmps_gradient(p, p_hat, idx, geom, w, n0)


# -- free surface ---------------------------------------------------------------------------
SURFACE_TEST.register("density_count")(free_surface)


@SURFACE_BC.register("dirichlet")
def _surface_dirichlet(idx, geom, w_lap, surface, has_pressure, l0):
    """The seed's condition: P = 0 on the flagged surface particles themselves."""
    return has_pressure & ~surface, None


@SURFACE_BC.register("ghost")
def _surface_ghost(idx, geom, w_lap, surface, has_pressure, l0):
    """P = 0 at the true surface, l0/2 beyond the outer particle layer, by linear
    extrapolation to the missing neighbours (:func:`jaxmps.operators.surface_ghost_weight`).
    Every pressure particle is an unknown; the surface rows keep a zero right-hand side."""
    extra = ops.surface_ghost_weight(idx, geom, w_lap, surface, 0.5 * l0)
    return has_pressure, jnp.where(has_pressure, extra, 0.0)

# -- PPE source -----------------------------------------------------------------------------
@PPE_SOURCE.register("kondo_koshizuka")
def _kondo_koshizuka(ctx: SourceContext) -> Array:
    """The seed's source: (n*-2n^k+n^{k-1})/(n0 dt^2) + B dn/(n0 dt) + Gamma dn0/n0."""
    return kondo_koshizuka_source(ctx.n_star, ctx.n_k, ctx.n_prev, ctx.n0, ctx.dt, ctx.b_coef,
                                  ctx.gamma_coef)


def hs_lattice_factor(re_over_l0: float) -> float:
    """d n0 / (n0 + N) on the square lattice at radius re (in l0): the factor that makes
    -(1/n0) Dn/Dt (HS) equal div u for a linear velocity field: for u = (x, z) every pair has
    r_ij . u_ij = r^2, so -(1/n0) Dn/Dt = (1/n0) sum re/r = (1/n0) sum (w + 1) = 1 + N/n0,
    against div u = d = 2. 0.7055 at re = 2.1 l0, 0.8078 at 3.1 l0."""
    k = lattice_constants(re_over_l0)
    return 2.0 * k.n0 / (k.n0 + k.count)


def _hs_rates(ctx: SourceContext, normalised: bool, at_k: bool):
    """(Dn/Dt)* at r* from u*, and (Dn/Dt)^k at r^k from u^k (or None); 1/s."""
    c = hs_lattice_factor(ctx.re_l0) if normalised else 1.0
    rate_star = c * ops.density_rate(ctx.u_star, ctx.idx, ctx.geom_star, ctx.re)
    rate_k = c * ops.density_rate(ctx.u_k, ctx.idx, ctx.geom_k, ctx.re) if at_k else None
    return rate_star, rate_k


def _hs(ctx: SourceContext, normalised: bool) -> Array:
    rate_star, _ = _hs_rates(ctx, normalised, at_k=False)
    return rate_star / (ctx.n0 * ctx.dt)


def _ecs(ctx: SourceContext, normalised: bool) -> Array:
    rate_star, rate_k = _hs_rates(ctx, normalised, at_k=True)
    err = (ctx.n_k - ctx.n0) / ctx.n0
    return (rate_star + jnp.abs(err) * rate_k + jnp.abs(rate_k) * err) / (ctx.n0 * ctx.dt)


@PPE_SOURCE.register("hs")
def _hs_normalised(ctx: SourceContext) -> Array:
    """Khayyer & Gotoh (2009) HS source, lattice-normalised: c (Dn/Dt)* / (n0 dt), with
    (Dn/Dt)* = -re sum_j (r_ij . u_ij) / r^3 at r* from u* (r < re, every neighbour, dummies
    included) and c = d n0 / (n0 + N) so that -(c/n0) Dn/Dt = div u on the lattice. It is
    (1/rho) of openmps's del^2 P = -(rho/(n0 dt)) Dn/Dt: our PPE is -(1/rho) lap P + ... = rhs."""
    return _hs(ctx, True)


@PPE_SOURCE.register("hs_raw")
def _hs_raw(ctx: SourceContext) -> Array:
    """The HS source without the lattice factor (as openmps writes it): (Dn/Dt)* / (n0 dt)."""
    return _hs(ctx, False)


@PPE_SOURCE.register("ecs")
def _ecs_normalised(ctx: SourceContext) -> Array:
    """Khayyer & Gotoh (2011) ECS: HS plus the error-compensating terms with dynamic
    coefficients, [(Dn/Dt)* + |e| (Dn/Dt)^k + |(Dn/Dt)^k| e] / (n0 dt), e = (n^k - n0)/n0,
    (Dn/Dt)^k from u^k at r^k; every rate lattice-normalised as in ``hs``. As openmps's
    ComputeErrorCorrection (ecs = |e| speed + |speed| e, b = -rho/(n0 dt)(speed + ecs)). Surface
    rows carry no source (their right-hand side is zeroed by the caller): ECS is off there."""
    return _ecs(ctx, True)


@PPE_SOURCE.register("hs_gamma")
def _hs_gamma(ctx: SourceContext) -> Array:
    """HS with the Kondo-Koshizuka density-error term (our variant, not from a paper): the
    lattice-normalised c (Dn/Dt)* / (n0 dt) of ``hs`` plus Gamma (n^k - n0) / n0. HS and ECS
    alone carry no restoring term at rest ((Dn/Dt)^k is zero there), and in the still tank the
    particles compacted until the neighbour list overflowed (experiments/quality.py, parts
    still of ``hs`` and ``ecs``); the Gamma term pulls n back to n0 as the seed's source does."""
    return _hs(ctx, True) + ctx.gamma_coef * (ctx.n_k - ctx.n0) / ctx.n0


@PPE_SOURCE.register("ecs_raw")
def _ecs_raw(ctx: SourceContext) -> Array:
    """ECS without the lattice factor (as openmps writes it)."""
    return _ecs(ctx, False)


# -- Laplacian ------------------------------------------------------------------------------
@LAPLACIAN.register("standard")
def _standard_laplacian(geom: ops.PairGeometry, re: float, l0: float) -> Array:
    """Koshizuka's Laplacian with the kernel w = re / r - 1 (r < re)."""
    return ops.weight(geom, re)


def hl_lattice_factor(re_over_l0: float) -> float:
    """k = 2 d n0 / ((5 - d) re sum_j 1/r_ij) on the square lattice (lengths in l0): the factor
    that makes the HL Laplacian exact for phi = x^2 + z^2 (lap = 2d) on the lattice. 0.4703
    at re = 2.1 l0, 0.5386 at 3.1 l0."""
    m = int(np.ceil(re_over_l0)) + 1
    i, j = np.meshgrid(np.arange(-m, m + 1), np.arange(-m, m + 1), indexing="ij")
    r = np.hypot(i, j).ravel()
    r = r[(r > 0) & (r < re_over_l0)]
    n0 = lattice_constants(re_over_l0).n0
    return float(4.0 * n0 / (3.0 * re_over_l0 * np.sum(1.0 / r)))


@LAPLACIAN.register("hl")
def _hl_laplacian(geom: ops.PairGeometry, re: float, l0: float) -> Array:
    """Khayyer & Gotoh (2010) higher-order Laplacian, <lap phi>_i = (k/n0) sum_j 3 re phi_ij/r^3
    in 2D (r < re), k = :func:`hl_lattice_factor` (exact for a quadratic field on the
    lattice). Returned as weights for the caller's coefficient 2d/(lambda0 n0):
    w = k 3 re lambda0 / (2d r^3); symmetric in i, j, so the PPE stays symmetric."""
    kc = lattice_constants(re / l0)
    lam = kc.lambda0 * l0 * l0
    k = hl_lattice_factor(re / l0)
    inside = geom.valid & (geom.r < re)
    return jnp.where(inside, k * 3.0 * re * lam / (4.0 * geom.r ** 3), 0.0)


# -- artificial viscosity form ----------------------------------------------------------------
@AV_FORM.register("seed")
def _av_seed(velocity, idx, geom, w, mask, delta, k: AVConstants):
    """The seed's term on u_ji itself."""
    return ops.artificial_viscosity(velocity, idx, geom, mask, k.re, k.c, k.n0, delta,
                                    k.approaching_only)


@AV_FORM.register("filtered")
def _av_filtered(velocity, idx, geom, w, mask, delta, k: AVConstants):
    """On u_ji less its linear part: the corrected velocity gradient of fluid neighbours."""
    grad_u = ops.velocity_gradient(velocity, idx, geom, w, k.n0, k.det_min)
    return ops.artificial_viscosity(velocity, idx, geom, mask, k.re, k.c, k.n0, delta,
                                    k.approaching_only, grad_u)


@AV_FORM.register("residual")
def _av_residual(velocity, idx, geom, w, mask, delta, k: AVConstants):
    """The seed's term on what the local linear fit leaves of u, applied symmetrically
    (R^T A R, :func:`jaxmps.operators.residual_artificial_viscosity`): dissipative, momentum
    kept, blind to linear fields; ``physics.av_approaching_only`` does not apply."""
    return ops.residual_artificial_viscosity(velocity, idx, geom, w, mask, k.re, k.c, k.n0,
                                             delta, k.det_min, k.fluid)


# -- CG warm start ----------------------------------------------------------------------------
@WARM_START.register("previous")
def _previous(pressure: Array, pressure_prev: Array) -> Array:
    return pressure


@WARM_START.register("extrapolate")
def _extrapolate(pressure: Array, pressure_prev: Array) -> Array:
    """Linear extrapolation from two levels, clipped at zero."""
    return jnp.maximum(2.0 * pressure - pressure_prev, 0.0)
