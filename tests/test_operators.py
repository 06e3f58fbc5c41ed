"""Operators on the square lattice: exactness on linear and quadratic fields, NaN-safe gradients.

Computed in float64 (x64 enabled locally): exactness is then checked to 1e-9 relative, which is
round-off for sums of ~30 terms of order 1e4.
"""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from _lattice import dense_neighbours, lattice

from jaxmps import operators as ops
from jaxmps.kernel import lattice_constants

L0 = 0.01
RE_N, RE_LAP = 2.1 * L0, 3.1 * L0


@pytest.fixture(scope="module")
def setup():
    with jax.enable_x64(True):
        pos = jnp.asarray(lattice(13, 13, L0))
        idx = jnp.asarray(dense_neighbours(np.asarray(pos), RE_LAP))
        geom = ops.pair_geometry(pos, idx)
        x, z = np.asarray(pos).T
        interior = (x > 3.5 * L0) & (x < 8.5 * L0) & (z > 3.5 * L0) & (z < 8.5 * L0)
        yield pos, idx, geom, x, z, interior


def test_number_density_interior_equals_n0(setup):
    with jax.enable_x64(True):
        pos, idx, geom, x, z, interior = setup
        n = ops.number_density(ops.weight(geom, RE_N))
        assert np.allclose(np.asarray(n)[interior], lattice_constants(2.1).n0, rtol=1e-12)


def test_laplacian_of_quadratics_is_exact(setup):
    with jax.enable_x64(True):
        pos, idx, geom, x, z, interior = setup
        k = lattice_constants(3.1)
        w = ops.weight(geom, RE_LAP)
        coef = k.lap_coef / L0**2
        lap_x2 = np.asarray(ops.laplacian(jnp.asarray(x**2), idx, w, coef))
        lap_r2 = np.asarray(ops.laplacian(jnp.asarray(x**2 + z**2), idx, w, coef))
        assert np.allclose(lap_x2[interior], 2.0, rtol=1e-9)
        assert np.allclose(lap_r2[interior], 4.0, rtol=1e-9)  # 2d with d = 2


def test_gradient_linear_exact_everywhere_quadratic_exact_inside(setup):
    with jax.enable_x64(True):
        pos, idx, geom, x, z, interior = setup
        w = ops.weight(geom, RE_N)
        n0 = lattice_constants(2.1).n0
        p_lin = jnp.asarray(3.0 + 2.0 * x - 5.0 * z)
        g = np.asarray(ops.gradient(p_lin, p_lin, idx, geom, w, n0, correct=True, det_min=0.0))
        # The corrective matrix makes linear fields exact on any non-degenerate stencil,
        # corners and edges included.
        assert np.allclose(g, [2.0, -5.0], rtol=1e-9, atol=1e-9)
        p_q = jnp.asarray(x**2 + 3 * x * z)
        gq = np.asarray(ops.gradient(p_q, p_q, idx, geom, w, n0))
        exact = np.stack([2 * x + 3 * z, 3 * x], axis=1)
        assert np.allclose(gq[interior], exact[interior], rtol=1e-9, atol=1e-12)
        # Constant field: zero with either reference pressure.
        c = jnp.full(x.shape, 7.0)
        assert np.abs(np.asarray(ops.gradient(c, c, idx, geom, w, n0))).max() < 1e-9
        p_hat = ops.neighbourhood_min(c, idx, w)
        assert np.abs(np.asarray(ops.gradient(c, p_hat, idx, geom, w, n0))).max() < 1e-9


def test_uncorrected_gradient_on_full_stencil_matches(setup):
    with jax.enable_x64(True):
        pos, idx, geom, x, z, interior = setup
        w = ops.weight(geom, RE_N)
        n0 = lattice_constants(2.1).n0
        p = jnp.asarray(2.0 * x + z)
        g0 = np.asarray(ops.gradient(p, p, idx, geom, w, n0, correct=False))
        # On the full isotropic stencil C = I/d: plain (d/n0) form is exact too.
        assert np.allclose(g0[interior], [2.0, 1.0], rtol=1e-9)


