"""Fixed bodies: their particles, their face panels, the load integration (exact on a
hydrostatic pressure; after a short settle of a still tank against hydrostatics and the tank's
momentum balance), the HDF5 record, and the bad inputs rejected at load time."""

from __future__ import annotations

import h5py
import jax.numpy as jnp
import numpy as np
import pytest
from scipy.spatial import cKDTree

from jaxmps import load_scene
from jaxmps.bodies import point_in_polygon, polygon_area
from jaxmps.geometry import Kind, build
from jaxmps.observables import OBSERVABLE, panel_loads, panels_of
from jaxmps.scene import SceneError
from jaxmps.simulate import simulate
from jaxmps.step import default_params, make_model

L0 = 0.025
SUB = [[0.3, 0.1], [0.5, 0.1], [0.5, 0.3], [0.3, 0.3]]  # submerged, on the lattice
PIERCE = [[0.7, 0.2], [0.85, 0.2], [0.85, 0.6], [0.7, 0.6]]  # across the surface, to the top
TILTED = [[0.45, 0.36], [0.55, 0.39], [0.52, 0.45], [0.42, 0.43]]  # off the lattice, submerged
TANK = {"tank.length": 1.0, "tank.depth": 0.5, "tank.height": 0.6, "particles.spacing": L0,
        "time.dt": 0.001, "output.frame_interval": 0.0, "probes.points": []}


def tank(bodies, **extra):
    """The still tank with ``bodies`` [(name, points) or (name, points, probes per face)]."""
    return load_scene("hydrostatic", {**TANK, "bodies": [
        {"name": b[0], "points": b[1], **({"probes": b[2]} if len(b) > 2 else {})}
        for b in bodies], **extra})


@pytest.fixture(scope="module")
def model():
    return make_model(tank([("sub", SUB), ("pierce", PIERCE), ("tilted", TILTED)],
                           **{"output.observables": ["body_loads", "wall_loads"]}))


def hydrostatic_state(model):
    """The model's initial state with P = rho g (h - z)^+ on every pressure particle, h the
    top fluid row (where the initial pressure and the PPE's surface put P = 0)."""
    ph = model.config.physics
    pos = model.particles.position
    h = pos[model.fluid_np, 1].max()
    p = np.where(model.pressure_np, ph.rho * ph.g * np.maximum(h - pos[:, 1], 0.0), 0.0)
    state = model.initial_state(default_params(model.scene))
    return state.replace(pressure=jnp.asarray(p, state.pressure.dtype)), h


def test_a_lattice_aligned_box_is_the_lattice_block_and_the_fluid_clears_it(model):
    p = build(model.config.geometry)
    pos, kind, layers = p.position, p.kind, 4
    box = np.asarray(SUB)
    inside = point_in_polygon(pos, box)
    # Layers 0-1 wall, 2-3 dummy, by the distance (in rows) from the box's nearest face.
    d_face = np.minimum.reduce([pos[:, 0] - 0.3, 0.5 - pos[:, 0], pos[:, 1] - 0.1,
                                0.3 - pos[:, 1]])
    ring = inside & (d_face < layers * L0)
    assert set(kind[ring]) <= {Kind.WALL, Kind.DUMMY}
    np.testing.assert_array_equal(kind[ring] == Kind.WALL, d_face[ring] < 2 * L0)
    # On the lattice: every body particle at a half-integer site, 8 x 8 sites minus the core.
    assert ring.sum() == 64 and inside.sum() == 64
    frac = np.abs((pos[inside] / L0 - 0.5) - np.round(pos[inside] / L0 - 0.5))
    assert frac.max() < 1e-9
    # No fluid inside or within l0/2 of any outline; nothing closer than l0 on the lattice.
    fluid = pos[kind == Kind.FLUID]
    for poly in (SUB, PIERCE, TILTED):
        assert not point_in_polygon(fluid, np.asarray(poly)).any()
    aligned = ~point_in_polygon(pos, np.asarray(TILTED) + [[-0.05, -0.05], [0.05, -0.05],
                                                           [0.05, 0.05], [-0.05, 0.05]])
    d, _ = cKDTree(pos[aligned]).query(pos[aligned], 2)
    assert d[:, 1].min() > 0.999 * L0
    d, _ = cKDTree(pos).query(pos, 2)
    assert d[:, 1].min() > 0.65 * L0  # the tilted body's corners: merged within 0.65 l0


