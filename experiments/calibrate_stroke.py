"""Calibrate the paddle stroke by gradient descent: from stroke_gain = 0.8, fit the mean wave
height at a gauge of the ``small_flume`` scene to its design height (0.06 m), at most 10
optimiser iterations, then check the fitted gain with an independent forward run of the driver
(the zero-crossing height the command line reports).

The residual is log H - log H_target in u = log stroke_gain, minimised by Gauss-Newton
(jaxmps.calibrate.calibrate_stroke: the height's derivative in forward mode, truncated to the
last 1 s by default; a step that raises the loss is halved). Every evaluation, rejected steps
included, counts as an iteration. Writes experiments/results/calibrate_stroke.json with the
iteration history (loss, stroke_gain, height, gradient, accepted, wall time) and
calibrate_stroke.png.

    python experiments/calibrate_stroke.py [--set key=value ...] [--gauge 0.6]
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
from _common import RESULTS, machine, write_json  # noqa: E402

from jaxmps import load_scene, metrics  # noqa: E402
from jaxmps.analysis import window  # noqa: E402
from jaxmps.calibrate import (  # noqa: E402
    calibrate_stroke,
    harmonic_height,
    height_window,
    wave_height,
)
from jaxmps.scene import parse_override  # noqa: E402
from jaxmps.simulate import Runner  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--set", dest="sets", action="append", default=[])
    ap.add_argument("--gauge", type=float, default=0.6)
    ap.add_argument("--start-gain", type=float, default=0.8)
    ap.add_argument("--iterations", type=int, default=10)
    ap.add_argument("--tol", type=float, default=0.005)
    ap.add_argument("--height", default="harmonic", choices=["harmonic", "max_min"])
    ap.add_argument("--truncate", type=float, default=1.0,
                    help="truncated back-propagation horizon (s); 0 for the exact gradient")
    args = ap.parse_args()
    scene = load_scene("small_flume", dict(parse_override(s) for s in args.sets))
    if scene["solver.dtype"] == "float64":
        jax.config.update("jax_enable_x64", True)
    target = scene["wave.height"]

    def show(row):
        a = row["aux"]
        print(f"it {row['iteration']:2d} gain {row['params']['stroke_gain']:.5f} "
              f"H {a['height']:.5f} ({100 * a['height_error']:+.2f} %) loss {row['loss']:.3e} "
              f"dL/dg {row['grad']['stroke_gain']:+.3e} "
              f"{'accepted' if row['accepted'] else 'rejected'} {row['wall_s']:.0f} s",
              flush=True)

    t0 = time.perf_counter()
    res = calibrate_stroke(scene, args.gauge, target, start_gain=args.start_gain,
                           iterations=args.iterations, tol=args.tol, progress=show,
                           truncate=args.truncate or None, height=args.height)
    wall = time.perf_counter() - t0
    g = list(scene["gauges.x"]).index(args.gauge)

    # Independent check: the driver (not the rollout) at the start and the fitted gain.
    checks = {}
    for label, p in (("start", res.history[0]["params"]["stroke_gain"]),
                     ("fitted", float(res.params.stroke_gain))):
        gain = jnp.asarray(p, jnp.asarray(res.params.delta).dtype)
        run = Runner(scene).run(res.params.replace(stroke_gain=gain))
        t, eta = run.gauge_t, run.gauge_eta[:, g]
        w0, w1 = window(scene, args.gauge, float(t[-1]))
        m = metrics.window_mask(t, w0, w1)
        zc = metrics.mean_wave_height(t[m], eta[m])
        n_waves = int(metrics.zero_down_crossing_heights(t[m], eta[m]).size)
        # The calibration's own estimator on the driver's series (its t = 0 row dropped).
        hw = height_window(scene, args.gauge)
        mm = float(wave_height(jnp.asarray(eta[1:]), *hw))
        h1 = float(harmonic_height(jnp.asarray(eta[1:]), *hw))
        checks[label] = {"stroke_gain": p, "height_zero_crossing": zc,
                         "height_error": (zc - target) / target if np.isfinite(zc) else None,
                         "zero_crossing_waves": n_waves, "height_max_min": mm,
                         "height_max_min_error": (mm - target) / target,
                         "height_harmonic": h1, "height_harmonic_error": (h1 - target) / target,
                         "window": [w0, w1]}
    last = [r for r in res.history if r["accepted"]][-1]  # the fitted point
    out = {
        "scene": "small_flume", "overrides": args.sets, "gauge_x": args.gauge,
        "target_height": target, "start_gain": args.start_gain, "tol": args.tol,
        "truncate_s": args.truncate or None, "dtype": scene["solver.dtype"],
        "height_estimator": args.height, "duration_s": scene["time.duration"],
        "fitted_gain": float(res.params.stroke_gain), "converged": res.converged,
        "iterations": res.history[-1]["iteration"], "final_height": last["aux"]["height"],
        "final_height_error": last["aux"]["height_error"],
        "acceptance": "within 1 % of the target height in at most 10 iterations",
        "within_1_percent": abs(last["aux"]["height_error"]) <= 0.01
        and last["iteration"] <= 10,
        "driver_check": checks, "history": res.history, "capacity": res.capacity,
        "wall_time_s": wall, "machine": machine(),
        "command": "python " + " ".join(sys.argv),
    }
    write_json("calibrate_stroke.json", out)
    plot(out, RESULTS / "calibrate_stroke.png")


def plot(out: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    h = out["history"]
    fig, ax = plt.subplots(1, 2, figsize=(9, 3.4))
    for ok, style, label in ((True, "o-", "accepted"), (False, "x", "rejected (halved)")):
        rows = [r for r in h if r["accepted"] == ok]
        if not rows:
            continue
        it = [r["iteration"] for r in rows]
        ax[0].plot(it, [r["params"]["stroke_gain"] for r in rows], style, label=label)
        ax[1].plot(it, [100 * r["aux"]["height_error"] for r in rows], style, label=label)
    ax[0].set(xlabel="iteration", ylabel="stroke_gain", title="paddle stroke gain")
    ax[0].legend()
    ax[1].axhspan(-1, 1, color="0.9", label="within 1 %")
    ax[1].set(xlabel="iteration", ylabel="height error (%)",
              title=f"wave height at x = {out['gauge_x']} m")
    ax[1].legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
