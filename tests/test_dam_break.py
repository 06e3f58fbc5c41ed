"""Dam break, coarse and short: Martin & Moyce surge front (a = 0.1 m = 20 l0, to T = 2.5).
The full check (a = 40 l0, 1 <= T <= 3, 10 %) is experiments/dam_break.py."""

from importlib import resources

import numpy as np
import pytest

from jaxmps import load_scene
from jaxmps.geometry import Kind
from jaxmps.simulate import Runner


@pytest.mark.slow
def test_martin_moyce_front_coarse():
    a, g = 0.1, 9.807
    scene = load_scene("dam_break", {
        "particles.spacing": 0.005, "dam.width": a, "dam.height": 2 * a,
        "tank.length": 0.55, "tank.height": 0.25, "time.dt": 2.5e-4,
        "time.duration": 2.5 / np.sqrt(2 * g / a), "output.frame_interval": 0.01})
    runner = Runner(scene)
    res = runner.run(keep_frames=True)
    fluid = runner.model.kind == Kind.FLUID
    t = np.array([f[0] for f in res.frames])
    xf = np.array([np.sort(f[1][fluid, 0])[-3] for f in res.frames])
    T_sim, Z_sim = t * np.sqrt(2 * g / a), xf / a
    rows = [ln.split(",") for ln in resources.files("jaxmps.data").joinpath(
        "martin_moyce_1952.csv").read_text().splitlines() if ln.startswith("front_table")]
    T_d = np.array([float(r[2]) for r in rows])
    Z_d = np.array([float(r[3]) for r in rows])
    sel = (T_d >= 1.0) & (T_d <= 2.5)
    err = np.interp(T_d[sel], T_sim, Z_sim) / Z_d[sel] - 1.0
    # 20 particles across the column (the experiment uses 40): 15 %.
    assert np.abs(err).max() < 0.15, err
    assert res.diagnostics["min_distance"].min() > 0.2 * scene.l0