def test_panels_tile_each_outline_with_outward_normals(model):
    pan = panels_of(model)
    assert pan.names == ("sub", "pierce", "tilted")
    for g, poly in enumerate((SUB, PIERCE, TILTED)):
        q = np.asarray(poly)
        perimeter = np.sum(np.hypot(*(np.roll(q, -1, axis=0) - q).T))
        s = pan.group == g
        np.testing.assert_allclose(pan.length[s].sum(), perimeter, rtol=1e-12)
        # A closed outline: sum n ds = 0, and sum x n_x ds = area (divergence theorem).
        np.testing.assert_allclose((pan.normal[s] * pan.length[s, None]).sum(0), 0.0,
                                   atol=1e-12)
        face = model.particles.position[pan.index[s]] + pan.offset[s]
        np.testing.assert_allclose((face[:, 0] * pan.normal[s, 0] * pan.length[s]).sum(),
                                   abs(polygon_area(q)), rtol=1e-9)
        # Each panel's particle is a wall particle of this body, about l0/2 behind the face.
        assert (model.kind[pan.index[s]] == Kind.WALL).all()
        assert point_in_polygon(model.particles.position[pan.index[s]], q).all()
        assert np.abs(np.hypot(*pan.offset[s].T) - 0.5 * L0).max() < 0.5 * L0


def test_hydrostatic_loads_are_exact_and_balance_the_water(model):
    """P = rho g (h - z)^+ on the particles gives the exact integral over each wetted outline
    (midpoint rule on linear p, each segment's pressure taken to its face): the submerged
    boxes get the buoyancy rho g A with no horizontal force, the piercing box rho g (h - z_b) W,
    and floor plus bodies carry the water's weight rho g (h L - A_sub - A_tilted - A_wet)."""
    state, h = hydrostatic_state(model)
    rho, g = model.config.physics.rho, model.config.physics.g
    body = np.asarray(OBSERVABLE["body_loads"](model)(state), np.float64)
    walls = np.asarray(OBSERVABLE["wall_loads"](model)(state), np.float64)
    rg = rho * g
    a_tilt = polygon_area(np.asarray(TILTED))
    q = np.asarray(TILTED)
    cross = q[:, 0] * np.roll(q[:, 1], -1) - np.roll(q[:, 0], -1) * q[:, 1]
    cx_tilt = np.sum((q[:, 0] + np.roll(q[:, 0], -1)) * cross) / (6 * a_tilt)
    w_pierce = rg * (h - 0.2) * 0.15
    exact = np.array([
        [0.0, rg * 0.04, rg * 0.04 * (0.4 - 0.3)],  # buoyancy through the centre x = 0.4
        [0.0, w_pierce, w_pierce * 0.075],
        [0.0, rg * a_tilt, rg * a_tilt * (cx_tilt - TILTED[0][0])],
    ])
    # float32 pressures of ~5 kPa summed over ~60 panels: 2e-5 relative, and an absolute 2e-4
    # of the smallest load (the buoyancy of SUB) for the zero horizontal forces.
    np.testing.assert_allclose(body, exact, atol=2e-4 * rg * 0.04, rtol=2e-5)
    # Floor: rho g h per metre, exact. Side walls: the waterline falls mid-segment (h = 19.5
    # l0), where the midpoint rule is off by rho g l0^2 / 8 (half a wet half-segment).
    np.testing.assert_allclose(walls[0, :2], [0.0, -rg * h * 1.0], rtol=2e-6)
    side = rg * h**2 / 2
    assert abs(-walls[1, 0] - side) <= rg * L0**2 / 8 * 1.0001
    assert abs(walls[2, 0] - side) <= rg * L0**2 / 8 * 1.0001
    np.testing.assert_allclose(walls[1, 0], -walls[2, 0], rtol=1e-6)
    weight = rg * (h * 1.0 - 0.04 - a_tilt - (h - 0.2) * 0.15)
    np.testing.assert_allclose(body[:, 1].sum() + walls[:, 1].sum(), -weight, rtol=1e-5)
    np.testing.assert_allclose(body[:, 0].sum() + walls[:, 0].sum(), 0.0, atol=1e-5 * weight)


