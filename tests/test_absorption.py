"""Active absorption at the piston (wavemaker.absorption): the near-field theory it subtracts
conserves mass and tends to Biesel's progressive wave, the scene keys are derived and checked,
the paddle does not fight its own wave, and the gradient through the loop is exact."""

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxmps import load_scene, wavetheory
from jaxmps.rollout import make_rollout
from jaxmps.scene import SceneError, from_toml
from jaxmps.simulate import Runner
from jaxmps.step import default_params, make_model

# The seed case with the settings these tests/results were recorded with (c = 100 m/s).
SEED = "stokes2_seed_literal"

CASES = [(0.15, 2.0, 0.64), (0.10, 1.5, 0.5), (0.04, 1.0, 0.3), (0.03, 4.0, 0.64)]


@pytest.mark.parametrize("height, period, depth", CASES)
def test_near_field_conserves_mass_and_tends_to_biesel(height, period, depth):
    """A piston displacing X h per unit width: the elevation it makes holds exactly that
    volume, int_0^inf (eta - progressive) dx = (h - F/k) X (F/k from the progressive wave's
    Abel-summed sine), which ties every evanescent coefficient to the depth. Far away only
    the progressive wave (H/2) cos(k x - omega t) is left."""
    case = wavetheory.describe(height, period, depth)
    f, k = case.biesel_piston, case.k
    x = depth * np.concatenate([[0.0], np.geomspace(1e-7, 12.0, 20001)])
    _, beta = wavetheory.piston_near_field(case, x, n_modes=4000)
    local = beta - f * np.sin(k * x)
    volume = np.sum(0.5 * (local[1:] + local[:-1]) * np.diff(x))
    # Trapezoid on a geometric grid of 2e4 points and 4000 modes: 1e-4 of the depth.
    assert volume == pytest.approx(depth - f / k, abs=1e-4 * depth)
    assert local[0] > 0.0  # pushing the paddle forward raises the water in front of it
    alpha, beta = wavetheory.piston_near_field(case, 3.0 * depth)
    assert alpha == pytest.approx(f / case.omega * np.cos(3.0 * k * depth), rel=1e-12)
    assert beta == pytest.approx(f * np.sin(3.0 * k * depth), abs=1e-3 * f)  # e^-(3 pi/2 ...)


def test_evanescent_wavenumbers_solve_their_dispersion_relation():
    case = wavetheory.describe(0.15, 2.0, 0.64)
    kn = wavetheory.evanescent_wavenumbers(case, 50)
    q = kn * case.depth
    assert np.all((q > (np.arange(1, 51) - 0.5) * np.pi) & (q < np.arange(1, 51) * np.pi))
    assert np.allclose(case.omega**2 + case.g * kn * np.tan(q), 0.0, atol=1e-8)


def test_absorption_keys_are_derived_and_checked():
    sc = load_scene(SEED, {"wavemaker.absorption": True})
    x = sc["wavemaker.absorption_x"]
    case = wavetheory.describe(0.15, 2.0, 0.64)
    travel = 2.5 * 0.5 * case.stroke_piston + 2.25 * abs(case.madsen_x2)
    assert x == pytest.approx(travel + 3.0 * 0.016 + 2 * 0.016, abs=1e-3)
    assert from_toml(sc.to_toml())["wavemaker.absorption_x"] == x  # round trip
    assert load_scene(SEED)["wavemaker.absorption"] is False  # off unless declared
    with pytest.raises(SceneError, match=r"wavemaker.absorption: true needs wavemaker.kind"):
        load_scene(SEED, {"wavemaker.absorption": True, "wavemaker.kind": "flap",
                               "wave.order": 1})
    with pytest.raises(SceneError, match=r"wavemaker.absorption_x: 0.1 m .* allowed: >= 0\.2"):
        load_scene(SEED, {"wavemaker.absorption": True, "wavemaker.absorption_x": 0.1})
    with pytest.raises(SceneError, match=r"wavemaker.absorption_x: 11.0 m .* beyond x = 10\.5"):
        load_scene(SEED, {"wavemaker.absorption": True, "wavemaker.absorption_x": 11.0})
    assert any("has no effect" in w for w in
               load_scene(SEED, {"wavemaker.absorption_x": 0.5}).warnings)
    # Without it the model carries no paddle state and no absorption constants.
    m = make_model(load_scene("small_flume"))
    assert m.paddle.absorption is None and m.paddle_state_size == 0


