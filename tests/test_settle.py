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


def _clear_compile_caches(monkeypatch):
    """A fresh process's caches: no model or runner compiled yet."""
    import importlib

    simulate_mod = importlib.import_module("jaxmps.simulate")  # the package's simulate is the
    step_mod = importlib.import_module("jaxmps.step")  # function of the same name

    monkeypatch.setattr(step_mod, "_MODELS", type(step_mod._MODELS)())
    monkeypatch.setattr(simulate_mod, "_RUNNERS", type(simulate_mod._RUNNERS)())


def test_a_resumed_run_does_not_settle_again(tmp_path, monkeypatch):
    """The run's file stores the settled positions (/particles/position0); a resume in a new
    process builds its model from them (settling again would cost the settling's time, and on
    another machine could place the water differently) and continues the uninterrupted run
    bit for bit."""
    import importlib

    import h5py

    from jaxmps.simulate import resume, simulate

    step_mod = importlib.import_module("jaxmps.step")

    scene = load_scene("hydrostatic", {**TANK, "particles.settle": 0.2,
                                       "output.frame_interval": 0.1})
    full = simulate(scene)
    out = tmp_path / "stopped.h5"

    class Stop(Exception):
        pass

    def stop_at_second(info):
        if info["steps"] == 100:
            raise Stop

    with pytest.raises(Stop):
        simulate(scene, out=out, progress=stop_at_second)
    with h5py.File(out) as f:
        assert np.array_equal(f["particles/position0"][:],
                              make_model(scene).particles.position)
    _clear_compile_caches(monkeypatch)

    def no_settling(model):
        raise AssertionError("the resumed run settled its water again")

    monkeypatch.setattr(step_mod, "_settled_fluid", no_settling)
    res = resume(out)
    assert res.n_steps == full.n_steps == 200
    assert np.array_equal(np.asarray(res.state.position), np.asarray(full.state.position))
    for k, v in full.diagnostics.items():
        assert np.array_equal(res.diagnostics[k], v), k


def test_settled_positions_of_another_scene_are_refused():
    scene = load_scene("hydrostatic", {**TANK, "particles.settle": 0.2})
    settled = make_model(scene).particles.position
    with pytest.raises(ValueError, match=r"settled positions: shape \(3, 2\)"):
        make_model(scene, settled=np.zeros((3, 2)))
    moved = np.array(settled, copy=True)
    moved[~(make_model(scene).kind == Kind.FLUID)] += 1e-3
    with pytest.raises(ValueError, match="walls, paddle or bodies are not at this scene's"):
        make_model(scene, settled=moved)
    again = make_model(scene, settled=settled)  # the positions a model had give that model
    assert np.array_equal(again.particles.position, settled)
