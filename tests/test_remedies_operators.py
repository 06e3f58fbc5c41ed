"""Operator-level remedies of issue #20 (REFERENCE section 14): the CMPS gradient, the HS and ECS
sources, the HL Laplacian and the ghost free-surface condition, each checked on the square
lattice where its normalisation is derived, plus smoke runs of the hydrostatic tank."""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np
import pytest
from _lattice import dense_neighbours, lattice
from conftest import SMALL_TANK

from jaxmps import load_scene, models
from jaxmps import operators as ops
from jaxmps.kernel import lattice_constants
from jaxmps.pressure import make_operator
from jaxmps.pressure import source as kk_source
from jaxmps.step import Pairs, default_params, make_model

L0 = 0.01
RHO_G = 1000.0 * 9.807


def _setup(re_l0, nx=15, jitter=0.0, seed=0):
    pos = lattice(nx, nx, L0)
    if jitter:
        pos = pos + np.random.default_rng(seed).uniform(-jitter, jitter, pos.shape) * L0
    idx = jnp.asarray(dense_neighbours(pos, (re_l0 + 1.0) * L0))
    p = jnp.asarray(pos)
    centre = np.all(np.abs(pos - (nx // 2) * L0) < 0.5 * L0, axis=1)
    # particles whose stencil (re <= 3.1 l0) is complete
    inner = np.all((pos > 3.6 * L0) & (pos < (nx - 1 - 3.6) * L0), axis=1)
    return pos, p, idx, ops.pair_geometry(p, idx), centre, inner


def _ctx(geom, idx, u_star, n_k, re_l0, u_k=None, dt=1e-3):
    k = lattice_constants(re_l0)
    u_k = jnp.zeros_like(u_star) if u_k is None else u_k
    return models.SourceContext(
        n_star=n_k, n_k=n_k, n_prev=n_k, n0=k.n0, dt=dt, b_coef=0.5 / dt,
        gamma_coef=0.05 / dt**2, rho=1000.0, re=re_l0 * L0, re_l0=re_l0, idx=idx,
        u_star=u_star, geom_star=geom, u_k=u_k, geom_k=geom)


# -- HS: Dn/Dt of a linear velocity field ---------------------------------------------------
@pytest.mark.parametrize("re_l0, factor", [(2.1, 2.835), (3.1, 2.476)])
def test_hs_rate_of_a_linear_field_carries_the_lattice_factor(re_l0, factor):
    """u = (x, z): r_ij . u_ij = r^2, so -(1/n0) Dn/Dt = (1/n0) sum re/r = 1 + N/n0 (not
    div u = 2); it is the exact time derivative of n under the dilation."""
    pos, p, idx, geom, centre, _ = _setup(re_l0)
    k = lattice_constants(re_l0)
    rate = ops.density_rate(p, idx, geom, re_l0 * L0)
    got = float(-rate[centre][0] / k.n0)
    assert got == pytest.approx(1.0 + k.count / k.n0, rel=1e-5)
    assert got == pytest.approx(factor, abs=1e-3)
    # the exact derivative of n: n at r (1 + eps) minus n at r, over eps
    eps = 1e-4
    n1 = ops.number_density(ops.weight(ops.pair_geometry(p * (1 + eps), idx), re_l0 * L0))
    n0 = ops.number_density(ops.weight(geom, re_l0 * L0))
    assert float((n1 - n0)[centre][0] / eps) == pytest.approx(float(rate[centre][0]), rel=2e-2)


@pytest.mark.parametrize("re_l0", [2.1, 3.1])
@pytest.mark.parametrize("field", ["dilation", "shear", "mixed"])
def test_hs_source_gives_minus_div_u_over_dt_on_the_lattice(re_l0, field):
    """The normalised HS source is -(div u*)/dt exactly for any linear u on the lattice
    (our PPE: -(1/rho) lap P + alpha/dt^2 P = rhs); 'hs_raw' is (1 + N/n0)/2 times it."""
    a = {"dilation": np.array([[1.0, 0.0], [0.0, 1.0]]),
         "shear": np.array([[0.0, 2.0], [-1.0, 0.0]]),
         "mixed": np.array([[0.7, 0.3], [-0.2, -1.9]])}[field]
    pos, p, idx, geom, centre, inner = _setup(re_l0)
    u = jnp.asarray(pos @ a.T + np.array([0.3, -0.1]))
    k = lattice_constants(re_l0)
    n = ops.number_density(ops.weight(geom, re_l0 * L0))
    ctx = _ctx(geom, idx, u, n, re_l0)
    div = np.trace(a)
    rhs = np.asarray(models.PPE_SOURCE["hs"](ctx))[inner]
    assert np.allclose(rhs * ctx.dt, -div, atol=2e-4)
    raw = np.asarray(models.PPE_SOURCE["hs_raw"](ctx))[inner]
    assert np.allclose(raw * ctx.dt, -div * (1.0 + k.count / k.n0) / 2.0, atol=2e-4)
    assert models.hs_lattice_factor(re_l0) == pytest.approx(2 * k.n0 / (k.n0 + k.count))


def test_hs_source_is_positive_for_compression():
    """Same sign as Kondo-Koshizuka: a converging flow (n rising) gives a positive rhs,
    so the solved P is positive and pushes the particles apart."""
    pos, p, idx, geom, centre, inner = _setup(2.1)
    n = ops.number_density(ops.weight(geom, 2.1 * L0))
    u = -jnp.asarray(pos - pos.mean(axis=0))
    rhs = models.PPE_SOURCE["hs"](_ctx(geom, idx, u, n, 2.1))
    assert np.all(np.asarray(rhs)[inner] > 0)


# -- ECS --------------------------------------------------------------------------------------
def test_ecs_is_hs_at_reference_density_and_adds_the_dynamic_terms():
    pos, p, idx, geom, centre, inner = _setup(2.1)
    k = lattice_constants(2.1)
    u_star = jnp.asarray(-(pos - pos.mean(axis=0)))
    u_k = 0.5 * u_star
    n_ref = jnp.full((len(pos),), k.n0)
    hs = models.PPE_SOURCE["hs"](_ctx(geom, idx, u_star, n_ref, 2.1, u_k))
    ecs = models.PPE_SOURCE["ecs"](_ctx(geom, idx, u_star, n_ref, 2.1, u_k))
    assert np.allclose(np.asarray(ecs), np.asarray(hs), rtol=1e-6, atol=1e-3)
    # n^k = 1.02 n0: + |e| (Dn/Dt)^k + |(Dn/Dt)^k| e, e = 0.02, all over n0 dt
    ctx = _ctx(geom, idx, u_star, n_ref * 1.02, 2.1, u_k)
    c = models.hs_lattice_factor(2.1)
    rate_k = c * ops.density_rate(u_k, idx, geom, 2.1 * L0)
    want = models.PPE_SOURCE["hs"](ctx) + (0.02 * rate_k + jnp.abs(rate_k) * 0.02) / (
        k.n0 * ctx.dt)
    assert np.allclose(np.asarray(models.PPE_SOURCE["ecs"](ctx)), np.asarray(want), rtol=1e-5)
    raw = models.PPE_SOURCE["ecs_raw"](ctx)
    assert np.allclose(np.asarray(raw)[inner] * c, np.asarray(want)[inner], rtol=1e-4)


def test_hs_gamma_is_hs_plus_the_density_error_term():
    pos, p, idx, geom, centre, inner = _setup(2.1)
    k = lattice_constants(2.1)
    u_star = jnp.asarray(-(pos - pos.mean(axis=0)))
    n_ref = jnp.full((len(pos),), k.n0)
    ctx = _ctx(geom, idx, u_star, n_ref, 2.1)
    assert np.allclose(np.asarray(models.PPE_SOURCE["hs_gamma"](ctx)),
                       np.asarray(models.PPE_SOURCE["hs"](ctx)), rtol=1e-6, atol=1e-3)
    # at rest with n^k = 1.01 n0 only the Gamma term is left: Gamma * 0.01 (1/s^2)
    rest = _ctx(geom, idx, jnp.zeros_like(u_star), n_ref * 1.01, 2.1)
    got = np.asarray(models.PPE_SOURCE["hs_gamma"](rest))
    assert np.allclose(got, rest.gamma_coef * 0.01, rtol=1e-4)
    assert np.allclose(np.asarray(models.PPE_SOURCE["hs"](rest)), 0.0, atol=1e-6)


def test_kondo_koshizuka_entry_is_the_seed_source():
    pos, p, idx, geom, centre, inner = _setup(2.1)
    rng = np.random.default_rng(1)
    n_s, n_k, n_p = (jnp.asarray(6.5 + 0.1 * rng.standard_normal(len(pos))) for _ in range(3))
    ctx = _ctx(geom, idx, jnp.zeros_like(p), n_k, 2.1)._replace(n_star=n_s, n_prev=n_p)
    want = kk_source(n_s, n_k, n_p, ctx.n0, ctx.dt, ctx.b_coef, ctx.gamma_coef)
    assert np.array_equal(np.asarray(models.PPE_SOURCE["kondo_koshizuka"](ctx)),
                          np.asarray(want))


# -- HL ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("re_l0, k_ref", [(2.1, 0.4703), (3.1, 0.5386)])
def test_hl_laplacian_is_exact_for_a_quadratic_field(re_l0, k_ref):
    """<lap (x^2 + z^2)> = 4 and <lap x^2> = 2 on the lattice interior with the factor
    k = 2 d n0 / (3 re sum 1/r); unscaled it would be 4/k_unscaled (x2.126 at 2.1)."""
    assert models.hl_lattice_factor(re_l0) == pytest.approx(k_ref, abs=1e-4)
    pos, p, idx, geom, centre, inner = _setup(re_l0)
    kc = lattice_constants(re_l0)
    w = models.LAPLACIAN["hl"](geom, re_l0 * L0, L0)
    coef = kc.lap_coef / L0**2
    lap_r2 = np.asarray(ops.laplacian(jnp.sum(p * p, axis=1), idx, w, coef))[inner]
    lap_x2 = np.asarray(ops.laplacian(p[:, 0] ** 2, idx, w, coef))[inner]
    lap_lin = np.asarray(ops.laplacian(3 * p[:, 0] - p[:, 1], idx, w, coef))[inner]
    assert np.allclose(lap_r2, 4.0, rtol=1e-4)
    assert np.allclose(lap_x2, 2.0, rtol=1e-4)
    assert np.allclose(lap_lin, 0.0, atol=1e-2)
    # unscaled HL: 4 / k times too large (x2.126 at 2.1, x1.857 at 3.1)
    assert 1.0 / models.hl_lattice_factor(re_l0) == pytest.approx(
        {2.1: 2.126, 3.1: 1.857}[re_l0], abs=1e-3)


def test_hl_ppe_operator_is_symmetric():
    pos, p, idx, geom, centre, inner = _setup(3.1, nx=9, jitter=0.1)
    n = len(pos)
    w = models.LAPLACIAN["hl"](geom, 3.1 * L0, L0)
    active = jnp.asarray(pos[:, 1] < 7.5 * L0)
    op = make_operator(idx, w, jnp.ones(idx.shape, bool), active, 0.086 / L0**2, 1000.0, 1e-3)
    a = np.stack([np.asarray(op.matvec(jnp.eye(n)[i])) for i in range(n)], axis=1)
    act = np.asarray(active)
    sub = a[np.ix_(act, act)]
    assert np.allclose(sub, sub.T, rtol=1e-5, atol=1e-6 * np.abs(sub).max())
    assert np.all(np.linalg.eigvalsh(0.5 * (sub + sub.T)) > 0)


# -- CMPS -------------------------------------------------------------------------------------
def _hydrostatic_gradient(form, jitter, reference="min", seed=0):
    pos, p, idx, geom, centre, inner = _setup(2.1, nx=15, jitter=jitter, seed=seed)
    pres = jnp.asarray(RHO_G * (1.0 - pos[:, 1]))
    w = ops.weight(geom, 2.1 * L0)
    p_hat = models.GRADIENT_REFERENCE[reference](pres, p, idx, w, RHO_G)
    k = lattice_constants(2.1)
    g = models.GRADIENT_FORM[form](pres, p_hat, idx, geom, w, k.n0, True, 0.2)
    return np.asarray(g)[inner] / RHO_G


def test_cmps_gradient_vanishes_for_hydrostatic_pressure_on_the_regular_lattice():
    """REFERENCE 14's caution, confirmed: on the regular lattice CMPS is the standard gradient
    of P - P^, which is constant for a linear P, so the lattice sums give zero, against the
    exact (0, -1) rho g; the seed form gives (0, -0.83...) there."""
    g = _hydrostatic_gradient("cmps", 0.0)
    assert np.abs(g).max() < 1e-4
    seed = _hydrostatic_gradient("seed", 0.0)
    assert np.allclose(seed[:, 0], 0.0, atol=1e-4) and np.all(seed[:, 1] < -0.5)


def test_cmps_gradient_on_a_jittered_lattice_is_noise_not_gravity():
    """With 10 % jitter CMPS gives a noisy field whose mean carries none of the hydrostatic
    (0, -1) (REFERENCE: (0.38, 0.45) at one interior particle); its pair sums are antisymmetric."""
    g = _hydrostatic_gradient("cmps", 0.1)
    seed = _hydrostatic_gradient("seed", 0.1)
    assert np.all(np.isfinite(g))
    assert abs(g[:, 1].mean()) < 0.3 < abs(seed[:, 1].mean())
    assert g.std(axis=0).max() > 0.1  # particle-scale noise, not a smooth field


def test_cmps_pair_forces_cancel():
    """Momentum: sum_i grad P_i (equal volumes) is zero whatever the pressures."""
    pos, p, idx, geom, centre, inner = _setup(2.1, nx=9, jitter=0.1)
    rng = np.random.default_rng(3)
    pres = jnp.asarray(rng.uniform(0, 1e3, len(pos)))
    w = ops.weight(geom, 2.1 * L0)
    p_hat = models.GRADIENT_REFERENCE["min"](pres, p, idx, w, RHO_G)
    g = np.asarray(models.GRADIENT_FORM["cmps"](pres, p_hat, idx, geom, w, 6.54, True, 0.2))
    assert np.abs(g.sum(axis=0)).max() < 1e-4 * np.abs(g).max() * len(pos)


# -- free-surface condition --------------------------------------------------------------------
def test_ghost_weight_on_a_flat_lattice_surface():
    """Top row: the missing first moment over l0/2; second row over 3 l0/2; deep rows 0."""
    pos, p, idx, geom, centre, inner = _setup(3.1, nx=15)
    surface = jnp.asarray(pos[:, 1] > 13.5 * L0)
    w = ops.weight(geom, 3.1 * L0)
    extra = np.asarray(ops.surface_ghost_weight(idx, geom, w, surface, 0.5 * L0))
    col = np.abs(pos[:, 0] - 7 * L0) < 1e-9
    ii, jj = np.meshgrid(np.arange(-4, 5), np.arange(-4, 5), indexing="ij")
    r = np.hypot(ii, jj)
    wl = np.where((r > 0) & (r < 3.1), 3.1 / np.where(r > 0, r, 1) - 1, 0.0)
    for row, depth in ((14, 0.5), (13, 1.5), (12, 2.5)):
        m1 = float(np.sum(wl * jj * (jj > 14 - row)))  # moment of the missing rows
        got = extra[col & (np.abs(pos[:, 1] - row * L0) < 1e-9)][0]
        assert got == pytest.approx(m1 / depth, rel=1e-4)
    assert np.all(extra[col & (pos[:, 1] < 10.5 * L0) & (pos[:, 1] > 4.5 * L0)] == 0)


def _column_pressure(bc):
    """One pressure solve of the still tank from rest with the HS source (exact divergence on
    the lattice) and c = 1e4 m/s (the alpha term's screening length c dt = 10 m)."""
    sc = load_scene("hydrostatic", {
        **SMALL_TANK, "time.duration": 0.01, "physics.surface_bc": bc,
        "physics.ppe_source": "hs", "physics.c": 1e4, "physics.delta": 0.0,
        "solver.cg_tol": 1e-7, "solver.cg_maxiter": 5000})
    m = make_model(sc)
    prm = default_params(sc)
    st = m.initial_state(prm)
    idx = m.plan.allocate(st.position).idx
    has_p, fl = jnp.asarray(m.pressure_np), jnp.asarray(m.fluid_np)
    pairs = Pairs(idx=idx, geom=ops.pair_geometry(st.position, idx),
                  has_p_j=ops.gather(has_p, idx, fill=False),
                  fluid_j=ops.gather(fl, idx, fill=False))
    pr = m.make_predictor()(st, prm, pairs)
    geom_s, w_n, surf, n_star = m.make_free_surface()(pr.r_star, idx)
    p, info = m.make_pressure_solve()(st, pairs, geom_s, surf, n_star, pr.n_k, pr.u_star)
    assert bool(info.converged)
    pos, f, l0 = np.asarray(st.position), m.fluid_np, m.particles.l0
    x, z = pos[:, 0], pos[:, 1]
    z_top = z[f].max()
    inner = f & (x > x[f].min() + 4 * l0) & (x < x[f].max() - 4 * l0)
    exact = RHO_G * (z_top + 0.5 * l0 - z)  # depth below the true surface
    top = inner & (z > z_top - 4.5 * l0)  # the four upper rows
    err = (np.asarray(p) - exact) / (RHO_G * l0)
    return err[top], err[inner], np.asarray(p)[inner & (z > z_top - 1e-9)] / (RHO_G * l0)


@pytest.mark.slow
def test_ghost_condition_puts_zero_pressure_at_the_true_surface():
    """Still column: with 'dirichlet' the top row has P = 0, half a spacing of water short of
    the true surface (error -0.5 rho g l0 at every depth); 'ghost' gives ~ rho g l0 / 2 there
    and is closer to rho g (depth) in the upper rows and on average."""
    top_d, all_d, row_d = _column_pressure("dirichlet")
    top_g, all_g, row_g = _column_pressure("ghost")
    assert np.all(row_d == 0.0)
    assert np.all(np.abs(row_g - 0.5) < 0.1)
    assert np.abs(top_g).mean() < 0.5 * np.abs(top_d).mean()
    assert np.abs(all_g).mean() < np.abs(all_d).mean()


def test_ghost_operator_stays_symmetric_positive_definite():
    pos, p, idx, geom, centre, inner = _setup(3.1, nx=9, jitter=0.1)
    n = len(pos)
    surface = jnp.asarray(pos[:, 1] > 7.5 * L0)
    w = models.LAPLACIAN["standard"](geom, 3.1 * L0, L0)
    has_p = jnp.ones(n, bool)
    active, extra = models.SURFACE_BC["ghost"](idx, geom, w, surface, has_p, L0)
    assert bool(jnp.all(active)) and bool(jnp.all(extra >= 0)) and float(extra.max()) > 0
    op = make_operator(idx, w, jnp.ones(idx.shape, bool), active, 0.086 / L0**2, 1000.0, 0.0,
                       extra)
    a = np.stack([np.asarray(op.matvec(jnp.eye(n)[i])) for i in range(n)], axis=1)
    assert np.allclose(a, a.T, rtol=1e-5, atol=1e-6 * np.abs(a).max())
    assert np.linalg.eigvalsh(0.5 * (a + a.T)).min() > 0
    d_active, d_extra = models.SURFACE_BC["dirichlet"](idx, geom, w, surface, has_p, L0)
    assert d_extra is None and np.array_equal(np.asarray(d_active), ~np.asarray(surface))


# -- defaults and smoke runs ---------------------------------------------------------------------
def test_defaults_are_the_seed_choices():
    ph = load_scene("default").compile().physics
    assert (ph.gradient_form, ph.surface_bc, ph.ppe_source, ph.laplacian) == (
        "seed", "dirichlet", "kondo_koshizuka", "standard")


@pytest.mark.slow
@pytest.mark.parametrize("option", [
    {"physics.gradient_form": "cmps"},
    {"physics.ppe_source": "hs"},
    {"physics.ppe_source": "ecs"},
    {"physics.laplacian": "hl"},
    {"physics.surface_bc": "ghost"},
], ids=lambda o: "-".join(f"{k.split('.')[1]}={v}" for k, v in o.items()))
def test_hydrostatic_smoke_run_with_each_option(option):
    """0.5 s of the small still tank: finite, nothing lost, CG converged, no blow-up."""
    from jaxmps.simulate import Runner

    sc = load_scene("hydrostatic", {**SMALL_TANK, "time.duration": 0.5,
                                    "output.frame_interval": 0.0, "probes.points": [],
                                    **option})
    res = Runner(sc).run()
    st = res.state
    fluid = make_model(sc).fluid_np
    assert res.n_steps == 500 and res.cg_nonconverged == 0
    assert np.all(np.isfinite(np.asarray(st.position))) and np.all(np.isfinite(np.asarray(
        st.pressure)))
    speed = np.linalg.norm(np.asarray(st.velocity)[fluid], axis=1)
    assert speed.max() < 0.5  # still water stays (nearly) still
