"""Differentiable rollout: the same gauges as the driver, gradients against central finite
differences in float64 (100 steps of a small flume), and vmap over parameter sets."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxmps import load_scene
from jaxmps.rollout import make_rollout, rollout, size_capacity
from jaxmps.simulate import Runner
from jaxmps.step import default_params, make_model

# The seed case with the settings these tests/results were recorded with (c = 100 m/s).
SEED = "stokes2_seed_literal"

SMALL_FLUME = {
    "flume.length": 3.0, "flume.depth": 0.3, "flume.height": 0.5, "wave.height": 0.04,
    "wave.period": 1.0, "wave.ramp_periods": 0.5, "absorber.length": 1.0,
    "gauges.x": [0.6, 1.2], "gauges.interval": 0.01, "particles.spacing": 0.03,
    "time.dt": 0.002, "output.frame_interval": 0.0,
}
SHORT = {**SMALL_FLUME, "time.duration": 0.1}


def _short_capacity() -> int:
    """The neighbour capacity of the 0.1 s flume's rollouts: one sizing rollout per process
    (size_capacity caches it), shared by the tests below, whose settings leave the forward
    run as it is."""
    return size_capacity(load_scene(SEED, SHORT))


@pytest.mark.slow
def test_rollout_matches_driver_float32():
    scene = load_scene(SEED, {**SMALL_FLUME, "time.duration": 0.2})
    params = default_params(scene)
    eta = np.asarray(rollout(scene, params))
    res = Runner(scene).run(params)
    assert eta.shape == (20, 2)
    assert np.allclose(eta, res.gauge_eta[1:], atol=1e-6)


def test_tiny_rollout_gradient_integrates_to_the_change_it_predicts():
    """The fast tier's gradient check (one compile: a vmapped value_and_grad over two stroke
    gains, 30 steps of a 1.2 m linear-wave flume, float32). For a loss L(g) quadratic in g the
    mean of the gradients at g = 0 and g = 1 equals L(1) - L(0) exactly; this early the
    response is nearly linear (the paddle has moved about 0.1 mm), so the reverse-mode
    gradient must match the forward runs' difference to float32 round-off (measured 7e-5) and
    each end's gradient must be within 1 % of it (measured 5e-4)."""
    scene = load_scene("stokes2", {**SMALL_FLUME, "wave.order": 1, "flume.length": 1.2,
                                   "absorber.length": 0.4, "gauges.x": [0.15, 0.3],
                                   "time.duration": 0.06})
    p0 = default_params(scene)
    capacity = make_model(scene).plan.allocate(
        jnp.asarray(make_model(scene).particles.position)).max_occupancy + 8
    run = make_rollout(scene, capacity)
    w = jnp.asarray(np.random.default_rng(0).normal(size=(6, 2)), jnp.float32)

    def loss(p):  # a fixed linear functional of the (6, 2) gauge series, in mm
        return jnp.sum(run(p) * w) * 1e3

    batch = p0.replace(stroke_gain=jnp.asarray([0.0, 1.0], jnp.float32),
                       delta=jnp.broadcast_to(p0.delta, (2,)))
    value, grad = jax.jit(jax.vmap(jax.value_and_grad(loss)))(batch)
    value, g_gain = np.asarray(value), np.asarray(grad.stroke_gain)
    change = float(value[1] - value[0])
    assert abs(change) > 1e-2 * np.abs(value).max()  # the stroke matters
    assert 0.5 * (g_gain[0] + g_gain[1]) == pytest.approx(change, rel=1e-3)
    assert g_gain == pytest.approx([change, change], rel=1e-2)
    g_delta = np.asarray(grad.delta)
    assert np.isfinite(g_delta).all() and np.all(g_delta != 0)


@pytest.mark.slow
def test_gradients_match_central_differences_float64():
    with jax.enable_x64(True):
        scene = load_scene(SEED, {**SMALL_FLUME, "time.duration": 0.2,
                                       "solver.dtype": "float64", "solver.cg_tol": 1e-13,
                                       "solver.cg_maxiter": 2000})
        p0 = default_params(scene, jnp.float64)
        capacity = Runner(scene).run(p0).capacity + 8
        run = jax.jit(make_rollout(scene, capacity))

        def loss(p):
            return jnp.sum(run(p) ** 2) * 1e4

        g = jax.grad(loss)(p0)
        for name, h in (("stroke_gain", 1e-4), ("delta", 1e-4)):
            def f(v, name=name):
                return float(loss(p0.replace(**{name: jnp.asarray(v, jnp.float64)})))

            v0 = float(getattr(p0, name))
            fd = (f(v0 + h) - f(v0 - h)) / (2 * h)
            ad = float(getattr(g, name))
            # 100 steps: the loss is smooth here (no surface flag or neighbour change inside
            # +-h), so autodiff and central differences agree to 1e-3 (the acceptance bound).
            assert ad == pytest.approx(fd, rel=1e-3), (name, ad, fd)
            assert fd != 0.0


