"""Driver: a forced neighbour-list overflow gives the same result as ample capacity; a blow-up
stops with an error naming the step, the time and the particle count."""

import jax.numpy as jnp
import numpy as np
import pytest

from jaxmps.simulate import SimulationError
from jaxmps.step import default_params


@pytest.mark.slow
def test_forced_overflow_reallocates_and_matches(small_tank_runner):
    ample = small_tank_runner.run(duration=0.3)
    tiny = small_tank_runner.run(duration=0.3, initial_capacity=4)
    assert ample.reallocations == 0
    assert tiny.reallocations >= 1
    a, b = np.asarray(ample.state.position), np.asarray(tiny.state.position)
    # Same pairs, same physics; only the padding differs, so float32 round-off at most.
    assert np.abs(a - b).max() <= 1e-5 * np.abs(a).max()
    # Pressures come from CG solves to a relative residual of 1e-5 whose float32 iterations
    # depend on the summation order: agreement to 1e-3 relative is that tolerance, not physics.
    assert np.allclose(ample.probe_pressure, tiny.probe_pressure, rtol=1e-3)


def test_blow_up_names_step_time_and_count(small_tank_runner, small_tank_scene):
    params = default_params(small_tank_scene).replace(delta=jnp.asarray(500.0, jnp.float32))
    with pytest.raises(SimulationError, match=r"step \d+ \(t = [0-9.]+ s\): \d+ particle"):
        small_tank_runner.run(params, duration=0.5)
