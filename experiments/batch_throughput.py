"""Batched against sequential rollouts, and the neighbour-rebuild plan under vmap.

For the ``small_flume`` scene (float32) and B = 8 stroke gains (0.8-1.2): the wall time of 8
sequential jitted rollouts, of one ``jax.jit(jax.vmap(rollout))`` over the 8 with the
batch-wide rebuild decision of :mod:`jaxmps.neighbors` (the default), and of the same vmap with
jax-md's plain update (its ``lax.cond`` becomes a select under vmap: every member rebuilds every
step). Also the number of rebuilds each way, the agreement of the batched gauges with the
single runs, and (``--devices N``, a separate process with N forced host devices) the sharded
batch. Each timing is the fastest of ``--repeat`` calls after a compile call.

Writes experiments/results/batch_throughput/batch_throughput.json.

    python experiments/batch_throughput.py [--duration 1.0] [--devices 4]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import write_result  # noqa: E402

from jaxmps import load_scene  # noqa: E402
from jaxmps.batch import batch_params, batch_rollout  # noqa: E402
from jaxmps.rollout import make_rollout  # noqa: E402
from jaxmps.simulate import Runner  # noqa: E402
from jaxmps.step import default_params, make_model  # noqa: E402
from jaxmps.trajectory import trajectory  # noqa: E402


def best(f, repeat: int) -> float:
    jax.block_until_ready(f())
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        jax.block_until_ready(f())
        times.append(time.perf_counter() - t)
    return min(times)


def plain_update_model(scene):
    """The model with jax-md's own update (no batch-wide decision): the naive vmap."""
    m = make_model(scene)
    plan = m.plan

    def maybe(need, shifted, nbrs):
        ref = jnp.where(need, nbrs.reference_position + 1e6, nbrs.reference_position)
        return plan.fns.update(shifted, nbrs.set(reference_position=ref))

    return replace(m, plan=replace(plan, maybe_rebuild=maybe))


def rebuild_counter(scene, model, capacity: int):
    """A jitted ``batch -> rebuilds``: the steps at which any member's list was rebuilt (its
    reference positions changed). One compile per batch shape."""
    step = model.make_step()
    nbrs0 = model.plan.allocate(jnp.asarray(model.particles.position, model.dtype),
                                extra_capacity=max(0, capacity - 1))
    n = int(round(scene["time.duration"] / model.dt))

    run = trajectory(step, lambda s: (), n, 1)

    def member(p):
        s = model.initial_state(p, nbrs=nbrs0)
        _, (_, d) = run((s, nbrs0), p)
        return d.rebuilt.reshape(-1)  # the step's own flag: the list was rebuilt

    counted = jax.jit(jax.vmap(member))
    return lambda batch: int(np.asarray(counted(batch)).any(axis=0).sum())


SHARDED = r"""
import json, sys, time
import jax, numpy as np
from jaxmps import load_scene
from jaxmps.batch import batch_params, batch_rollout
from jaxmps.step import default_params
duration, cap, repeat = float(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3])
scene = load_scene("small_flume", {"time.duration": duration})
batch = batch_params(default_params(scene), stroke_gain=np.linspace(0.8, 1.2, 8))
f = lambda devs: batch_rollout(scene, batch, capacity=cap, devices=devs)
a = np.asarray(f(None)); b = np.asarray(f(jax.devices()))
ts = {}
for name, devs in (("unsharded", None), ("sharded", jax.devices())):
    f(devs); t = []
    for _ in range(repeat):
        t0 = time.perf_counter(); f(devs).block_until_ready(); t.append(time.perf_counter() - t0)
    ts[name] = min(t)
print(json.dumps({"devices": len(jax.devices()), "max_diff": float(np.abs(a - b).max()),
                  **{k + "_s": v for k, v in ts.items()}}))
"""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=1.0)
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--devices", type=int, default=4)
    args = ap.parse_args()
    scene = load_scene("small_flume", {"time.duration": args.duration})
    p0 = default_params(scene)
    gains = np.linspace(0.8, 1.2, 8)
    batch = batch_params(p0, stroke_gain=gains)
    cap = int(Runner(scene).run(p0.replace(stroke_gain=jnp.float32(1.2))).capacity * 1.25) + 2
    run = jax.jit(make_rollout(scene, cap))
    members = [jax.tree_util.tree_map(lambda x, k=k: x[k], batch) for k in range(8)]
    t_seq = best(lambda: [run(p) for p in members], args.repeat)
    vm = jax.jit(jax.vmap(make_rollout(scene, cap)))
    t_vmap = best(lambda: vm(batch), args.repeat)
    naive = jax.jit(jax.vmap(make_rollout(scene, cap, model=plain_update_model(scene))))
    t_naive = best(lambda: naive(batch), args.repeat)
    singles = np.stack([np.asarray(run(p)) for p in members])
    batched = np.asarray(batch_rollout(scene, batch, capacity=cap))
    model = make_model(scene)
    count = rebuild_counter(scene, model, cap)
    shared = count(batch)
    per_member = [count(jax.tree_util.tree_map(lambda x, k=k: x[k:k + 1], batch))
                  for k in range(8)]
    naive_count = rebuild_counter(scene, plain_update_model(scene), cap)(batch)
    n = make_model(scene).n
    steps = int(round(args.duration / scene["time.dt"]))
    out = {
        "scene_name": "small_flume", "duration_s": args.duration, "steps": steps, "particles": n,
        "batch": 8, "stroke_gains": gains, "capacity": cap,
        "sequential_s": t_seq, "vmap_shared_rebuild_s": t_vmap, "vmap_plain_update_s": t_naive,
        "speedup_vmap_vs_sequential": t_seq / t_vmap,
        "speedup_shared_vs_plain": t_naive / t_vmap,
        "particle_steps_per_s": {"sequential": 8 * n * steps / t_seq,
                                 "vmap": 8 * n * steps / t_vmap},
        "rebuilds": {"batch_shared": shared, "members_alone": per_member,
                     "plain_update_under_vmap": naive_count},
        "max_diff_batched_vs_single_m": float(np.abs(batched - singles).max()),
    }
    print(json.dumps({k: v for k, v in out.items() if k != "stroke_gains"}, indent=1,
                     default=float), flush=True)
    if args.devices > 1:
        env = dict(os.environ, XLA_FLAGS=f"--xla_force_host_platform_device_count="
                                         f"{args.devices}")
        res = subprocess.run([sys.executable, "-c", SHARDED, str(args.duration), str(cap),
                              str(args.repeat)], capture_output=True, text=True, env=env)
        if res.returncode != 0:
            raise SystemExit(res.stderr[-3000:])
        out["sharded"] = json.loads(res.stdout.strip().splitlines()[-1])
        out["sharded"]["note"] = ("forced host devices share the same 2 cores: this checks "
                                  "sharding, it cannot speed up")
    write_result("batch_throughput", "batch_throughput", out, scene=scene)


if __name__ == "__main__":
    main()