@pytest.mark.slow
def test_vmap_over_params_equals_single_runs():
    scene = load_scene(SEED, SHORT)
    p0 = default_params(scene)
    capacity = _short_capacity()
    run = make_rollout(scene, capacity)
    gains = jnp.asarray([0.8, 1.0, 1.2], jnp.float32)
    batch = jax.tree_util.tree_map(lambda x: jnp.broadcast_to(x, gains.shape), p0)
    batch = batch.replace(stroke_gain=gains)
    etas = np.asarray(jax.jit(jax.vmap(run))(batch))
    depth = scene.water_depth
    for k, gval in enumerate(gains):
        single = np.asarray(run(p0.replace(stroke_gain=gval)))
        # eta is a column reading (about the depth, 0.3 m) minus its initial value: float32
        # agreement is judged relative to that reading, 1e-5 of it (a few ulps of 0.3 m).
        assert np.abs(etas[k] - single).max() <= 1e-5 * depth


@pytest.mark.slow
def test_checkpoint_plans_and_truncation_keep_the_forward_and_the_first_block_gradient():
    # 0.1 s: 10 samples, two blocks of 5 for the truncation (the plans' programs compile
    # four times; the horizon is short to keep that affordable).
    scene = load_scene(SEED, SHORT)
    p0 = default_params(scene)
    capacity = _short_capacity()
    exact = make_rollout(scene, capacity)
    eta = np.asarray(jax.jit(exact)(p0))

    def parts(run):  # d/d stroke_gain of the first-block readings' sum and of the rest
        def f(p):
            e = run(p)
            return jnp.stack([jnp.sum(e[:5]), jnp.sum(e[5:])])
        return np.asarray(jax.jit(jax.jacrev(f))(p0).stroke_gain)

    ref = parts(exact)
    for kw in ({"levels": 2}, {"save_pressure": False}, {"truncate_samples": 5}):
        run = make_rollout(scene, capacity, **kw)
        assert np.array_equal(np.asarray(jax.jit(run)(p0)), eta), kw  # forward unchanged
        got = parts(run)
        if "truncate_samples" in kw:
            # Readings of the first block (samples 1..5) see the whole past: exact gradient;
            # later readings lose the part that flows back through the cut.
            assert got[0] == pytest.approx(ref[0], rel=1e-4)
            assert got[1] != pytest.approx(ref[1], rel=1e-2)
        else:
            # Same derivative, another recomputation order: float32 round-off only.
            assert np.allclose(got, ref, rtol=1e-4), kw
    with pytest.raises(ValueError, match="truncate_samples"):
        make_rollout(scene, capacity, levels=2, truncate_samples=5)


@pytest.mark.slow
@pytest.mark.parametrize("truncate", [None, 2])
def test_jacfwd_equals_grad(truncate):
    # Also truncated: the Gauss-Newton calibrations take the truncated derivative in forward
    # mode (the tangent is stopped where the cotangent is), so the two must agree.
    # The adjoint CG at the forward tolerance, as forward mode's tangent solve runs, so both
    # modes differentiate the same program (the default adjoint tolerance, 10x cg_tol, moves
    # this float32 gradient by about 1e-3; float64, 100 steps: 1e-4, README).
    scene = load_scene(SEED, {**SHORT, "solver.adjoint_tol": 1e-5})
    p0 = default_params(scene)
    run = make_rollout(scene, _short_capacity(), truncate_samples=truncate)

    def loss(p):
        return jnp.sum(run(p) ** 2) * 1e6

    fwd, rev = jax.jit(jax.jacfwd(loss))(p0), jax.jit(jax.grad(loss))(p0)
    for name in ("stroke_gain", "delta"):
        # Forward and reverse mode of the same float32 program: round-off apart.
        assert float(getattr(fwd, name)) == pytest.approx(float(getattr(rev, name)),
                                                          rel=1e-3), name
