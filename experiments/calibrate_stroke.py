"""Calibrate the paddle stroke by gradient descent: from stroke_gain = 0.8, fit the mean wave
height at a gauge of the ``small_flume`` scene to its design height (0.06 m), at most 10
optimiser iterations, then check the fitted gain with an independent forward run of the driver
(the zero-crossing height the command line reports).

The residual is log H - log H_target in u = log stroke_gain, minimised by Gauss-Newton
(jaxmps.calibrate.calibrate_stroke: the height's derivative in forward mode, truncated to the
last 1 s by default; a step that raises the loss is halved). Every evaluation, rejected steps
included, counts as an iteration. Writes experiments/results/calibrate_stroke/NAME.json with the
iteration history (loss, stroke_gain, height, gradient, accepted, wall time) and NAME.png.

``--members K`` fits the mean height of an ensemble of K vmapped runs at gains spread over
+-``--spread`` (relative, in log; default 0.05) about the fitted gain, because one run's height
on this coarse scene is a draw with a scatter of about 3 % (``experiments/stroke_landscape.py``).
The check then adds an independent ensemble at the fitted gain: K - 1 members at the midpoints
of the fit's grid, so none of them is a member the fit saw; its mean and standard error say
whether the typical wave at the fitted gain meets the target. ``--height incident`` fits the
incident height separated by the ``--array`` gauges (Mansard & Funke), added to the scene's
gauges.

    python experiments/calibrate_stroke.py [--set key=value ...] [--gauge 0.6]
        [--members 6 --spread 0.05] [--height incident --array 0.45 0.6 0.75] [--name NAME]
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
from _common import result_path, write_result  # noqa: E402

from jaxmps import load_scene, metrics  # noqa: E402
from jaxmps.analysis import window  # noqa: E402
from jaxmps.batch import batch_params, batch_rollout  # noqa: E402
from jaxmps.calibrate import calibrate_stroke, member_factors  # noqa: E402
from jaxmps.estimators import (  # noqa: E402
    harmonic_height,
    height_window,
    incident_height,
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
    ap.add_argument("--height", default="harmonic", choices=["harmonic", "max_min", "incident"])
    ap.add_argument("--array", type=float, nargs="+", default=[0.45, 0.6, 0.75],
                    help="gauges of the incident separation (m), with --height incident")
    ap.add_argument("--members", type=int, default=1)
    ap.add_argument("--spread", type=float, default=0.05,
                    help="members' gain spread, in log (the recorded run used 0.01)")
    ap.add_argument("--capacity", type=int, default=None)
    ap.add_argument("--truncate", type=float, default=1.0,
                    help="truncated back-propagation horizon (s); 0 for the exact gradient")
    ap.add_argument("--name", default="calibrate_stroke")
    args = ap.parse_args()
    over = dict(parse_override(s) for s in args.sets)
    if args.height == "incident":
        base = load_scene("small_flume", over)
        over["gauges.x"] = sorted(set(base["gauges.x"]) | set(args.array) | {args.gauge})
    scene = load_scene("small_flume", over)
    if scene["solver.dtype"] == "float64":
        jax.config.update("jax_enable_x64", True)
    target = scene["wave.height"]
    fit_gauge = args.array if args.height == "incident" else args.gauge

    def show(row):
        a = row["aux"]
        print(f"it {row['iteration']:2d} gain {row['params']['stroke_gain']:.5f} "
              f"H {a['height']:.5f} ({100 * a['height_error']:+.2f} % "
              f"+- {100 * a['height_se']:.2f}) loss {row['loss']:.3e} "
              f"dL/dg {row['grad']['stroke_gain']:+.3e} "
              f"{'accepted' if row['accepted'] else 'rejected'} {row['wall_s']:.0f} s",
              flush=True)

    t0 = time.perf_counter()
    res = calibrate_stroke(scene, fit_gauge, target, start_gain=args.start_gain,
                           iterations=args.iterations, tol=args.tol, progress=show,
                           truncate=args.truncate or None, height=args.height,
                           members=args.members, spread=args.spread, capacity=args.capacity)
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
    if args.members > 1:
        checks["ensemble"] = ensemble_check(scene, args, res, target, g)
    last = [r for r in res.history if r["accepted"]][-1]  # the fitted point
    out = {
        "scene_name": "small_flume", "overrides": args.sets, "gauges_x": list(scene["gauges.x"]),
        "gauge_x": args.gauge,
        "members": args.members, "spread": args.spread,
        "array": args.array if args.height == "incident" else None,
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
        "wall_time_s": wall,
    }
    write_result("calibrate_stroke", args.name, out, scene=scene)
    plot(out, result_path("calibrate_stroke", args.name, ".png"))


def ensemble_check(scene, args, res, target: float, g: int) -> dict:
    """An ensemble at the fitted gain that the fit never saw: the midpoints of its grid."""
    grid = np.log(member_factors(args.members, args.spread))
    factors = np.exp(0.5 * (grid[1:] + grid[:-1]))
    gain = float(res.params.stroke_gain)
    p = batch_params(res.params, stroke_gain=gain * factors)
    eta = np.asarray(batch_rollout(scene, p, capacity=res.capacity))  # (B, T, G)
    x = scene["gauges.x"][g]
    first, per, periods = height_window(scene, x)
    h1 = np.asarray([float(harmonic_height(jnp.asarray(e[:, g]), first, per, periods))
                     for e in eta])
    hm = np.asarray([float(wave_height(jnp.asarray(e[:, g]), first, per, periods))
                     for e in eta])
    out = {"stroke_gains": (gain * factors).tolist(), "gauge_x": x,
           "height_harmonic": h1.tolist(), "height_max_min": hm.tolist()}
    est = {"harmonic": h1, "max_min": hm}
    if args.height == "incident":
        xs = list(scene["gauges.x"])
        idx = [xs.index(v) for v in args.array]
        win = height_window(scene, max(args.array))
        k = scene.compile().wave.case.k  # at the simulated depth, as calibrate_stroke
        hi = np.asarray([float(incident_height(jnp.asarray(e[:, idx]), args.array, k, *win))
                         for e in eta])
        out["height_incident"] = hi.tolist()
        est["incident"] = hi
    for name, h in est.items():
        mean, sd = float(np.mean(h)), float(np.std(h, ddof=1))
        out[f"{name}_mean_error"] = mean / target - 1
        out[f"{name}_se"] = sd / np.sqrt(h.size) / mean
        out[f"{name}_sd"] = sd / mean
        print(f"check ensemble ({h.size} members), {name}: {100 * (mean / target - 1):+.2f} % "
              f"+- {100 * out[f'{name}_se']:.2f} % (se; members' sd {100 * sd / mean:.1f} %)",
              flush=True)
    return out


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
    what = (f"incident height ({min(out['array'])}-{max(out['array'])} m)"
            if out.get("height_estimator") == "incident"
            else f"wave height at x = {out['gauge_x']} m")
    if out.get("members", 1) > 1:
        what += f", mean of {out['members']}"
        chk = out["driver_check"].get("ensemble")
        key = out["height_estimator"]  # the check's keys use the estimators' names
        if chk is not None:
            ax[1].errorbar([h[-1]["iteration"] + 1], [100 * chk[f"{key}_mean_error"]],
                           yerr=[100 * chk[f"{key}_se"]], fmt="s", color="k", capsize=3,
                           label="independent check +- se")
    ax[1].set(xlabel="iteration", ylabel="height error (%)", title=what)
    ax[1].legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
