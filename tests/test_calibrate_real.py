"""calibrate_stroke on a real rollout: a short, small flume (small_flume's depth, spacing and
time step; 1.5 m long, T = 0.8 s, 3.3 s: 1,164 particles, 1,650 steps). The target height is
the one a forward run (the driver, no derivatives) measures at stroke gain 1; from gain 0.75
the Gauss-Newton fit must lower the misfit and bring the gain towards 1.

tests/test_calibrate.py checks the optimiser on smooth fakes; this is the one test that goes
through the rollout's forward-mode derivative, the truncation and the capacity handling.
Coarse on purpose (2.4 particles per wave height): at this spacing and depth heights of gains
1 % apart scatter by about 1-2 %, and the height is nearly flat above gain 1 (0.0530, 0.0528,
0.0519 m at gains 1.0, 1.01, 1.03; 0.0368 m at 0.7, 0.0499 m at 0.9), so the test asks for
the gain to close most of the gap, not for a 1 % fit.
"""

import math

import jax.numpy as jnp
import numpy as np
import pytest

from jaxmps import calibrate_stroke, load_scene
from jaxmps.calibrate import harmonic_height, height_window
from jaxmps.simulate import Runner
from jaxmps.step import default_params

TINY_FLUME = {"flume.length": 1.5, "absorber.length": 0.5, "gauges.x": [0.3],
              "wave.period": 0.8, "time.duration": 3.3}
GAUGE = 0.3
TRUE_GAIN, START_GAIN = 1.0, 0.75


@pytest.mark.slow
def test_calibrate_stroke_on_a_real_rollout_moves_towards_the_gain_of_the_target():
    scene = load_scene("small_flume", TINY_FLUME)
    window = height_window(scene, GAUGE)
    assert window[2] >= 1  # one whole period in the steady window

    # The target: the height a forward run measures at the true gain. The driver's series
    # starts with the t = 0 sample; the rollout's (which the fit differentiates) does not.
    p = default_params(scene)
    ref = Runner(scene).run(p.replace(stroke_gain=jnp.float32(TRUE_GAIN)))
    target = float(harmonic_height(jnp.asarray(ref.gauge_eta[1:, 0]), *window))
    assert 0.5 * scene["wave.height"] < target < 1.5 * scene["wave.height"], target

    cal = calibrate_stroke(scene, gauge=GAUGE, target_height=target, start_gain=START_GAIN,
                           iterations=3, tol=0.02, capacity=int(ref.capacity * 1.5) + 2)
    hist = cal.history
    first = hist[0]
    assert first["params"]["stroke_gain"] == pytest.approx(START_GAIN, rel=1e-6)
    # The start is well off: a 25 % smaller stroke makes a clearly lower wave.
    assert first["aux"]["height"] < 0.85 * target, first
    assert first["loss"] == pytest.approx(math.log(first["aux"]["height"] / target) ** 2,
                                          rel=1e-4)

    accepted = [r for r in hist if r.get("accepted", True)]
    losses = [r["loss"] for r in accepted]
    assert len(accepted) >= 2, hist
    # Accepted points lower the misfit, and the fit ends far below where it started.
    assert all(b < a for a, b in zip(losses, losses[1:], strict=False)), losses
    assert losses[-1] < 0.1 * losses[0], losses
    gain = float(cal.params.stroke_gain)
    assert gain == pytest.approx(accepted[-1]["params"]["stroke_gain"], rel=1e-6)
    # Towards the gain of the target: at least two thirds of the way in log gain.
    gap0 = abs(math.log(START_GAIN / TRUE_GAIN))
    assert abs(math.log(gain / TRUE_GAIN)) < gap0 / 3, (gain, hist)
    assert abs(accepted[-1]["aux"]["height"] / target - 1) < abs(first["aux"]["height"]
                                                                  / target - 1)
    assert np.isfinite([r["grad"]["stroke_gain"] for r in hist]).all()
    # d loss / d gain at the start is negative: a larger stroke lowers the misfit.
    assert first["grad"]["stroke_gain"] < 0, first
