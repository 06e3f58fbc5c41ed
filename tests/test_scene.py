"""Scene loading and validation: defaults, overrides, derived values, warnings and errors that
name the key, the value and what is allowed."""

import pytest

from jaxmps import load_scene
from jaxmps.scene import SCHEMA, SceneError, builtin_scenes, from_toml, parse_override


def test_builtins_load_and_round_trip():
    for name in builtin_scenes():
        scene = load_scene(name)
        assert dict(from_toml(scene.to_toml()).values) == dict(scene.values)


def test_seed_scene_matches_the_seed():
    s = load_scene("stokes2")
    assert (s["flume.length"], s["flume.depth"], s["wave.height"], s["wave.period"]) == (
        15.0, 0.64, 0.15, 2.0)
    # Recommended settings ship in the scene; the seed's literal ones in stokes2_seed_literal.
    assert s["time.dt"] == 0.002 and s["physics.c"] == 50.0
    assert s["wave.order"] == 2 and s["wavemaker.kind"] == "piston"
    lit = load_scene("stokes2_seed_literal")
    assert lit["time.dt"] == 0.001 and lit["physics.c"] == 100.0
    differ = ("time.dt", "physics.c", "name", "solver.skin")  # the skin is derived from dt
    assert {k: v for k, v in lit.values.items() if k not in differ} \
        == {k: v for k, v in s.values.items() if k not in differ}
    assert {2.0, 4.0, 6.0} <= set(s["gauges.x"])
    assert s["absorber.length"] == pytest.approx(4.471, abs=1e-3)  # one wavelength, derived
    from jaxmps.geometry import build
    from jaxmps.wavemaker import make_paddle

    cfg = s.compile()
    travel = make_paddle(cfg.wave, cfg.wavemaker, cfg.time.dt).max_travel
    assert build(cfg.geometry, travel).n <= 42236


def test_adjoint_tolerance_follows_the_cg_tolerance_unless_given():
    # 0 (the default) derives 10 solver.cg_tol, so tightening the forward solve for float64
    # gradients tightens the adjoint with it; a given value is kept, through TOML too.
    assert load_scene("stokes2")["solver.adjoint_tol"] == pytest.approx(1e-4)
    s = load_scene("stokes2", {"solver.cg_tol": 1e-10})
    assert s["solver.adjoint_tol"] == pytest.approx(1e-9)
    assert load_scene("stokes2", {"solver.cg_tol": 0.05})["solver.adjoint_tol"] == 0.1
    assert load_scene("stokes2", {"solver.adjoint_tol": 1e-6})["solver.adjoint_tol"] == 1e-6
    assert from_toml(s.to_toml())["solver.adjoint_tol"] == s["solver.adjoint_tol"]


def test_skin_is_derived_from_the_time_step_unless_given():
    # 0 (the default) derives max(0.3, 3 u_ref dt / l0): a particle at u_ref / 2 needs three
    # steps to cross skin / 2, so large time steps do not rebuild the list at every step.
    from jaxmps.scene import velocity_scale

    assert load_scene("stokes2_seed_literal")["solver.skin"] == 0.3  # dt = 1 ms: the floor
    assert load_scene("stokes2")["solver.skin"] == pytest.approx(0.446)  # dt = 2 ms
    s = load_scene("stokes2", {"particles.spacing": 0.025, "time.dt": 0.004})
    u_ref, what = velocity_scale(s.values)
    assert what == "2 (u_orbital + u_paddle)" and u_ref == pytest.approx(1.1886, rel=1e-3)
    assert s["solver.skin"] == pytest.approx(3 * u_ref * 0.004 / 0.025, abs=1e-3)  # 0.571
    assert load_scene("stokes2", {"time.dt": 0.002, "solver.skin": 0.3})["solver.skin"] == 0.3
    # The resolved value is kept by a round trip through TOML (output files, --resume).
    assert from_toml(s.to_toml())["solver.skin"] == s["solver.skin"]


