"""Geometry: initial particles of tanks, dam breaks and flumes (numpy, outside jit).

Owns the particle kinds and the lattice layout; must not touch JAX or the physics.

Coordinates: x = 0 at the inner face of the left wall (the paddle's mean face in a flume),
z = 0 at the bed (inner face of the floor); metres. Particles sit on a square lattice of spacing
l0 at half-integer offsets, so the wall faces lie half a spacing from the nearest particles. Walls
are ``wall_layers`` layers of wall particles (pressure unknowns) backed by ``dummy_layers`` layers
of dummy particles (number density only); the paddle of a flume is the left wall made of moving
wall and moving dummy particles.

A flume's bed profile (``GeometryConfig.bed``) replaces the floor between the paddle's mean
face and the end wall by layers that follow the profile (:mod:`jaxmps.bodies`); the floor under
the paddle's travel stays the lattice floor (the profile is flat there), the end wall rises from
the bed, and the still water fills the lattice above the bed up to ``depth``, each fluid
particle at least ``FLUID_CLEARANCE`` = 0.35 l0 from the bed line (0.85 l0 from its first
layer; l0 where the line is a lattice line). Fixed bodies (``GeometryConfig.bodies``) are
polygons of wall and dummy layers inside their outline; the fluid inside them and within
0.35 l0 of their outline is removed. Without a bed and bodies the
layout is the original lattice one, bit for bit. ``Particles.panels`` (the bodies) and
``Particles.wall_panels`` (groups 'bed', 'left', 'right': the floor or bed, the left wall or
paddle, the end wall) are the faces loads are integrated over (:class:`jaxmps.bodies.Panels`).
"""

from __future__ import annotations

import enum
import json
from dataclasses import dataclass

import numpy as np

from jaxmps import bodies as bodies_mod
from jaxmps.bodies import Panels
from jaxmps.config import GeometryConfig

__all__ = ["Kind", "Particles", "build", "column_top", "KINDS_JSON"]


class Kind(enum.IntEnum):
    """Particle kinds, stored as int8 in ``/particles/kind``."""

    FLUID = 0
    WALL = 1
    DUMMY = 2
    MOVING_WALL = 3
    MOVING_DUMMY = 4


KINDS_JSON = json.dumps({k.name.lower(): int(k) for k in Kind})


@dataclass(frozen=True)
class Particles:
    """Initial particles: ``position`` (N, 2) m, ``kind`` (N,) int8, and the domain.

    ``bounds`` = (x_min, z_min, x_max, z_max) in m is the region particles may occupy (walls,
    paddle travel and splash headroom included); a particle leaving it has escaped.
    ``length`` is the effective inner length (m): a whole number of spacings. ``panels``: the
    bodies' faces; ``wall_panels``: the bed's and the walls' ('bed', 'left', 'right'), indices
    into ``position`` (None when made elsewhere without them).
    """

    position: np.ndarray
    kind: np.ndarray
    l0: float
    length: float
    bounds: tuple[float, float, float, float]
    panels: Panels | None = None
    wall_panels: Panels | None = None

    @property
    def n(self) -> int:
        return int(self.position.shape[0])

    @property
    def n_fluid(self) -> int:
        return int((self.kind == Kind.FLUID).sum())


def column_top(column: np.ndarray, z: np.ndarray, member: np.ndarray) -> np.ndarray:
    """Per particle, the highest z (m) among ``member`` particles of its integer ``column``
    (-inf for a column without members); shapes (N,)."""
    col = column - column.min()
    top = np.full(col.max() + 1, -np.inf)
    np.maximum.at(top, col[member], z[member])
    return top[col]


def _block(nx: int, nz: int, x0: float, z0: float, l0: float) -> np.ndarray:
    """Centres of an nx x nz block whose lower-left cell corner is (x0, z0)."""
    i, j = np.meshgrid(np.arange(nx), np.arange(nz), indexing="ij")
    return np.stack([x0 + (i.ravel() + 0.5) * l0, z0 + (j.ravel() + 0.5) * l0], axis=1)


def _layers_kind(dist_layers: np.ndarray, wall_layers: int, moving: bool) -> np.ndarray:
    wall = Kind.MOVING_WALL if moving else Kind.WALL
    dummy = Kind.MOVING_DUMMY if moving else Kind.DUMMY
    return np.where(dist_layers < wall_layers, wall, dummy).astype(np.int8)


