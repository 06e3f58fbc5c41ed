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


def test_replace_derives_again_what_the_scene_derived():
    # Scene.replace is resolve of the scene's given values with the overrides: a derived value
    # follows the new values (as load_scene with the same overrides gives), a given one stays.
    s = load_scene("stokes2")
    assert {"absorber.length", "solver.skin", "solver.adjoint_tol"} <= s.derived
    for over in ({"time__dt": 0.004, "particles__spacing": 0.025}, {"wave__period": 2.5},
                 {"solver__cg_tol": 1e-8}, {"flume__depth": 0.5}):
        flat = {k.replace("__", "."): v for k, v in over.items()}
        assert dict(s.replace(**over).values) == dict(load_scene("stokes2", flat).values), over
    longer = s.replace(wave__period=2.5)
    assert longer["absorber.length"] > s["absorber.length"] + 0.5  # one new wavelength
    assert s.replace(time__dt=0.0025)["solver.skin"] > s["solver.skin"]
    # A value the overrides set is kept, and so is one the scene was given.
    assert s.replace(time__dt=0.0025, solver__skin=0.3)["solver.skin"] == 0.3
    given = load_scene("stokes2", {"absorber.length": 3.0})
    assert "absorber.length" not in given.derived
    assert given.replace(wave__period=2.5)["absorber.length"] == 3.0
    # A sea's band and repeat period are derived again too: a longer record of a scene whose
    # repeat period was derived from its duration gets a longer one, not a refusal.
    sea = load_scene("jonswap", {"wave.repeat_period": 0.0, "time.duration": 40.0})
    assert {"wave.f_min", "wave.f_max", "wave.repeat_period"} <= sea.derived
    assert sea.replace(time__duration=80.0)["wave.repeat_period"] == load_scene(
        "jonswap", {"wave.repeat_period": 0.0, "time.duration": 80.0})["wave.repeat_period"]
    assert sea.replace(wave__seed=2)["wave.f_max"] == sea["wave.f_max"]
    # Read back from a stored TOML every value counts as given (a run's scene, --resume).
    back = from_toml(s.to_toml())
    assert back.derived == frozenset()
    assert back.replace(wave__period=2.5)["absorber.length"] == s["absorber.length"]


def test_replace_rescales_a_new_spectrum_file_to_its_own_hm0(tmp_path):
    import numpy as np

    f = np.linspace(0.2, 1.5, 60)
    for name, scale in (("a.csv", 1.0), ("b.csv", 1.44)):
        rows = np.column_stack([f, scale * 0.002 * np.exp(-((f - 0.5) / 0.1) ** 2)])
        np.savetxt(tmp_path / name, rows, delimiter=",", header="f,S", comments="")
    over = {"wave.hm0": 0.0, "wave.tp": 0.0, "wave.repeat_period": 0.0}
    a = load_scene("jonswap", {**over, "wave.spectrum": str(tmp_path / "a.csv")})
    assert {"wave.hm0", "wave.tp"} <= a.derived
    b = a.replace(wave__spectrum=str(tmp_path / "b.csv"))
    assert b["wave.hm0"] == pytest.approx(1.2 * a["wave.hm0"], rel=1e-4)  # 1.44x the variance
    assert dict(b.values) == dict(load_scene(
        "jonswap", {**over, "wave.spectrum": str(tmp_path / "b.csv")}).values)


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
