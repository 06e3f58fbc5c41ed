"""The residual artificial viscosity (``physics.av_form = "residual"``, issue #20 round 5): the
seed's term acting on what the local linear fit leaves of the velocity, R^T A R. Checked in
float64 on the square lattice (edges and corners are one-sided stencils, as at a free
surface) and on a jittered one: blind to linear fields, dissipative, momentum-conserving, and
as strong as the seed's term on particle-scale noise while far weaker on a smooth wave."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from _lattice import dense_neighbours, lattice

from jaxmps import operators as ops
from jaxmps.kernel import lattice_constants

L0 = 0.01
RE = 2.1 * L0
N0 = lattice_constants(2.1).n0
C, DELTA, DET_MIN = 50.0, 0.005, 0.2


def _setup(nx=15, jitter=0.0):
    pos = lattice(nx, nx, L0)
    if jitter:
        pos = pos + np.random.default_rng(1).uniform(-jitter, jitter, pos.shape) * L0
    idx = jnp.asarray(dense_neighbours(pos, RE))
    geom = ops.pair_geometry(jnp.asarray(pos), idx)
    w = ops.weight(geom, RE)
    fluid = jnp.ones(len(pos), bool)
    return pos, idx, geom, w, fluid


def _res_av(u, idx, geom, w, fluid):
    return ops.residual_artificial_viscosity(u, idx, geom, w, w > 0, RE, C, N0, DELTA, DET_MIN,
                                             fluid)


@pytest.mark.parametrize("jitter", [0.0, 0.1])
def test_linear_fields_feel_nothing_anywhere(jitter):
    with jax.enable_x64(True):
        pos, idx, geom, w, fluid = _setup(jitter=jitter)
        x, z = pos.T
        u = jnp.asarray(np.stack([0.3 + 2.0 * x - 1.0 * z, -0.2 + 0.5 * x + 3.0 * z], axis=1))
        v = np.asarray(ops.fit_residual(u, idx, geom, w, N0, DET_MIN, fluid))
        cm = np.asarray(ops.corrective_matrix(geom, w, N0))
        regular = np.linalg.det(cm) > DET_MIN / 4.0
        assert (~regular).sum() <= 4  # only the corners fall back to the uncorrected gradient
        assert np.abs(v[regular]).max() < 1e-12  # edges included
        # the force: zero wherever no corner's residual reaches
        a = np.asarray(_res_av(u, idx, geom, w, fluid))
        seed = np.asarray(ops.artificial_viscosity(u, idx, geom, w > 0, RE, C, N0, DELTA))
        far = np.min(np.linalg.norm(pos[:, None] - pos[~regular][None], axis=-1), axis=1)
        far = far > 2.0 * RE
        assert far.sum() > 0.6 * len(pos)
        assert np.abs(a[far]).max() < 1e-9 * np.abs(seed).max()


@pytest.mark.parametrize("jitter", [0.0, 0.1])
def test_it_only_dissipates_and_keeps_momentum(jitter):
    with jax.enable_x64(True):
        pos, idx, geom, w, fluid = _setup(jitter=jitter)
        rng = np.random.default_rng(2)
        for _ in range(3):
            u = jnp.asarray(rng.normal(size=pos.shape))
            a = np.asarray(_res_av(u, idx, geom, w, fluid))
            power = float(np.sum(np.asarray(u) * a))
            assert power < 0.0
            assert np.abs(a.sum(axis=0)).max() < 1e-10 * np.abs(a).sum()


def test_noise_is_damped_like_the_seed_and_a_smooth_wave_far_less():
    with jax.enable_x64(True):
        pos, idx, geom, w, fluid = _setup(nx=21)
        x, z = pos.T
        inner = np.all((pos > 4.5 * L0) & (pos < 15.5 * L0), axis=1)
        every = np.ones(len(pos), bool)

        def rate(u, m):
            """-(u . a) / (u . u) over the particles m: the energy decay rate (1/s)."""
            ua = np.asarray(u)
            seed = np.asarray(ops.artificial_viscosity(u, idx, geom, w > 0, RE, C, N0, DELTA))
            res = np.asarray(_res_av(u, idx, geom, w, fluid))
            norm = np.sum(ua[m] ** 2)
            return -np.sum(ua[m] * seed[m]) / norm, -np.sum(ua[m] * res[m]) / norm

        checker = np.where((np.round(x / L0) + np.round(z / L0)) % 2 == 0, 1.0, -1.0)
        s_noise, r_noise = rate(jnp.asarray(np.stack([checker, np.zeros_like(x)], axis=1)),
                                inner)
        # a potential-flow wave 20 spacings long (k re = 0.66), over the whole block: its four
        # edges are one-sided stencils, as at a free surface
        k = 2.0 * np.pi / (20 * L0)
        wave = jnp.asarray(np.stack([np.cos(k * x) * np.cosh(k * z),
                                     np.sin(k * x) * np.sinh(k * z)], axis=1))
        s_wave, r_wave = rate(wave, every)
        assert s_noise > 0 and s_wave > 0
        assert r_noise > s_noise  # particle-scale motion: damped at least as by the seed's
        assert r_wave < 0.02 * s_wave  # the smooth wave: fifty times less drag


def test_its_largest_damping_rate_is_about_1_6_times_the_seeds():
    """The explicit step is stable while (largest rate) dt < 2: the residual form's largest
    rate (power iteration) is 1.6 times the seed's on the regular and on a jittered lattice,
    so a scene near the seed's limit (the still tank, delta = 0.05, c = 100 m/s, dt = 1 ms:
    1.7) is beyond the residual form's."""
    with jax.enable_x64(True):
        for jitter in (0.0, 0.1):
            assert 1.4 < _largest_rate_ratio(jitter) < 1.8, jitter


def _largest_rate_ratio(jitter: float) -> float:
    pos, idx, geom, w, fluid = _setup(nx=21, jitter=jitter)

    def seed(u):
        return -ops.artificial_viscosity(u, idx, geom, w > 0, RE, C, N0, DELTA)

    def residual(u):
        return -_res_av(u, idx, geom, w, fluid)

    rates = []
    for op in (jax.jit(seed), jax.jit(residual)):
        u = jnp.asarray(np.random.default_rng(0).normal(size=pos.shape))
        for _ in range(200):
            v = op(u)
            lam = float(jnp.vdot(u, v) / jnp.vdot(u, u))
            u = v / jnp.linalg.norm(v)
        rates.append(lam)
    return rates[1] / rates[0]
