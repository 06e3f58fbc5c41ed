"""Cost and memory of reverse mode through a rollout, against the horizon.

For the ``small_flume`` scene (float32) at 1,000, 2,000 and 4,000 steps and each checkpoint
plan of :func:`jaxmps.rollout.make_rollout` (``levels`` 1 or 2, ``save_pressure`` on or off):
the wall time of the jitted forward rollout and of ``jax.value_and_grad`` of a loss on it (each
compiled ahead of time, then timed on a second call, alternating forward and gradient ``--repeat``
times and keeping the fastest of each, because the machine is shared), their ratio, XLA's
buffer assignment of the gradient program (``memory_analysis``: temporary plus argument and
output bytes, the peak device memory XLA plans) and the process's peak resident memory. Each
configuration runs in its own process so that the peak resident memory is its own.
``--adjoint TOL:SYM,...`` repeats every configuration for each adjoint CG setting
(``solver.adjoint_tol``, ``solver.adjoint_symmetric`` 0/1; ``default`` = the scene's), e.g.
``--adjoint 1e-5:0,default`` compares the former adjoint (transposed matvec, 1e-5) with the
default one (forward matvec, 1e-4).

Writes experiments/results/grad_cost/NAME.json.

    python experiments/grad_cost.py [--steps 1000 2000 4000]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import write_result  # noqa: E402

CONFIGS = [(1, False), (1, True), (2, True), (2, False)]

ONE = r"""
import json, resource, sys, time
import jax, jax.numpy as jnp
from jaxmps import load_scene
from jaxmps.rollout import make_rollout
from jaxmps.simulate import Runner
from jaxmps.step import default_params
steps, levels, save = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3] == "1"
over = {"time.duration": steps * 0.002}
if sys.argv[5] != "default":
    tol, sym = sys.argv[5].split(":")
    over.update({"solver.adjoint_tol": float(tol), "solver.adjoint_symmetric": sym == "1"})
scene = load_scene("small_flume", over)
p0 = default_params(scene)
cap = int(Runner(scene).run(p0).capacity * 1.25) + 2
run = make_rollout(scene, cap, levels=levels, save_pressure=save)
def loss(p):
    return jnp.sum(run(p) ** 2)
t = time.perf_counter(); fwd = jax.jit(run).lower(p0).compile(); c_f = time.perf_counter() - t
t = time.perf_counter(); grad = jax.jit(jax.value_and_grad(loss)).lower(p0).compile()
c_g = time.perf_counter() - t
ma = grad.memory_analysis()
fwd(p0).block_until_ready(); jax.block_until_ready(grad(p0))
tf, tg = [], []
for _ in range(int(sys.argv[4])):
    t = time.perf_counter(); fwd(p0).block_until_ready(); tf.append(time.perf_counter() - t)
    t = time.perf_counter(); jax.block_until_ready(grad(p0)); tg.append(time.perf_counter() - t)
v, g = grad(p0)
print(json.dumps({"steps": steps, "levels": levels, "save_pressure": save,
    "adjoint_tol": scene["solver.adjoint_tol"],
    "adjoint_symmetric": scene["solver.adjoint_symmetric"],
    "particles": Runner(scene).model.n, "capacity": cap,
    "forward_s": min(tf), "grad_s": min(tg), "ratio": min(tg) / min(tf),
    "forward_all_s": tf, "grad_all_s": tg, "compile_forward_s": c_f, "compile_grad_s": c_g,
    "xla_temp_bytes": ma.temp_size_in_bytes,
    "xla_total_bytes": ma.temp_size_in_bytes + ma.argument_size_in_bytes
                       + ma.output_size_in_bytes,
    "peak_rss_bytes": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024,
    "loss": float(v), "grad": {"delta": float(g.delta), "stroke_gain": float(g.stroke_gain)},
    "scene_toml": scene.to_toml()}))
"""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, nargs="+", default=[1000, 2000, 4000])
    ap.add_argument("--configs", default="all", help="'all' or e.g. '1:1,2:1' (levels:save)")
    ap.add_argument("--repeat", type=int, default=3, help="timed calls of each (fastest kept)")
    ap.add_argument("--adjoint", default="default",
                    help="adjoint CG settings 'TOL:SYM,...' or 'default' (the scene's)")
    ap.add_argument("--name", default="grad_cost",
                    help="JSON name in experiments/results/grad_cost")
    args = ap.parse_args()
    adjoints = args.adjoint.split(",")
    configs = CONFIGS if args.configs == "all" else [
        (int(a), b == "1") for a, b in (c.split(":") for c in args.configs.split(","))]
    rows, scenes = [], {}
    for steps in args.steps:
        for (levels, save), adj in ((c, a) for c in configs for a in adjoints):
            out = subprocess.run([sys.executable, "-c", ONE, str(steps), str(levels),
                                  "1" if save else "0", str(args.repeat), adj],
                                 capture_output=True, text=True)
            if out.returncode != 0:
                raise SystemExit(out.stderr[-3000:])
            row = json.loads(out.stdout.strip().splitlines()[-1])
            scenes[f"steps_{steps}_adjoint_{adj}"] = row.pop("scene_toml")
            rows.append(row)
            print(f"{steps} steps levels={levels} save_pressure={save} adjoint "
                  f"{row['adjoint_tol']:g}/{'sym' if row['adjoint_symmetric'] else 'transpose'}"
                  f": forward "
                  f"{row['forward_s']:.1f} s, grad {row['grad_s']:.1f} s, ratio "
                  f"{row['ratio']:.2f}, XLA {row['xla_total_bytes'] / 1e6:.0f} MB, RSS "
                  f"{row['peak_rss_bytes'] / 1e6:.0f} MB", flush=True)
    write_result("grad_cost", args.name, {
        "scene_name": "small_flume", "dtype": "float32", "rows": rows,
        "acceptance": "grad <= 4x forward; memory sub-linear in steps"}, scene=scenes)


if __name__ == "__main__":
    main()
