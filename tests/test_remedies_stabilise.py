"""The position-level remedies of issue #20 (``physics.stabiliser``, jaxmps/stabilise.py): DS
and particle shifting (Fickian, OPS) on small lattices with a brute-force neighbour list, then
in the composed step (the default 'none' is not traced; the hydrostatic tank stays quiet with
each; gradients through a few steps are finite)."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from _lattice import dense_neighbours, lattice

from jaxmps import load_scene
from jaxmps import stabilise as stab
from jaxmps.geometry import Kind
from jaxmps.kernel import lattice_constants
from jaxmps.stabilise import STABILISER, StabiliserSetup, rebase_history
from jaxmps.step import default_params, make_model
from jaxmps.surface import free_surface

L0 = 0.01
DT = 1e-3
KN = lattice_constants(2.1)


def _setup(n: int, fluid=None, **kw) -> StabiliserSetup:
    fluid = np.ones(n, bool) if fluid is None else fluid
    base = dict(fluid=jnp.asarray(fluid), has_p=jnp.ones(n, bool), dt=DT, l0=L0, re_n=2.1 * L0,
                n0_n=KN.n0, count0=KN.count, det_min=0.2, beta=0.97, count_ratio=0.85,
                surface_test=free_surface, shift_coefficient=2.0, shift_max=0.2 * L0,
                ds_distance=0.9 * L0)
    base.update(kw)
    return StabiliserSetup(**base)


def _pairs(pos, fluid=None):
    n = len(pos)
    idx = dense_neighbours(np.asarray(pos, np.float64), 3.1 * L0 + 1e-9)
    fluid = np.ones(n, bool) if fluid is None else fluid
    real = idx < n
    fluid_j = real & np.concatenate([fluid, [False]])[idx]
    return jnp.asarray(idx), jnp.asarray(real), jnp.asarray(fluid_j)


def _apply(name, setup, pos, u, r_star=None):
    idx, has_p_j, fluid_j = _pairs(pos)
    pos = jnp.asarray(pos, jnp.float32)
    r_star = pos if r_star is None else jnp.asarray(r_star, jnp.float32)
    return STABILISER[name](setup, pos, jnp.asarray(u, jnp.float32), r_star, idx, has_p_j,
                            fluid_j)


def _centre(nx: int, nz: int) -> int:
    return (nx // 2) * nz + nz // 2  # lattice() orders i (x) slowest


# -- DS ---------------------------------------------------------------------------------------
def test_ds_conserves_momentum_and_separates_close_pairs():
    rng = np.random.default_rng(3)
    pos = lattice(9, 9, 0.95 * L0) + rng.uniform(-0.15, 0.15, (81, 2)) * L0
    u = rng.normal(0, 0.05, (81, 2))
    setup = _setup(81)
    r, u2, shift = _apply("ds", setup, pos, u)
    du = np.asarray(u2, np.float64) - np.asarray(u, np.float32)
    assert shift is None  # DS moves particles through a velocity
    assert np.abs(du).sum() > 0  # close pairs exist and are pushed
    # Antisymmetric pair terms: the total momentum is unchanged to float32 round-off.
    assert np.abs(du.sum(axis=0)).max() < 1e-5 * np.abs(du).sum()
    # x += du dt (float32 positions of about 0.1 m: 1e-8 m resolution).
    np.testing.assert_allclose(np.asarray(r, np.float64) - pos.astype(np.float32), DT * du,
                               atol=2e-8)


def test_ds_pushes_a_close_pair_apart_along_its_line():
    pos = np.array([[0.0, 0.0], [0.5 * L0, 0.0]])
    r, u, _ = _apply("ds", _setup(2), pos, np.zeros((2, 2)))
    r, u = np.asarray(r), np.asarray(u)
    # du_i = -(1/(2 n0 dt)) (d_s - r) e_ij: each moves (0.9 - 0.5) l0 / (2 n0) outward.
    expect = 0.4 * L0 / (2 * KN.n0)
    np.testing.assert_allclose(r[1] - r[0] - (pos[1] - pos[0]), [2 * expect, 0.0], rtol=1e-4,
                               atol=1e-9)
    np.testing.assert_allclose(u[0], [-expect / DT, 0.0], rtol=1e-4)
    np.testing.assert_allclose(u[0] + u[1], 0.0, atol=1e-6)


def test_ds_takes_the_direction_before_the_correction():
    """openmps's e_ij is the pair's direction at the positions before the pressure correction."""
    pos = np.array([[0.0, 0.0], [0.5 * L0, 0.0]])
    r_star = np.array([[0.0, 0.0], [0.0, 0.6 * L0]])  # the pair was vertical at r*
    _, u, _ = _apply("ds", _setup(2), pos, np.zeros((2, 2)), r_star)
    u = np.asarray(u)
    assert abs(u[0, 0]) < 1e-6 and u[0, 1] < 0 and u[1, 1] > 0


def test_ds_leaves_a_regular_lattice_untouched():
    pos = lattice(9, 9, L0)
    u = np.full((81, 2), 0.1)
    r, u2, _ = _apply("ds", _setup(81), pos, u)
    assert np.array_equal(np.asarray(r), pos.astype(np.float32))
    assert np.array_equal(np.asarray(u2), u.astype(np.float32))


# -- shifting ---------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["shift_fickian", "shift_ops"])
def test_shifting_leaves_a_regular_interior_untouched(name):
    pos = lattice(13, 13, L0)
    u = np.tile([0.5, -0.2], (169, 1))
    r, _, dr = _apply(name, _setup(169), pos, u)
    inner = np.asarray(dr).reshape(13, 13, 2)[3:10, 3:10]
    assert np.abs(inner).max() < 1e-4 * L0  # float32 round-off of the lattice sums


@pytest.mark.parametrize("name", ["shift_fickian", "shift_ops"])
def test_shifting_moves_a_displaced_particle_back(name):
    pos = lattice(13, 13, L0)
    c = _centre(13, 13)
    site = pos[c].copy()
    pos[c] += np.array([0.1, -0.05]) * L0
    u = np.tile([0.5, 0.0], (169, 1))
    r, _, dr = _apply(name, _setup(169), pos, u)
    before = np.linalg.norm(pos[c] - site)
    after = np.linalg.norm(np.asarray(r)[c] - site)
    assert after < 0.95 * before
    # D = A l0 |u| dt = 2 * 0.01 * 0.5 * 1e-3: about 17 % of the offset per step here.
    assert after > 0.5 * before


def test_shifting_stays_at_rest_and_is_capped():
    pos = lattice(13, 13, L0)
    c = _centre(13, 13)
    pos[c] += np.array([0.2, 0.0]) * L0
    _, _, dr0 = _apply("shift_ops", _setup(169), pos, np.zeros((169, 2)))
    assert np.array_equal(np.asarray(dr0), np.zeros((169, 2)))  # D ∝ |u|: no shift at rest
    fast = np.tile([50.0, 0.0], (169, 1))
    _, _, dr = _apply("shift_ops", _setup(169, shift_max=0.05 * L0), pos, fast)
    assert np.linalg.norm(np.asarray(dr), axis=1).max() <= 0.05 * L0 * (1 + 1e-5)


@pytest.mark.parametrize("name", ["shift_fickian", "shift_ops"])
def test_shift_rest_moves_a_displaced_particle_back_at_rest(name):
    """physics.shift_rest: D = A l0 |u| dt + A0 l0^2 acts on water at rest, where the speed
    term gives nothing; a regular interior stays where it is."""
    pos = lattice(13, 13, L0)
    c = _centre(13, 13)
    site = pos[c].copy()
    pos[c] += np.array([0.1, -0.05]) * L0
    r, u, dr = _apply(name, _setup(169, shift_rest=0.05 * L0**2), pos, np.zeros((169, 2)))
    before = np.linalg.norm(pos[c] - site)
    after = np.linalg.norm(np.asarray(r)[c] - site)
    assert after < 0.9 * before
    assert np.array_equal(np.asarray(u), np.zeros((169, 2)))  # no velocity at rest: none added
    flat = lattice(13, 13, L0)
    _, _, dr_flat = _apply(name, _setup(169, shift_rest=0.05 * L0**2), flat, np.zeros((169, 2)))
    assert np.abs(np.asarray(dr_flat).reshape(13, 13, 2)[3:10, 3:10]).max() < 1e-4 * L0


@pytest.mark.parametrize("name", ["shift_fickian", "shift_ops"])
def test_shift_rest_leaves_the_surface_layer_at_rest(name):
    """On a block at rest with a free surface, the rest term moves no particle at or next to
    the surface (their C falls short of 1 by construction: a shift there would lift the rows
    under the surface at every step)."""
    pos = lattice(13, 8, L0)
    setup = _setup(len(pos), shift_rest=0.05 * L0**2)
    _, _, dr = _apply(name, setup, pos, np.zeros((len(pos), 2)))
    dr = np.asarray(dr).reshape(13, 8, 2)
    assert np.abs(dr[:, -3:]).max() == 0.0  # the top row and the rows within re of it


def test_shift_rest_needs_a_shifting_stabiliser():
    from jaxmps.scene import SceneError

    with pytest.raises(SceneError, match=r"physics.shift_rest: 0.1 acts only with "
                                         r"physics.stabiliser = 'shift_fickian' or 'shift_ops' "
                                         r"\(it is 'none'\)"):
        load_scene("hydrostatic", {"physics.shift_rest": 0.1})
    with pytest.raises(SceneError, match=r"physics.shift_rest: 0.3 is outside the allowed range"):
        load_scene("hydrostatic", {"physics.shift_rest": 0.3, "physics.stabiliser": "shift_ops"})
    scene = load_scene("hydrostatic", {"physics.shift_rest": 0.1,
                                       "physics.stabiliser": "shift_ops",
                                       "particles.spacing": 0.025})
    assert scene.compile().physics.shift_rest == pytest.approx(0.1 * 0.025**2)


def _block_with_surface():
    """A 15 x 9 fluid block (flat top at row 8) on a 3-layer floor and side walls, with the
    fluid jittered by 0.1 l0: the top row is the free surface."""
    rng = np.random.default_rng(7)
    pos = lattice(21, 12, L0) - np.array([3, 3]) * L0
    x, z = pos[:, 0] / L0, pos[:, 1] / L0
    fluid = (x > -0.5) & (x < 14.5) & (z > -0.5)
    keep = fluid | (z < -0.5) | (x < -0.5) | (x > 14.5)
    keep &= z < 8.5
    pos, fluid = pos[keep], fluid[keep]
    pos[fluid] += rng.uniform(-0.1, 0.1, (fluid.sum(), 2)) * L0
    top = fluid & (np.round(pos[:, 1] / L0) == 8)
    return pos, fluid, top


def test_ops_does_not_move_surface_particles_along_the_normal():
    pos, fluid, top = _block_with_surface()
    n = len(pos)
    setup = _setup(n, fluid=fluid)
    idx, has_p_j, fluid_j = _pairs(pos, fluid)
    u = jnp.asarray(np.tile([0.5, 0.0], (n, 1)), jnp.float32)
    p32 = jnp.asarray(pos, jnp.float32)
    _, _, dr_ops = STABILISER["shift_ops"](setup, p32, u, p32, idx, has_p_j, fluid_j)
    _, _, dr_fick = STABILISER["shift_fickian"](setup, p32, u, p32, idx, has_p_j, fluid_j)
    dr_ops, dr_fick = np.asarray(dr_ops), np.asarray(dr_fick)
    # The MPS normal n_i = -(1/n0) sum_j w r_ij / r, normalised, at the top row.
    geom = stab.ops.pair_geometry(p32, idx)
    w = np.asarray(stab.ops.weight(geom, 2.1 * L0))
    m = -np.einsum("nk,nka->na", w / np.asarray(geom.r), np.asarray(geom.rij))
    normal = m / np.linalg.norm(m, axis=1, keepdims=True)
    assert (normal[top, 1] > 0.8).all()  # points up, out of the fluid
    along = np.sum(dr_ops * normal, axis=1)
    assert np.abs(along[top]).max() < 1e-6 * L0
    assert np.abs(dr_ops[top]).max() > 1e-4 * L0  # tangential shifting does happen there
    assert np.abs(dr_fick[top]).max() == 0.0  # Fickian shifts inner particles only
    assert np.abs(dr_ops[~fluid]).max() == 0.0 and np.abs(dr_fick[~fluid]).max() == 0.0


def test_isolated_particle_is_not_shifted():
    pos = np.concatenate([lattice(9, 9, L0), [[4 * L0, 10.6 * L0], [4.7 * L0, 10.9 * L0]]])
    n = len(pos)
    _, _, dr = _apply("shift_ops", _setup(n), pos, np.full((n, 2), 0.5))
    assert np.abs(np.asarray(dr)[-2:]).max() == 0.0


@pytest.mark.parametrize("name", ["shift_fickian", "shift_ops"])
def test_taylor_correction_keeps_a_linear_velocity_field(name):
    rng = np.random.default_rng(11)
    pos = lattice(13, 13, L0) + rng.uniform(-0.1, 0.1, (169, 2)) * L0
    a = np.array([0.4, -0.1])
    grad = np.array([[2.0, -1.0], [0.5, -2.0]])  # du_a/dx_b, 1/s
    u = a + pos @ grad.T
    r, u2, dr = _apply(name, _setup(169), pos, u)
    r, u2, dr = (np.asarray(v, np.float64) for v in (r, u2, dr))
    # Exact where the corrected gradient is used (det C_i >= det_min / d^2): away from the
    # block's corners, where the uncorrected fallback is not exact.
    site = np.round(lattice(13, 13, 1.0)).astype(int)
    away = (site.min(axis=1) >= 1) & (site.max(axis=1) <= 11)
    moved = (np.linalg.norm(dr, axis=1) > 0) & away
    assert moved.sum() > 50
    exact = a + r @ grad.T
    scale = np.abs(grad @ dr.T).max()
    np.testing.assert_allclose(u2[moved], exact[moved], atol=1e-3 * scale + 2e-6)


def test_rebase_history_adds_the_shifts_density_change():
    pos = lattice(9, 9, L0)
    idx, _, _ = _pairs(pos)
    p32 = jnp.asarray(pos, jnp.float32)
    n_prev = jnp.full(81, 6.0)
    assert np.array_equal(rebase_history(n_prev, p32, jnp.zeros_like(p32), idx, 2.1 * L0),
                          np.asarray(n_prev))
    shift = jnp.zeros_like(p32).at[40].set(jnp.array([0.1 * L0, 0.0]))
    out = np.asarray(rebase_history(n_prev, p32, shift, idx, 2.1 * L0))
    geom0 = stab.ops.pair_geometry(p32, idx)
    geom1 = stab.ops.pair_geometry(p32 + shift, idx)
    dn = (np.asarray(stab.ops.weight(geom1, 2.1 * L0)).sum(1)
          - np.asarray(stab.ops.weight(geom0, 2.1 * L0)).sum(1))
    np.testing.assert_allclose(out, 6.0 + dn, rtol=1e-6)
    assert dn[40] > 0  # off its site the particle sees a higher n


# -- in the step ------------------------------------------------------------------------------
COARSE = {"particles.spacing": 0.05, "time.duration": 0.01, "output.frame_interval": 0.0,
          "probes.points": []}


def test_default_none_traces_no_stabiliser(monkeypatch):
    """'none' (the default) builds no sub-step: the step is today's, bit for bit (measured
    against 52b9d42: 20 steps of the hydrostatic scene, positions, velocities, pressures and
    n_prev identical)."""
    import jaxmps.step as step_mod

    sc = load_scene("hydrostatic", COARSE)
    assert sc["physics.stabiliser"] == "none"
    m = make_model(sc)
    assert m.make_stabiliser() is None

    def boom(*a, **k):
        raise AssertionError("traced")

    monkeypatch.setattr(step_mod, "rebase_history", boom)
    for name in ("ds", "shift_fickian", "shift_ops"):
        monkeypatch.setitem(STABILISER._entries, name, boom)
    params = default_params(sc)
    nbrs = m.plan.allocate(m.particles.position)
    jax.make_jaxpr(m.make_step())(m.initial_state(params, nbrs), params, nbrs)


def _perturbed(m, params, nbrs, amp=0.12):
    st = m.initial_state(params, nbrs)
    rng = np.random.default_rng(5)
    fl = m.kind == Kind.FLUID
    noise = np.zeros(st.position.shape)
    noise[fl] = rng.uniform(-amp, amp, (fl.sum(), 2)) * m.particles.l0
    return st.replace(position=st.position + jnp.asarray(noise, st.position.dtype))


@pytest.mark.slow
@pytest.mark.parametrize("name", ["ds", "shift_fickian", "shift_ops"])
def test_gradients_through_a_few_steps_are_finite(name):
    sc = load_scene("hydrostatic", {**COARSE, "physics.stabiliser": name})
    m = make_model(sc)
    params = default_params(sc)
    nbrs = m.plan.allocate(m.particles.position)
    st0 = _perturbed(m, params, nbrs)
    step = m.make_step()
    fl = jnp.asarray(m.kind == Kind.FLUID)

    def loss(delta, noise_scale):
        p = params.__class__(delta=delta, stroke_gain=params.stroke_gain)
        s = st0.replace(velocity=st0.velocity + noise_scale)
        nb = nbrs
        for _ in range(3):
            s, nb, _ = step(s, p, nb)
        return jnp.sum(jnp.where(fl[:, None], s.velocity ** 2, 0.0)) + jnp.sum(
            jnp.where(fl, s.position[:, 1], 0.0))

    g = jax.jit(jax.grad(loss, argnums=(0, 1)))(params.delta, jnp.asarray(0.01, jnp.float32))
    assert all(np.isfinite(np.asarray(x)).all() for x in g)
    assert float(jnp.abs(g[0])) > 0


@pytest.mark.slow
@pytest.mark.parametrize("name", ["ds", "shift_fickian", "shift_ops"])
def test_hydrostatic_half_second_is_finite_and_quiet(name):
    """0.5 s of the built-in hydrostatic tank (1.0 m x 0.5 m, l0 = 0.02 m) with each remedy,
    from a lattice jittered by 0.12 l0 so that DS and shifting have something to act on."""
    sc = load_scene("hydrostatic", {"physics.stabiliser": name, "time.duration": 0.5,
                                    "output.frame_interval": 0.0, "probes.points": []})
    m = make_model(sc)
    params = default_params(sc)
    nbrs = m.plan.allocate(m.particles.position, extra_capacity=8)
    st = _perturbed(m, params, nbrs)
    step = m.make_step()

    def body(c, _):
        s, nb = c
        s, nb, d = step(s, params, nb)
        return (s, nb), (d.max_speed, d.min_distance, d.n_bad, nb.did_buffer_overflow)

    n_steps = sc.compile().time.n_steps
    (st, nbrs), (vmax, dmin, nbad, ovf) = jax.jit(
        lambda s, nb: jax.lax.scan(body, (s, nb), None, length=n_steps))(st, nbrs)
    vmax, dmin = np.asarray(vmax), np.asarray(dmin)
    assert not bool(np.asarray(ovf).any())
    assert int(np.asarray(nbad).max()) == 0
    assert np.isfinite(np.asarray(st.position)).all() and np.isfinite(vmax).all()
    l0 = m.particles.l0
    assert dmin[-100:].min() > 0.5 * l0
    # Stable: the start-up transient (about 0.1-0.2 m/s from the jitter) does not grow.
    assert vmax[-50:].max() < 0.5 * np.sqrt(sc["physics.g"] * sc["tank.depth"])
    assert vmax[-50:].max() < max(vmax[:50].max(), 0.05)


def _graded_lattice(n: int, eps: float) -> np.ndarray:
    """A 2-D lattice whose spacing shrinks smoothly with z: z' = z - eps z^2 / (n L0), so the
    number density rises by about 2 eps / (n L0) per m upward, a smooth (not particle-scale)
    gradient of C."""
    pos = lattice(n, n, L0)
    z = pos[:, 1] - pos[:, 1].min()
    pos[:, 1] = z - eps * z * z / (n * L0)
    return pos


@pytest.mark.parametrize("drive", ["residual", "difference"])
def test_shift_rest_drive_options_on_a_smooth_gradient(drive):
    """physics.shift_rest_drive: on a lattice with a smooth C gradient and no particle-scale
    disorder, 'residual' removes the smooth part (the interior is not shifted, while
    'gradient' shifts it down the gradient); 'difference' (the MPS gradient of C) shifts it
    the same way, from high C to low C."""
    n = 17
    pos = _graded_lattice(n, 0.05)
    inner = np.zeros((n, n), bool)
    inner[5:12, 5:12] = True
    inner = inner.reshape(-1)
    zero = np.zeros((n * n, 2))
    _, _, dr_g = _apply("shift_fickian", _setup(n * n, shift_rest=0.05 * L0**2), pos, zero)
    _, _, dr_d = _apply("shift_fickian", _setup(n * n, shift_rest=0.05 * L0**2,
                                                shift_rest_drive=drive), pos, zero)
    dr_g, dr_d = np.asarray(dr_g)[inner], np.asarray(dr_d)[inner]
    # C rises with z here (closer rows above): 'gradient' shifts the interior downwards.
    assert dr_g[:, 1].mean() < 0 and np.abs(dr_g[:, 1].mean()) > 5 * np.abs(dr_g[:, 0]).max()
    if drive == "residual":
        assert np.abs(dr_d).max() < 0.1 * np.abs(dr_g[:, 1]).mean()
    else:
        assert dr_d[:, 1].mean() < 0 and (dr_d[:, 1] < 0).all()


def test_shift_rest_drive_residual_still_returns_a_displaced_particle():
    """The residual drive keeps the particle-scale part: a displaced particle on a regular
    lattice still moves back towards its site."""
    pos = lattice(13, 13, L0)
    c = _centre(13, 13)
    site = pos[c].copy()
    pos[c] += np.array([0.1, -0.05]) * L0
    setup = _setup(169, shift_rest=0.05 * L0**2, shift_rest_drive="residual")
    r, _, _ = _apply("shift_ops", setup, pos, np.zeros((169, 2)))
    assert np.linalg.norm(np.asarray(r)[c] - site) < 0.9 * np.linalg.norm(pos[c] - site)


def test_shift_rest_drive_is_checked():
    from jaxmps.scene import SceneError

    with pytest.raises(SceneError, match=r"physics.shift_rest_drive"):
        load_scene("hydrostatic", {"physics.shift_rest_drive": "smooth"})
    with pytest.raises(SceneError, match=r"physics.shift_rest_drive: 'residual' acts only with "
                                         r"physics.shift_rest > 0 \(it is 0.0\)"):
        load_scene("hydrostatic", {"physics.shift_rest_drive": "residual",
                                   "physics.stabiliser": "shift_ops"})
    scene = load_scene("hydrostatic", {"physics.shift_rest": 0.02,
                                       "physics.stabiliser": "shift_ops",
                                       "physics.shift_rest_drive": "residual"})
    assert make_model(scene).config.physics.shift_rest_drive == "residual"


def test_shift_speed_cap_limits_the_speed_term():
    """physics.shift_speed_cap: D = min(A l0 |u| dt, cap); a fast particle displaced from its
    site is shifted by the capped D, a slow one as without the cap."""
    pos = lattice(13, 13, L0)
    c = _centre(13, 13)
    pos[c] += np.array([0.1, -0.05]) * L0
    for speed, capped in ((0.2, True), (0.01, False)):  # D = 0.2 and 0.01 l0^2 uncapped
        u = np.tile([speed, 0.0], (169, 1))
        big = dict(shift_coefficient=10.0, shift_max=1.0 * L0)
        _, _, dr = _apply("shift_fickian", _setup(169, **big), pos, u)
        _, _, dr_cap = _apply("shift_fickian", _setup(169, shift_speed_cap=0.05 * L0**2, **big),
                              pos, u)
        a, b = np.asarray(dr)[c], np.asarray(dr_cap)[c]
        d_free = 10.0 * L0 * speed * DT
        if capped:
            np.testing.assert_allclose(b, a * (0.05 * L0**2 / d_free), rtol=1e-5)
        else:
            np.testing.assert_allclose(b, a, rtol=1e-6)
    from jaxmps.scene import SceneError

    with pytest.raises(SceneError, match=r"physics.shift_speed_cap: 0.5 is outside"):
        load_scene("hydrostatic", {"physics.shift_speed_cap": 0.5})
    with pytest.raises(SceneError, match=r"physics.shift_speed_cap: 0.05 acts only with "
                                         r"physics.stabiliser = 'shift_fickian' or 'shift_ops' "
                                         r"\(it is 'none'\)"):
        load_scene("hydrostatic", {"physics.shift_speed_cap": 0.05})
    scene = load_scene("hydrostatic", {"physics.shift_speed_cap": 0.05,
                                       "physics.stabiliser": "shift_ops",
                                       "particles.spacing": 0.025})
    assert scene.compile().physics.shift_speed_cap == pytest.approx(0.05 * 0.025**2)