def build(geometry: GeometryConfig, paddle_travel: float = 0.0) -> Particles:
    """Build the initial particles of a scene's ``geometry`` (``Scene.compile().geometry``).

    ``paddle_travel`` (m) is the largest paddle excursion to the left of its mean face: the
    floor is extended under it so the paddle always slides on the bed.
    """
    l0 = geometry.l0
    wl = geometry.wall_layers
    layers = wl + geometry.dummy_layers
    nx = int(round(geometry.nominal_length / l0))
    length = nx * l0
    nz_wall = int(round(geometry.wall_height / l0))
    flume = geometry.type == "flume"

    parts: list[np.ndarray] = []
    kinds: list[np.ndarray] = []

    # Fluid.
    if geometry.type == "dam_break":
        fx = int(round(geometry.dam_width / l0))
    else:
        fx = nx
    fz = int(round(geometry.nominal_depth / l0))
    fluid = _block(fx, fz, 0.0, 0.0, l0)
    bed = _bed_profile(geometry, length)
    if bed is not None:
        fluid = fluid[_clear_of(fluid, bed, False, l0)
                      & (fluid[:, 1] > bodies_mod.bed_height(bed, fluid[:, 0]))]
    polygons = [_ccw(b.points) for b in geometry.bodies]
    for poly in polygons:
        fluid = fluid[_clear_of(fluid, poly, True, l0)
                      & ~bodies_mod.point_in_polygon(fluid, poly)]
    parts.append(fluid)
    kinds.append(np.full(len(fluid), Kind.FLUID, np.int8))

    # Floor, extended left under the paddle travel (flume) and under both side walls.
    n_left = layers + (int(np.ceil(paddle_travel / l0)) + 1 if flume else 0)
    floor = _block(n_left + nx + layers, layers, -n_left * l0, -layers * l0, l0)
    zl = np.floor(-floor[:, 1] / l0).astype(int)  # 0 = first layer below the bed
    xl_left = np.floor(-floor[:, 0] / l0).astype(int)  # >= 0 under the left wall
    xl_right = np.floor((floor[:, 0] - length) / l0).astype(int)
    # Under the paddle the floor is a plain floor (its depth alone decides the kind); under a
    # fixed side wall the corner block takes the larger of the two layer distances.
    dist = np.maximum(zl, xl_right)
    if not flume:
        dist = np.maximum(dist, xl_left)
    floor_kind = _layers_kind(dist, wl, moving=False)
    if bed is not None:  # the profile's layers replace the floor between the walls
        keep = (floor[:, 0] < 0.0) | (floor[:, 0] > length)
        floor, floor_kind = floor[keep], floor_kind[keep]
    parts.append(floor)
    kinds.append(floor_kind)

    # Left wall (the paddle in a flume) and right wall, from the bed up to the wall height.
    left = _block(layers, nz_wall, -layers * l0, 0.0, l0)
    parts.append(left)
    kinds.append(_layers_kind(np.floor(-left[:, 0] / l0).astype(int), wl, moving=flume))
    right = _block(layers, nz_wall, length, 0.0, l0)
    parts.append(right)
    kinds.append(_layers_kind(np.floor((right[:, 0] - length) / l0).astype(int), wl, False))
    segments: list[tuple[str, int, dict]] = []  # (group, its part in parts, layer-0 segments)
    if bed is not None:
        # The floor's and end wall's kinds by their distance to the wetted boundary (the bed,
        # the floor under the paddle, the end wall's face); beyond all layers: left out.
        wet = np.concatenate([[[-(n_left + layers) * l0, 0.0]], bed,
                              [[length, nz_wall * l0]]])
        for j in (1, 3):  # the floor's ends and the end wall (the paddle is kept as it is)
            d = bodies_mod.segment_distance(parts[j], wet[:-1], wet[1:]).min(axis=1)
            lay = np.floor(d / l0 + 1e-6).astype(int)
            ok = lay < layers
            parts[j], kinds[j] = parts[j][ok], _layers_kind(lay[ok], wl, moving=False)
        chain = bed[::-1]  # solid on the left: from the end wall back to the paddle
        pos, lay, seg = bodies_mod.outline_particles(
            chain, False, l0, layers,
            lambda q: ((q[:, 0] >= 0.0) & (q[:, 0] < length - 0.25 * l0)
                       & (q[:, 1] < bodies_mod.bed_height(bed, q[:, 0]))))
        segments.append(("bed", len(parts), seg))
        parts.append(pos)
        kinds.append(_layers_kind(lay, wl, moving=False))
    for body, poly in zip(geometry.bodies, polygons, strict=True):
        pos, lay, seg = bodies_mod.outline_particles(
            poly, True, l0, layers, lambda q, poly=poly: bodies_mod.point_in_polygon(q, poly))
        segments.append((body.name, len(parts), seg))
        parts.append(pos)
        kinds.append(_layers_kind(lay, wl, moving=False))

    position = np.concatenate(parts)
    kind = np.concatenate(kinds)
    # Spatial order (columns of one radius, then height) keeps neighbour gathers local.
    col = np.floor(position[:, 0] / (4 * l0)).astype(np.int64)
    order = np.lexsort((position[:, 1], col))
    position, kind = position[order], kind[order]
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))  # pre-sort index -> index in the sorted arrays
    if geometry.jitter > 0.0:
        # Seeded offsets of the fluid after the ordering (so particle k is the same lattice site
        # in every member of an ensemble that differs only by the seed).
        rng = np.random.default_rng(geometry.seed)
        fl = kind == Kind.FLUID
        position = position.copy()
        position[fl] += rng.uniform(-geometry.jitter, geometry.jitter, (int(fl.sum()), 2))

    headroom = max(0.5 * geometry.wall_height, 10 * l0)
    x_min = -(n_left + 2) * l0
    bounds = (x_min, -(layers + 2) * l0, length + (layers + 2) * l0,
              geometry.wall_height + headroom)
    panels, wall_panels = _panels(geometry, length, nz_wall * l0, bed, polygons, segments,
                                  rank, parts, layers)
    return Particles(position=position, kind=kind, l0=l0, length=length, bounds=bounds,
                     panels=panels, wall_panels=wall_panels)