def test_dry_panels_carry_no_load_and_a_uniform_pressure_none(model):
    state, _ = hydrostatic_state(model)
    pan = panels_of(model)
    rho, g = model.config.physics.rho, model.config.physics.g
    zero = panel_loads(state.position, jnp.zeros_like(state.pressure), pan, rho, g)
    assert float(jnp.abs(zero).max()) == 0.0
    # Without gravity a uniform pressure on a closed outline has no resultant force.
    uniform = panel_loads(state.position, jnp.full_like(state.pressure, 1000.0), pan, rho, 0.0)
    np.testing.assert_allclose(np.asarray(uniform)[:, :2], 0.0, atol=2e-4)


@pytest.fixture(scope="module")
def settled(tmp_path_factory):
    """1 s of the still tank with the submerged and the piercing box, l0 = 0.025 m (1,208
    particles), loads recorded every 0.02 s into the HDF5 file, two pressure probes on each
    face of the submerged box."""
    sc = tank([("sub", SUB, 2), ("pierce", PIERCE)],
              **{"output.observables": ["body_loads", "wall_loads"], "time.duration": 1.0})
    out = tmp_path_factory.mktemp("bodies") / "still.h5"
    return sc, simulate(sc, out=out), out


def test_loads_after_a_short_settle_match_hydrostatics_and_the_momentum_balance(settled):
    """After 1 s (0.5-1 s averaged: past the start-up transient) the boxes' loads are within
    4 % of the exact hydrostatic ones: MPS still water at 20 rows sits 1-3 % below hydrostatic
    (tests/test_hydrostatic.py allows 3 %; here -2.4 % and -1.3 % were measured). The sum of
    the vertical loads on every solid is the water's weight rho g N l0^2 within 5 %: the PPE's
    P = 0 on the top row removes l0 / (2 h) = 2.5 % of the column, the rest is that deficit
    (-3.9 % measured); the horizontal loads cancel within 0.5 % of it."""
    sc, res, _ = settled
    model = make_model(sc)
    rho, g = sc["physics.rho"], sc["physics.g"]
    fluid = model.fluid_np
    h = model.particles.position[fluid, 1].max()
    t, body = res.observables["body_loads"]
    _, walls = res.observables["wall_loads"]
    late = t >= 0.5
    assert late.sum() >= 20
    b = body[late].mean(axis=0)
    exact_z = np.array([rho * g * 0.04, rho * g * (h - 0.2) * 0.15])
    assert np.all(np.abs(b[:, 1] / exact_z - 1.0) < 0.04), b
    assert np.all(np.abs(b[:, 0]) < 0.02 * exact_z), b
    weight = rho * g * fluid.sum() * sc.l0**2
    total = body[late].sum(axis=1) + walls[late].sum(axis=1)
    assert abs(total[:, 1].mean() / -weight - 1.0) < 0.05, total[:, 1].mean() / weight
    assert abs(total[:, 0].mean()) < 0.005 * weight


def test_loads_are_written_to_the_file(settled):
    _, res, out = settled
    with h5py.File(out, "r") as f:
        value = f["observables/body_loads/value"][:]
        t = f["observables/body_loads/t"][:]
        assert value.shape == (len(t), 2, 3)
        assert f["observables/wall_loads/value"].shape == (len(t), 3, 3)
    np.testing.assert_array_equal(value, res.observables["body_loads"][1])


def test_face_probes_sit_on_the_wetted_faces_and_read_the_hydrostatic_pressure(settled):
    """Two probes per face of the submerged box, named BODY.e{edge}.{i} after probes.points;
    averaged over 0.5-1 s each reads rho g (h - z) within 4 % of the top face's pressure (the
    loads' tolerance: MPS still water at 20 rows sits 1-3 % below hydrostatic), h the top fluid
    row."""
    sc, res, out = settled
    cfg = sc.compile()
    names = list(cfg.probes.names)
    assert names == [f"sub.e{j}.{i}" for j in range(4) for i in range(2)]
    pts = np.asarray(cfg.probes.points)
    np.testing.assert_allclose(pts, [[0.35, 0.1], [0.45, 0.1], [0.5, 0.15], [0.5, 0.25],
                                     [0.45, 0.3], [0.35, 0.3], [0.3, 0.25], [0.3, 0.15]])
    with h5py.File(out, "r") as f:
        assert [n.decode() for n in f["probes/names"][:]] == names
        np.testing.assert_array_equal(f["probes/points"][:], pts)
        t, p = f["probes/t"][:], f["probes/pressure"][:]
    model = make_model(sc)
    h = model.particles.position[model.fluid_np, 1].max()
    rho, g = sc["physics.rho"], sc["physics.g"]
    late = t >= 0.5
    exact = rho * g * (h - pts[:, 1])
    mean = p[late].mean(axis=0)
    assert np.all(np.abs(mean - exact) < 0.04 * exact.min()), (mean, exact)
    from jaxmps.cli import main  # the plot labels each face probe by its name

    png = out.with_name("still_probes.png")
    assert main(["plot", str(out), "--out", str(png)]) == 0 and png.stat().st_size > 20_000


