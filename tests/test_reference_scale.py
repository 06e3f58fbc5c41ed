"""physics.reference_scale: the gradient reference's offset scaled, P^_i -> P_i - s (P_i - P^_i).
s = 1 is the seed's gradient (not even traced), s = 0 the consistent gradient
(``gradient_reference = 'self'``) exactly, and in between the velocity correction is the linear
mix of the two (the PPE does not depend on the reference); out-of-range values are refused
with the key named."""

import jax
import numpy as np
import pytest

from jaxmps import load_scene
from jaxmps.scene import SceneError
from jaxmps.step import default_params, make_model

TANK = {"tank.length": 0.5, "tank.depth": 0.25, "tank.height": 0.35,
        "particles.spacing": 0.025, "time.dt": 0.002, "time.duration": 0.1,
        "probes.points": [], "output.frame_interval": 0.0}


def _after(over: dict, steps: int = 5):
    """The state after ``steps`` steps from the lattice and the velocity the last one made."""
    model = make_model(load_scene("hydrostatic", {**TANK, **over}))
    params = default_params(model.scene)
    state = model.initial_state(params)
    nbrs = model.plan.allocate(state.position)
    step = jax.jit(model.make_step())
    for _ in range(steps - 1):
        state, nbrs, _ = step(state, params, nbrs)
    return state, step(state, params, nbrs)[0]


def test_scale_one_is_the_seed_and_zero_is_the_consistent_gradient():
    # s = 1 is the default: the same scene, so the same model (the scale is not traced at 1)
    assert dict(load_scene("hydrostatic", {**TANK, "physics.reference_scale": 1.0}).values) \
        == dict(load_scene("hydrostatic", TANK).values)
    seed = _after({})[1]
    zero = _after({"physics.reference_scale": 0.0})[1]
    self_ref = _after({"physics.gradient_reference": "self"})[1]
    np.testing.assert_array_equal(np.asarray(zero.velocity), np.asarray(self_ref.velocity))
    assert not np.array_equal(np.asarray(zero.velocity), np.asarray(seed.velocity))


def test_a_scale_between_mixes_the_two_corrections_linearly():
    # From the same state (the seed's after 4 steps) one more step with s = 0, 0.5, 1: the
    # predictor and the PPE do not see s, so u^{k+1} is linear in s.
    before, _ = _after({}, steps=5)
    out = {}
    for s in (0.0, 0.5, 1.0):
        model = make_model(load_scene("hydrostatic", {**TANK, "physics.reference_scale": s}))
        params = default_params(model.scene)
        nbrs = model.plan.allocate(before.position)
        out[s] = np.asarray(jax.jit(model.make_step())(before, params, nbrs)[0].velocity,
                            np.float64)
    fluid = np.asarray(make_model(load_scene("hydrostatic", TANK)).fluid_np)
    mid = 0.5 * (out[0.0] + out[1.0])
    spread = np.abs(out[1.0] - out[0.0])[fluid].max()
    assert spread > 1e-4  # the two corrections differ (m/s)
    assert np.abs(out[0.5] - mid)[fluid].max() < 1e-4 * spread + 1e-6


@pytest.mark.parametrize("value", [-0.1, 4.5])
def test_out_of_range_scales_are_refused(value):
    with pytest.raises(SceneError, match=r"physics.reference_scale: .* outside the allowed "):
        load_scene("hydrostatic", {**TANK, "physics.reference_scale": value})


def test_the_scale_reaches_the_compiled_model():
    cfg = load_scene("hydrostatic", {**TANK, "physics.reference_scale": 0.5}).compile()
    assert cfg.physics.reference_scale == 0.5
