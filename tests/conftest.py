"""Shared fixtures: small compiled scenes reused across tests (each compile costs seconds)."""

from __future__ import annotations

import pytest

from jaxmps import load_scene
from jaxmps.simulate import Runner

SMALL_TANK = {
    "tank.length": 1.0, "tank.depth": 0.5, "tank.height": 0.6, "particles.spacing": 0.025,
    "time.dt": 0.001, "output.frame_interval": 0.1, "probes.points": [[0.5, 0.025]],
}


@pytest.fixture(scope="session")
def small_tank_scene():
    return load_scene("hydrostatic", {**SMALL_TANK, "time.duration": 3.0})


@pytest.fixture(scope="session")
def small_tank_runner(small_tank_scene):
    return Runner(small_tank_scene)


@pytest.fixture(scope="session")
def small_tank_run(small_tank_runner):
    """3 s of a 1.0 m x 0.5 m tank at l0 = 0.025 m (800 fluid particles), frames every 0.1 s."""
    return small_tank_runner.run(keep_frames=True)
