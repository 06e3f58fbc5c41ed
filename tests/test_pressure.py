"""PPE: CG equals a dense solve, the operator is symmetric, a droplet does not break the solve,
and the implicit adjoint gives the dense solve's gradient. float64 (x64 enabled locally)."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from _lattice import dense_neighbours, lattice

from jaxmps import operators as ops
from jaxmps.kernel import lattice_constants
from jaxmps.pressure import cg_solve, make_operator, source

L0 = 0.01
RE = 3.1 * L0
RHO, C, DT = 1000.0, 100.0, 1e-3
ALPHA_DT2 = 1.0 / (RHO * C * C * DT * DT)


def system(top_dirichlet: bool = True, jitter: float = 0.1):
    rng = np.random.default_rng(1)
    pos = lattice(10, 8, L0) + rng.uniform(-jitter, jitter, size=(80, 2)) * L0
    idx = dense_neighbours(pos, RE)
    z = pos[:, 1]
    active = ~(z > 6.5 * L0) if top_dirichlet else np.ones(len(pos), bool)
    has_p = np.ones(len(pos), bool)
    has_p[:4] = False  # a few dummies: in nothing but n
    active &= has_p
    return pos, idx, active, has_p


def dense_matrix(pos, idx, active, has_p):
    """A from the reference formula, built independently of the operator code."""
    k = lattice_constants(3.1).lap_coef / L0**2 / RHO
    n = len(pos)
    a = np.eye(n)
    for i in range(n):
        if not active[i]:
            continue
        diag = ALPHA_DT2
        for j in idx[i]:
            if j == n:
                continue
            r = np.linalg.norm(pos[j] - pos[i])
            w = RE / r - 1.0 if r < RE else 0.0
            if has_p[j]:
                diag += k * w
                if active[j]:
                    a[i, j] = -k * w
        a[i, i] = diag
    return a


def build_op(pos, idx, active, has_p):
    geom = ops.pair_geometry(jnp.asarray(pos), jnp.asarray(idx))
    w = ops.weight(geom, RE)
    has_p_j = ops.gather(jnp.asarray(has_p), jnp.asarray(idx), fill=False)
    return make_operator(jnp.asarray(idx), w, has_p_j, jnp.asarray(active),
                         lattice_constants(3.1).lap_coef / L0**2, RHO, ALPHA_DT2)


def test_cg_equals_dense_solve():
    with jax.enable_x64(True):
        pos, idx, active, has_p = system()
        op = build_op(pos, idx, active, has_p)
        rng = np.random.default_rng(2)
        b = np.where(active, rng.normal(size=len(pos)) * 1e3, 0.0)
        x, info = cg_solve(op, jnp.asarray(b), jnp.zeros(len(pos)), tol=1e-12, maxiter=1000)
        ref = np.linalg.solve(dense_matrix(pos, idx, active, has_p), b)
        assert np.linalg.norm(np.asarray(x) - ref) / np.linalg.norm(ref) < 1e-6
        assert float(info.residual) < 1e-12
        assert 0 < int(info.iterations) < 1000
        # The matrix-free operator is the dense matrix.
        eye = np.eye(len(pos))
        cols = np.stack([np.asarray(op.matvec(jnp.asarray(e))) for e in eye], axis=1)
        assert np.allclose(cols, dense_matrix(pos, idx, active, has_p), rtol=1e-12, atol=1e-9)


def test_operator_is_symmetric():
    with jax.enable_x64(True):
        pos, idx, active, has_p = system()
        op = build_op(pos, idx, active, has_p)
        rng = np.random.default_rng(3)
        for _ in range(5):
            x, y = (jnp.asarray(rng.normal(size=len(pos))) for _ in range(2))
            lhs, rhs = float(x @ op.matvec(y)), float(y @ op.matvec(x))
            assert lhs == pytest.approx(rhs, rel=1e-12)


def test_detached_droplet_without_dirichlet_is_solved():
    # No free-surface particle at all: the pure Laplacian would be singular; alpha keeps the
    # system definite and CG converges.
    with jax.enable_x64(True):
        pos, idx, active, has_p = system(top_dirichlet=False)
        op = build_op(pos, idx, active, has_p)
        b = jnp.where(jnp.asarray(active), 1.0, 0.0)
        x, info = cg_solve(op, b, jnp.zeros(len(pos)), tol=1e-10, maxiter=2000)
        assert np.isfinite(np.asarray(x)).all()
        assert float(info.residual) < 1e-10
        # A constant source on an all-Neumann cluster gives P = b / (alpha/dt^2) exactly
        # where the Laplacian of a constant vanishes (rows whose neighbours are all active).
        assert np.asarray(x)[active].max() == pytest.approx(1.0 / ALPHA_DT2, rel=1e-6)


def test_source_is_zero_at_rest_and_positive_when_compressed():
    n0 = 18.0
    n = jnp.full(3, n0)
    assert np.allclose(np.asarray(source(n, n, n, n0, DT, 500.0, 5e4)), 0.0)
    assert float(source(n + 0.1, n, n, n0, DT, 500.0, 5e4)[0]) > 0


@pytest.mark.parametrize("symmetric", [False, True])
def test_gradient_through_solve_matches_dense(symmetric):
    # symmetric=True runs the adjoint on the forward matvec (the default in a scene): it must
    # give the same gradient as JAX's transpose of the matvec, since A is symmetric.
    with jax.enable_x64(True):
        pos, idx, active, has_p = system()
        a = dense_matrix(pos, idx, active, has_p)
        rng = np.random.default_rng(4)
        b = jnp.asarray(np.where(active, rng.normal(size=len(pos)), 0.0))
        c = jnp.asarray(rng.normal(size=len(pos)))

        def loss(bb, scale):
            op = build_op(pos, idx, active, has_p)
            op = op._replace(w_off=op.w_off * scale, diag=jnp.where(op.active, (
                op.diag - ALPHA_DT2) * scale + ALPHA_DT2, 1.0))
            x, _ = cg_solve(op, bb, jnp.zeros(len(pos)), tol=1e-13, maxiter=2000,
                            symmetric=symmetric)
            return jnp.vdot(c, x)

        gb, gs = jax.grad(loss, argnums=(0, 1))(b, 1.0)
        ref_gb = np.linalg.solve(a.T, np.asarray(c))
        assert np.allclose(np.asarray(gb), ref_gb, rtol=1e-7, atol=1e-12)
        eps = 1e-6
        fd = (float(loss(b, 1.0 + eps)) - float(loss(b, 1.0 - eps))) / (2 * eps)
        assert float(gs) == pytest.approx(fd, rel=1e-5)


def test_custom_preconditioner_gives_the_same_solution():
    """cg_solve's ``preconditioner`` hook: Jacobi passed explicitly reproduces the default
    iterates exactly (same arithmetic), and a different SPD preconditioner (exact inverse of the
    dense matrix: one iteration) reaches the same solution to the tolerance."""
    with jax.enable_x64(True):
        pos, idx, active, has_p = system()
        op = build_op(pos, idx, active, has_p)
        a = dense_matrix(pos, idx, active, has_p)
        b = jnp.asarray(np.random.default_rng(3).normal(size=len(pos)))
        x0 = jnp.zeros_like(b)
        x_def, info_def = cg_solve(op, b, x0, tol=1e-12, maxiter=500)
        inv_d = 1.0 / op.diag
        x_jac, info_jac = cg_solve(op, b, x0, tol=1e-12, maxiter=500,
                                   preconditioner=lambda r: inv_d * r)
        assert int(info_jac.iterations) == int(info_def.iterations)
        np.testing.assert_array_equal(np.asarray(x_jac), np.asarray(x_def))
        a_inv = jnp.asarray(np.linalg.inv(a))
        x_ex, info_ex = cg_solve(op, b, x0, tol=1e-12, maxiter=500,
                                 preconditioner=lambda r: a_inv @ r)
        assert int(info_ex.iterations) <= 2  # the exact inverse: one step, up to round-off
        np.testing.assert_allclose(np.asarray(x_ex), np.asarray(x_def), rtol=1e-9, atol=1e-12)
