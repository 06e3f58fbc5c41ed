"""Where the linear case loses its height: generation at the paddle or decay along the flume.

The `linear` scene (H = 0.03 m) at the seed spacing is 10-19 % low at 2-6 m, the seed wave
(H = 0.15 m) 3-4 % at the same settings. This experiment runs a scene at one or more wave heights
with many gauges and separates the wave made at the paddle from what it loses on the way, so a
setting (amplitude, delta, c, dt, the gauge's kernel) can be checked against each.

For each height it runs the scene (first-order piston by default) and reports per gauge, over
the steady window (t >= t_ramp + x/c_g + 2 T), the first-harmonic height 2 A_1 from a harmonic
fit and the mean zero-down-crossing height, each against the target H. With many gauges it also
fits the first harmonic's complex amplitudes along the flume (x >= 0.9 m, past the paddle's
evanescent modes) to an incident wave that decays in space plus a reflected one,
Z(x) = a exp(-(mu + i k) x) + b exp(i k x): the incident height at the paddle 2|a| (the
generation), the spatial decay rate mu (1/m) and the reflection |b|/|a|, so a generation deficit
and a loss along the flume are told apart. ``--refit FILE`` redoes only that fit on a JSON
written before. ``--gauge-widths 3 6 8`` keeps frames at the gauge interval and recomputes the
column-mass gauges from them with those kernel half-widths (l0), to tell a gauge artefact from
a loss in the particle field.

    python experiments/linear_amplitude.py --set particles.spacing=0.032 --set time.dt=0.004 \
        --set physics.c=50.0 --set flume.length=10 --set flume.height=0.96 \
        --set time.duration=16 --heights 0.06 0.12 --gauge-range 1.0 5.25 0.25 \
        --name linear_decay_heights

(flume.height = 0.96 m leaves room for H = 0.12 m; ``--gauge-range X0 X1 DX`` sets gauges.x
to X0, X0 + DX, ..., X1 m.) The other runs of the README's table change
one setting of that command (`results/linear_amplitude/linear_decay_*.json`, each with its
command).

Writes experiments/results/linear_amplitude/NAME.json.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import scene_parser, write_result  # noqa: E402

from jaxmps import load_scene, metrics, simulate  # noqa: E402
from jaxmps.analysis import wave_case, window  # noqa: E402
from jaxmps.scene import parse_override  # noqa: E402


def decay_fit(gauges: list[dict], k_theory: float, height: float,
              x_min: float = 0.9) -> dict | None:
    """``metrics.incident_decay_fit`` of the per-gauge first harmonics at x >= ``x_min`` (past
    the paddle's evanescent modes); None with fewer than 5 gauges."""
    g = [q for q in gauges if "first_harmonic_complex" in q and q["x"] >= x_min]
    if len(g) < 5:
        return None
    x = np.array([q["x"] for q in g])
    z = np.array([complex(*q["first_harmonic_complex"]) for q in g])
    f = metrics.incident_decay_fit(x, z, k_theory)
    inc = 2.0 * f["a_incident"]
    return {"x_range": [float(x.min()), float(x.max())], "gauges": len(x),
            "mu_per_m": f["mu"], "k_fit": f["k"], "k_theory": float(k_theory),
            "incident_height_at_paddle": inc, "incident_height_error": inc / height - 1.0,
            "reflection": f["Kr"], "loss_over_6m": float(1.0 - np.exp(-6.0 * f["mu"])),
            "residual_rms_over_a": f["residual"]}


def first_harmonics(scene, t: np.ndarray, eta: np.ndarray) -> list[dict]:
    """Per gauge (``eta`` (T, G) m at times ``t`` (T,) s): the steady window, the first-harmonic
    height 2 A_1 and its complex amplitude from a 3-harmonic fit, the mean zero-down-crossing
    height; a gauge whose window is shorter than a period gets a note instead."""
    case = wave_case(scene)
    omega = 2.0 * np.pi / case.period
    out = []
    for g, x in enumerate(scene["gauges.x"]):
        t0, t1 = window(scene, x, float(t[-1]))
        if t1 - t0 < case.period:
            out.append({"x": x, "note": "record too short for the window"})
            continue
        m = metrics.window_mask(t, t0, t1)
        fit = metrics.harmonic_fit(t[m], eta[m, g], omega, n_harmonics=3)
        h_zc = metrics.mean_wave_height(t[m], eta[m, g])
        out.append({
            "x": x, "window": [t0, t1],
            "height_first": fit["height_first"],
            "height_first_error": fit["height_first"] / scene["wave.height"] - 1.0,
            "height_zero_crossing": h_zc,
            "height_zero_crossing_error": h_zc / scene["wave.height"] - 1.0,
            "second_harmonic_ratio": float(fit["amplitudes"][1] / fit["amplitudes"][0]),
            "first_harmonic_complex": [float(fit["complex"][0].real),
                                       float(fit["complex"][0].imag)],
        })
    return out


def width_check(scene, res, widths: list[float]) -> list[dict]:
    """Recompute the column-mass gauges from the run's frames with kernel half-widths
    ``widths`` (l0) and redo the per-gauge first harmonics and the decay fit for each: whether
    the gauge kernel (its lattice ripple, its smoothing) shapes the measured loss."""
    import jax
    import jax.numpy as jnp

    from jaxmps.gauges import column_mass
    from jaxmps.geometry import Kind
    from jaxmps.simulate import runner_for

    fluid = jnp.asarray(np.asarray(runner_for(scene).model.kind) == Kind.FLUID)
    xg = jnp.asarray(scene["gauges.x"])
    # The frames' float32 times, replaced by the gauges' float64 ones (the same instants), so
    # the windows hold the same samples as the in-scan gauges'.
    t_frames = np.array([f[0] for f in res.frames])
    t = np.asarray(res.gauge_t)[:len(t_frames)]
    if len(t) != len(t_frames) or not np.allclose(t, t_frames, atol=1e-5):
        raise RuntimeError("frames and gauge samples are not at the same times")
    out = []
    for bw in widths:
        read = jax.jit(lambda p, b=bw * scene["particles.spacing"]: column_mass(
            p, fluid, xg, scene["particles.spacing"], b))
        rd = np.stack([np.asarray(read(jnp.asarray(f[1]))) for f in res.frames])  # (F, G) m
        gauges = [q for q in first_harmonics(scene, t, rd - rd[0]) if "note" not in q]
        fit = decay_fit(gauges, wave_case(scene).k, scene["wave.height"])
        e = np.array([g["height_first_error"] for g in gauges])
        out.append({"width_l0": bw, "height_first_error_mean": float(e.mean()),
                    "height_first_error_sd": float(e.std()), "decay_fit": fit})
        if fit is not None:
            print(f"gauge width {bw:g} l0: decay {fit['mu_per_m']:.3f} 1/m, incident "
                  f"{100 * fit['incident_height_error']:+.1f} %, first harmonic "
                  f"{100 * e.mean():+.1f} % (sd {100 * e.std():.1f} %) over the gauges",
                  flush=True)
    return out


def run_scene(over: dict, scene_name: str, widths: list[float] | None = None):
    if widths:  # frames at the gauge interval, kept in memory for width_check
        base = load_scene(scene_name, over)
        over = {**over, "output.frame_interval": base["gauges.interval"]}
    return load_scene(scene_name, over)


def run_one(over: dict, scene_name: str, widths: list[float] | None = None) -> dict:
    scene = run_scene(over, scene_name, widths)
    res = simulate(scene, keep_frames=bool(widths))
    case = wave_case(scene)
    gauges = first_harmonics(scene, res.gauge_t, res.gauge_eta)
    for q in gauges:
        if "note" not in q:
            print(f"H = {scene['wave.height']:g} m, x = {q['x']:g} m: 2 A1 "
                  f"{q['height_first']:.4f} m ({100 * q['height_first_error']:+.1f} %), "
                  f"zero-crossing {q['height_zero_crossing']:.4f} m "
                  f"({100 * q['height_zero_crossing_error']:+.1f} %)", flush=True)
    fit = decay_fit(gauges, case.k, scene["wave.height"])
    if fit is not None:
        print(f"H = {scene['wave.height']:g} m: incident at the paddle "
              f"{100 * fit['incident_height_error']:+.1f} %, decay {fit['mu_per_m']:.3f} 1/m "
              f"({100 * fit['loss_over_6m']:.0f} % over 6 m), reflection "
              f"{100 * fit['reflection']:.1f} %", flush=True)
    return {"height": scene["wave.height"], "particles": res.n_particles, "decay_fit": fit,
            "width_check": width_check(scene, res, widths) if widths else None,
            "steps": res.n_steps, "wall_time_s": res.wall_time_s,
            "stroke_amplitude": 0.5 * case.stroke_piston,
            "stroke_amplitude_over_l0": 0.5 * case.stroke_piston / scene["particles.spacing"],
            "gauges": gauges}


def main() -> None:
    ap = scene_parser(__doc__.splitlines()[0], "linear_amplitude")
    ap.set_defaults(scene="linear")
    ap.add_argument("--heights", type=float, nargs="+", default=[0.03, 0.06, 0.12])
    ap.add_argument("--gauge-range", type=float, nargs=3, metavar=("X0", "X1", "DX"),
                    help="gauges.x = X0, X0 + DX, ..., X1 (m)")
    ap.add_argument("--gauge-widths", type=float, nargs="+", default=None, metavar="B",
                    help="also recompute the gauges from frames with these kernel half-widths "
                         "(l0)")
    ap.add_argument("--refit", help="redo the decay fit of this JSON in place; no run")
    args = ap.parse_args()
    if args.refit:
        import json

        data = json.loads(Path(args.refit).read_text())
        for row in data["rows"]:
            scene = load_scene(data.get("scene_name", data["scene"]),  # legacy: "scene"
                               {**data["scene_overrides"], "wave.height": row["height"]})
            row["decay_fit"] = decay_fit(row["gauges"], wave_case(scene).k, row["height"])
            print(row["height"], row["decay_fit"])
        Path(args.refit).write_text(json.dumps(data, indent=2) + "\n")
        return
    over = dict(parse_override(s) for s in args.sets)
    if args.gauge_range:
        x0, x1, dx = args.gauge_range
        over["gauges.x"] = [round(x0 + i * dx, 6) for i in range(int(round((x1 - x0) / dx)) + 1)]
    rows = [run_one({**over, "wave.height": h}, args.scene, args.gauge_widths)
            for h in args.heights]
    write_result("linear_amplitude", args.name, {
        "scene_name": args.scene, "scene_overrides": over, "rows": rows},
        scene={f"H{h:g}": run_scene({**over, "wave.height": h}, args.scene, args.gauge_widths)
               for h in args.heights})


if __name__ == "__main__":
    main()