def test_face_probes_skip_faces_against_the_floor_and_other_bodies():
    foot = [[0.3, 0.0], [0.5, 0.0], [0.5, 0.2], [0.3, 0.2]]  # on the floor
    beside = [[0.5, 0.0], [0.6, 0.0], [0.6, 0.3], [0.5, 0.3]]  # against foot's right face
    sc = tank([("foot", foot, 1), ("beside", beside, 3)])
    names = sc.compile().probes.names
    # foot: e0 (the bottom) on the floor, e1 (x = 0.5) against beside: no probes there
    assert [n for n in names if n.startswith("foot.")] == ["foot.e2.0", "foot.e3.0"]
    # beside: its left face (e3, x = 0.5) is wetted above foot's top (z 0.2-0.3) only
    pts = dict(zip(names, sc.compile().probes.points, strict=True))
    assert {n for n in names if n.startswith("beside.e3")} == {"beside.e3.0"}
    assert pts["beside.e3.0"] == pytest.approx((0.5, 0.25))
    assert not any(n.startswith("beside.e0") for n in names)
    # probes.points come first, named p0, p1, ...
    sc = tank([("foot", foot, 1)], **{"probes.points": [[0.8, 0.1]]})
    assert sc.compile().probes.names[:2] == ("p0", "foot.e1.0") and sc.has_probes
    assert tank([("foot", foot)]).compile().probes is None


@pytest.mark.parametrize("probes", [-1, 1.5, True, 51, "2"])
def test_a_bad_probes_count_is_rejected(probes):
    with pytest.raises(SceneError, match=r"bodies\[0\]\.probes \('sub'\): .*allowed: an integer "
                                         r"in \[0, 50\]"):
        tank([("sub", SUB, probes)])


def test_thin_bodies_and_narrow_gaps_are_warned():
    plate = [[0.3, 0.2], [0.6, 0.2], [0.6, 0.25], [0.3, 0.25]]  # 0.05 m: 2 of its 4 layers
    w = tank([("plate", plate)]).warnings
    assert any(m.startswith("bodies[0] ('plate'): 0.05 m thick at its edge 0, thinner than its "
                            "wall_layers + dummy_layers = 4 particle layers (0.1 m)")
               and "interact through the body" in m for m in w), w  # 0.05 < 2.1 l0
    slab = [[0.3, 0.2], [0.6, 0.2], [0.6, 0.275], [0.3, 0.275]]  # 3 layers: overlap only
    w = [m for m in tank([("slab", slab)]).warnings if m.startswith("bodies")]
    assert len(w) == 1 and "0.075 m thick" in w[0] and "through" not in w[0], w
    low = [[0.3, 0.03], [0.5, 0.03], [0.5, 0.3], [0.3, 0.3]]  # 0.03 m above the floor
    assert any(m.startswith("bodies[0] ('low'): a gap of 0.03 m to the bed")
               for m in tank([("low", low)]).warnings)
    wall = [[0.3, 0.1], [0.98, 0.1], [0.98, 0.3], [0.3, 0.3]]  # 0.02 m from the end wall
    assert any("a gap of 0.02 m to the end wall" in m for m in tank([("w", wall)]).warnings)
    sc = load_scene("beach", {"bodies": [{"name": "low", "points": [[1.0, 0.015], [1.3, 0.015],
                                                                     [1.3, 0.25], [1.0, 0.25]]}]})
    assert any(m.startswith("bodies[0] ('low'): a gap of 0.015 m to the bed")
               for m in sc.warnings), sc.warnings
    near = [[0.52, 0.1], [0.7, 0.1], [0.7, 0.3], [0.52, 0.3]]  # 0.02 m from SUB's right face
    assert any("a gap of 0.02 m to bodies[0] ('sub')" in m
               for m in tank([("sub", SUB), ("near", near)]).warnings)
    assert not [m for m in tank([("sub", SUB)]).warnings if m.startswith("bodies")]