@pytest.mark.parametrize("over, needle", [
    ({"tank.lenght": 1.0}, "did you mean 'tank.length'"),
    ({"wave.height": 0.1}, "wave.height: not a key of a 'tank' scene"),
    ({"time.dt": 0.0}, "time.dt: 0.0 is outside the allowed range"),
    ({"time.dt": "fast"}, "time.dt: 'fast' is not a number"),
    ({"particles.wall_layers": 1.5}, "particles.wall_layers: 1.5 is not an integer"),
    ({"physics.clamp_negative": 1}, "physics.clamp_negative: 1 is not true or false"),
    ({"solver.dtype": "float16"}, "solver.dtype: 'float16' is not one of"),
    ({"tank.depth": 0.7}, "tank.depth: 0.7 m is above tank.height"),
    ({"gauges.x": [1.5]}, "gauges.x: 1.5 m is outside the water"),
    ({"gauges.x": ["a"]}, "gauges.x: 'a'"),
    ({"particles.dummy_layers": 0}, "fewer than the 4 required"),
    ({"time.dt": 0.02}, "time.dt: 0.02 s is above the stability limit"),
    ({"particles.spacing": 0.2}, "tank.depth: 0.5 m is under 4 particle spacings"),
    ({"probes.points": [[0.5]]}, "probes.points: [0.5] is not a point"),
    ({"output.frame_interval": 0.0005}, "output.frame_interval: 0.0005 s is shorter"),
    ({"physics.delta": 0.2}, "physics.delta: 0.2 gives delta c dt / l0 = 1"),
])
def test_invalid_tank_values_name_key_and_allowed(over, needle):
    with pytest.raises(SceneError, match=None) as exc:
        load_scene("hydrostatic", over)
    assert needle in str(exc.value)
    assert "\n" not in str(exc.value)


@pytest.mark.parametrize("over, needle", [
    ({"wave.height": 0.6}, "McCowan"),
    ({"wave.height": 0.45, "wave.period": 1.0, "flume.height": 2.0}, "Miche"),
    ({"wavemaker.kind": "paddle"}, "wavemaker.kind: 'paddle' is not one of 'piston', 'flap'"),
    ({"absorber.length": 14.9}, "absorber.length: 14.9 m leaves less than one depth"),
    ({"wave.height": 0.3}, "flume.height: 0.96 m is below depth + 2 H"),
    ({"wave.order": 3}, "wave.order: 3 is not one of 1, 2"),
])
def test_invalid_flume_values(over, needle):
    with pytest.raises(SceneError) as exc:
        load_scene("stokes2_seed_literal", over)  # dt = 1 ms: no time-step error first
    assert needle in str(exc.value)


def test_doubtful_choices_warn_and_run():
    s = load_scene("stokes2", {"wave.period": 6.0, "absorber.length": 5.0})  # Ursell > limit
    assert any("Madsen" in w for w in s.warnings)
    s = load_scene("stokes2", {"flume.depth": 0.5})  # 31.25 rows of 0.016 m
    assert any("flume.depth" in w and "0.496" in w for w in s.warnings)
    assert s.water_depth == pytest.approx(0.496)
    s = load_scene("stokes2", {"flume.length": 10.0})  # gauges at 7.5, 8 m in the absorber
    assert any("inside the absorber" in w for w in s.warnings)


def test_parse_override_values():
    assert parse_override("time.dt=0.002") == ("time.dt", 0.002)
    assert parse_override('wavemaker.kind="flap"') == ("wavemaker.kind", "flap")
    assert parse_override("wavemaker.kind=flap") == ("wavemaker.kind", "flap")
    assert parse_override("gauges.x=[2.0, 4.0]") == ("gauges.x", [2.0, 4.0])
    with pytest.raises(SceneError):
        parse_override("time.dt")


def test_every_key_is_documented():
    for key in SCHEMA.values():
        assert key.unit and key.doc, key.name


def test_a_sampling_interval_that_is_not_a_whole_number_of_steps_is_warned():
    """gauges.interval / time.dt is rounded to whole steps; over 0.1 % off, the scene says what
    interval the records really have."""
    sc = load_scene("small_flume", {"time.dt": 0.006, "gauges.interval": 0.02})
    msg = [m for m in sc.warnings if m.startswith("gauges.interval")]
    assert msg == ["gauges.interval: 0.02 s is not a whole multiple of time.dt = 0.006 s: "
                   "gauges, probes and observables are sampled every 3 steps, 0.018 s apart "
                   "(the files' times are the steps' own)"], sc.warnings
    assert sc.compile().time.sample_every == 3
    assert not [m for m in load_scene("small_flume").warnings if m.startswith("gauges.interval")]
