"""``jaxmps.rollout(scene, p)`` without ``capacity=`` works under every transformation: the list
is sized by a forward run outside the trace (at the scene's default parameters when ``p`` is
traced), never a tracer error from inside a driver."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxmps
from jaxmps.rollout import size_capacity

TINY_FLUME = {"flume.length": 1.0, "absorber.length": 0.3, "gauges.x": [0.4],
              "time.duration": 0.2, "particles.spacing": 0.05, "flume.depth": 0.3,
              "wave.height": 0.03, "time.dt": 0.004, "wave.ramp_periods": 0.1}


def _scene():
    return jaxmps.load_scene("small_flume", TINY_FLUME)


@pytest.mark.slow
def test_grad_of_rollout_without_capacity():
    scene = _scene()
    p0 = jaxmps.default_params(scene)

    def loss(p):
        return jnp.sum(jaxmps.rollout(scene, p) ** 2)

    g = jax.grad(loss)(p0)
    assert np.isfinite(float(g.stroke_gain)) and float(g.stroke_gain) > 0  # bigger waves
    # The same capacity as the concrete call, so the same value.
    cap = size_capacity(scene)
    np.testing.assert_allclose(float(loss(p0)),
                               float(jnp.sum(jaxmps.rollout(scene, p0, capacity=cap) ** 2)),
                               rtol=1e-6)


@pytest.mark.slow
def test_vmap_and_jit_of_rollout_without_capacity():
    scene = _scene()
    p0 = jaxmps.default_params(scene)
    batch = jaxmps.batch_params(p0, stroke_gain=[0.9, 1.1])
    eta = jax.vmap(lambda p: jaxmps.rollout(scene, p))(batch)
    assert eta.shape[0] == 2 and np.isfinite(np.asarray(eta)).all()
    # Members agree with single runs at the same capacity (vmap is not a different model).
    one = jaxmps.rollout(scene, p0.replace(stroke_gain=jnp.float32(1.1)),
                         capacity=size_capacity(scene))
    np.testing.assert_allclose(np.asarray(eta[1]), np.asarray(one), atol=2e-5)
    eta_j = jax.jit(lambda p: jaxmps.rollout(scene, p))(p0)
    assert eta_j.shape == eta.shape[1:]
