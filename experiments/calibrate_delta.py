"""Recover a known artificial-viscosity coefficient delta by gradient descent.

A synthetic reference run of the ``small_flume`` scene at delta_true = 0.005 gives the gauge
series (T, G); the calibration starts 2x off (delta = 0.01, and 0.0025 with --start) and fits
delta to that series by the normalised least-squares misfit (jaxmps.calibrate.calibrate_delta:
Gauss-Newton with the series' forward-mode derivative, a step that raises the misfit halved)
until the Gauss-Newton step is below 0.1 % of delta. Writes
experiments/results/calibrate_delta/calibrate_delta.json with the iteration history.

Float64 with a tight CG tolerance over a 1 s horizon, because the misfit must be smooth in
delta at the scale of the fit: measured on this scene (one-off probes; the same study as a
script is experiments/horizon_smoothness.py), a relative change of 1e-6 in delta moves the
float32 series by 0.14 % at 1 s (CG tolerance and float32 round-off), while float64
responds linearly from 1e-6 to 1e-1 at 1 s; at 4 s even float64 is no longer linear at 1e-4.

    python experiments/calibrate_delta.py [--start 0.01] [--duration 1.0]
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
from jaxmps.calibrate import calibrate_delta  # noqa: E402
from jaxmps.rollout import make_rollout  # noqa: E402
from jaxmps.simulate import Runner  # noqa: E402
from jaxmps.step import default_params  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--true", type=float, default=0.005, help="delta of the reference run")
    ap.add_argument("--start", type=float, nargs="+", default=[0.01, 0.0025])
    ap.add_argument("--duration", type=float, default=1.0, help="horizon (s)")
    ap.add_argument("--iterations", type=int, default=15)
    args = ap.parse_args()
    scene = load_scene("small_flume", {"time.duration": args.duration,
                                       "solver.dtype": "float64", "solver.cg_tol": 1e-12,
                                       "solver.cg_maxiter": 3000})
    p_true = default_params(scene, jnp.float64).replace(delta=jnp.float64(args.true))
    capacity = int(Runner(scene).run(p_true).capacity * 1.25) + 2
    reference = jax.jit(make_rollout(scene, capacity))(p_true)
    runs = []
    for start in args.start:
        def show(row, start=start):
            print(f"start {start}: it {row['iteration']:2d} delta {row['params']['delta']:.6f} "
                  f"misfit {row['aux']['misfit']:.3e} dL/ddelta {row['grad']['delta']:+.3e} "
                  f"{row['wall_s']:.0f} s", flush=True)

        t0 = time.perf_counter()
        res = calibrate_delta(scene, reference, start_delta=start, params0=p_true,
                              iterations=args.iterations, capacity=capacity, progress=show)
        fitted = float(res.params.delta)
        runs.append({"start_delta": start, "fitted_delta": fitted,
                     "relative_error": (fitted - args.true) / args.true,
                     "within_5_percent": abs(fitted - args.true) <= 0.05 * args.true,
                     "converged": res.converged, "iterations": res.history[-1]["iteration"],
                     "wall_time_s": time.perf_counter() - t0, "history": res.history})
    write_result("calibrate_delta", "calibrate_delta", {
        "scene_name": "small_flume", "duration_s": args.duration, "dtype": "float64",
        "cg_tol": 1e-12, "true_delta": args.true, "gauges_x": list(scene["gauges.x"]),
        "samples": int(reference.shape[0]), "particles": Runner(scene).model.n,
        "runs": runs, "acceptance": "recover delta within 5 % starting 2x off"},
        scene=scene)


if __name__ == "__main__":
    main()
