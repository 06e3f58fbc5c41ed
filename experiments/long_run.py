"""Long run: the seed case for 60 s (30 periods), checking that nothing blows up and that the
wave height does not drift.

Runs a flume scene (default ``stokes2``; overrides with --set, e.g. a coarser spacing to fit the
machine) for ``--duration`` seconds and reports, per gauge, the mean zero-down-crossing height
over consecutive blocks of 5 periods from the start of the steady window
t0 = t_ramp + x/c_g + 2 T. The acceptance figure is at x = 4 m: the mean height over the last
5 periods within 5 % of the mean over the first steady 5 periods. A run that stops (non-finite
values, escaped particles) is recorded with the error and its time, not hidden. Writes
experiments/results/long_run/NAME.json and NAME.png (block heights against time, and the x = 4 m
record).

    python experiments/long_run.py [--set key=value ...] [--duration 60] [--name long_run]
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import save_figure, scene_parser, write_result  # noqa: E402

from jaxmps import load_scene, metrics, simulate  # noqa: E402
from jaxmps.analysis import score_gauges, wave_case, window  # noqa: E402
from jaxmps.scene import parse_override  # noqa: E402
from jaxmps.simulate import SimulationError  # noqa: E402

BLOCK_PERIODS = 5
TOLERANCE = 0.05  # the issue's: last 5 periods within 5 % of the first steady 5 at x = 4 m
REFLECTION_GAUGES = (6.0, 6.7, 7.5)  # three-gauge reflection, as in stokes2_seed.py


def block_heights(t: np.ndarray, eta: np.ndarray, t0: float, period: float) -> list[dict]:
    """Mean zero-down-crossing height (m) of each complete block of BLOCK_PERIODS periods from
    t0, and of the last BLOCK_PERIODS periods of the record (flagged ``last``)."""
    span = BLOCK_PERIODS * period
    out = []
    n = int((t[-1] - t0) // span)
    for b in range(n):
        a = t0 + b * span
        m = metrics.window_mask(t, a, a + span)
        out.append({"t0": a, "t1": a + span, "height": metrics.mean_wave_height(t[m], eta[m])})
    if n:
        m = metrics.window_mask(t, t[-1] - span, t[-1])
        out.append({"t0": float(t[-1] - span), "t1": float(t[-1]), "last": True,
                    "height": metrics.mean_wave_height(t[m], eta[m])})
    return out


def block_reflection(scene, t: np.ndarray, eta: np.ndarray, t0: float,
                     periods: int = BLOCK_PERIODS) -> list[dict]:
    """Reflection coefficient Kr and the incident / reflected amplitudes (m; three-gauge method
    at REFLECTION_GAUGES, fundamental) over each complete block of ``periods`` periods from
    t0; [] when a gauge is missing."""
    case = wave_case(scene)
    gx = list(scene["gauges.x"])
    if not all(x in gx for x in REFLECTION_GAUGES):
        return []
    idx = [gx.index(x) for x in REFLECTION_GAUGES]
    span = periods * case.period
    out = []
    for b in range(int((t[-1] - t0) // span)):
        a = t0 + b * span
        m = metrics.window_mask(t, a, a + span)
        r = metrics.reflection_three_gauge(t[m], eta[m][:, idx].T, np.asarray(REFLECTION_GAUGES),
                                           case.k, case.omega)
        out.append({"t0": a, "t1": a + span, "Kr": float(r["Kr"]),
                    "a_incident": float(r["a_incident"]), "a_reflected": float(r["a_reflected"])})
    return out


def plot(scene, t, eta, rows, name: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a1, a2) = plt.subplots(2, 1, figsize=(9, 6))
    for r in rows:
        b = [x for x in r["blocks"] if not x.get("last")]
        if b:
            a1.plot([0.5 * (x["t0"] + x["t1"]) for x in b], [x["height"] for x in b], "o-",
                    label=f"x = {r['x']:g} m")
    H = scene["wave.height"]
    a1.axhspan(H * (1 - TOLERANCE), H * (1 + TOLERANCE), color="0.92", zorder=0,
               label="target +-5 %")
    a1.set_ylabel(f"mean height per {BLOCK_PERIODS} periods (m)")
    a1.legend(fontsize=8)
    gx = list(scene["gauges.x"])
    if 4.0 in gx:
        a2.plot(t, eta[:, gx.index(4.0)], "b-", lw=0.6)
        a2.set_title("x = 4 m", fontsize=9)
    a2.set_xlabel("t (s)")
    a2.set_ylabel("eta (m)")
    fig.tight_layout()
    save_figure("long_run", name, fig)


def main() -> None:
    ap = scene_parser(__doc__.splitlines()[0], "long_run")
    ap.add_argument("--duration", type=float, default=60.0, help="simulated time, s")
    args = ap.parse_args()
    over = dict(parse_override(s) for s in args.sets)
    over["time.duration"] = args.duration
    scene = load_scene(args.scene, over)
    case = wave_case(scene)
    last = {"time": 0.0}

    def progress(i):
        last["time"] = i["time"]
        print(f"t = {i['time']:.2f} s, wall {i['wall']:.0f} s, CG {i['cg_iterations']:.1f}",
              flush=True)

    out = {"scene_name": args.scene, "scene_overrides": over, "duration_s": args.duration,
           "periods": args.duration / case.period}
    try:
        res = simulate(scene, progress=progress)
    except SimulationError as err:
        out.update({"completed": False, "error": str(err), "stopped_near_s": last["time"]})
        write_result("long_run", args.name, out, scene=scene)
        raise SystemExit(f"the run stopped: {err}") from None
    t, eta = res.gauge_t, res.gauge_eta
    rows = []
    for g, x in enumerate(scene["gauges.x"]):
        t0, _ = window(scene, x, float(t[-1]))
        rows.append({"x": x, "window_start": t0,
                     "blocks": block_heights(t, eta[:, g], t0, case.period)})
    out.update({
        "completed": True, "particles": res.n_particles, "steps": res.n_steps,
        "wall_time_s": res.wall_time_s,
        "cg_iterations_mean": float(res.diagnostics["cg_iterations"].mean()),
        "cg_iterations_max": int(res.diagnostics["cg_iterations"].max()),
        "block_periods": BLOCK_PERIODS, "gauges": rows,
        "scores": score_gauges(scene, t, eta),
    })
    if all(x in scene["gauges.x"] for x in REFLECTION_GAUGES):
        t0r = max(window(scene, x, float(t[-1]))[0] for x in REFLECTION_GAUGES)
        out["reflection_blocks"] = {"gauges": list(REFLECTION_GAUGES),
                                    "blocks": block_reflection(scene, t, eta, t0r)}
        print("Kr per block: " + ", ".join(f"{b['Kr']:.3f}" for b in
                                           out["reflection_blocks"]["blocks"]))
    # The gauge record every 0.1 s (or every sample if coarser), for later diagnosis.
    every = max(1, round(0.1 / scene["gauges.interval"]))
    out["series"] = {"x": scene["gauges.x"], "t": t[::every], "eta": eta[::every]}
    if scene["wavemaker.absorption"]:
        xc = res.diagnostics["paddle_offset"]
        per = max(1, round(0.1 / scene["time.dt"]))
        out["paddle_offset"] = {"max_abs_m": float(np.abs(xc).max()), "every_s": per *
                                scene["time.dt"], "series_m": xc[per - 1::per]}
        print(f"active absorption: max |X_c| = {1e3 * np.abs(xc).max():.2f} mm")
    gx = list(scene["gauges.x"])
    if 4.0 in gx:
        b = rows[gx.index(4.0)]["blocks"]
        if len(b) >= 2:
            first, final = b[0]["height"], b[-1]["height"]
            drift = (final - first) / first
            out["x4"] = {"first_steady_height": first, "last_height": final,
                         "first_window": [b[0]["t0"], b[0]["t1"]],
                         "last_window": [b[-1]["t0"], b[-1]["t1"]],
                         "relative_change": drift, "tolerance": TOLERANCE,
                         "within_tolerance": bool(abs(drift) <= TOLERANCE)}
            print(f"x = 4 m: first steady {BLOCK_PERIODS} periods H = {first:.4f} m, last "
                  f"{BLOCK_PERIODS} H = {final:.4f} m ({100 * drift:+.1f} %)")
    for r in rows:
        print(f"x = {r['x']:g} m: " + ", ".join(f"{x['height']:.4f}" for x in r["blocks"]))
    write_result("long_run", args.name, out, scene=scene)
    plot(scene, t, eta, rows, args.name)


if __name__ == "__main__":
    main()
