"""A small square lattice with a brute-force dense neighbour array (for operator tests)."""

from __future__ import annotations

import numpy as np


def lattice(nx: int = 13, nz: int = 13, l0: float = 0.01) -> np.ndarray:
    i, j = np.meshgrid(np.arange(nx), np.arange(nz), indexing="ij")
    return np.stack([i.ravel() * l0, j.ravel() * l0], axis=1).astype(np.float64)


def dense_neighbours(pos: np.ndarray, cutoff: float) -> np.ndarray:
    n = len(pos)
    d = np.linalg.norm(pos[:, None] - pos[None], axis=-1)
    rows = [np.nonzero((d[i] < cutoff) & (np.arange(n) != i))[0] for i in range(n)]
    k = max(len(r) for r in rows)
    idx = np.full((n, k), n, np.int32)
    for i, r in enumerate(rows):
        idx[i, : len(r)] = r
    return idx
