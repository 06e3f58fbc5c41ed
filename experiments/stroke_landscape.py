"""The stroke calibration's loss landscape: the wave height at the calibration gauge(s) against
stroke_gain, forward runs only, on a fine grid of gains around the fitted value.

``experiments/calibrate_stroke.py`` fits the first-harmonic height 2 |a1| at one gauge of
``small_flume`` (float64, 7.2 s) and found it rough: 6 % between gains 0.3 % apart. This
script measures that roughness directly, in one jitted, vmapped batch of forward runs
(``jaxmps.batch.batch_rollout``), for every gauge of the scene, for the mean over the gauges
and for the incident height of a three-gauge separation
(``jaxmps.metrics.reflection_three_gauge`` on the first three), so that an estimator can be
chosen by its noise: for each estimator the JSON gives the heights, the relative residual about
a straight-line fit of log H in log g (the noise a calibration step sees) and the slope
d log H / d log g (1 for a height proportional to the stroke); per gauge also the first-harmonic
height of each period of the window, so that the noise of a longer or shorter window can be read
off one run.
Writes experiments/results/stroke_landscape/NAME.json.

    python experiments/stroke_landscape.py [--set key=value ...] [--gains 1.25 1.26 ...]
        [--gauges 0.45 0.6 0.75 0.9 1.2] [--name stroke_landscape]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import jax

jax.config.update("jax_enable_x64", True)

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import write_result  # noqa: E402

from jaxmps import load_scene, metrics, wavetheory  # noqa: E402
from jaxmps.batch import batch_params, batch_rollout  # noqa: E402
from jaxmps.calibrate import harmonic_height, height_window, wave_height  # noqa: E402
from jaxmps.scene import parse_override  # noqa: E402
from jaxmps.step import default_params  # noqa: E402

# calibrate_stroke.json's settings.
BASE = {"solver.dtype": "float64", "solver.cg_tol": 1e-10, "solver.cg_maxiter": 2000,
        "time.duration": 7.2}


def roughness(gains: np.ndarray, heights: np.ndarray) -> dict:
    """Straight-line fit of log H against log g: slope and the residual's RMS and max (relative
    heights)."""
    x, y = np.log(gains), np.log(heights)
    slope, icpt = np.polyfit(x, y, 1)
    res = y - (slope * x + icpt)
    return {"slope_dlogH_dlogg": float(slope), "residual_rms": float(np.sqrt(np.mean(res**2))),
            "residual_max": float(np.max(np.abs(res)))}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--set", dest="sets", action="append", default=[])
    ap.add_argument("--gains", type=float, nargs="+",
                    default=[1.2500, 1.2525, 1.2550, 1.2575, 1.2600, 1.2625])
    ap.add_argument("--gauges", type=float, nargs="+", default=[0.45, 0.6, 0.75, 0.9, 1.2],
                    help="gauge x (m); the first three also give the incident height")
    ap.add_argument("--name", default="stroke_landscape")
    args = ap.parse_args()
    over = dict(BASE)
    over["gauges.x"] = args.gauges
    over.update(dict(parse_override(s) for s in args.sets))
    scene = load_scene("small_flume", over)
    gains = np.asarray(args.gains, np.float64)
    params = batch_params(default_params(scene), stroke_gain=gains)
    t0 = time.perf_counter()
    eta = np.asarray(batch_rollout(scene, params))  # (B, T, G)
    wall = time.perf_counter() - t0
    target = scene["wave.height"]
    per_gauge = []
    h1_all = []
    for gi, x in enumerate(scene["gauges.x"]):
        first, per, periods = height_window(scene, x)
        h1 = np.asarray([float(harmonic_height(e[:, gi], first, per, periods)) for e in eta])
        hm = np.asarray([float(wave_height(e[:, gi], first, per, periods)) for e in eta])
        # Per period, so the window's length can be weighed: (gains, periods).
        h1_per = np.asarray([[float(harmonic_height(e[:, gi], first + j * per, per, 1))
                              for j in range(periods)] for e in eta])
        h1_all.append(h1)
        per_gauge.append({"x": x, "window_samples": [first, first + per * periods],
                          "periods": periods, "height_harmonic": h1.tolist(),
                          "height_max_min": hm.tolist(),
                          "height_harmonic_per_period": h1_per.tolist(),
                          "harmonic": roughness(gains, h1), "max_min": roughness(gains, hm)})
        print(f"x = {x} m ({periods} periods): 2|a1| " + " ".join(f"{h:.5f}" for h in h1)
              + f"  rough rms {per_gauge[-1]['harmonic']['residual_rms']:.4f}")
    mean = np.mean(np.asarray(h1_all), axis=0)
    mean_fig = {"height_harmonic": mean.tolist(), "harmonic": roughness(gains, mean)}
    print("mean of the gauges: " + " ".join(f"{h:.5f}" for h in mean)
          + f"  rough rms {mean_fig['harmonic']['residual_rms']:.4f}")
    # Incident height from the first three gauges (Mansard & Funke least squares at the
    # fundamental, linear k), over the window of the farthest of them.
    xs3 = np.asarray(scene["gauges.x"][:3])
    first, per, periods = height_window(scene, float(xs3.max()))
    period = scene["wave.period"]
    t = (np.arange(eta.shape[1]) + 1) * scene["gauges.interval"]
    sl = slice(first, first + per * periods)
    k = wavetheory.wavenumber(period, scene["flume.depth"], g=scene["physics.g"])
    omega = 2 * np.pi / period
    inc, kr = [], []
    for e in eta:
        r = metrics.reflection_three_gauge(t[sl], e[sl, :3].T, xs3, k, omega)
        inc.append(2 * r["a_incident"])
        kr.append(r["Kr"])
    inc = np.asarray(inc)
    incident_fig = {"gauges_x": xs3.tolist(), "window_samples": [first, first + per * periods],
                    "height_incident": inc.tolist(), "reflection": kr,
                    "harmonic": roughness(gains, inc)}
    print(f"incident (x = {xs3.tolist()}): " + " ".join(f"{h:.5f}" for h in inc)
          + f"  rough rms {incident_fig['harmonic']['residual_rms']:.4f}; Kr "
          + " ".join(f"{v:.3f}" for v in kr))
    write_result("stroke_landscape", args.name, {
        "scene_name": "small_flume", "overrides": over, "target_height": target,
        "gains": gains.tolist(), "gauges": per_gauge, "mean_over_gauges": mean_fig,
        "incident_three_gauge": incident_fig,
        "wall_time_s": wall}, scene=scene)


if __name__ == "__main__":
    main()