def test_neighbourhood_min_and_artificial_viscosity(setup):
    with jax.enable_x64(True):
        pos, idx, geom, x, z, interior = setup
        w = ops.weight(geom, RE_N)
        p = jnp.asarray(x + z)
        p_hat = np.asarray(ops.neighbourhood_min(p, idx, w))
        i = int(np.nonzero(interior)[0][0])
        # within 2.1 l0 the lowest of x + z is at (-1, -1) or (-2, 0): 2 l0 below the centre
        assert p_hat[i] == pytest.approx(x[i] + z[i] - 2 * L0, rel=1e-12)
        uniform = jnp.ones((len(x), 2))
        a = ops.artificial_viscosity(uniform, idx, geom, w > 0, RE_N, 100.0, 6.54, 0.05)
        assert np.abs(np.asarray(a)).max() < 1e-12  # no relative velocity, no force
        # Two particles approaching along x: each is pushed away from the other.
        p2 = jnp.asarray([[0.0, 0.0], [L0, 0.0]])
        idx2 = jnp.asarray([[1], [0]])
        u2 = jnp.asarray([[1.0, 0.0], [-1.0, 0.0]])
        g2 = ops.pair_geometry(p2, idx2)
        a2 = np.asarray(ops.artificial_viscosity(u2, idx2, g2, g2.valid, RE_N, 100.0, 6.54, 0.05))
        assert a2[0, 0] < 0 < a2[1, 0]


@pytest.mark.slow
def test_grad_through_operators_is_finite_with_coincident_particles():
    with jax.enable_x64(True):
        pos = lattice(6, 6, L0)
        pos[1] = pos[0]  # two coincident particles
        idx = jnp.asarray(dense_neighbours(pos + np.arange(len(pos))[:, None] * 1e-9, RE_LAP))
        # the brute-force list excludes r = 0 only for i == j; make sure the pair is present
        assert 1 in np.asarray(idx)[0]
        n0 = lattice_constants(2.1).n0
        u = jnp.asarray(np.random.default_rng(0).normal(size=pos.shape))

        def losses(p):
            geom = ops.pair_geometry(p, idx)
            w = ops.weight(geom, RE_N)
            wl = ops.weight(geom, RE_LAP)
            pr = p[:, 1] * 1000.0
            return (jnp.sum(ops.number_density(w)) + jnp.sum(ops.laplacian(pr, idx, wl, 1.0))
                    + jnp.sum(ops.gradient(pr, ops.neighbourhood_min(pr, idx, w), idx, geom, w,
                                           n0) ** 2)
                    + jnp.sum(ops.artificial_viscosity(u, idx, geom, w > 0, RE_N, 10.0, n0,
                                                       0.1) ** 2))

        g = jax.grad(losses)(jnp.asarray(pos))
        assert np.isfinite(np.asarray(g)).all()
        assert np.isfinite(float(losses(jnp.asarray(pos))))


def test_piezometric_reference_removes_only_the_hydrostatic_offset(setup):
    """On hydrostatic pressure the piezometric pressure is uniform, so the reference is P_i
    itself and the gradient exact (rho g); on hydrostatics plus a dynamic tilt it is the seed's
    neighbourhood minimum of the tilt alone."""
    with jax.enable_x64(True):
        pos, idx, geom, x, z, interior = setup
        w = ops.weight(geom, RE_N)
        n0 = lattice_constants(2.1).n0
        rho_g = 1000.0 * 9.807
        p_h = jnp.asarray(rho_g * (0.2 - z))
        ref = np.asarray(ops.piezometric_min(p_h, jnp.asarray(z), rho_g, idx, w))
        assert np.allclose(ref, np.asarray(p_h), rtol=0, atol=1e-9)
        g = np.asarray(ops.gradient(p_h, jnp.asarray(ref), idx, geom, w, n0, det_min=0.0))
        assert np.allclose(g, [0.0, -rho_g], rtol=1e-9, atol=1e-6)
        tilt = 50.0 * x
        ref2 = np.asarray(ops.piezometric_min(p_h + tilt, jnp.asarray(z), rho_g, idx, w))
        expected = np.asarray(p_h + tilt) - (tilt - np.asarray(
            ops.neighbourhood_min(jnp.asarray(tilt), idx, w)))
        assert np.allclose(ref2, expected, rtol=0, atol=1e-9)