SMALL = {"flume.length": 3.0, "flume.depth": 0.3, "flume.height": 0.5, "wave.height": 0.04,
         "wave.period": 1.0, "wave.ramp_periods": 0.5, "absorber.length": 1.0,
         "gauges.x": [0.6, 1.2], "gauges.interval": 0.02, "particles.spacing": 0.03,
         "time.dt": 0.002, "output.frame_interval": 0.0}


@pytest.mark.slow
def test_the_paddle_does_not_fight_its_own_wave():
    """Between the correction's start (2.5 s) and the first returning wave (about 4.6 s at the
    gauge: the front reaches the absorber at 2 m after 2.6 s, c_g = 0.93 m/s), the correction
    only sees the model's error, since the subtracted near field is the paddle's own wave.
    Measured at l0 = 0.02 m (2 particles per wave height, a 15 % generation deficit at the
    gauge): |X_c| <= 0.027 of the stroke amplitude, against 0.46 with the near field not
    subtracted (alpha = beta = 0); the bound 0.1 separates the two."""
    over = {**SMALL, "time.duration": 4.5, "particles.spacing": 0.02}
    on = Runner(load_scene(SEED, {**over, "wavemaker.absorption": True})).run()
    amp1 = make_model(load_scene(SEED, over)).paddle.amp1
    xc = on.diagnostics["paddle_offset"]
    steps = np.arange(1, xc.size + 1) * 0.002
    assert np.all(np.isfinite(xc)) and np.abs(xc).max() <= 0.1 * amp1, np.abs(xc).max() / amp1
    assert np.abs(xc[steps <= 2.5]).max() == 0.0  # off until the wave is established


@pytest.mark.slow
def test_gradient_through_the_absorption_loop_float64():
    """d loss / d stroke_gain and d delta with the absorption's feedback in the loop, against
    central differences (100 steps, as the rollout's test: 1e-3). The correction is switched
    on from t = 0 here (its start moved from 2.5 s), so that the 100 steps go through it.
    Steps 1e-4 (stroke gain) and 1e-5 (delta = 0.005), where the loss is smooth: central
    differences (stroke gain, h = 1e-3 / 1e-4 / 1e-5 / 1e-6: 6.542114e-3 / 6.542115e-3 /
    6.542115e-3 / 6.542115e-3 against autodiff 6.542115e-3; delta, h = 1e-4 / 1e-5 / 1e-6:
    0.0353717 / 0.0353700 / 0.0353700 against 0.0353700)."""
    with jax.enable_x64(True):
        scene = load_scene(SEED, {**SMALL, "gauges.interval": 0.01, "time.duration": 0.2,
                                       "wavemaker.absorption": True, "solver.dtype": "float64",
                                       "solver.cg_tol": 1e-13, "solver.cg_maxiter": 2000,
                                       "solver.adjoint_tol": 1e-13})
        m = make_model(scene)
        awas = dataclasses.replace(m.paddle.absorption, start=0.0, ramp_in=0.05)
        m = dataclasses.replace(m, paddle=dataclasses.replace(m.paddle, absorption=awas))
        p0 = default_params(scene, jnp.float64)
        res = Runner(m).run(p0)
        assert np.abs(res.diagnostics["paddle_offset"]).max() > 0.0  # the loop is active
        run = jax.jit(make_rollout(scene, res.capacity + 8, model=m))

        def loss(p):
            return jnp.sum(run(p) ** 2) * 1e4

        g = jax.grad(loss)(p0)
        for name, h in (("stroke_gain", 1e-4), ("delta", 1e-5)):
            v0 = float(getattr(p0, name))

            def f(v, name=name):
                return float(loss(p0.replace(**{name: jnp.asarray(v, jnp.float64)})))

            fd = (f(v0 + h) - f(v0 - h)) / (2 * h)
            assert float(getattr(g, name)) == pytest.approx(fd, rel=1e-3), name
