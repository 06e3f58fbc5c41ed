"""Stabilise: position-level remedies applied after the pressure correction
(``physics.stabiliser``).

Owns the registry :data:`STABILISER` and its entries, dynamic stabilisation (``ds``) and particle
shifting with a Taylor correction of the velocity (``shift_fickian``, ``shift_ops``); must not
read scene keys, do I/O or touch pressures (it takes a :class:`StabiliserSetup` of static values
and returns positions, velocities and the shift). ``none`` (the default) selects no function:
the step then never traces this module's code.

Every entry has the signature::

    fn(setup, r (N, 2), u (N, 2), r_star (N, 2), idx (N, K), has_p_j (N, K), fluid_j (N, K))
        -> (r', u', shift)

with ``r``, ``u`` the particles after the correction and the boundaries (paddle guard,
absorber), ``r_star`` the positions before the pressure correction, ``idx`` the step's
neighbour list, ``has_p_j`` / ``fluid_j`` whether neighbour j is a pressure (fluid or wall)
particle / a fluid particle. ``shift`` (N, 2) m is the displacement that is not a velocity (a
shift), or None when the remedy moves particles only through a velocity (DS). The step uses it
to take the shift out of the number-density history of the PPE source (:func:`rebase_history`).

Neighbours: the pairs used here lie within re_n (shifting) or within d_s < l0 (DS) at ``r``;
the list holds every pair within max(re_n, re_lap) at ``r`` (jaxmps.neighbors' rebuild rule
covers the predictor and the corrector), so none is missed. Only fluid particles move.

Formulas (r_ij = r_j - r_i, w = re_n/r - 1, d = 2, n0 at re_n):

- ``ds`` (Tsuruta, Khayyer & Gotoh 2013, as openmps/openmps ``Computer::DynamicStabilize``
  implements it): for a fluid i and a non-dummy j with |r_ij| < d_s,
  du_i = -(1/(2 n0 dt)) sum_j [sqrt(d_s^2 - r_perp^2) - r_par] e_ij, x_i += du_i dt, with e_ij
  the unit vector of r_ij *before the pressure correction* (r*), r_par = r_ij . e_ij and
  r_perp the rest; antisymmetric in i, j (fluid pairs conserve momentum; a wall does not move).
- ``shift_fickian`` (Lind et al. 2012; the MPS concentration of rubensamarojr/polymps
  ``MpsShifting::calcConcAndConcGradient``): C_i = n_i/n0 (non-fluid neighbours count C = 1),
  grad C_i = (d/n0) sum_j (C_i + C_j) r_ij w / r^2, dr_i = -D_i grad C_i with
  D_i = A l0 |u_i| dt (Skillen et al. 2013, pypr/pysph ``FickianShift``; h = l0); free-surface
  and isolated particles are not shifted (as polymps shifts only inner particles).
- ``shift_ops`` (Khayyer, Gotoh & Shimizu 2017): inside as ``shift_fickian``; a surface particle
  or a fluid particle with a surface fluid neighbour within re_n gets
  dr_i = -D_i (grad C_i - (n_i . grad C_i) n_i), n_i the unit vector of
  -(1/n0) sum_j w r_ij / r (polymps ``calcNormalParticles``); isolated particles not shifted.
- Both shifts: D_i = min(A l0 |u_i| dt, ``shift_speed_cap``) (no cap at 0) plus, off the
  surface layer, the rest term A0 l0^2 (``shift_rest``) acting on ``shift_rest_drive``: grad C
  ('gradient'), grad C less its average over the fluid neighbours off the surface layer
  ('residual'), or the MPS gradient (2/n0) sum_j (C_j - C_i) r_ij w / r^2 ('difference');
  |dr_i| capped at ``shift_max``; then u_i' = u_i + G_i dr_i with G_i the corrected
  velocity gradient over fluid neighbours (:func:`jaxmps.operators.velocity_gradient`), exact
  for a linear velocity field.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import jax.numpy as jnp
from jax import Array

from jaxmps import operators as ops
from jaxmps.registry import Registry

__all__ = ["STABILISER", "SHIFT_REST_DRIVE", "StabiliserSetup", "rebase_history", "ISOLATED_RATIO",
           "concentration_gradient", "neighbour_average"]

STABILISER = Registry(
    "physics.stabiliser",
    "position-level remedy after the pressure correction: fn(setup, r, u, r_star (N, 2), "
    "idx, has_p_j, fluid_j (N, K)) -> (r, u, shift (N, 2) or None)", extra=("none",))

# A particle with n_i below this fraction of n0 is isolated (a splash): it is not shifted.
ISOLATED_RATIO = 0.4


@dataclass(frozen=True, eq=False)
class StabiliserSetup:
    """Static values of a stabiliser (lengths in m, dt in s).

    fluid, has_p: (N,) bool masks (fluid; fluid or wall). surface_test: the step's
    ``physics.surface_test`` function (signature of :data:`jaxmps.models.SURFACE_TEST`).
    shift_coefficient: A of D = A l0 |u| dt; shift_max: cap on |dr| (m); ds_distance: d_s (m);
    shift_rest: A0 l0^2 (m^2), added to D off the surface layer (the surface particles and
    their fluid neighbours keep the speed term only; 0: no shift at rest).
    shift_rest_drive: what the rest term acts on: 'gradient' (grad C, as the speed term) or
    'residual' (grad C less its average over the fluid neighbours off the surface layer, so
    that a smooth gradient, e.g. the weakly compressible pressure's compression, is left to
    the pressure and only the particle-scale part is shifted at rest) or 'difference' (the
    MPS gradient of C, (2/n0) sum_j (C_j - C_i) r_ij w / r^2, whose fixed point is a uniform
    n, the pressure's own, rather than an isotropic neighbourhood).
    shift_speed_cap: cap (m^2) on the speed term A l0 |u| dt (0: none), so that a large A
    shifts slow flow strongly without overshooting where the flow is fast (a displaced
    particle returns by about 4 D / l0^2 of its offset per step, over 1 at D > 0.25 l0^2).
    """

    fluid: Any
    has_p: Any
    dt: float
    l0: float
    re_n: float
    n0_n: float
    count0: int
    det_min: float
    beta: float
    count_ratio: float
    surface_test: Callable[..., Any]
    shift_coefficient: float
    shift_max: float
    ds_distance: float
    shift_rest: float = 0.0
    shift_rest_drive: str = "gradient"
    shift_speed_cap: float = 0.0


SHIFT_REST_DRIVE = ("gradient", "residual", "difference")


def _safe_norm(v: Array, eps: float = 0.0) -> tuple[Array, Array]:
    """|v| over the last axis and where it exceeds ``eps``; finite gradients at v = 0."""
    s = jnp.sum(v * v, axis=-1)
    ok = s > eps * eps
    return jnp.where(ok, jnp.sqrt(jnp.where(ok, s, 1.0)), 0.0), ok


# -- dynamic stabilisation ---------------------------------------------------------------------
@STABILISER.register("ds")
def dynamic_stabilisation(setup: StabiliserSetup, r: Array, u: Array, r_star: Array, idx: Array,
                          has_p_j: Array, fluid_j: Array):
    """DS (openmps): separate fluid particles closer than d_s from their neighbours."""
    d2 = setup.ds_distance ** 2
    geom = ops.pair_geometry(r, idx)
    r2 = jnp.sum(geom.rij * geom.rij, axis=-1)
    close = geom.valid & has_p_j & (r2 < d2) & setup.fluid[:, None]
    # Direction of the pair before the pressure correction (openmps keeps x before it).
    rij0 = ops.gather(r_star, idx) - r_star[:, None, :]
    len0, ok0 = _safe_norm(rij0)
    close = close & ok0
    e = jnp.where(close[..., None], rij0 / jnp.where(ok0, len0, 1.0)[..., None], 0.0)
    r_par = jnp.sum(geom.rij * e, axis=-1)
    r_perp2 = jnp.sum((geom.rij - r_par[..., None] * e) ** 2, axis=-1)
    # r_perp^2 <= r^2 < d_s^2 on close pairs; the other branch is masked before the root.
    root = jnp.sqrt(jnp.where(close, d2 - r_perp2, 1.0))
    mag = jnp.where(close, root - r_par, 0.0)
    du = -(1.0 / (2.0 * setup.n0_n * setup.dt)) * jnp.einsum("nk,nka->na", mag, e)
    du = jnp.where(setup.fluid[:, None], du, 0.0)
    return r + setup.dt * du, u + du, None


# -- particle shifting -------------------------------------------------------------------------
def concentration_gradient(r: Array, idx: Array, fluid_j: Array, re_n: float, n0: float):
    """Shifting's concentration and its gradient (polymps' MPS form): C_i = n_i / n0 and
    grad C_i = (2/n0) sum_j (C_i + C_j) r_ij w / r^2 (1/m), with a non-fluid neighbour at
    C_j = 1. Returns (pair geometry, w (N, K), C (N,), grad C (N, 2)); r in m, re_n in m."""
    geom = ops.pair_geometry(r, idx)
    w = ops.weight(geom, re_n)
    c = jnp.sum(w, axis=1) / n0
    c_j = jnp.where(fluid_j, ops.gather(c, idx), 1.0)
    coef = jnp.where(w > 0, (c[:, None] + c_j) * w / (geom.r * geom.r), 0.0)
    return geom, w, c, (2.0 / n0) * jnp.einsum("nk,nka->na", coef, geom.rij)


def neighbour_average(field: Array, idx: Array, w: Array, use_j: Array) -> Array:
    """sum_j w_ij f_j / sum_j w_ij over the neighbours j with ``use_j`` (N, K) and w > 0, the
    particle itself left out; 0 where there is none. field (N, 2)."""
    wj = jnp.where(use_j & (w > 0), w, 0.0)
    total = jnp.sum(wj, axis=1)
    acc = jnp.einsum("nk,nka->na", wj, ops.gather(field, idx))
    return jnp.where(total[:, None] > 0, acc / jnp.where(total > 0, total, 1.0)[:, None], 0.0)


def _shift(setup: StabiliserSetup, r: Array, u: Array, idx: Array, fluid_j: Array,
           ops_surface: bool):
    """(r + dr, Taylor-corrected u, dr (N, 2) m). C_i = n_i/n0 with a non-fluid neighbour at
    C_j = 1 (walls and dummies hold the reference density; dummies have no row of their own).
    ``ops_surface`` selects OPS's treatment of the free surface (else surface particles are not
    shifted)."""
    geom, w, c, grad_c = concentration_gradient(r, idx, fluid_j, setup.re_n, setup.n0_n)
    n0 = setup.n0_n
    speed, _ = _safe_norm(u)
    surface, n = setup.surface_test(w, setup.has_p, n0, setup.count0, setup.beta,
                                    setup.count_ratio)
    surface = surface & setup.fluid
    near = surface | jnp.any(ops.gather(surface, idx, fill=False) & fluid_j & (w > 0), axis=1)
    # D_i (m^2). The rest term acts off the surface layer only: there C falls short of 1 by
    # construction (the missing neighbours above), and a shift at rest would push the rows
    # under the surface up, and the surface's corners off the walls, at every step.
    diff = setup.shift_coefficient * setup.l0 * speed * setup.dt
    if setup.shift_speed_cap > 0.0:
        diff = jnp.minimum(diff, setup.shift_speed_cap)
    rest = jnp.where(near, 0.0, setup.shift_rest)
    isolated = n < ISOLATED_RATIO * n0
    if setup.shift_rest_drive == "residual":
        rest_drive = grad_c - neighbour_average(grad_c, idx, w, fluid_j & ~ops.gather(
            near, idx, fill=True))
    elif setup.shift_rest_drive == "difference":
        c_j = jnp.where(fluid_j, ops.gather(c, idx), 1.0)
        coef = jnp.where(w > 0, (c_j - c[:, None]) * w / (geom.r * geom.r), 0.0)
        rest_drive = (2.0 / n0) * jnp.einsum("nk,nka->na", coef, geom.rij)
    else:
        rest_drive = grad_c
    if ops_surface:
        m = -(1.0 / n0) * jnp.einsum("nk,nka->na", w / geom.r, geom.rij)
        m_len, m_ok = _safe_norm(m, 1e-6)
        normal = jnp.where(m_ok[:, None], m / jnp.where(m_ok, m_len, 1.0)[:, None], 0.0)
        tangential = grad_c - jnp.sum(normal * grad_c, axis=1)[:, None] * normal
        grad_c = jnp.where(near[:, None], tangential, grad_c)
        moves = setup.fluid & ~isolated
    else:
        moves = setup.fluid & ~isolated & ~surface
    # The rest term is zero on the surface layer, so its drive needs no OPS projection.
    dr = jnp.where(moves[:, None], -diff[:, None] * grad_c - rest[:, None] * rest_drive, 0.0)
    dr_len, dr_ok = _safe_norm(dr)
    scale = jnp.where(dr_len > setup.shift_max,
                      setup.shift_max / jnp.where(dr_ok, dr_len, 1.0), 1.0)
    dr = dr * scale[:, None]
    w_f = jnp.where(fluid_j, w, 0.0)
    grad_u = ops.velocity_gradient(u, idx, geom, w_f, n0, setup.det_min)
    u_new = u + jnp.where(moves[:, None], jnp.einsum("nab,nb->na", grad_u, dr), 0.0)
    return r + dr, u_new, dr


@STABILISER.register("shift_fickian")
def shift_fickian(setup: StabiliserSetup, r: Array, u: Array, r_star: Array, idx: Array,
                  has_p_j: Array, fluid_j: Array):
    """Fickian shifting of inner fluid particles with the velocity's Taylor correction."""
    return _shift(setup, r, u, idx, fluid_j, ops_surface=False)


@STABILISER.register("shift_ops")
def shift_ops(setup: StabiliserSetup, r: Array, u: Array, r_star: Array, idx: Array,
              has_p_j: Array, fluid_j: Array):
    """Optimised particle shifting (OPS): tangential only at and near the free surface."""
    return _shift(setup, r, u, idx, fluid_j, ops_surface=True)


# -- the PPE source's history ------------------------------------------------------------------
def rebase_history(n_prev: Array, r_before: Array, shift: Array, idx: Array, re: float) -> Array:
    """n_prev + n(r + shift) - n(r) (N,): the number density at the source radius ``re`` (m)
    changes by the shift, which is not a motion; adding the change to the history keeps it
    out of the next step's (n^{k+1} - n^k) and (n* - 2 n^{k+1} + n^k) terms, so that the
    source sees only the motion (the Gamma term still sees the shifted n^{k+1})."""
    n_before = ops.number_density(ops.weight(ops.pair_geometry(r_before, idx), re))
    n_after = ops.number_density(ops.weight(ops.pair_geometry(r_before + shift, idx), re))
    return n_prev + (n_after - n_before)
