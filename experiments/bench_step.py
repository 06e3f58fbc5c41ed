"""Step benchmark: particle-steps/s, CG iterations per step and the time share of the
neighbour update, the PPE and the other operators, for a still tank of about 5k, 20k and 40k
particles in float32 and float64. Writes experiments/results/bench_step/NAME.json.

Time shares are measured by difference on the same compiled scan length: the full step; the
step with the CG capped at 0 iterations (the PPE's solve removed; its operator set-up stays in
"other"); and the neighbour update alone (with the observed rebuild frequency). Still tank,
l0 = 0.01 m, dt = 1 ms, 0.5 s of settled flow (after 0.2 s of warm-up), steps timed after
compilation. Numbers are for this machine only; compare ratios within one run.

    python experiments/bench_step.py [--sizes 5000 20000 40000] [--steps 200]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import write_result  # noqa: E402

from jaxmps import load_scene  # noqa: E402
from jaxmps.scene import resolve  # noqa: E402
from jaxmps.step import default_params, make_model  # noqa: E402


def tank_for(n_target: int, l0: float = 0.01) -> dict:
    # fluid ~ (L/l0)(h/l0), walls ~ 4 (L + 2 H)/l0 with L = 2 h.
    h = l0 * np.sqrt(n_target / 2.0) * 0.93
    # delta = 0.03 keeps delta c dt / l0 = 0.3 under the explicit limit at l0 = 0.01 m.
    return {"tank.length": round(2 * h, 3), "tank.depth": round(h, 3),
            "tank.height": round(1.1 * h, 3), "particles.spacing": l0, "probes.points": [],
            "output.frame_interval": 0.0, "physics.delta": 0.03}


def timed_scan(fn, carry, steps):
    run = jax.jit(lambda c: jax.lax.scan(fn, c, None, length=steps))
    out = run(carry)
    jax.block_until_ready(out)
    t0 = time.perf_counter()
    out = run(carry)
    jax.block_until_ready(out)
    return time.perf_counter() - t0, out


def stage_profile(model, params, state, nbrs, steps: int, rebuild_rate: float | None = None
                  ) -> dict:
    """Time shares of one step of ``model`` (``jaxmps.step.Model``) from ``state`` (and its
    neighbour list), by
    difference on compiled scans of ``steps`` steps: the full step; the step with the CG capped
    at one iteration (the solve removed, its set-up kept in "other"); the neighbour update alone,
    forced to rebuild at ``rebuild_rate`` (default: the rate the full scan saw). Also returns the
    steady particle-steps/s of the full scan (compilation excluded)."""
    step = model.make_step()

    def body(c, _):
        s, nb = c
        s, nb, d = step(s, params, nb)
        return (s, nb), d

    t_full, (_, d) = timed_scan(body, (state, nbrs), steps)
    if rebuild_rate is None:
        rebuild_rate = float(np.asarray(d.rebuilt).mean())
    step0 = make_model(resolve({**model.scene.values, "solver.cg_maxiter": 1})).make_step()

    def body0(c, _):
        s, nb = c
        s, nb, dd = step0(s, params, nb)
        return (s, nb), dd

    t_nocg, _ = timed_scan(body0, (state, nbrs), steps)
    vb = jnp.asarray(0.0, model.dtype)

    def upd(c, k):
        nb = c
        # Force rebuilds at the observed rate, plain updates otherwise.
        forced = nb.set(reference_position=nb.reference_position + jnp.where(
            k < rebuild_rate * steps, 1e6, 0.0))
        nb, _ = model.plan.update(state.position, forced, vb, model.dt)
        return nb, None

    run_u = jax.jit(lambda c: jax.lax.scan(upd, c, jnp.arange(steps)))
    jax.block_until_ready(run_u(nbrs))
    t0 = time.perf_counter()
    jax.block_until_ready(run_u(nbrs))
    t_nbr = time.perf_counter() - t0
    cg_it = float(np.asarray(d.cg_iterations).mean())
    t_ppe = max(t_full - t_nocg, 0.0)
    t_other = max(t_full - t_ppe - t_nbr, 0.0)
    return {
        "steps": steps, "wall_s": t_full, "particle_steps_per_s": model.n * steps / t_full,
        "cg_iterations_mean": cg_it, "rebuild_fraction": rebuild_rate,
        "neighbour_capacity": int(nbrs.idx.shape[1]),
        "share": {"neighbours": t_nbr / t_full, "ppe_cg": t_ppe / t_full,
                  "other": t_other / t_full},
        "ms_per_cg_iteration": 1e3 * t_ppe / steps / max(cg_it - 1, 1e-9),
    }


def bench(n_target: int, dtype: str, steps: int) -> dict:
    over = {**tank_for(n_target), "solver.dtype": dtype}
    scene = load_scene("hydrostatic", over)
    model = make_model(scene)
    params = default_params(scene)
    step = model.make_step()
    state = model.initial_state(params)
    nbrs = model.plan.allocate(state.position)

    def body(c, _):
        s, nb = c
        s, nb, d = step(s, params, nb)
        return (s, nb), d

    # Warm up 0.2 s so the flow is settled and the warm start realistic.
    _, ((state, nbrs), _) = timed_scan(body, (state, nbrs), 200)
    prof = stage_profile(model, params, state, nbrs, steps)
    return {"target": n_target, "particles": model.n, "fluid": int(model.fluid_np.sum()),
            "dtype": dtype, **prof}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[5000, 20000, 40000])
    ap.add_argument("--dtypes", nargs="+", default=["float32", "float64"])
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--name", default="bench_step.json")
    args = ap.parse_args()
    rows = []
    for dt in args.dtypes:
        for n in args.sizes:
            if dt == "float64":
                jax.config.update("jax_enable_x64", True)
            r = bench(n, dt, args.steps)
            rows.append(r)
            print(f"{dt} N={r['particles']:6d}: {r['particle_steps_per_s']:.3g} particle-steps/s, "
                  f"CG {r['cg_iterations_mean']:.1f}, shares {r['share']}")
    write_result("bench_step", args.name, {"runs": rows}, scene={
        f"{r['dtype']}_{r['target']}": load_scene("hydrostatic", {**tank_for(r["target"]),
                                                                 "solver.dtype": r["dtype"]})
        for r in rows})


if __name__ == "__main__":
    main()
