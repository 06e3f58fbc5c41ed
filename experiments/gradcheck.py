"""Gradient check: d loss / d stroke_gain and d loss / d delta by reverse mode against central
finite differences, in float64, on a small flume (3 m x 0.3 m, l0 = 0.03 m, about 1.5k
particles), at 100 steps (the acceptance horizon) and longer horizons (reported).

loss = 1e4 sum_t sum_g eta(t, g)^2 over the gauge series. Central differences at two relative
steps (1e-4, the headline, and 1e-6): where they disagree with each other the loss is no
longer smooth at that scale (see experiments/horizon_smoothness.py), and no gradient can match
them. Writes experiments/results/gradcheck/gradcheck.json with the step sizes used.

    python experiments/gradcheck.py [--steps 100 1000 3000] [--name gradcheck]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import jax

jax.config.update("jax_enable_x64", True)

import jax.numpy as jnp  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import write_result  # noqa: E402

from jaxmps import load_scene  # noqa: E402
from jaxmps.rollout import make_rollout  # noqa: E402
from jaxmps.simulate import Runner  # noqa: E402
from jaxmps.step import default_params  # noqa: E402

# The seed case with the settings these tests/results were recorded with (c = 100 m/s).
SEED = "stokes2_seed_literal"

SMALL_FLUME = {
    "flume.length": 3.0, "flume.depth": 0.3, "flume.height": 0.5, "wave.height": 0.04,
    "wave.period": 1.0, "wave.ramp_periods": 0.5, "absorber.length": 1.0,
    "gauges.x": [0.6, 1.2], "gauges.interval": 0.01, "particles.spacing": 0.03,
    "time.dt": 0.002, "output.frame_interval": 0.0, "solver.dtype": "float64",
    "solver.cg_tol": 1e-13, "solver.cg_maxiter": 3000,
    "solver.adjoint_tol": 1e-13,  # the adjoint at cg_tol too: this checks the gradient itself
}


def check(steps: int, h: list[float]) -> dict:
    scene = load_scene(SEED, {**SMALL_FLUME, "time.duration": steps * 0.002})
    p0 = default_params(scene, jnp.float64)
    capacity = Runner(scene).run(p0).capacity + 8
    run = jax.jit(make_rollout(scene, capacity))

    def loss(p):
        return jnp.sum(run(p) ** 2) * 1e4

    t0 = time.perf_counter()
    val, g = jax.jit(jax.value_and_grad(loss))(p0)
    t_grad = time.perf_counter() - t0
    out = {"steps": steps, "loss": float(val), "grad_wall_s": t_grad, "params": {}}
    for name in ("stroke_gain", "delta"):
        v0 = float(getattr(p0, name))
        ad = float(getattr(g, name))

        def f(v, name=name):
            return float(loss(p0.replace(**{name: jnp.asarray(v, jnp.float64)})))

        row = {"autodiff": ad, "value": v0, "fd": []}
        for rel in h:
            step = rel * abs(v0)
            fd = (f(v0 + step) - f(v0 - step)) / (2 * step)
            row["fd"].append({"relative_step": rel, "step": step, "finite_difference": fd,
                              "rel_error": abs(ad - fd) / max(abs(fd), 1e-300)})
        # The headline figure: the first (acceptance) step size.
        row["finite_difference"] = row["fd"][0]["finite_difference"]
        row["fd_step"] = row["fd"][0]["step"]
        row["rel_error"] = row["fd"][0]["rel_error"]
        out["params"][name] = row
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, nargs="+", default=[100, 1000, 3000])
    ap.add_argument("--name", default="gradcheck", help="the JSON's stem in results/gradcheck/")
    ap.add_argument("--h", type=float, nargs="+", default=[1e-4, 1e-6],
                    help="relative finite-difference steps (the first is the headline)")
    args = ap.parse_args()
    rows = []
    for s in args.steps:
        r = check(s, args.h)
        rows.append(r)
        print(s, {k: [f"{x['rel_error']:.2e}" for x in v["fd"]]
                  for k, v in r["params"].items()}, flush=True)
    write_result("gradcheck", args.name, {
        "runs": rows, "particles_scene": SMALL_FLUME,
        "acceptance": "rel_error <= 1e-3 at 100 steps"},
        scene={f"steps_{s}": load_scene(SEED, {**SMALL_FLUME, "time.duration": s * 0.002})
               for s in args.steps})


if __name__ == "__main__":
    main()
