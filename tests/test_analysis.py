"""Gauge scores: a record that ends before a gauge's window gets a note, not an exception."""

import numpy as np

from jaxmps import load_scene
from jaxmps.analysis import score_gauges, window


def test_record_ending_before_the_window_is_reported_not_raised():
    scene = load_scene("stokes2")
    t = np.arange(0.0, 2.0, 0.02)  # the window at x = 2 m starts after about 5 s
    assert window(scene, 2.0, t[-1])[0] > t[-1]
    scores = score_gauges(scene, t, np.zeros((len(t), len(scene["gauges.x"]))))
    assert all(s["R"] is None and "too short" in s["note"] for s in scores)
