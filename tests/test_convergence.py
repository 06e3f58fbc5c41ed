"""No silent solver failure: a CG solve forced to stop at ``solver.cg_maxiter`` is reported by
the step (true residual, converged flag), the chunked driver (one warning, a count, an error with
``solver.nonconverged = 'error'``, the HDF5 attribute) and the rollout (warning, error, info)."""

from __future__ import annotations

import warnings

import h5py
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxmps import load_scene, make_rollout, simulate
from jaxmps.pressure import SolverWarning, cg_solve, make_operator
from jaxmps.rollout import RolloutInfo
from jaxmps.simulate import Runner, SimulationError

TINY_TANK = {"tank.length": 0.3, "tank.depth": 0.2, "tank.height": 0.3,
             "particles.spacing": 0.025, "time.duration": 0.02, "time.dt": 0.002,
             "output.frame_interval": 0.0, "probes.points": [[0.15, 0.05]]}
TINY_FLUME = {"flume.length": 1.0, "absorber.length": 0.3, "gauges.x": [0.4],
              "time.duration": 0.04, "particles.spacing": 0.05, "flume.depth": 0.3,
              "wave.height": 0.03, "time.dt": 0.004}


def test_cg_reports_the_true_residual_and_convergence():
    # A 1-D Laplacian chain as the operator: SPD, solved in n iterations exactly.
    n = 12
    idx = jnp.asarray([[max(i - 1, 0) if i > 0 else n, i + 1 if i < n - 1 else n]
                       for i in range(n)], jnp.int32)
    w = jnp.where(idx < n, 1.0, 0.0)
    op = make_operator(idx, w, idx < n, jnp.ones(n, bool), 1.0, 1.0, 0.1)
    b = jnp.sin(jnp.arange(n, dtype=jnp.float32))
    x, info = cg_solve(op, b, jnp.zeros(n), tol=1e-6, maxiter=100)
    true = float(jnp.linalg.norm(b - op.matvec(x)) / jnp.linalg.norm(b))
    # Converged: both residuals at float32 round-off (the solver's is computed on b / |b|).
    assert bool(info.converged) and float(info.residual) < 1e-6 and true < 1e-6
    x2, info2 = cg_solve(op, b, jnp.zeros(n), tol=1e-6, maxiter=2)
    true2 = float(jnp.linalg.norm(b - op.matvec(x2)) / jnp.linalg.norm(b))
    assert not bool(info2.converged) and int(info2.iterations) == 2
    assert float(info2.residual) == pytest.approx(true2, rel=1e-5) and true2 > 1e-3


def test_driver_warns_once_counts_and_records(tmp_path):
    scene = load_scene("hydrostatic", {**TINY_TANK, "solver.cg_maxiter": 1})
    out = tmp_path / "t.h5"
    with pytest.warns(SolverWarning, match=r"step 1 \(t = 0.0020 s\).*cg_maxiter = 1") as rec:
        res = simulate(scene, out=out)
    assert len([w for w in rec if issubclass(w.category, SolverWarning)]) == 1
    assert res.cg_nonconverged == 10  # every one of the 10 steps stopped at one iteration
    assert not res.diagnostics["cg_converged"].any()
    with h5py.File(out, "r") as f:
        assert int(f.attrs["cg_nonconverged"]) == 10
        assert not f["diagnostics/cg_converged"][:].any()


def test_driver_is_quiet_when_the_solves_converge():
    scene = load_scene("hydrostatic", TINY_TANK)
    with warnings.catch_warnings():
        warnings.simplefilter("error", SolverWarning)
        res = Runner(scene).run()
    assert res.cg_nonconverged == 0 and res.diagnostics["cg_converged"].all()
    assert (res.diagnostics["cg_residual"] <= 10 * scene["solver.cg_tol"]).all()


def test_driver_raises_with_the_option(tmp_path):
    scene = load_scene("hydrostatic", {**TINY_TANK, "solver.cg_maxiter": 1,
                                       "solver.nonconverged": "error"})
    with pytest.raises(SimulationError, match=r"step 1 .*solver.nonconverged = 'error'"):
        simulate(scene, out=tmp_path / "e.h5")


@pytest.mark.slow
def test_rollout_reports_nonconvergence():
    bad = load_scene("small_flume", {**TINY_FLUME, "solver.cg_maxiter": 1})
    p = jaxmps_params(bad)
    run = make_rollout(bad, 40, return_info=True)
    with pytest.warns(SolverWarning, match="stopped at solver.cg_maxiter = 1"):
        eta, info = run(p)
        jax.block_until_ready(eta)
    assert isinstance(info, RolloutInfo)
    assert int(info.cg_nonconverged) == 10 and float(info.cg_max_residual) > 1e-5
    assert int(info.n_bad) == 0 and not bool(info.overflow)
    good = load_scene("small_flume", TINY_FLUME)
    eta_ok, info_ok = make_rollout(good, 40, return_info=True)(p)
    assert int(info_ok.cg_nonconverged) == 0 and eta_ok.shape == eta.shape
    strict = load_scene("small_flume", {**TINY_FLUME, "solver.cg_maxiter": 1,
                                        "solver.nonconverged": "error"})
    with pytest.raises(Exception, match="solver.nonconverged = 'error'"):
        jax.block_until_ready(make_rollout(strict, 40)(p))


def jaxmps_params(scene):
    from jaxmps import default_params

    return default_params(scene)


@pytest.mark.slow
def test_nonconverged_is_counted_under_vmap():
    bad = load_scene("small_flume", {**TINY_FLUME, "solver.cg_maxiter": 1})
    p = jaxmps_params(bad)
    batch = jax.tree_util.tree_map(lambda x: jnp.stack([x, x]), p)
    with pytest.warns(SolverWarning):
        _, info = jax.vmap(make_rollout(bad, 40, return_info=True))(batch)
        jax.block_until_ready(info)
    np.testing.assert_array_equal(np.asarray(info.cg_nonconverged), [10, 10])
