"""Still tank, coarse and short (conftest's SMALL_TANK: 1.0 m x 0.5 m, l0 = 0.025 m, 40 x 20 =
800 fluid particles, dt = 1 ms, 3 s): hydrostatic pressure, rest, no wall crossing, no
clustering. The full 10 s check is experiments/hydrostatic.py."""

import numpy as np
import pytest

from jaxmps.geometry import Kind


@pytest.mark.slow
def test_hydrostatic_pressure_and_rest(small_tank_run, small_tank_runner, small_tank_scene):
    sc, m, res = small_tank_scene, small_tank_runner.model, small_tank_run
    rho, g, l0, h = sc["physics.rho"], sc["physics.g"], sc.l0, sc["tank.depth"]
    fluid = m.kind == Kind.FLUID
    bottom = fluid & (m.particles.position[:, 1] < l0)
    ratios = []
    for t, pos, _, p in res.frames:
        if t < 1.0:  # start-up acoustic transient
            continue
        zs = pos[fluid, 1].max()
        ratios.append(p[bottom] / (rho * g * (zs - pos[bottom, 1])))
    ratio = float(np.mean(ratios))
    # 20 rows only and a 2 s average: 3 % (the 10 s experiment at 25 rows checks 2 %).
    assert abs(ratio - 1.0) < 0.03, ratio
    d = res.diagnostics
    t = sc["time.dt"] * np.arange(1, len(d["max_speed"]) + 1)
    assert d["max_speed"][t >= 2.0].max() < 0.01 * np.sqrt(g * h)  # REFERENCE section 11
    assert d["min_distance"].min() > 0.5 * l0
    # Every solve converged; the residual is the true |b - Ax| / |b| recomputed at exit, which in
    # float32 sits up to a few per cent above CG's own recursive estimate (the stop criterion).
    assert d["cg_converged"].all()
    assert d["cg_residual"].max() <= 1.5 * sc["solver.cg_tol"]
    for _, pos, _, _ in res.frames:
        x, z = pos[fluid, 0], pos[fluid, 1]
        assert x.min() > 0 and x.max() < m.particles.length and z.min() > 0


@pytest.mark.slow
def test_probe_reads_hydrostatic_pressure(small_tank_run, small_tank_scene):
    sc = small_tank_scene
    t, p = small_tank_run.probe_t, small_tank_run.probe_pressure[:, 0]
    late = p[t >= 1.0].mean()
    expected = sc["physics.rho"] * sc["physics.g"] * (sc["tank.depth"] - 0.5 * sc.l0 - 0.025)
    # The probe averages particles within 2.1 l0 of z = 0.02 m, walls included: 5 %.
    assert abs(late / expected - 1.0) < 0.05
