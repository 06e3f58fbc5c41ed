"""The PPE operator of a real step on a real jax-md neighbour list is symmetric and positive
definite (float64, x64 enabled locally).

tests/test_pressure.py checks the operator on a brute-force neighbour array; here the list is
the one a run uses (``model.plan.allocate``: jax-md's cell list with its skin, capacity padding
and the dummy rows emptied) and the operator is the one ``Model.make_step`` hands to CG, taken
from inside a step of a small still tank whose fluid has been jittered off the lattice (so the
free surface, walls, dummies and irregular pair distances all enter).
"""

import jax
import jax.numpy as jnp
import numpy as np

import jaxmps.step as step_mod
from jaxmps import load_scene
from jaxmps.geometry import Kind
from jaxmps.pressure import PPEOperator

# A 0.3 m x 0.15 m tank at l0 = 0.025 m: 12 x 6 fluid particles and their walls (~300 in all).
SMALL = {"tank.length": 0.3, "tank.depth": 0.15, "tank.height": 0.25,
         "particles.spacing": 0.025, "time.dt": 0.001, "time.duration": 0.01,
         "output.frame_interval": 0.0, "probes.points": [], "solver.dtype": "float64"}


def _real_step_operator(monkeypatch):
    """(model, operator, alpha/dt^2) of one real step from a jittered still tank."""
    captured = {}
    real_cg = step_mod.cg_solve

    def spy(op, *args, **kwargs):
        captured["op"] = op
        return real_cg(op, *args, **kwargs)

    monkeypatch.setattr(step_mod, "cg_solve", spy)
    scene = load_scene("hydrostatic", SMALL)
    model = step_mod.make_model(scene)
    params = step_mod.default_params(scene)
    assert model.dtype == jnp.float64
    fluid = model.kind == Kind.FLUID
    rng = np.random.default_rng(7)
    position = np.array(model.particles.position, dtype=np.float64)
    position[fluid] += rng.uniform(-0.15, 0.15, size=(int(fluid.sum()), 2)) * model.particles.l0
    nbrs = model.plan.allocate(jnp.asarray(position))  # the real jax-md list
    state = model.initial_state(params, nbrs).replace(position=jnp.asarray(position))
    step = model.make_step()

    def one_step(state, params, nbrs):
        new, _, _ = step(state, params, nbrs)
        assert "op" in captured, "the step no longer solves through jaxmps.step.cg_solve"
        return new, captured["op"]  # the operator the step built, out of the trace

    new, op = jax.jit(one_step)(state, params, nbrs)
    assert np.isfinite(np.asarray(new.position)).all()
    assert isinstance(op, PPEOperator)
    alpha_dt2 = 1.0 / (scene["physics.rho"] * scene["physics.c"] ** 2 * scene["time.dt"] ** 2)
    return model, op, alpha_dt2


def test_real_step_operator_is_symmetric_and_positive_definite(monkeypatch):
    with jax.enable_x64(True):
        model, op, alpha_dt2 = _real_step_operator(monkeypatch)
        n = model.n
        active = np.asarray(op.active)
        kind = model.kind
        # The step's active set: pressure particles (fluid and walls) off the free surface.
        pressure = np.isin(kind, [int(Kind.FLUID), int(Kind.WALL), int(Kind.MOVING_WALL)])
        assert not active[~pressure].any()
        assert active[kind == Kind.WALL].any() and active[kind == Kind.FLUID].any()
        assert (pressure & ~active).any()  # a free surface exists (the top row)

        rng = np.random.default_rng(11)
        apply = jax.jit(jax.vmap(op.matvec))  # rows of the argument are vectors
        a = np.asarray(apply(jnp.eye(n, dtype=jnp.float64))).T  # column i is A e_i
        xs, ys = rng.normal(size=(5, n)), rng.normal(size=(5, n))
        ax, ay = np.asarray(apply(jnp.asarray(xs))), np.asarray(apply(jnp.asarray(ys)))
        for x, y, a_x, a_y in zip(xs, ys, ax, ay, strict=True):
            xay, yax = float(x @ a_y), float(y @ a_x)
            # Round-off bound: the sum of the magnitudes of the terms, times a few eps.
            scale = float(np.abs(x) @ np.abs(a) @ np.abs(y))
            assert abs(xay - yax) <= 1e-13 * scale, (xay, yax, scale)
            # The dense matrix is the operator.
            np.testing.assert_allclose(a_x, a @ x, rtol=0, atol=1e-12 * np.abs(a).max() * 10)

        assert np.abs(a - a.T).max() <= 1e-13 * np.abs(a).max()
        # Inactive rows (and, by symmetry, columns) are the identity.
        inactive = ~active
        np.testing.assert_array_equal(a[inactive], np.eye(n)[inactive])
        # Coupling between active particles is real: the list brought neighbours in.
        a_act = a[np.ix_(active, active)]
        off = a_act - np.diag(np.diag(a_act))
        assert (off < 0).sum() > 4 * active.sum()
        # Positive definite on the active set. A is diagonally dominant by alpha/dt^2
        # (A_ii = k sum_P w + alpha/dt^2 >= sum_j |A_ij| + alpha/dt^2), so by Gershgorin every
        # eigenvalue is at least alpha/dt^2: a bound that does not come from the code.
        eig = np.linalg.eigvalsh(a_act)
        assert eig.min() >= alpha_dt2 * (1 - 1e-9), (eig.min(), alpha_dt2)
        assert eig.min() < eig.max()


def test_real_neighbour_list_is_symmetric_between_centres():
    """The jax-md list holds pair (i, j) in row i exactly when it holds (j, i) in row j, for
    every two centres (non-dummies) within the cutoff; the operator's symmetry rests on it."""
    with jax.enable_x64(True):
        scene = load_scene("hydrostatic", SMALL)
        model = step_mod.make_model(scene)
        rng = np.random.default_rng(3)
        position = np.array(model.particles.position, dtype=np.float64)
        fluid = model.kind == Kind.FLUID
        position[fluid] += rng.uniform(-0.15, 0.15, size=(int(fluid.sum()), 2)) * model.particles.l0
        nbrs = model.plan.allocate(jnp.asarray(position))
        idx = np.asarray(nbrs.idx)
        n = model.n
        centre = ~np.isin(model.kind, [int(Kind.DUMMY), int(Kind.MOVING_DUMMY)])
        pairs = {(i, int(j)) for i in range(n) for j in idx[i] if j < n}
        assert all(centre[i] for i, _ in pairs)  # dummy rows are emptied
        within = {(i, j) for i, j in pairs if centre[j]}
        assert all((j, i) in within for i, j in within)
        cutoff = model.plan.cutoff
        d = np.linalg.norm(position[:, None] - position[None], axis=-1)
        ii, jj = np.nonzero((d < cutoff) & ~np.eye(n, dtype=bool))
        missing = [(i, j) for i, j in zip(ii, jj, strict=True) if centre[i] and (i, j) not in pairs]
        assert not missing, missing[:5]
