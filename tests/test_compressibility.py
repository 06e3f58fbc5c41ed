"""physics.compressibility_memory (theta): the PPE's weak-compressibility term alpha P / dt^2
acting on P - theta P^k. With the seed's form (theta = 0) the still water's equilibrium needs
a compressed lattice ((n - n0)/n0 = P / (rho c^2 Gamma dt^2)), so the uncompressed starting
lattice with its hydrostatic pressure is far from it: the first solve nearly drops the interior
pressure. With theta = 1 the hydrostatic start is (nearly) the PPE's fixed point. Coordinates:
the hydrostatic tank, x from the left wall's inner face, z = 0 at the bed."""

from __future__ import annotations

import jax
import numpy as np
import pytest

from jaxmps import load_scene
from jaxmps.scene import SceneError
from jaxmps.step import default_params, make_model


def _first_step_pressure_ratio(theta: float) -> float:
    """Mean over interior fluid particles (4 l0 from walls, bed and surface) of P after one
    step over the hydrostatic P it started from."""
    scene = load_scene("hydrostatic", {"physics.compressibility_memory": theta,
                                       "time.duration": 0.001})
    model = make_model(scene)
    params = default_params(scene)
    state = model.initial_state(params)
    nbrs = model.plan.allocate(state.position)
    new, _, diag = jax.jit(model.make_step())(state, params, nbrs)
    assert bool(diag.cg_converged)
    pos, l0 = np.asarray(model.particles.position), model.particles.l0
    depth = scene["tank.depth"]
    inner = (model.fluid_np & (pos[:, 0] > 4 * l0) & (pos[:, 0] < model.particles.length - 4 * l0)
             & (pos[:, 1] > 4 * l0) & (pos[:, 1] < depth - 4 * l0))
    return float(np.mean(np.asarray(new.pressure)[inner] / np.asarray(state.pressure)[inner]))


def test_the_seed_form_drops_the_hydrostatic_start_and_memory_keeps_it():
    seed = _first_step_pressure_ratio(0.0)
    memory = _first_step_pressure_ratio(1.0)
    assert seed < 0.1, seed  # the fluid starts almost in free fall (measured 0.03)
    assert memory > 0.85, memory  # measured 0.91


def test_the_default_is_the_seed_form_and_the_key_is_bounded():
    assert load_scene("hydrostatic").compile().physics.compressibility_memory == 0.0
    with pytest.raises(SceneError, match="physics.compressibility_memory"):
        load_scene("hydrostatic", {"physics.compressibility_memory": 1.5})