def _ccw(points) -> np.ndarray:
    """A body's polygon (P, 2) m counter-clockwise, a closing repeat of the first point
    dropped."""
    p = bodies_mod.polygon(points)
    return p if bodies_mod.polygon_area(p) > 0 else p[::-1].copy()


def _bed_profile(geometry: GeometryConfig, length: float) -> np.ndarray | None:
    """The bed profile (P, 2) m from x = 0 to the simulated ``length`` (held level from the
    last point to the end wall), or None for the flat bed."""
    if not geometry.bed:
        return None
    bed = np.asarray(geometry.bed, float)
    if bed[-1, 0] < length - 0.5 * geometry.l0:
        bed = np.concatenate([bed, [[length, bed[-1, 1]]]])
    else:
        bed = bed.copy()
        bed[-1, 0] = length
    return bed


FLUID_CLEARANCE = 0.35
"""The least distance (l0) of a fluid particle from a bed or body outline: its first layer of
wall particles lies l0/2 behind the outline, so fluid stays at least 0.85 l0 from it (on a
lattice-aligned outline exactly l0, as at the flume's walls). Measured on 1:5 and 1:20 slopes
at l0 = 0.04 m: 0.5 leaves more fluid particles above the slope's lattice staircase with an
initial n < 0.97 n0 (74 and 254 against 73 and 227), 0.25 brings fluid within 0.78 l0."""


def _clear_of(q: np.ndarray, outline: np.ndarray, closed: bool, l0: float) -> np.ndarray:
    """Which points of ``q`` (N, 2) are at least FLUID_CLEARANCE l0 from the outline (V, 2)
    m."""
    a = outline if closed else outline[:-1]
    b = np.roll(outline, -1, axis=0) if closed else outline[1:]
    return bodies_mod.segment_distance(q, a, b).min(axis=1) >= FLUID_CLEARANCE * l0 * (1 - 1e-6)


