"""State and Params: the two pytrees that flow through a step.

``State`` holds what changes every step; ``Params`` holds the few traced numbers that can be
differentiated or batched. Both are frozen dataclasses registered as pytrees. Units SI.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import jax
from jax import Array

__all__ = ["AbsorptionState", "State", "Params", "Diagnostics", "flatten_state",
           "unflatten_state"]


def _register(cls):
    names = [f.name for f in fields(cls)]
    jax.tree_util.register_dataclass(cls, data_fields=names, meta_fields=[])
    return cls


@_register
@dataclass(frozen=True)
class AbsorptionState:
    """The piston's active absorption (:class:`jaxmps.wavemaker.ActiveAbsorption`): the
    correction's displacement ``x_c`` () m and velocity ``u_c`` () m/s; ring buffers over the
    last period (M = T / dt steps) of the incoming wave's estimate ``eta_in`` (M,) m and of
    the correction ``x_hist`` (M,) m."""

    x_c: Array
    u_c: Array
    eta_in: Array
    x_hist: Array


@_register
@dataclass(frozen=True)
class State:
    """One time level k.

    position (N, 2) m; velocity (N, 2) m/s; pressure, pressure_prev (N,) Pa at levels k and
    k-1 (the CG's warm start extrapolates from both); n_prev (N,) number density at
    level k-1 (the PPE source's radius; level k is recomputed from the positions); time () s;
    step () int32; paddle: the paddle's :class:`AbsorptionState`, or None when the scene has
    no active absorption (a component a scene lacks has no state).
    """

    position: Array
    velocity: Array
    pressure: Array
    pressure_prev: Array
    n_prev: Array
    time: Array
    step: Array
    paddle: AbsorptionState | None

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


def _path_name(path) -> str:
    return "/".join(str(getattr(k, "name", getattr(k, "key", k))) for k in path)


def flatten_state(state: State) -> dict[str, Array]:
    """The state's leaves by their pytree path (``position``, ``paddle/x_c``, ...): what a
    checkpoint stores, so a new state field needs no edit in the writer or the driver."""
    leaves, _ = jax.tree_util.tree_flatten_with_path(state)
    return {_path_name(path): leaf for path, leaf in leaves}


def unflatten_state(template: State, flat: dict[str, Array]) -> State:
    """A state shaped like ``template`` from :func:`flatten_state`'s names. A checkpoint of an
    older layout is read too: ``paddle`` as one flat vector [x_c, u_c, eta_in, x_hist] (files
    written before the state was nested), or empty/absent when there is no absorption."""
    flat = dict(flat)
    old = flat.pop("paddle", None)
    if old is not None and template.paddle is not None:
        m = template.paddle.eta_in.shape[0]
        if old.shape != (2 + 2 * m,):
            raise ValueError(f"checkpoint: paddle state {old.shape} does not fit the scene's "
                             f"({2 + 2 * m},) (wavemaker.absorption)")
        flat.update({"paddle/x_c": old[0], "paddle/u_c": old[1],
                     "paddle/eta_in": old[2:2 + m], "paddle/x_hist": old[2 + m:]})
    elif old is not None and old.size:
        raise ValueError(f"checkpoint: a paddle state {old.shape} for a scene without "
                         "wavemaker.absorption")
    leaves, treedef = jax.tree_util.tree_flatten_with_path(template)
    names = [_path_name(path) for path, _ in leaves]
    missing = [n for n in names if n not in flat]
    extra = [n for n in flat if n not in names]
    if missing or extra:
        raise ValueError(f"checkpoint: state fields {sorted(flat)} do not fit the scene's "
                         f"{names} (missing {missing}, unexpected {extra})")
    return jax.tree_util.tree_unflatten(treedef, [flat[n] for n in names])