@pytest.mark.parametrize("bodies, needle", [
    ([("a", [[0.3, 0.1], [0.5, 0.1]])], "at least 3 points"),
    ([("a", [[0.3, 0.1], [0.5, 0.3], [0.5, 0.1], [0.3, 0.3]])], "not a simple polygon"),
    ([("a", [[0.3, 0.1], [0.5, 0.1], [0.4, 0.1]])], "fold back"),
    ([("a", [[0.3, 0.1], [0.31, 0.1], [0.3, 0.3]])], "under 0.025 m"),
    ([("a", [[0.9, 0.1], [1.1, 0.1], [1.1, 0.3], [0.9, 0.3]])], "inside the tank"),
    ([("a", SUB), ("b", [[0.4, 0.2], [0.6, 0.2], [0.6, 0.4], [0.4, 0.4]])], "overlaps bodies[0]"),
    ([("a", SUB), ("b", SUB)], "overlaps bodies[0]"),
    ([("a", SUB), ("a", PIERCE)], "names two bodies"),
])
def test_a_bad_body_is_rejected_naming_it(bodies, needle):
    with pytest.raises(SceneError) as err:
        tank(bodies)
    assert needle in str(err.value) and str(err.value).startswith("bodies"), str(err.value)


def test_touching_bodies_are_allowed_and_their_contact_faces_carry_no_load():
    beside = [[0.5, 0.1], [0.6, 0.1], [0.6, 0.3], [0.5, 0.3]]  # shares the edge x = 0.5
    m = make_model(tank([("a", SUB), ("b", beside)]))
    pan = panels_of(m)
    face = m.particles.position[pan.index] + pan.offset
    shared = np.abs(face[:, 0] - 0.5) < 1e-9
    assert not shared.any()  # neither body has a panel on the shared face
    # On the floor: the bottom faces touch it, no panel there either.
    m = make_model(tank([("foot", [[0.3, 0.0], [0.5, 0.0], [0.5, 0.2], [0.3, 0.2]])]))
    pan = panels_of(m)
    face = m.particles.position[pan.index] + pan.offset
    assert (face[:, 1] > 1e-9).all()
    np.testing.assert_allclose(pan.length.sum(), 0.6, rtol=1e-12)


def test_body_loads_without_bodies_and_bodies_on_the_paddle_are_rejected():
    with pytest.raises(SceneError, match="'body_loads' with no bodies"):
        load_scene("hydrostatic", {**TANK, "output.observables": ["body_loads"]})
    with pytest.raises(SceneError, match=r"within the paddle's travel"):
        load_scene("default", {"bodies": [{"name": "w", "points": [[0.1, 0.0], [0.3, 0.0],
                                                                   [0.3, 0.3], [0.1, 0.3]]}]})
    with pytest.raises(SceneError, match=r"bodies: 3 is not a table"):
        load_scene("hydrostatic", {**TANK, "bodies": [3]})


def test_a_scene_file_with_bodies_tables_round_trips(tmp_path):
    """[[bodies]] tables in a scene file; the resolved scene written as TOML (the HDF5 file's
    ``scene`` attribute) reads back to the same scene and the same bodies."""
    from jaxmps.scene import from_toml

    path = tmp_path / "s.toml"
    path.write_text('type = "tank"\n[tank]\nlength = 1.0\n[particles]\nspacing = 0.025\n'
                    '[[bodies]]\nname = "sub"\npoints = [[0.3, 0.1], [0.5, 0.1], [0.5, 0.3], '
                    '[0.3, 0.3]]\nprobes = 3\n')
    sc = load_scene(path)
    again = from_toml(sc.to_toml())
    assert again.values == sc.values
    assert again.compile().geometry.bodies[0].points[0] == (0.3, 0.1)
    assert len(again.compile().probes.names) == 12 and again["bodies"][0]["probes"] == 3
