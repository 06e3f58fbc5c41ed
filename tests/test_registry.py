"""Extending the model: each example of docs/extending.md done once. A toy pressure-gradient
reference, a toy paddle signal and the energy observable are each one function and one registry
line; the scene accepts the new name, the step builds it and the driver records it."""

from __future__ import annotations

import h5py
import jax.numpy as jnp
import numpy as np
import pytest

from jaxmps import SceneError, load_scene, simulate
from jaxmps.models import GRADIENT_REFERENCE
from jaxmps.registry import Registry
from jaxmps.scene import keys_markdown
from jaxmps.simulate import Runner
from jaxmps.wavemaker import PADDLE_SIGNAL

TINY_TANK = {"tank.length": 0.3, "tank.depth": 0.2, "tank.height": 0.3,
             "particles.spacing": 0.025, "time.duration": 0.1, "time.dt": 0.002,
             "output.frame_interval": 0.0, "probes.points": [[0.15, 0.05]]}
TINY_FLUME = {"flume.length": 1.0, "absorber.length": 0.3, "gauges.x": [0.4],
              "time.duration": 0.2, "particles.spacing": 0.05, "flume.depth": 0.3,
              "wave.height": 0.03, "time.dt": 0.004, "output.frame_interval": 0.0}


def test_registry_contract():
    r = Registry("demo.key", extra=("none",))

    @r.register("a")
    def a():
        return 1

    assert list(r) == ["a", "none"] and "a" in r and "none" in r and "b" not in r
    with pytest.raises(ValueError, match="already registered"):
        r.register("a")(a)
    with pytest.raises(KeyError, match=r"demo.key: 'b' is not registered; allowed: 'a'"):
        r["b"]
    r.unregister("a")
    assert list(r) == ["none"]


def test_a_toy_gradient_reference_is_one_function_and_one_line():
    @GRADIENT_REFERENCE.register("toy_zero")
    def toy_zero(p, position, idx, w, rho_g):
        """P^ = 0: the gradient of P itself (a toy, not a model)."""
        return jnp.zeros_like(p)

    try:
        assert "`\"toy_zero\"`" in keys_markdown()  # listed with the allowed values
        scene = load_scene("hydrostatic", {**TINY_TANK, "physics.gradient_reference": "toy_zero"})
        base = load_scene("hydrostatic", TINY_TANK)
        toy, ref = Runner(scene).run(), Runner(base).run()
        assert np.isfinite(np.asarray(toy.state.position)).all()
        # A different model: the particles move differently from the seed's P^ = min.
        assert not np.array_equal(np.asarray(toy.state.position), np.asarray(ref.state.position))
    finally:
        GRADIENT_REFERENCE.unregister("toy_zero")
    with pytest.raises(SceneError, match="physics.gradient_reference: 'toy_zero' is not one of"):
        load_scene("hydrostatic", {**TINY_TANK, "physics.gradient_reference": "toy_zero"})


def test_a_toy_paddle_signal_moves_the_paddle():
    @PADDLE_SIGNAL.register("toy_drift")
    def toy_drift(paddle, t, gain):
        """A constant velocity of gain * 1 cm/s (a toy)."""
        return gain * 0.01 * t, gain * 0.01 + 0.0 * t

    try:
        scene = load_scene("small_flume", {**TINY_FLUME, "wavemaker.signal": "toy_drift"})
        runner = Runner(scene)
        res = runner.run()
        m = runner.model
        moved = np.asarray(res.state.position)[m.moving_idx, 0] - m.particles.position[
            m.moving_idx, 0]
        np.testing.assert_allclose(moved, 0.01 * 0.2, rtol=1e-4)  # X(t = 0.2 s) on every one
    finally:
        PADDLE_SIGNAL.unregister("toy_drift")


def test_energy_observable_is_recorded_in_the_scan(tmp_path):
    scene = load_scene("hydrostatic", {**TINY_TANK, "output.observables": ["energy"]})
    out = tmp_path / "e.h5"
    res = simulate(scene, out=out)
    t, e = res.observables["energy"]
    assert e.shape == (len(t), 2) and t[0] == 0.0
    rho, g = scene["physics.rho"], scene["physics.g"]
    # At rest on the lattice: E_k = 0, E_p = rho g l0^2 sum z = rho g (L d) d / 2 exactly.
    assert e[0, 0] == 0.0
    np.testing.assert_allclose(e[0, 1], rho * g * 0.3 * 0.2 * 0.1, rtol=1e-5)
    assert (e[1:, 0] >= 0).all() and np.abs(e[:, 1] / e[0, 1] - 1).max() < 0.01  # still
    with h5py.File(out) as f:
        np.testing.assert_array_equal(f["observables/energy/value"][:], e)
        np.testing.assert_array_equal(f["observables/energy/t"][:], t)
    with pytest.raises(SceneError, match="output.observables: 'momentum' is not one of 'energy'"):
        load_scene("hydrostatic", {**TINY_TANK, "output.observables": ["momentum"]})