def _panels(geometry: GeometryConfig, length: float, wall_top: float, bed: np.ndarray | None,
            polygons: list[np.ndarray], segments: list[tuple[str, int, dict]],
            rank: np.ndarray, parts: list[np.ndarray], layers: int) -> tuple[Panels, Panels]:
    """The bodies' panels and the walls' ('bed', 'left', 'right'), indices after the sort.

    A segment whose face touches another solid (the point l0/2 outside its midpoint lies in
    a body, below the bed, or beyond a side wall) is not wetted and left out.
    """
    l0 = geometry.l0

    def solid(q: np.ndarray, own: int | None) -> np.ndarray:
        hit = q[:, 1] < (bodies_mod.bed_height(bed, q[:, 0]) if bed is not None else 0.0)
        hit |= (q[:, 0] > length) | (q[:, 0] < 0.0)
        for i, poly in enumerate(polygons):
            if i != own:
                hit |= bodies_mod.point_in_polygon(q, poly)
        return hit

    def make(names, refs, rows) -> Panels:
        if not rows:
            return Panels.empty(tuple(names), np.asarray(refs, float).reshape(-1, 2))
        idx, ln, nrm, off, grp = (np.concatenate(c) for c in zip(*rows, strict=True))
        return Panels(index=rank[idx], length=ln, normal=nrm, offset=off, group=grp,
                      names=tuple(names), reference=np.asarray(refs, float).reshape(-1, 2))

    def rows_of(group: int, start: int, seg: dict, pos: np.ndarray, own: int | None):
        wet = ~solid(seg["mid"] + 0.5 * l0 * seg["normal"], own)
        carrier = seg["keep"][wet]
        return (start + carrier, seg["length"][wet], seg["normal"][wet],
                seg["mid"][wet] - pos[carrier], np.full(int(wet.sum()), group))

    body_rows, wall_rows = [], []
    offsets = np.cumsum([0] + [len(p) for p in parts])
    seg_of = {name: (int(offsets[j]), seg, parts[j]) for name, j, seg in segments}
    for g, body in enumerate(geometry.bodies):
        body_rows.append(rows_of(g, *seg_of[body.name], g))
    # Walls: the floor (or the bed), the left wall (or paddle), the end wall; each a lattice
    # row of layer 0 at l0/2 behind its face, unless a bed replaced the floor.
    n_fluid = len(parts[0])
    floor, left, right = parts[1], parts[2], parts[3]
    start_floor = n_fluid
    start_left = start_floor + len(floor)
    start_right = start_left + len(left)
    z_end = float(bed[-1, 1]) if bed is not None else 0.0
    if bed is not None:
        wall_rows.append(rows_of(0, *seg_of["bed"], None))
    else:
        on = (np.abs(floor[:, 1] + 0.5 * l0) < 1e-9 * max(l0, 1.0)) & (floor[:, 0] > 0) & (
            floor[:, 0] < length)
        wall_rows.append(_lattice_rows(0, start_floor, floor, on, (0.0, 1.0), l0, solid))
    on = np.abs(left[:, 0] + 0.5 * l0) < 1e-9 * max(l0, 1.0)
    wall_rows.append(_lattice_rows(1, start_left, left, on, (1.0, 0.0), l0, solid))
    on = (np.abs(right[:, 0] - length - 0.5 * l0) < 1e-9 * max(l0, 1.0)) & (
        right[:, 1] > z_end)
    wall_rows.append(_lattice_rows(2, start_right, right, on, (-1.0, 0.0), l0, solid))
    refs = [b.points[0] for b in geometry.bodies]
    return (make([b.name for b in geometry.bodies], refs, body_rows),
            make(["bed", "left", "right"], [[0.0, 0.0], [0.0, 0.0], [length, 0.0]], wall_rows))


def _lattice_rows(group: int, start: int, pos: np.ndarray, on: np.ndarray,
                  normal: tuple[float, float], l0: float, solid):
    """Panels of a lattice wall's layer-0 particles ``pos[on]`` (one spacing each, the face
    l0/2 along ``normal``); faces against a body are left out."""
    nrm = np.asarray(normal, float)
    face = pos + 0.5 * l0 * nrm
    i = np.nonzero(on & ~solid(face + 0.5 * l0 * nrm, None))[0]
    return (start + i, np.full(len(i), l0), np.tile(nrm, (len(i), 1)),
            np.tile(0.5 * l0 * nrm, (len(i), 1)), np.full(len(i), group))
