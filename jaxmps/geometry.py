"""Geometry: initial particles of tanks, dam breaks and flumes (numpy, outside jit).

Owns the particle kinds and the lattice layout; must not touch JAX or the physics.

Coordinates: x = 0 at the inner face of the left wall (the paddle's mean face in a flume),
z = 0 at the bed (inner face of the floor); metres. Particles sit on a square lattice of spacing
l0 at half-integer offsets, so the wall faces lie half a spacing from the nearest particles. Walls
are ``wall_layers`` layers of wall particles (pressure unknowns) backed by ``dummy_layers`` layers
of dummy particles (number density only); the paddle of a flume is the left wall made of moving
wall and moving dummy particles.
"""

from __future__ import annotations

import enum
import json
from dataclasses import dataclass

import numpy as np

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
    ``length`` is the effective inner length (m): a whole number of spacings.
    """

    position: np.ndarray
    kind: np.ndarray
    l0: float
    length: float
    bounds: tuple[float, float, float, float]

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
    parts.append(floor)
    kinds.append(_layers_kind(dist, wl, moving=False))

    # Left wall (the paddle in a flume) and right wall, from the bed up to the wall height.
    left = _block(layers, nz_wall, -layers * l0, 0.0, l0)
    parts.append(left)
    kinds.append(_layers_kind(np.floor(-left[:, 0] / l0).astype(int), wl, moving=flume))
    right = _block(layers, nz_wall, length, 0.0, l0)
    parts.append(right)
    kinds.append(_layers_kind(np.floor((right[:, 0] - length) / l0).astype(int), wl, False))

    position = np.concatenate(parts)
    kind = np.concatenate(kinds)
    # Spatial order (columns of one radius, then height) keeps neighbour gathers local.
    col = np.floor(position[:, 0] / (4 * l0)).astype(np.int64)
    order = np.lexsort((position[:, 1], col))
    position, kind = position[order], kind[order]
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
    return Particles(position=position, kind=kind, l0=l0, length=length, bounds=bounds)
