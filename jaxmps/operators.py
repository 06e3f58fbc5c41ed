"""MPS operators over positions and a dense neighbour array (pure JAX functions).

Owns the pair geometry and the discrete operators of the seed: number density, Laplacian,
corrected pressure gradient with the neighbourhood minimum pressure, and the artificial
viscosity. Must not know about kinds, scenes or time stepping: callers pass masks.

Neighbours are a dense ``idx`` array of shape (N, K): row i lists the neighbours j of particle
i, padded with the value N. All pair quantities have shape (N, K). Every distance is masked
before the square root and the division ("double where"), so padded slots and coincident
particles give finite values and finite gradients: a coincident pair contributes nothing.
Lengths in m, pressures in Pa.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
from jax import Array

__all__ = [
    "PairGeometry",
    "pair_geometry",
    "weight",
    "gather",
    "number_density",
    "laplacian",
    "corrective_matrix",
    "gradient",
    "neighbourhood_min",
    "piezometric_min",
    "artificial_viscosity",
    "velocity_gradient",
    "fit_residual",
    "residual_artificial_viscosity",
    "density_rate",
    "cmps_gradient",
    "surface_ghost_weight",
]


class PairGeometry(NamedTuple):
    """rij = r_j - r_i (N, K, 2) m; r (N, K) m (1 where invalid); valid (N, K) bool."""

    rij: Array
    r: Array
    valid: Array


def gather(values: Array, idx: Array, fill: float | int | bool = 0) -> Array:
    """values[idx] with the padding index N mapped to ``fill``; shape (N, K, ...)."""
    pad = jnp.full((1,) + values.shape[1:], fill, dtype=values.dtype)
    return jnp.concatenate([values, pad], axis=0)[idx]


def pair_geometry(position: Array, idx: Array) -> PairGeometry:
    """Pair vectors and distances for a dense neighbour array; coincident pairs are invalid."""
    n = position.shape[0]
    pj = gather(position, idx)
    rij = pj - position[:, None, :]
    r2 = jnp.sum(rij * rij, axis=-1)
    valid = (idx < n) & (r2 > 0)
    r = jnp.sqrt(jnp.where(valid, r2, 1.0))
    return PairGeometry(rij=rij, r=r, valid=valid)


def weight(geom: PairGeometry, re: float) -> Array:
    """MPS weight re/r - 1 for 0 < r < re (m), else 0; shape (N, K)."""
    inside = geom.valid & (geom.r < re)
    return jnp.where(inside, re / geom.r - 1.0, 0.0)


def number_density(w: Array, mask_j: Array | None = None) -> Array:
    """n_i = sum_j w_ij over neighbours allowed by ``mask_j`` (N, K); shape (N,)."""
    if mask_j is not None:
        w = jnp.where(mask_j, w, 0.0)
    return jnp.sum(w, axis=1)


def laplacian(phi: Array, idx: Array, w: Array, coef: float) -> Array:
    """<lap phi>_i = coef sum_j (phi_j - phi_i) w_ij, coef = 2d/(lambda0 n0) (1/m^2).

    ``phi`` has shape (N,) or (N, C); ``w`` must already be zero for excluded pairs.
    """
    pj = gather(phi, idx)
    if phi.ndim == 1:
        return coef * jnp.sum((pj - phi[:, None]) * w, axis=1)
    return coef * jnp.sum((pj - phi[:, None, :]) * w[..., None], axis=1)


def corrective_matrix(geom: PairGeometry, w: Array, n0: float) -> Array:
    """C_i = (1/n0) sum_j (e_ij outer e_ij) w_ij with e = rij/r; shape (N, 2, 2)."""
    e = geom.rij / geom.r[..., None]
    return jnp.einsum("nk,nka,nkb->nab", w, e, e) / n0


def neighbourhood_min(p: Array, idx: Array, w: Array) -> Array:
    """P^_i = min(P_i, min over j with w_ij > 0 of P_j); shape (N,)."""
    pj = gather(p, idx, fill=jnp.inf)
    pj = jnp.where(w > 0, pj, jnp.inf)
    return jnp.minimum(p, jnp.min(pj, axis=1))


def piezometric_min(p: Array, z: Array, rho_g: float, idx: Array, w: Array) -> Array:
    """Reference pressure P_i - (P'_i - P'^_i) (Pa), shape (N,), with P' = P + rho g z the
    piezometric pressure and P'^ its :func:`neighbourhood_min`: the seed's repulsive offset
    P_i - P^_i without the hydrostatic part (rho g re at rest). ``z`` (N,) m, any origin."""
    p_pz = p + rho_g * z
    return p - (p_pz - neighbourhood_min(p_pz, idx, w))


def gradient(
    p: Array,
    p_ref: Array,
    idx: Array,
    geom: PairGeometry,
    w: Array,
    n0: float,
    correct: bool = True,
    det_min: float = 0.2,
) -> Array:
    """Corrected gradient C_i^-1 (1/n0) sum_j (P_j - P_ref_i) rij w_ij / r_ij^2; (N, 2).

    With ``p_ref = p`` it is exact for linear fields on any non-degenerate stencil; with
    ``p_ref`` the neighbourhood minimum it is the seed's stabilised form. Where
    det(C_i) < det_min / d^2 (one-sided or sparse neighbourhoods) the uncorrected form
    (d/n0) sum_j ... is used instead (d = 2).
    """
    pj = gather(p, idx)
    coef = jnp.where(w > 0, (pj - p_ref[:, None]) * w / (geom.r * geom.r), 0.0)
    vec = jnp.einsum("nk,nka->na", coef, geom.rij) / n0
    plain = 2.0 * vec
    if not correct:
        return plain
    c = corrective_matrix(geom, w, n0)
    a, b, d = c[:, 0, 0], c[:, 0, 1], c[:, 1, 1]
    det = a * d - b * b
    ok = det > det_min / 4.0
    inv_det = 1.0 / jnp.where(ok, det, 1.0)
    gx = inv_det * (d * vec[:, 0] - b * vec[:, 1])
    gz = inv_det * (-b * vec[:, 0] + a * vec[:, 1])
    corrected = jnp.stack([gx, gz], axis=1)
    return jnp.where(ok[:, None], corrected, plain)


def velocity_gradient(u: Array, idx: Array, geom: PairGeometry, w: Array, n0: float,
                      det_min: float = 0.2) -> Array:
    """Corrected velocity gradient G_i[a, b] = du_a/dx_b (1/s), shape (N, 2, 2).

    G_i = (1/n0) sum_j (u_j - u_i) (x) rij w_ij / r_ij^2 . C_i^-1: exact for linear fields where
    det(C_i) >= det_min / d^2; elsewhere the uncorrected (d/n0) form.
    """
    du = gather(u, idx) - u[:, None, :]
    coef = jnp.where(w > 0, w / (geom.r * geom.r), 0.0)
    m = jnp.einsum("nk,nka,nkb->nab", coef, du, geom.rij) / n0
    c = corrective_matrix(geom, w, n0)
    det = c[:, 0, 0] * c[:, 1, 1] - c[:, 0, 1] * c[:, 1, 0]
    ok = det > det_min / 4.0
    safe = jnp.where(ok[:, None, None], c, jnp.eye(2)[None])
    corrected = jnp.einsum("nab,nbc->nac", m, jnp.linalg.inv(safe))
    return jnp.where(ok[:, None, None], corrected, 2.0 * m)


def artificial_viscosity(
    u: Array,
    idx: Array,
    geom: PairGeometry,
    w_mask: Array,
    re: float,
    c: float,
    n0: float,
    delta: Array | float,
    approaching_only: bool = False,
    grad_u: Array | None = None,
) -> Array:
    """The seed's artificial viscosity acceleration (m/s^2), shape (N, 2).

    a_i = (delta c / n0) sum_j [u_ji . r_ji / (r_ji^2 + 0.01 re^2)] (re / r_ji)^2 r_ji / r_ji,
    with u_ji = u_j - u_i, r_ji = r_j - r_i, over pairs where ``w_mask`` (N, K) is true.
    Approaching pairs (u_ji . r_ji < 0) are pushed apart.

    With ``grad_u`` (N, 2, 2) the linear part of the velocity field is removed first,
    u_ji <- u_ji - (G_i + G_j)/2 r_ji, so a smooth flow (waves) feels no drag, even on the
    one-sided stencils of the free surface, while particle-scale noise is damped as before.
    The pair term stays antisymmetric: momentum is conserved in either form.
    """
    uj = gather(u, idx)
    uij = uj - u[:, None, :]
    if grad_u is not None:
        g_pair = 0.5 * (grad_u[:, None] + gather(grad_u, idx))
        uij = uij - jnp.einsum("nkab,nkb->nka", g_pair, geom.rij)
    dot = jnp.sum(uij * geom.rij, axis=-1)
    if approaching_only:
        dot = jnp.minimum(dot, 0.0)
    r = geom.r
    s = dot / (r * r + 0.01 * re * re) * (re / r) ** 2 / r
    s = jnp.where(w_mask, s, 0.0)
    return (delta * c / n0) * jnp.einsum("nk,nka->na", s, geom.rij)


def fit_residual(u: Array, idx: Array, geom: PairGeometry, w: Array, n0: float,
                 det_min: float, fluid: Array) -> Array:
    """What the local linear fit leaves of the velocity at each fluid particle (m/s), (N, 2).

    v_i = -(1/W_i) sum_j w_ij (u_j - u_i - G_i r_ij), W_i = sum_j w_ij, with G the corrected
    velocity gradient (:func:`velocity_gradient`) of the same weights ``w`` (N, K), which
    should be zero for non-fluid neighbours. Zero for any linear field wherever the corrective
    matrix is regular (free surface included); small for a smooth field; about
    u_i - <u>_i for particle-scale noise. Zero for non-``fluid`` (N,)
    particles and for particles with no weighted neighbour. Linear in ``u``.
    """
    g = velocity_gradient(u, idx, geom, w, n0, det_min)
    du = gather(u, idx) - u[:, None, :]
    res = du - jnp.einsum("nab,nkb->nka", g, geom.rij)
    wsum = jnp.sum(w, axis=1)
    ok = fluid & (wsum > 0)
    v = -jnp.einsum("nk,nka->na", w, res) / jnp.where(ok, wsum, 1.0)[:, None]
    return jnp.where(ok[:, None], v, 0.0)


def residual_artificial_viscosity(u: Array, idx: Array, geom: PairGeometry, w: Array,
                                  mask: Array, re: float, c: float, n0: float,
                                  delta: Array | float, det_min: float, fluid: Array) -> Array:
    """The seed's artificial viscosity acting on particle-scale motion only (m/s^2), (N, 2).

    a = R^T A(R u): R is :func:`fit_residual` (linear in u), A the seed's
    :func:`artificial_viscosity` (pairs ``mask``), R^T its transpose (by ``jax.vjp``). So
    u . a = (R u) . A(R u) <= 0: it only dissipates; sum_i a_i = 0 since R maps a uniform
    velocity to zero (momentum kept); a linear velocity field feels nothing (free surface
    included) and a smooth one far less than the seed's term (a potential-flow wave 20
    spacings long: under 1/50), while particle-scale noise is damped at least as fast; the
    largest damping rate is 1.6 times the seed's (``tests/test_residual_av.py``). Masses are
    equal, so R^T is the adjoint in the kinetic-energy inner product.
    """
    v, transpose = jax.vjp(lambda q: fit_residual(q, idx, geom, w, n0, det_min, fluid), u)
    f = artificial_viscosity(v, idx, geom, mask, re, c, n0, delta)
    return transpose(f)[0]


def density_rate(u: Array, idx: Array, geom: PairGeometry, re: float) -> Array:
    """Dn/Dt_i = sum_j w'(r) (r_ij . u_ij)/r = -re sum_j (r_ij . u_ij)/r^3 over 0 < r < re, every
    neighbour in ``idx`` (Khayyer & Gotoh 2009, the HS source); 1/s, shape (N,). The exact
    time derivative of n_i = sum_j w(r_ij) for the velocities ``u`` (N, 2)."""
    uij = gather(u, idx) - u[:, None, :]
    dot = jnp.sum(geom.rij * uij, axis=-1)
    inside = geom.valid & (geom.r < re)
    return -re * jnp.sum(jnp.where(inside, dot / geom.r ** 3, 0.0), axis=1)


def cmps_gradient(p: Array, p_ref: Array, idx: Array, geom: PairGeometry, w: Array,
                  n0: float) -> Array:
    """CMPS gradient (Khayyer & Gotoh 2008): (d/n0) sum_j [(P_i + P_j) - (P^_i + P^_j)]
    r_ij w_ij / r^2, d = 2; (N, 2). ``p_ref`` (N,) is P^ of every particle, ``w`` zero for
    excluded pairs. On a regular lattice it equals the standard gradient of P - P^, zero for a
    linear P (the lattice sums of r_ij w / r^2 vanish)."""
    q = p - p_ref
    qj = gather(q, idx)
    coef = jnp.where(w > 0, (q[:, None] + qj) * w / (geom.r * geom.r), 0.0)
    return 2.0 * jnp.einsum("nk,nka->na", coef, geom.rij) / n0


def surface_ghost_weight(idx: Array, geom: PairGeometry, w: Array, surface: Array,
                         half_l0: float) -> Array:
    """Diagonal weight (units of ``w``) of the missing neighbours of i beyond the free surface
    with P extrapolated linearly to 0 at the true surface; shape (N,).

    The missing neighbours' first moment is m_i = -sum_j w_ij r_ij (a full stencil has none);
    with P = a h along the outward normal e = m_i/|m_i| (h the depth below the surface), the
    missing terms sum_j w_ij (P_j - P_i) are -|m_i| P_i / h_i. The depth is
    h_i = half_l0 + max_j (r_ij . e) over surface-flagged j (i itself included, at 0): the
    surface lies half a spacing beyond the outer layer. Particles with no surface particle
    in their stencil get 0. Exact for a hydrostatic P on a flat lattice surface; a diagonal
    term >= 0, so the PPE stays symmetric positive definite.
    """
    m = -jnp.einsum("nk,nka->na", w, geom.rij)
    norm2 = jnp.sum(m * m, axis=1)
    has_m = norm2 > (1e-6 * half_l0) ** 2 * (1.0 + jnp.sum(w, axis=1)) ** 2
    norm = jnp.sqrt(jnp.where(has_m, norm2, 1.0))
    e = m / norm[:, None]
    surface_j = gather(surface, idx, fill=False) & (w > 0)
    along = jnp.sum(geom.rij * e[:, None, :], axis=-1)
    reach = jnp.max(jnp.where(surface_j, along, -jnp.inf), axis=1)
    reach = jnp.where(surface, jnp.maximum(reach, 0.0), reach)
    near = has_m & jnp.isfinite(reach)
    depth = half_l0 + jnp.maximum(jnp.where(near, reach, 0.0), 0.0)
    return jnp.where(near, norm / depth, 0.0)
