"""Batches: vmap over 8 parameter sets equals 8 single runs, the batch-wide neighbour rebuild,
and the sharded batch (4 forced host devices, in a subprocess) equals the unsharded one."""

import json
import os
import subprocess
import sys
import textwrap

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxmps import load_scene
from jaxmps.batch import batch_params, batch_rollout, batch_size
from jaxmps.neighbors import make_plan
from jaxmps.rollout import make_rollout
from jaxmps.simulate import Runner
from jaxmps.step import default_params

SHORT = {"time.duration": 0.2}


@pytest.mark.slow
def test_vmap_over_8_params_equals_8_single_runs():
    scene = load_scene("small_flume", SHORT)
    p0 = default_params(scene)
    capacity = Runner(scene).run(p0.replace(stroke_gain=jnp.float32(1.3))).capacity + 8
    run = make_rollout(scene, capacity)
    gains = np.linspace(0.6, 1.3, 8)
    deltas = np.linspace(0.0025, 0.01, 8)
    batch = batch_params(p0, stroke_gain=gains, delta=deltas)
    assert batch_size(batch) == 8
    etas = np.asarray(batch_rollout(scene, batch, capacity=capacity))
    assert etas.shape == (8, 10, 2)
    single_run = jax.jit(run)
    for k in range(8):
        single = np.asarray(single_run(jax.tree_util.tree_map(lambda x, k=k: x[k], batch)))
        # eta is a float32 column reading (about the depth, 0.3 m) minus its initial value;
        # batched and single runs may order float32 sums differently, so agreement is judged
        # against that reading: 1e-5 of it, the float32 bound.
        assert np.abs(etas[k] - single).max() <= 1e-5 * scene.water_depth, k
    # The members really differ (a test of batching, not of one repeated run).
    assert np.abs(etas[0] - etas[-1]).max() > 1e-4


def test_batch_rebuilds_together_only_when_a_member_needs_it():
    rng = np.random.default_rng(0)
    pos = rng.uniform(0.1, 0.9, size=(64, 2))
    plan = make_plan(0.08, 0.02, (0.0, 0.0, 1.0, 1.0), np.ones(64, bool))
    nb = plan.allocate(pos)
    batch_pos = jnp.stack([jnp.asarray(pos), jnp.asarray(pos)])
    batch_nb = jax.tree_util.tree_map(lambda x: jnp.stack([x, x]), nb)

    def upd(p, n):
        return plan.update(p, n, jnp.asarray(0.0), 1e-3)

    # No member moved: no rebuild, the reference positions stay.
    out, need = jax.vmap(upd)(batch_pos, batch_nb)
    assert not bool(need.any())
    assert np.array_equal(np.asarray(out.reference_position),
                          np.asarray(batch_nb.reference_position))
    # Member 1 moved beyond skin/2: both members rebuild (reference = their current positions).
    moved = batch_pos.at[1, 0, 0].add(0.015)
    out, need = jax.vmap(upd)(moved, batch_nb)
    assert need.tolist() == [False, True]
    ref = np.asarray(out.reference_position) + plan.origin
    assert np.allclose(ref[0], pos) and np.allclose(ref[1], np.asarray(moved[1]))
    # The rebuilt list holds the pairs of a fresh allocation at the moved positions.
    fresh = plan.allocate(moved[1])
    for a, b in zip(np.asarray(out.idx[1]), np.asarray(fresh.idx), strict=True):
        assert set(a[a < 64].tolist()) == set(b[b < 64].tolist())


SHARDED = textwrap.dedent("""
    import json, os
    import jax, jax.numpy as jnp, numpy as np
    from jaxmps import load_scene
    from jaxmps.batch import batch_params, batch_rollout
    from jaxmps.simulate import Runner
    from jaxmps.step import default_params
    assert len(jax.devices()) == 4, jax.devices()
    scene = load_scene("small_flume", {"time.duration": 0.1})
    p0 = default_params(scene)
    cap = Runner(scene).run(p0.replace(stroke_gain=jnp.float32(1.2))).capacity + 8
    batch = batch_params(p0, stroke_gain=np.linspace(0.7, 1.2, 6))
    a = np.asarray(batch_rollout(scene, batch, capacity=cap))
    b = batch_rollout(scene, batch, capacity=cap, devices=jax.devices())
    shards = len(b.sharding.device_set) if hasattr(b, "sharding") else 0
    print(json.dumps({"max_diff": float(np.abs(a - np.asarray(b)).max()),
                      "shape": list(np.asarray(b).shape), "devices": shards,
                      "scale": float(np.abs(a).max())}))
""")


@pytest.mark.slow
def test_sharded_batch_equals_unsharded(tmp_path):
    env = dict(os.environ, XLA_FLAGS="--xla_force_host_platform_device_count=4",
               JAX_PLATFORMS="cpu")
    out = subprocess.run([sys.executable, "-c", SHARDED], capture_output=True, text=True,
                         env=env, cwd=tmp_path, timeout=600)
    assert out.returncode == 0, out.stderr[-3000:]
    res = json.loads(out.stdout.strip().splitlines()[-1])
    assert res["shape"] == [6, 5, 2]  # padded to 8 members for 4 devices, trimmed back to 6
    assert res["devices"] == 4, res  # the result really is spread over the 4 host devices
    assert res["scale"] > 1e-5
    # Same float32 bound as the vmap test: 1e-5 of the 0.3 m column reading.
    assert res["max_diff"] <= 1e-5 * 0.3, res


def test_batch_params_errors():
    scene = load_scene("small_flume", SHORT)
    p0 = default_params(scene)
    with pytest.raises(ValueError, match="stroke"):
        batch_params(p0, strok_gain=[1.0])
    with pytest.raises(ValueError, match="lengths"):
        batch_params(p0, stroke_gain=[1.0, 2.0], delta=[0.01])
    with pytest.raises(ValueError, match="shape"):
        batch_size(p0)
