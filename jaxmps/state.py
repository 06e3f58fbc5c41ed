"""State and Params: the two pytrees that flow through a step.

``State`` holds what changes every step; ``Params`` holds the few traced numbers that can be
differentiated or batched. Both are frozen dataclasses registered as pytrees. Units SI.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import jax
from jax import Array

__all__ = ["State", "Params", "Diagnostics"]


def _register(cls):
    names = [f.name for f in fields(cls)]
    jax.tree_util.register_dataclass(cls, data_fields=names, meta_fields=[])
    return cls


@_register
@dataclass(frozen=True)
class State:
    """One time level k.

    position (N, 2) m; velocity (N, 2) m/s; pressure, pressure_prev (N,) Pa at levels k and
    k-1 (the CG's warm start extrapolates from both); n_prev (N,) number density at
    level k-1 (the PPE source's radius; level k is recomputed from the positions); time () s;
    step () int32; paddle (P,): the paddle's active absorption state (X_c m, U_c m/s, then
    the last period of the incoming wave's estimate and of X_c, m; P = 2 + 2 T/dt), or (0,)
    when the scene has none.
    """

    position: Array
    velocity: Array
    pressure: Array
    pressure_prev: Array
    n_prev: Array
    time: Array
    step: Array
    paddle: Array

    def replace(self, **kw) -> State:
        return State(**{f.name: kw.get(f.name, getattr(self, f.name)) for f in fields(self)})


@_register
@dataclass(frozen=True)
class Params:
    """Traced parameters: ``delta`` (artificial viscosity, -) and ``stroke_gain`` (-).

    ``stroke_gain`` multiplies the theoretical first-harmonic paddle stroke (the second
    harmonic scales with its square, as Madsen's term scales with H^2); it is unused in scenes
    without a wavemaker.
    """

    delta: Array
    stroke_gain: Array

    def replace(self, **kw) -> Params:
        return Params(**{f.name: kw.get(f.name, getattr(self, f.name)) for f in fields(self)})


@_register
@dataclass(frozen=True)
class Diagnostics:
    """Per-step diagnostics: CG iterations, the true relative residual |b - A x| / |b| at exit
    and whether the solve converged (stopped below solver.cg_tol, not at cg_maxiter), surface
    count, rebuilt flag,
    max fluid speed (m/s), min fluid pair distance (m), count of bad (non-finite or escaped)
    particles, the active absorption's paddle correction X_c (m; None, so not recorded,
    without one)."""

    cg_iterations: Array
    cg_residual: Array
    cg_converged: Array
    n_surface: Array
    rebuilt: Array
    max_speed: Array
    min_distance: Array
    n_bad: Array
    paddle_offset: Array
