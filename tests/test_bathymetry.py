"""Bathymetry: the bed profile's particles (layers that follow the slope, no staircase), the
still water over it up to a shoreline, its wall panels, a short run over a beach, and the bad
profiles rejected at load time."""

from __future__ import annotations

import jax
import numpy as np
import pytest
from scipy.spatial import cKDTree

from jaxmps import load_scene
from jaxmps.bodies import bed_height, segment_distance
from jaxmps.geometry import FLUID_CLEARANCE, Kind
from jaxmps.observables import OBSERVABLE, panels_of
from jaxmps.scene import SceneError
from jaxmps.step import default_params, make_model

BEACH = [[0.0, 0.0], [1.5, 0.0], [5.5, 0.8], [6.0, 0.8]]  # 1:5 to a dry top at 0.8 m
BAR = [[0.0, 0.0], [2.0, 0.0], [3.0, 0.3], [3.5, 0.3], [4.0, 0.05], [6.0, 0.05]]
STEP = [[0.0, 0.0], [2.0, 0.0], [2.05, 0.3], [6.0, 0.3]]  # 1:6 riser, 0.3 m high


def flume(bed, **extra):
    return load_scene("default", {"flume.length": 6.0, "flume.bed": bed, "gauges.x": [1.0],
                                  "absorber.kind": "none", **extra})


@pytest.mark.parametrize("bed", [BEACH, BAR, STEP], ids=["beach", "bar", "step"])
def test_the_bed_layers_follow_the_profile_and_the_water_fills_it(bed):
    m = make_model(flume(bed))
    pos, kind, l0 = m.particles.position, m.kind, m.particles.l0
    prof = np.asarray(bed)
    a, b = prof[:-1], prof[1:]
    d_bed = segment_distance(pos, a, b).min(axis=1)
    zb = bed_height(prof, pos[:, 0])
    fixed = np.isin(kind, [Kind.WALL, Kind.DUMMY]) & (pos[:, 0] > 0) & (pos[:, 0] < 6.0)
    below = fixed & (pos[:, 1] < zb)
    # Four layers behind the bed, each within l0/2 of its offset (k + 1/2) l0: no staircase.
    assert below.sum() > 4 * 0.9 * np.hypot(*(b - a).T).sum() / l0
    k = np.round(d_bed[below] / l0 - 0.5)
    assert k.max() <= 3 and np.abs(d_bed[below] / l0 - 0.5 - k).max() < 0.5
    np.testing.assert_array_equal(kind[below] == Kind.WALL, k < 2)
    # The first layer is continuous: along the bed no gap wider than 1.5 l0.
    first = pos[below][k == 0]
    order = np.argsort(first[:, 0])
    gaps = np.hypot(*np.diff(first[order], axis=0).T)
    assert gaps.max() < 1.5 * l0 and gaps.min() > 0.6 * l0
    # Water: above the bed by the clearance, up to the still-water depth, to the shoreline.
    f = kind == Kind.FLUID
    assert (pos[f, 1] > zb[f]).all()
    assert d_bed[f].min() >= FLUID_CLEARANCE * l0 * (1 - 1e-6)
    depth = m.config.geometry.depth
    assert abs(pos[f, 1].max() - (depth - 0.5 * l0)) < 1e-9
    d, _ = cKDTree(pos).query(pos, 2)
    assert d[:, 1].min() > 0.5 * l0
    dry = zb > depth - FLUID_CLEARANCE * l0
    if dry.any():  # a shoreline: no water beyond where the bed leaves the water
        x_shore = np.interp(depth, prof[:, 1], prof[:, 0]) if bed is BEACH else None
        assert pos[f, 0].max() < x_shore
        assert pos[f, 0].max() > x_shore - 3 * l0 / np.tan(np.arctan(0.8 / 4.0))


