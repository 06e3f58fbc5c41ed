"""Bodies and beds: outlines of fixed solids, the particles that follow them, and the face
panels their loads are integrated over (numpy, outside jit).

Owns the polygon and profile geometry (simple-polygon, inside and distance tests, the layers of
particles that follow an outline, the panels); must not touch JAX, the physics or scene keys
(:mod:`jaxmps.geometry` calls it with the typed :class:`~jaxmps.config.GeometryConfig` values,
:mod:`jaxmps.scene` with plain point lists to validate them).

Coordinates: x from the paddle's mean face (the left wall's inner face in a tank), z up, z = 0
at the deep bed; metres. An *outline* is a chain of straight edges with the solid on its left
(a body's polygon counter-clockwise; the bed's profile traversed from the end wall back to the
paddle), so an edge a -> b has the outward normal (the unit vector into the fluid)
n = (b_z - a_z, a_x - b_x) / |b - a|.

Particles of an outline, as the flume's walls are built: layer k (k = 0 .. layers - 1) lies
(k + 1/2) l0 behind the outline along the inward normal; each edge of length L is cut into
m = max(1, round(L / l0)) equal segments of length s = L / m and layer k has one particle
behind each segment's midpoint. Behind a re-entrant corner of the solid (the toe of a beach)
the gap between two edges' layers is filled by particles on the arc of radius (k + 1/2) l0
about the vertex, about l0 apart; a candidate closer than (k + 1/2 - 0.3) l0 to another edge
(behind a salient corner, or through a thin body) is dropped, and of two candidates closer
than 0.65 l0 the shallower (the earlier) is kept. A lattice-aligned box is thereby exactly the
lattice block a tank's corner is. The first ``wall_layers`` layers are wall particles (PPE
unknowns), the rest dummies. No staircase: every layer follows the edge within l0 / 2.

A *panel* is one segment of layer 0: the particle that carries its pressure, the segment's
length s (m, the outline length it represents per metre of width), its outward normal and the
vector from the particle to the segment's midpoint (the face point), (l0/2) n on a straight
edge. Panels whose face touches another solid (a body standing on the bed, a face against the
end wall) are not wetted and are left out.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = [
    "Panels",
    "bed_height",
    "crossing",
    "face_probes",
    "interior_probes",
    "outline_particles",
    "point_in_polygon",
    "polygon",
    "polygon_area",
    "polygons_overlap",
    "segment_distance",
    "simple_polygon_problem",
    "thinnest",
]

_DROP = 0.3  # l0: a candidate nearer another edge than (k + 1/2 - _DROP) l0 is dropped
_MERGE = 0.65  # l0: of two candidates nearer than this, the first is kept


@dataclass(frozen=True)
class Panels:
    """Face panels of M segments in G groups (bodies, or the flume's bed and walls).

    ``index`` (M,) int: the particle carrying the segment's pressure; ``length`` (M,) m;
    ``normal`` (M, 2) outward unit normals (into the fluid); ``offset`` (M, 2) m from that
    particle to the segment's midpoint; ``group`` (M,) int in [0, G); ``names`` (G,) and
    ``reference`` (G, 2) m: the point each group's moment is taken about.
    """

    index: np.ndarray
    length: np.ndarray
    normal: np.ndarray
    offset: np.ndarray
    group: np.ndarray
    names: tuple[str, ...]
    reference: np.ndarray

    @property
    def n_groups(self) -> int:
        return len(self.names)

    @staticmethod
    def empty(names: tuple[str, ...] = (), reference: np.ndarray | None = None) -> Panels:
        ref = np.zeros((len(names), 2)) if reference is None else reference
        return Panels(np.zeros(0, np.int64), np.zeros(0), np.zeros((0, 2)), np.zeros((0, 2)),
                      np.zeros(0, np.int64), names, ref)


# -- plane geometry -------------------------------------------------------------------------------
def polygon(points) -> np.ndarray:
    """A body's points [[x, z], ...] as its polygon (P, 2) m, a closing repeat of the first
    point (exactly equal, after at least 3 others) dropped: the outline closes by itself."""
    p = np.asarray(points, float)
    return p[:-1] if len(p) > 3 and np.array_equal(p[0], p[-1]) else p


def polygon_area(points: np.ndarray) -> float:
    """Signed area (m^2) of the closed polygon ``points`` (P, 2): > 0 counter-clockwise."""
    x, z = points[:, 0], points[:, 1]
    return 0.5 * float(np.sum(x * np.roll(z, -1) - np.roll(x, -1) * z))


def _orient(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Twice the signed area of the triangles (a, b, c); broadcasting over leading axes."""
    return ((b[..., 0] - a[..., 0]) * (c[..., 1] - a[..., 1])
            - (b[..., 1] - a[..., 1]) * (c[..., 0] - a[..., 0]))


def crossing(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray,
             touching: bool = False, eps: float = 1e-12) -> bool:
    """Whether the segments a-b and c-d (each (2,) m) cross; ``touching`` also counts a common
    point (an end on the other segment, collinear overlap)."""
    scale = max(np.abs(np.stack([a, b, c, d])).max(), 1.0) ** 2
    tol = eps * scale
    o1, o2 = _orient(a, b, c), _orient(a, b, d)
    o3, o4 = _orient(c, d, a), _orient(c, d, b)
    if ((o1 > tol and o2 < -tol) or (o1 < -tol and o2 > tol)) and (
            (o3 > tol and o4 < -tol) or (o3 < -tol and o4 > tol)):
        return True
    if not touching:
        return False

    def on(p, q, r, o):  # r on segment p-q, given orient(p, q, r) = o
        return abs(o) <= tol and (min(p[0], q[0]) - 1e-12 <= r[0] <= max(p[0], q[0]) + 1e-12
                                  and min(p[1], q[1]) - 1e-12 <= r[1] <= max(p[1], q[1]) + 1e-12)

    return on(a, b, c, o1) or on(a, b, d, o2) or on(c, d, a, o3) or on(c, d, b, o4)


def simple_polygon_problem(points: np.ndarray, min_edge: float) -> str | None:
    """Why ``points`` (P, 2) is not a simple polygon with edges of at least ``min_edge`` m (the
    outline closes from the last point to the first), or None when it is."""
    p = len(points)
    if p < 3:
        return f"{p} points; a polygon needs at least 3"
    edges = [(points[i], points[(i + 1) % p]) for i in range(p)]
    for a, b in edges:
        if np.hypot(*(b - a)) < min_edge:
            return (f"the edge from {a.tolist()} to {b.tolist()} is {np.hypot(*(b - a)):.4g} m "
                    f"long, under {min_edge:.4g} m (one particle spacing)")
    for i in range(p):
        for j in range(i + 1, p):
            adjacent = j == i + 1 or (i == 0 and j == p - 1)
            (a, b), (c, d) = edges[i], edges[j]
            if adjacent:
                # Adjacent edges share one vertex; they must not fold back onto each other.
                u, w = (b - a, d - c) if j == i + 1 else (a - b, c - d)
                cos = float(u @ w) / (np.hypot(*u) * np.hypot(*w))
                if abs(_orient(a, b, d if j == i + 1 else c)) <= 1e-12 and cos < 0:
                    return (f"the edges at {(b if j == i + 1 else a).tolist()} fold back onto "
                            "each other")
                continue
            if crossing(a, b, c, d, touching=True):
                return (f"the edges {a.tolist()}-{b.tolist()} and {c.tolist()}-{d.tolist()} "
                        "cross or touch (not a simple polygon)")
    if abs(polygon_area(points)) < 0.5 * min_edge**2:
        return "its area is zero (collinear points)"
    return None


def interior_probes(points: np.ndarray, eps: float = 1e-6) -> np.ndarray:
    """Points (P, 2) just inside the simple polygon ``points`` (P, 2): each edge's midpoint moved
    ``eps`` m along its inward normal (an overlap test that a shared edge does not trigger)."""
    p = points if polygon_area(points) > 0 else points[::-1]
    d = np.roll(p, -1, axis=0) - p
    n_in = np.stack([-d[:, 1], d[:, 0]], axis=1) / np.hypot(d[:, 0], d[:, 1])[:, None]
    return p + 0.5 * d + eps * n_in


def polygons_overlap(p: np.ndarray, q: np.ndarray) -> bool:
    """Whether the simple polygons ``p`` and ``q`` ((P, 2), (Q, 2) m) share interior area:
    their edges cross, or a point just inside one lies inside the other. Touching (a common
    vertex or edge) is not an overlap."""
    for i in range(len(p)):
        for j in range(len(q)):
            if crossing(p[i], p[(i + 1) % len(p)], q[j], q[(j + 1) % len(q)]):
                return True
    return bool(point_in_polygon(interior_probes(p), q).any()
                or point_in_polygon(interior_probes(q), p).any())


def point_in_polygon(q: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Whether each point of ``q`` (N, 2) lies strictly inside the polygon ``points`` (P, 2)
    (even-odd rule; points on the outline count as outside up to rounding)."""
    x, z = q[:, 0:1], q[:, 1:2]
    a, b = points, np.roll(points, -1, axis=0)
    up = (a[:, 1] <= z) != (b[:, 1] <= z)
    with np.errstate(divide="ignore", invalid="ignore"):
        xc = a[:, 0] + (z - a[:, 1]) * (b[:, 0] - a[:, 0]) / (b[:, 1] - a[:, 1])
    return (np.sum(up & (x < xc), axis=1) % 2) == 1


def segment_distance(q: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance (m) from each point of ``q`` (N, 2) to each segment a-b ((E, 2) each): (N, E)."""
    ab = b - a
    den = np.maximum(np.sum(ab * ab, axis=1), 1e-300)
    t = np.clip(np.einsum("nek,ek->ne", q[:, None, :] - a[None], ab) / den, 0.0, 1.0)
    foot = a[None] + t[..., None] * ab[None]
    return np.hypot(*(q[:, None, :] - foot).transpose(2, 0, 1))


def bed_height(profile: np.ndarray, x: np.ndarray) -> np.ndarray:
    """The bed's height z_b (m) at ``x`` (N,) m from the profile (P, 2) of increasing x (linear
    between points, constant beyond the ends)."""
    return np.interp(x, profile[:, 0], profile[:, 1])


def face_probes(points, n: int, l0: float, length: float, height: float,
                bed: np.ndarray | None, others: list[np.ndarray]) -> list[tuple[str, tuple]]:
    """Pressure probe points on a body's wetted faces: ``n`` per edge, at (i + 1/2) / n of edge
    j (from the body's point j to point j + 1, the order given, the last edge closing to the
    first point), named ``e{j}.{i}``, each on the face itself (the probe's kernel then spans
    the fluid in front of the face and the wall particles behind it, as a point on the
    flume's end wall does). A point is wetted when the point l0/2 in front of it (along the
    outward normal) lies inside the tank (0, length) x (0, height), above the bed profile
    ``bed`` (P, 2) if given, and outside each polygon of ``others``; a face against the bed,
    the end wall or another body carries no probe. Returns [(name, (x, z))]."""
    p = polygon(points)
    sign = 1.0 if polygon_area(p) > 0 else -1.0  # outward normal of a counter-clockwise edge
    out: list[tuple[str, tuple]] = []
    for j in range(len(p)):
        a, b = p[j], p[(j + 1) % len(p)]
        t = b - a
        normal = sign * np.array([t[1], -t[0]]) / np.hypot(*t)
        for i in range(n):
            q = a + (i + 0.5) / n * t
            front = q + 0.5 * l0 * normal
            wet = 0.0 < front[0] < length and 0.0 < front[1] < height
            if wet and bed is not None:
                wet = front[1] > float(bed_height(bed, front[:1])[0])
            if wet and any(point_in_polygon(front[None], o)[0] for o in others):
                wet = False
            if wet:
                out.append((f"e{j}.{i}", (float(q[0]), float(q[1]))))
    return out


def thinnest(points) -> tuple[float, int]:
    """The body's thickness (m) where it is thinnest and the edge it is measured from: from each
    edge's midpoint, the distance along the inward normal to the nearest other edge (the
    chord through the body); (inf, -1) when no chord meets an edge (not for a closed
    polygon)."""
    p = polygon(points)
    sign = 1.0 if polygon_area(p) > 0 else -1.0
    a, b = p, np.roll(p, -1, axis=0)
    best, where = np.inf, -1
    for j in range(len(p)):
        t = b[j] - a[j]
        m = 0.5 * (a[j] + b[j])
        d = -sign * np.array([t[1], -t[0]]) / np.hypot(*t)  # inward
        for k in range(len(p)):
            if k == j:
                continue
            e = b[k] - a[k]
            den = d[0] * (-e[1]) + d[1] * e[0]  # det([d, -e])
            if abs(den) < 1e-14:
                continue
            r = a[k] - m
            s_ray = (r[0] * (-e[1]) + r[1] * e[0]) / den
            u = (d[0] * r[1] - d[1] * r[0]) / den
            if s_ray > 1e-12 and -1e-12 <= u <= 1.0 + 1e-12 and s_ray < best:
                best, where = float(s_ray), j
    return best, where


# -- particles along an outline ------------------------------------------------------------------
def outline_particles(vertices: np.ndarray, closed: bool, l0: float, layers: int,
                      inside) -> tuple[np.ndarray, np.ndarray, dict]:
    """Particles behind the outline ``vertices`` (V, 2), solid on its left (module docstring).

    ``closed``: a polygon (the last vertex joins the first) or an open chain (the bed).
    ``inside(q)`` -> (N,) bool says which candidate points (N, 2) lie in the solid. Returns the
    positions (N, 2) m, their layer (N,) int (0 nearest the face), and the layer-0 segments
    ``{"keep": (S,) index into the positions of the particle carrying each segment, "mid":
    (S, 2) m midpoints, "normal": (S, 2), "length": (S,) m}``.
    """
    from scipy.spatial import cKDTree

    v = np.asarray(vertices, float)
    a = v if closed else v[:-1]
    b = np.roll(v, -1, axis=0) if closed else v[1:]
    d = b - a
    ln = np.hypot(d[:, 0], d[:, 1])
    t = d / ln[:, None]
    n_out = np.stack([t[:, 1], -t[:, 0]], axis=1)  # right of the direction: the fluid side
    m = np.maximum(1, np.round(ln / l0)).astype(int)
    s = ln / m
    seg_edge = np.repeat(np.arange(len(a)), m)
    seg_j = np.concatenate([np.arange(k) for k in m])
    mid = a[seg_edge] + t[seg_edge] * ((seg_j + 0.5) * s[seg_edge])[:, None]
    # Re-entrant vertices (right turns with the solid on the left): arcs fill the gap.
    arcs = []
    n_vert = len(v)
    for iv in range(n_vert):
        if closed:
            e_in, e_out = (iv - 1) % len(a), iv
        else:
            if iv == 0 or iv == n_vert - 1:
                continue
            e_in, e_out = iv - 1, iv
        cross = t[e_in, 0] * t[e_out, 1] - t[e_in, 1] * t[e_out, 0]
        if cross < -1e-9:
            ang0 = np.arctan2(-n_out[e_in, 1], -n_out[e_in, 0])
            theta = np.arccos(np.clip(t[e_in] @ t[e_out], -1.0, 1.0))
            arcs.append((v[iv], ang0, -theta))  # the inward normal turns clockwise
    pos_all, layer_all, src_all = [], [], []
    for k in range(layers):
        dk = (k + 0.5) * l0
        cand = [mid - dk * n_out[seg_edge]]
        src = [np.arange(len(mid))]
        for centre, ang0, dtheta in arcs:
            n_arc = int(round(abs(dtheta) * dk / l0))
            if n_arc == 0:
                continue
            ang = ang0 + dtheta * (np.arange(n_arc) + 0.5) / n_arc
            cand.append(centre + dk * np.stack([np.cos(ang), np.sin(ang)], axis=1))
            src.append(np.full(n_arc, -1))
        q = np.concatenate(cand)
        sq = np.concatenate(src)
        dist = segment_distance(q, a, b).min(axis=1)
        ok = inside(q) & (dist >= dk - _DROP * l0)
        pos_all.append(q[ok])
        layer_all.append(np.full(int(ok.sum()), k))
        src_all.append(sq[ok])
    pos = np.concatenate(pos_all) if pos_all else np.zeros((0, 2))
    layer = np.concatenate(layer_all) if layer_all else np.zeros(0, int)
    src = np.concatenate(src_all) if src_all else np.zeros(0, int)
    # Merge near-duplicates, the shallower (earlier) first.
    tree = cKDTree(pos)
    kept = np.ones(len(pos), bool)
    for i, j in sorted(tree.query_pairs(_MERGE * l0)):
        if kept[i] and kept[j]:
            kept[j] = False
    new_index = np.cumsum(kept) - 1
    # Each layer-0 segment is carried by its own candidate or, where that was dropped or
    # merged, by the nearest kept particle of layer 0.
    seg_pos = mid - 0.5 * l0 * n_out[seg_edge]
    l0_kept = np.nonzero(kept & (layer == 0))[0]
    if len(l0_kept) == 0:
        raise ValueError("an outline without layer-0 particles (thinner than l0/2?)")
    carrier = l0_kept[cKDTree(pos[l0_kept]).query(seg_pos)[1]]
    own = np.full(len(mid), -1)
    first = src[: len(layer_all[0])] if layer_all else np.zeros(0, int)
    own_idx = np.nonzero(first >= 0)[0]
    own[first[own_idx]] = own_idx
    use_own = (own >= 0) & kept[np.maximum(own, 0)]
    carrier = np.where(use_own, own, carrier)
    segments = {"keep": new_index[carrier], "mid": mid, "normal": n_out[seg_edge],
                "length": s[seg_edge]}
    return pos[kept], layer[kept], segments
