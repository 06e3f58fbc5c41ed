"""A coarse short flume (8 m, l0 = 0.04 m, dt = 4 ms, about 4k particles, 12 s): the generated
second-order wave's height and phase at the gauges match Stokes theory within coarse-resolution
tolerances. The seed-resolution check is experiments/stokes2_seed.py."""

import numpy as np
import pytest

from jaxmps import load_scene
from jaxmps.analysis import score_gauges
from jaxmps.simulate import Runner


@pytest.fixture(scope="module")
def coarse_flume():
    # The seed's wave at the main job's numerics (l0 = 0.04 m, dt = 4 ms, c = 50 m/s, as the
    # `default` scene), on a shorter flume.
    scene = load_scene("stokes2", {
        "flume.length": 8.0, "absorber.length": 3.0, "gauges.x": [2.0, 3.0],
        "particles.spacing": 0.04, "time.dt": 0.004, "physics.c": 50.0, "time.duration": 12.0,
        "output.frame_interval": 0.0})
    res = Runner(scene).run()
    return scene, res


@pytest.mark.slow
def test_coarse_flume_height_and_phase(coarse_flume):
    scene, res = coarse_flume
    scores = score_gauges(scene, res.gauge_t, res.gauge_eta)
    for s in scores:
        # 16 rows and under 4 particles per wave height: the wave is resolved coarsely, so
        # 10 % on the height and a tenth of a period on the phase (the seed resolution in the
        # experiment meets 5 %); R against theory without any phase fit.
        assert abs(s["height_error"]) < 0.10, s
        assert abs(s["phase_lag_s"]) < 0.1 * scene["wave.period"], s
        assert s["R"] > 0.95, s
    assert np.isfinite(res.gauge_eta).all()


@pytest.mark.slow
def test_gauges_start_from_zero_and_stay_bounded(coarse_flume):
    scene, res = coarse_flume
    # The still-water offset removed is the column reading at rest: the simulated depth (16
    # rows of 0.04 m) to a tenth of a spacing (the lattice sum of the gauge's unit kernel
    # reads 0.6390 m); eta is the reading minus it.
    assert res.gauge_raw0 == pytest.approx([scene.water_depth] * 2, abs=0.1 * scene.l0)
    # Nothing reaches the gauges before the wave front (ramp + travel at c_g), and crests stay
    # below twice the theoretical crest.
    assert np.abs(res.gauge_eta[res.gauge_t < 0.5]).max() < 0.005
    assert res.gauge_eta.max() < 2 * 0.0884
