"""particles.settle: still-water settling before t = 0 places the fluid, at rest; walls, the
paddle and the bed keep their lattice positions; the settled water starts quieter than the
lattice; bad values and scenes without still water are refused before any run."""

import jax.numpy as jnp
import numpy as np
import pytest

from jaxmps import load_scene
from jaxmps.geometry import Kind
from jaxmps.scene import SceneError
from jaxmps.simulate import Runner
from jaxmps.step import default_params, make_model

TANK = {"tank.length": 0.5, "tank.depth": 0.25, "tank.height": 0.35,
        "particles.spacing": 0.025, "time.dt": 0.002, "time.duration": 0.4,
        "probes.points": [], "output.frame_interval": 0.0}


def test_settle_moves_the_fluid_only_and_starts_it_at_rest():
    lattice = make_model(load_scene("hydrostatic", TANK))
    settled = make_model(load_scene("hydrostatic", {**TANK, "particles.settle": 0.4}))
    fluid = lattice.kind == Kind.FLUID
    assert np.array_equal(settled.kind, lattice.kind)
    moved = np.abs(settled.particles.position - lattice.particles.position).max(axis=1)
    assert np.all(moved[~fluid] == 0.0)
    l0 = TANK["particles.spacing"]
    assert moved[fluid].max() > 1e-3 * l0  # the water did move
    assert moved[fluid].max() < 0.5 * l0  # and stayed a lattice, not a splash
    state = settled.initial_state(default_params(settled.scene))
    assert float(jnp.abs(state.velocity).max()) == 0.0
    assert float(state.time) == 0.0


@pytest.mark.slow
def test_settled_water_starts_quieter_than_the_lattice():
    """From the lattice, the water's compression transient makes its largest speeds in the
    first tenth of a second (37 mm/s here); after 3 s of settling the water starts at rest
    with a tenth of that (3-4 mm/s; after 1 s the transient is still there: 35 mm/s)."""
    speeds = {}
    for settle in (0.0, 3.0):
        scene = load_scene("hydrostatic", {**TANK, "particles.settle": settle})
        res = Runner(scene).run(default_params(scene))
        speeds[settle] = float(np.max(res.diagnostics["max_speed"]))
    assert speeds[3.0] < 0.3 * speeds[0.0], speeds


@pytest.mark.parametrize("over, match", [
    ({"particles.settle": -1.0}, r"particles.settle: -1.0 is outside the allowed range"),
    ({"particles.settle": 601.0}, r"particles.settle: 601.0 is outside the allowed range"),
])
def test_settle_bad_values_are_refused(over, match):
    with pytest.raises(SceneError, match=match):
        load_scene("hydrostatic", {**TANK, **over})


def test_a_dam_break_has_no_still_water_to_settle():
    with pytest.raises(SceneError, match=r"particles.settle: not a key of a 'dam_break' scene"):
        load_scene("dam_break", {"particles.settle": 1.0})
