"""Beaches: the plane beach the beach.* keys derive, the BP04 placement of a generated solitary
wave and its file attributes, the run-up detector and the overtopping volume on synthetic
states, and the bad inputs rejected at load time."""

from __future__ import annotations

import math

import h5py
import numpy as np
import pytest

from jaxmps import load_scene
from jaxmps.beach import bp04_offset, plane_beach, runup_law, runup_segments, shoreline
from jaxmps.bodies import bed_height
from jaxmps.observables import OBSERVABLE
from jaxmps.scene import SceneError, beach_attributes, from_toml
from jaxmps.simulate import simulate
from jaxmps.solitary import Solitary
from jaxmps.step import default_params, make_model

COARSE = {"particles.spacing": 0.025, "time.dt": 0.001, "gauges.x": [1.0]}


def test_plane_beach_profile_and_the_shoreline():
    assert plane_beach(2.0, 10.0, 0.4, 8.0) == [[0.0, 0.0], [2.0, 0.0], [6.0, 0.4], [8.0, 0.4]]
    # the slope meets the end wall first
    assert plane_beach(2.0, 10.0, 0.4, 5.0) == [[0.0, 0.0], [2.0, 0.0], [5.0, 0.3]]
    assert shoreline(np.array(plane_beach(2.0, 10.0, 0.4, 8.0)), 0.25) == pytest.approx(4.5)
    assert shoreline(np.array([[0.0, 0.0], [5.0, 0.0]]), 0.25) is None
    seg = runup_segments(((0.0, 0.0), (2.0, 0.0), (6.0, 0.4)), 8.0, 1.0)
    assert seg.tolist() == [[[0, 0], [2, 0]], [[2, 0], [6, 0.4]], [[6, 0.4], [8, 0.4]],
                            [[8, 0.4], [8, 1.0]]]


def test_bp04_offset_and_the_runup_law():
    # gamma = sqrt(3 * 0.3 / 4) = 0.4743, arccosh(sqrt(20)) = 2.178: L = 4.592 d
    assert bp04_offset(0.3, 1.0) == pytest.approx(math.acosh(math.sqrt(20)) / math.sqrt(0.225))
    assert bp04_offset(0.06, 0.2) == pytest.approx(0.2 * 4.5922, rel=1e-4)
    assert runup_law(0.02, 1.0, 19.85) == pytest.approx(2.831 * math.sqrt(19.85) * 0.02**1.25)


def test_the_beach_scene_derives_the_bp04_set_up():
    s = load_scene("beach")
    d, H, cot, l0 = 0.2, 0.06, 19.85, s.l0
    wave = Solitary(H, d, g=s["physics.g"])
    L = bp04_offset(H, d)
    toe = wave.stroke + wave.half_length + l0 + L
    assert s["beach.toe"] == pytest.approx(toe, abs=1e-4)
    assert s["beach.top"] == pytest.approx(d)
    assert s["flume.length"] == pytest.approx(s["beach.toe"] + cot * 2 * d, abs=1e-4)
    assert s["flume.bed"] == [[0.0, 0.0], [s["beach.toe"], 0.0], [s["flume.length"], 2 * d]]
    a = beach_attributes(s.values)
    assert a["shoreline_x"] == pytest.approx(s["beach.toe"] + cot * d)
    assert a["benchmark_T"] == pytest.approx(math.sqrt(d / s["physics.g"]))
    # at benchmark_t0 the theory's crest is L offshore of the toe: X = X0 + L from the shoreline
    assert a["shoreline_x"] - a["benchmark_crest_x"] == pytest.approx(cot * d + L)
    assert a["benchmark_t0"] == pytest.approx(float(wave.crest_time(s["beach.toe"] - L)))
    assert wave.elevation(a["benchmark_crest_x"], a["benchmark_t0"]) == pytest.approx(H)
    # the wave's back (1 % of H) is clear of the paddle's final position at that instant
    assert a["benchmark_crest_x"] - wave.half_length > wave.stroke
    # the stored TOML reads back to the same scene; a new depth derives a new toe, top and bed
    # (the BP04 placement of the deeper wave), as loading the scene at that depth does
    assert from_toml(s.to_toml()).values == s.values
    deeper = s.replace(flume__depth=0.22)
    assert dict(deeper.values) == dict(load_scene("beach", {"flume.depth": 0.22}).values)
    wave22 = Solitary(H, 0.22, g=s["physics.g"])
    assert deeper["beach.toe"] == pytest.approx(
        wave22.stroke + wave22.half_length + l0 + bp04_offset(H, 0.22), abs=1e-4)
    assert deeper["flume.bed"][1][0] == deeper["beach.toe"]
    assert beach_attributes(deeper.values)["shoreline_x"] == pytest.approx(
        deeper["beach.toe"] + cot * 0.22)
    # a toe the scene was given stays where it was
    given = load_scene("beach", {"beach.toe": s["beach.toe"]}).replace(flume__depth=0.22)
    assert given["flume.bed"][1][0] == s["beach.toe"]


