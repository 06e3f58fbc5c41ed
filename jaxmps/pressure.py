"""Pressure Poisson equation: the Kondo-Koshizuka source and a matrix-free Jacobi-preconditioned
conjugate-gradient solve that reports its iteration count and final relative residual.

Owns the PPE's right-hand side, its symmetric operator and the solver; must not move particles.

The system (REFERENCE section 4), for the active particles (pressure particles that are not on the
free surface):

    A_ii = (1/rho) L sum_{j in P} w_ij + alpha/dt^2,    A_ij = -(1/rho) L w_ij  (i, j active),

with L = 2d/(lambda0 n0) (1/m^2), P the pressure particles (fluid and walls; dummies excluded),
alpha = 1/(rho c^2). Free-surface particles are Dirichlet (P = 0) and every inactive row is the
identity with a zero right-hand side, so A is symmetric positive definite on the whole vector:
CG applies. ``lax.custom_linear_solve`` gives the implicit adjoint (one more CG solve) for
reverse-mode gradients. By default (``solver.adjoint_symmetric``) the adjoint runs on the forward
matvec, since A is symmetric whenever the neighbour list is (a full list; a rollout raises on
overflow); otherwise on the transpose JAX derives from the matvec (a scatter-add: the same
gradient to rounding, ``tests/test_pressure.py``, at a higher cost). The adjoint's tolerance is
``solver.adjoint_tol`` (by default 10x ``solver.cg_tol``; docs/gradients.md has its cost and
accuracy). alpha > 0 keeps a droplet that touches no Dirichlet particle definite. The
right-hand side is normalised before each solve (forward and adjoint), which keeps float32 inner
products away from underflow (jax issue 40254).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import jax.numpy as jnp
from jax import Array, lax

from jaxmps.operators import gather

__all__ = ["PPEOperator", "make_operator", "source", "cg_solve", "CGInfo", "SolverWarning"]


class SolverWarning(UserWarning):
    """A pressure solve stopped at ``solver.cg_maxiter`` above ``solver.cg_tol``."""


class PPEOperator(NamedTuple):
    """Matrix-free A: off-diagonal weights ``w_off`` (N, K), diagonal (N,), active mask (N,)."""

    idx: Array
    w_off: Array
    diag: Array
    active: Array

    def matvec(self, x: Array) -> Array:
        xj = gather(x, self.idx)
        ax = self.diag * x - jnp.sum(self.w_off * xj, axis=1)
        return jnp.where(self.active, ax, x)


def make_operator(
    idx: Array,
    w_lap: Array,
    is_pressure_j: Array,
    active: Array,
    lap_coef: float,
    rho: float,
    alpha_dt2: float,
    extra_diag: Array | None = None,
) -> PPEOperator:
    """Build A from Laplacian weights w_lap (N, K) at r*; ``lap_coef`` = 2d/(lambda0 n0) (1/m^2).

    ``is_pressure_j`` (N, K): neighbour j carries a pressure (fluid or wall); ``active`` (N,):
    row i is an unknown. ``alpha_dt2`` = alpha/dt^2 (1/(Pa s^2)). ``extra_diag`` (N,) >= 0, in
    units of w_lap: weight of images with P = 0 (``physics.surface_bc``), added to the diagonal.
    """
    k = lap_coef / rho
    w_p = jnp.where(is_pressure_j, w_lap, 0.0)
    active_j = gather(active, idx, fill=False)
    w_off = jnp.where(active_j & active[:, None], k * w_p, 0.0)
    w_sum = jnp.sum(w_p, axis=1)
    if extra_diag is not None:
        w_sum = w_sum + extra_diag
    diag = k * w_sum + alpha_dt2
    diag = jnp.where(active, diag, 1.0)
    return PPEOperator(idx=idx, w_off=w_off, diag=diag, active=active)


def source(
    n_star: Array,
    n_k: Array,
    n_km1: Array,
    n0: float,
    dt: float,
    b_coef: float,
    gamma_coef: float,
) -> Array:
    """Kondo-Koshizuka source (1/s^2): (n*-2n^k+n^{k-1})/(n0 dt^2) + B dn/(n0 dt) + Gamma dn0/n0."""
    return ((n_star - 2.0 * n_k + n_km1) / (n0 * dt * dt)
            + b_coef * (n_k - n_km1) / (n0 * dt)
            + gamma_coef * (n_k - n0) / n0)


class CGInfo(NamedTuple):
    """One solve: iterations used; the true relative residual |b - A x| / |b| recomputed from
    the returned x (0 for b = 0); ``converged``: CG's own residual reached the tolerance before
    ``maxiter`` (or the true one is below it)."""

    iterations: Array
    residual: Array
    converged: Array


def _pcg(matvec, b: Array, x0: Array, precond: Callable[[Array], Array], tol: float,
         maxiter: int):
    """Preconditioned CG for a right-hand side of unit norm (or zero)."""
    r0 = b - matvec(x0)
    z0 = precond(r0)
    tol2 = tol * tol  # |b| = 1

    def cond(carry):
        _, r, _, _, _, k = carry
        return (jnp.vdot(r, r) > tol2) & (k < maxiter)

    def body(carry):
        x, r, z, p, rz, k = carry
        ap = matvec(p)
        pap = jnp.vdot(p, ap)
        a = rz / jnp.where(pap != 0, pap, 1.0)
        x = x + a * p
        r = r - a * ap
        z = precond(r)
        rz_new = jnp.vdot(r, z)
        beta = rz_new / jnp.where(rz != 0, rz, 1.0)
        p = z + beta * p
        return x, r, z, p, rz_new, k + 1

    rz0 = jnp.vdot(r0, z0)
    x, r, *_, k = lax.while_loop(cond, body, (x0, r0, z0, z0, rz0, jnp.int32(0)))
    running = jnp.vdot(r, r)
    true_r = b - matvec(x)  # CG's recursive residual drifts from the true one in float32
    res = jnp.sqrt(jnp.vdot(true_r, true_r))
    converged = (running <= tol2) | (res <= tol)
    return x, k, res, converged


def cg_solve(
    op: PPEOperator,
    b: Array,
    x0: Array,
    tol: float = 1e-5,
    maxiter: int = 500,
    adjoint_tol: float | None = None,
    symmetric: bool = False,
    preconditioner: Callable[[Array], Array] | None = None,
) -> tuple[Array, CGInfo]:
    """Solve A x = b by Jacobi-preconditioned CG warm-started at ``x0`` (gradient stopped).

    Differentiable in ``b`` and in the operator's arrays through the implicit adjoint; the
    residual is recomputed from the returned x at exit (one more matvec), relative to |b|
    (0 for b = 0), and ``converged`` says whether the solve stopped below ``tol``. The adjoint solve
    (reverse mode) runs to ``adjoint_tol`` (default ``tol``) from a cold start. ``symmetric``
    runs it on the forward matvec instead of JAX's transpose of it (a scatter-add, the costly
    half of the adjoint on CPU); only for an operator that is symmetric, as A is when the
    neighbour list is (a full list with no overflow). ``preconditioner`` (r -> z, symmetric
    positive definite; ``experiments/ppe_solvers.py`` tries a two-level one) replaces Jacobi in
    both solves.
    """
    atol = tol if adjoint_tol is None else adjoint_tol
    if preconditioner is None:
        inv_diag = lax.stop_gradient(1.0 / op.diag)

        def precond(r):
            return inv_diag * r
    else:
        precond = preconditioner
    x0 = lax.stop_gradient(x0)

    def solve(matvec, rhs):
        norm = jnp.sqrt(jnp.vdot(rhs, rhs))
        scale = jnp.where(norm > 0, norm, 1.0)
        guess = x0 / scale
        x, k, res, ok = _pcg(matvec, rhs / scale, guess, precond, tol, maxiter)
        return x * scale, (k, jnp.where(norm > 0, res, 0.0), ok | (norm == 0))

    def transpose_solve(matvec, rhs):
        # Adjoint solve: same symmetric operator, cold start (the cotangent is unrelated to x0).
        norm = jnp.sqrt(jnp.vdot(rhs, rhs))
        scale = jnp.where(norm > 0, norm, 1.0)
        x, k, res, ok = _pcg(matvec, rhs / scale, jnp.zeros_like(rhs), precond, atol, maxiter)
        return x * scale, (k, res, ok | (norm == 0))

    x, (k, res, ok) = lax.custom_linear_solve(op.matvec, b, solve, transpose_solve,
                                              symmetric=symmetric, has_aux=True)
    return x, CGInfo(iterations=k, residual=res, converged=ok)