def test_the_bed_panels_carry_the_water_over_it():
    """A hydrostatic P on the beach: the bed's vertical load is the weight of the water column
    over each panel (rho g (h - z_face) ds n_z summed), its horizontal load the slope's
    rho g (h - z)^2 / 2 share pushing the beach landward, both from the same midpoint rule as
    a body's, exact but for the one segment the waterline cuts."""
    sc = flume(BEACH, **{"output.observables": ["wall_loads"]})
    m = make_model(sc)
    pan = panels_of(m, "wall_panels")
    pos = m.particles.position
    rho, g = sc["physics.rho"], sc["physics.g"]
    h = pos[m.fluid_np, 1].max()
    p = np.where(m.pressure_np, rho * g * np.maximum(h - pos[:, 1], 0.0), 0.0)
    state = m.initial_state(default_params(sc))
    state = state.replace(pressure=jax.numpy.asarray(p, state.pressure.dtype))
    loads = np.asarray(OBSERVABLE["wall_loads"](m)(state), np.float64)
    bed = pan.group == 0
    np.testing.assert_allclose(pan.length[bed].sum(), np.hypot(*np.diff(
        np.asarray(BEACH), axis=0).T).sum(), rtol=1e-9)
    # Exact integrals over the profile of rho g (h - z)^+ n ds with n = (-dz, dx)/ds.
    x_shore = 1.5 + (h / 0.8) * 4.0
    fz = -rho * g * (h * 1.5 + 0.5 * h * (x_shore - 1.5))
    fx = rho * g * h**2 / 2  # the slope pushed landward (+x)
    cut = rho * g * m.particles.l0**2 / 8 * 5  # the waterline's segment on a 1:5 slope
    assert abs(loads[0, 1] - fz) < cut and abs(loads[0, 0] - fx) < cut, (loads[0], fx, fz)


def test_a_short_run_over_the_beach_stays_in_the_flume():
    """0.4 s of waves over the 1:5 beach (1,960 particles, l0 = 0.04 m; 11 s here): finite, no
    particle leaves the domain (the driver raises) or goes through the bed, no fluid pair
    closer than l0 / 2."""
    from jaxmps.simulate import Runner

    sc = flume(BEACH, **{"time.duration": 0.4, "output.frame_interval": 0.2})
    res = Runner(sc).run(keep_frames=True)
    m = make_model(sc)
    f = m.fluid_np
    assert res.diagnostics["min_distance"].min() > 0.5 * sc.l0
    for _, pos, vel, _ in res.frames:
        assert np.isfinite(pos).all() and np.isfinite(vel).all()
        assert (pos[f, 1] > bed_height(np.asarray(BEACH), pos[f, 0]) - 0.5 * sc.l0).all()


@pytest.mark.parametrize("bed, needle", [
    ([[0.0, 0.0]], "at least 2 points"),
    ([[0.2, 0.0], [6.0, 0.0]], "starts at x = 0.2"),
    ([[0.0, 0.7], [6.0, 0.7]], "at or above the still-water level"),
    ([[0.0, 0.1], [6.0, 0.1]], "z_b(0) = 0"),
    ([[0.0, 0.0], [3.0, 0.0], [2.5, 0.2], [6.0, 0.2]], "strictly increasing"),
    ([[0.0, 0.0], [3.0, 0.0], [3.0, 0.2], [6.0, 0.2]], "strictly increasing"),
    ([[0.0, 0.0], [3.0, 0.0], [7.0, 0.2]], "beyond the end wall"),
    ([[0.0, 0.0], [3.0, 0.0], [4.0, -0.1], [6.0, 0.0]], "below the deep bed"),
    ([[0.0, 0.0], [3.0, 0.0], [5.0, 0.96], [6.0, 0.5]], "flume's top"),
    ([[0.0, 0.0], [0.1, 0.05], [6.0, 0.05]], "within the paddle's travel"),
    ([[0.0, 0.0], [3.0, 0.0], [3.02, 0.01], [6.0, 0.01]], "at least particles.spacing"),
])
def test_a_bad_profile_is_rejected_naming_the_key(bed, needle):
    with pytest.raises(SceneError) as err:
        flume(bed)
    assert str(err.value).startswith("flume.bed: ") and needle in str(err.value), str(err.value)


def test_a_body_below_the_bed_is_rejected_and_one_standing_on_it_accepted():
    box = [[4.0, 0.45], [4.4, 0.45], [4.4, 0.9], [4.0, 0.9]]  # the slope is at 0.5 at x = 4
    with pytest.raises(SceneError, match=r"bodies\[0\] \('c'\).points: the body overlaps the bed"):
        flume(BEACH, bodies=[{"name": "c", "points": box}])
    on = [[4.0, 0.5], [4.4, 0.58], [4.4, 0.9], [4.0, 0.9]]
    m = make_model(flume(BEACH, bodies=[{"name": "c", "points": on}]))
    pan = panels_of(m)
    face = m.particles.position[pan.index] + pan.offset
    # Its foot on the slope is not wetted: no panel there, and none of the bed's under it.
    assert (face[:, 1] > bed_height(np.asarray(BEACH), face[:, 0]) + 1e-6).all()
    wp = panels_of(m, "wall_panels")
    wface = m.particles.position[wp.index[wp.group == 0]] + wp.offset[wp.group == 0]
    assert not ((wface[:, 0] > 4.0 + 1e-6) & (wface[:, 0] < 4.4 - 1e-6)).any()
