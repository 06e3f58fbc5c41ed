"""Kernel: the MPS weight function and the lattice constants n0 and lambda0.

Owns w(r) = re/r - 1 (0 < r < re) and the reference constants of the initial square lattice.
Radii are given in units of l0 (``re_over_l0``); the returned constants are dimensionless
(n0) or in l0^2 (lambda0). Nothing here depends on a scene.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["KernelConstants", "lattice_constants", "weight_np"]


def weight_np(r: np.ndarray, re: float) -> np.ndarray:
    """MPS weight re/r - 1 for 0 < r < re, else 0 (numpy, for set-up and tests)."""
    r = np.asarray(r, dtype=np.float64)
    out = np.zeros_like(r)
    m = (r > 0) & (r < re)
    out[m] = re / r[m] - 1.0
    return out


@dataclass(frozen=True)
class KernelConstants:
    """Lattice constants for one radius (re in l0): n0, lambda0 (l0^2), neighbour count N0."""

    re: float
    n0: float
    lambda0: float
    count: int

    @property
    def lap_coef(self) -> float:
        """2d/(lambda0 n0) in units of 1/l0^2 (d = 2)."""
        return 4.0 / (self.lambda0 * self.n0)


def lattice_constants(re_over_l0: float) -> KernelConstants:
    """n0, lambda0 and N0 around one interior particle of the full square lattice of spacing 1."""
    m = int(np.ceil(re_over_l0)) + 1
    i, j = np.meshgrid(np.arange(-m, m + 1), np.arange(-m, m + 1), indexing="ij")
    r = np.hypot(i, j).ravel().astype(np.float64)
    w = weight_np(r, re_over_l0)
    n0 = float(w.sum())
    lambda0 = float((r**2 * w).sum() / w.sum())
    return KernelConstants(float(re_over_l0), n0, lambda0, int((w > 0).sum()))