def test_the_beach_run_writes_its_benchmark_attributes_and_the_runup(tmp_path):
    s = load_scene("beach", {**COARSE, "time.duration": 0.02, "output.frame_interval": 0.01})
    out = tmp_path / "b.h5"
    simulate(s, out=out)
    with h5py.File(out, "r") as f:
        a = beach_attributes(s.values)
        for k in ("benchmark_t0", "shoreline_x", "benchmark_T"):
            assert f.attrs[k] == pytest.approx(a[k])
        assert len(f["frames/t"]) == 3
        r = np.asarray(f["observables/runup/value"])
    assert r.shape == (3, 2)
    # at rest the highest wet bed point is under the top row, within 1.5 l0 of the shoreline
    assert -1.5 * s.l0 < r[0, 0] < 0.0
    assert r[0, 1] == pytest.approx(a["shoreline_x"], abs=1.5 * s.l0 * s["beach.slope"])


@pytest.fixture(scope="module")
def beach_model():
    return make_model(load_scene("beach", COARSE))


def _state(model, position):
    st = model.initial_state(default_params(model.config))
    return st.replace(position=np.asarray(position, st.position.dtype))


def test_the_runup_detector_on_a_synthetic_film(beach_model):
    m = beach_model
    geo = m.config.geometry
    l0, d = geo.l0, geo.depth
    bed = np.asarray(geo.bed)
    observe = OBSERVABLE["runup"](m)
    pos = np.array(m.particles.position, float)
    fluid = np.flatnonzero(m.fluid_np)
    cot = 19.85
    n_hat = np.array([-1.0, cot]) / math.hypot(1.0, cot)  # the slope's normal, into the water
    x_c = geo.bed[1][0] + cot * (d + 0.05)  # a bed point 0.05 m above the still water
    contact = np.array([x_c, bed_height(bed, np.array([x_c]))[0]])
    pos[fluid[0]] = contact + 0.6 * l0 * n_hat  # wet: 0.6 l0 from the bed
    pos[fluid[1]] = contact + np.array([cot, 1.0]) * 0.02 + 1.3 * l0 * n_hat  # higher, dry
    r = np.asarray(observe(_state(m, pos)))
    assert r[0] == pytest.approx(0.05, abs=1e-5)
    assert r[1] == pytest.approx(x_c, abs=1e-4)
    # rundown: every fluid particle below z = d - 0.1 m reads a negative run-up
    pos = np.array(m.particles.position, float)
    keep = pos[fluid, 1] < d - 0.1
    pos[fluid[~keep]] = pos[fluid[keep][0]]
    r = np.asarray(observe(_state(m, pos)))
    assert -0.1 - 1.5 * l0 < r[0] < -0.1


def test_the_overtopping_volume_counts_the_particles_past_the_crest():
    s = load_scene("beach", {**COARSE, "beach.top": 0.1, "flume.length": 9.0,
                             "output.observables": ["overtopping"]})
    assert s["output.overtopping_x"] == pytest.approx(s["flume.bed"][2][0])
    m = make_model(s)
    observe = OBSERVABLE["overtopping"](m)
    pos = np.array(m.particles.position, float)
    fluid = np.flatnonzero(m.fluid_np)
    assert float(observe(_state(m, pos))[0]) == 0.0
    pos[fluid[:7]] = [s["output.overtopping_x"] + 0.2, s["flume.depth"] + 0.12]
    assert float(observe(_state(m, pos))[0]) == pytest.approx(7 * s.l0**2, rel=1e-5)


@pytest.mark.parametrize("sets, match", [
    ({"flume.bed": [[0.0, 0.0], [9.0, 0.3]]}, r"flume.bed: .* given with beach.slope"),
    ({"beach.toe": 0.1}, r"beach.toe: 0.1 m is within the paddle's travel"),
    ({"beach.toe": 11.0, "flume.length": 11.0}, r"beach.toe: 11.0 m is at or beyond the end"),
    ({"beach.top": 0.45}, r"beach.top: 0.45 m puts the beach's top at z = 0.65 m, at or above "
                          r"flume.height"),
    ({"flume.height": 0.25, "wave.height": 0.02}, r"beach.top: 0 \(derived"),
    ({"beach.slope": 0.0, "flume.length": 9.0}, r"beach.top: 0.2 m has no beach"),
    ({"output.observables": ["overtopping"]}, r"output.overtopping_x: 0 \(derived.* at the end"),
    ({"output.overtopping_x": 11.0}, r"output.overtopping_x: 11.0 m is not inside"),
])
def test_bad_beach_input_is_refused_with_the_key_and_the_limit(sets, match):
    base = dict(COARSE)
    if sets.get("beach.slope") == 0.0:
        base["beach.top"] = 0.2
    with pytest.raises(SceneError, match=match):
        load_scene("beach", {**base, **sets})


def test_a_zero_length_needs_a_beach():
    with pytest.raises(SceneError, match=r"flume.length: 0 m; allowed: > 0 m \(0 derives"):
        load_scene("default", {"flume.length": 0.0})


def test_a_gauge_on_the_dry_beach_is_warned():
    """On a 1:10 beach the shoreline moves to 4.44 m: the scene's gauge at 6.21 m is on dry
    bed, which the scene says (the built-in 1:19.85 beach has every gauge in the water)."""
    steep = load_scene("beach", {"beach.slope": 10.0})
    dry = [m for m in steep.warnings if "on dry bed" in m]
    assert len(dry) == 1 and dry[0].startswith("gauges.x: 6.21 m is on dry bed at rest"), dry
    assert not [m for m in load_scene("beach").warnings if "on dry bed" in m]
