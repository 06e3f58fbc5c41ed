"""Free surface in a still tank: exactly the top fluid row is flagged (plus the wall particles
above the water, which are Dirichlet too), initially and throughout a 3 s run at rest."""

import jax.numpy as jnp
import numpy as np
import pytest

from jaxmps import operators as ops
from jaxmps.geometry import Kind
from jaxmps.surface import free_surface


def test_initial_lattice_flags_only_top_row(small_tank_runner):
    m = small_tank_runner.model
    pos = jnp.asarray(m.particles.position)
    nbrs = m.plan.allocate(pos)
    w = ops.weight(ops.pair_geometry(pos, nbrs.idx), m.re_n)
    surf, n = free_surface(w, jnp.asarray(m.pressure_np), m.n0_n, m.count0)
    surf = np.asarray(surf)
    fluid = m.kind == Kind.FLUID
    z = m.particles.position[:, 1]
    top = fluid & (z > z[fluid].max() - 0.5 * m.particles.l0)
    assert (surf[fluid] == top[fluid]).all()
    # Walls: flagged only above the water (their neighbourhoods lack the fluid side).
    walls = m.kind == Kind.WALL
    depth = m.scene["tank.depth"]
    assert not surf[walls & (z < depth - 2 * m.particles.l0)].any()
    x, l0 = m.particles.position[:, 0], m.particles.l0
    inner_layer = (x > -l0) & (x < m.particles.length + l0)  # the wall layer touching water
    high = walls & (z > depth + 2 * l0) & inner_layer
    assert high.sum() >= 2 and surf[high].all()


@pytest.mark.slow
def test_surface_count_stays_the_top_row_at_rest(small_tank_run, small_tank_scene):
    d = small_tank_run.diagnostics
    top_row = round(small_tank_scene["tank.length"] / small_tank_scene.l0)
    late = d["n_surface"][len(d["n_surface"]) // 3:]
    # Settling rearranges a handful of particles at the corners: +-10 % of the row.
    assert late.min() >= 0.9 * top_row and late.max() <= 1.1 * top_row
