"""particles.jitter / particles.seed: seeded random offsets of the fluid's initial positions
(the ensemble members of the quality harness's scatter measurement, experiments/quality.py)."""

import numpy as np
import pytest

from jaxmps import load_scene
from jaxmps.geometry import Kind, build
from jaxmps.scene import SceneError


def _particles(**over):
    return build(load_scene("hydrostatic", over).compile().geometry)


def test_zero_jitter_is_the_lattice_and_jitter_moves_only_the_fluid_within_its_bound():
    base = _particles()
    jit = _particles(**{"particles.jitter": 1e-2, "particles.seed": 3})
    assert np.array_equal(base.kind, jit.kind)
    l0 = base.l0
    d = jit.position - base.position
    fluid = base.kind == Kind.FLUID
    assert np.all(d[~fluid] == 0.0)
    assert np.all(np.abs(d[fluid]) <= 1e-2 * l0 * (1 + 1e-9))
    assert np.abs(d[fluid]).max() > 0.5e-2 * l0  # uniform in [-a, a]: some near the bound
    # the lattice itself: spacings of l0 (x from the left wall's inner face, z = 0 at the bed)
    xs = np.unique(np.round(base.position[fluid, 0] / l0, 6))
    assert np.allclose(np.diff(xs), 1.0)


def test_the_seed_decides_the_offsets():
    a = _particles(**{"particles.jitter": 1e-4, "particles.seed": 1}).position
    b = _particles(**{"particles.jitter": 1e-4, "particles.seed": 1}).position
    c = _particles(**{"particles.jitter": 1e-4, "particles.seed": 2}).position
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)


@pytest.mark.parametrize("over, needle", [
    ({"particles.jitter": 0.5}, "particles.jitter: 0.5"),
    ({"particles.jitter": -1e-4}, "particles.jitter: -0.0001"),
    ({"particles.seed": -1}, "particles.seed: -1"),
])
def test_bad_jitter_names_the_key(over, needle):
    with pytest.raises(SceneError) as exc:
        load_scene("hydrostatic", over)
    assert needle in str(exc.value)
