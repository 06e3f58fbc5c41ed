"""Active absorption at the paddle against a fully reflecting end wall.

The hard case for the paddle's absorption (``wavemaker.absorption``, jaxmps/wavemaker.py): the
seed flume with no far-end absorber (``absorber.kind = none``), so every wave comes back. A
paddle without absorption re-reflects it, and the flume fills up as a resonator; with it the
paddle should keep sending the target wave and swallow what comes back. This is the
validation DualSPHysics gives for its AWAS (a piston and a vertical wall). Both runs
(coarse by default: l0 = 0.04 m, dt = 4 ms, c = 50 m/s), per block of 2 periods: the incident
and reflected amplitudes by the three-gauge method at x = 6.0, 6.7, 7.5 m, the height at every
gauge and the largest paddle correction |X_c|. Writes experiments/results/active_absorption/
NAME.json and .png.

    python experiments/active_absorption.py [--set key=value ...] [--duration 40]
        [--name active_absorption]
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import save_figure, scene_parser, write_result  # noqa: E402
from long_run import REFLECTION_GAUGES, block_reflection  # noqa: E402

from jaxmps import load_scene, metrics, simulate  # noqa: E402
from jaxmps.analysis import wave_case  # noqa: E402
from jaxmps.scene import parse_override  # noqa: E402

# The seed case with the settings these tests/results were recorded with (c = 100 m/s).
SEED = "stokes2_seed_literal"

BASE = {"particles.spacing": 0.04, "time.dt": 0.004, "physics.c": 50.0,
        "absorber.kind": "none"}
BLOCK_PERIODS = 2


def run(over: dict, absorption: bool) -> dict:
    scene = load_scene(SEED, {**over, "wavemaker.absorption": absorption})
    case = wave_case(scene)
    res = simulate(scene)
    t, eta = res.gauge_t, res.gauge_eta
    gx = list(scene["gauges.x"])
    xc = res.diagnostics.get("paddle_offset", np.zeros(res.n_steps))
    t_step = np.arange(1, xc.size + 1) * scene["time.dt"]
    span = BLOCK_PERIODS * case.period
    blocks = block_reflection(scene, t, eta, span, periods=BLOCK_PERIODS)
    for b in blocks:
        a = b["t0"]
        m = metrics.window_mask(t, a, a + span)
        ms = (t_step >= a) & (t_step < a + span)
        b["heights"] = {f"{x:g}": metrics.mean_wave_height(t[m], eta[m, g])
                        for g, x in enumerate(gx)}
        b["max_abs_paddle_offset_m"] = float(np.abs(xc[ms]).max())
        print(f"{'on ' if absorption else 'off'} {a:5.1f}-{a + span:5.1f} s: A = "
              f"{b['a_incident']:.4f} B = {b['a_reflected']:.4f} m, |X_c| <= "
              f"{1e3 * b['max_abs_paddle_offset_m']:.1f} mm", flush=True)
    return {"absorption": absorption, "particles": res.n_particles, "steps": res.n_steps,
            "wall_time_s": res.wall_time_s, "target_amplitude_m": case.a1,
            "stroke_amplitude_m": 0.5 * case.stroke_piston,
            "absorption_x_m": scene["wavemaker.absorption_x"] if absorption else None,
            "blocks": blocks}


def plot(rows: list[dict], name: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for r in rows:
        tc = [0.5 * (b["t0"] + b["t1"]) for b in r["blocks"]]
        lab = "with active absorption" if r["absorption"] else "without"
        a1.plot(tc, [b["a_incident"] for b in r["blocks"]], "o-", label=f"incident, {lab}")
        a1.plot(tc, [b["a_reflected"] for b in r["blocks"]], "s--", label=f"reflected, {lab}")
        a2.plot(tc, [1e3 * b["max_abs_paddle_offset_m"] for b in r["blocks"]], "o-", label=lab)
    a1.axhline(rows[0]["target_amplitude_m"], color="k", lw=0.8, label="target H/2")
    a1.set_ylabel("amplitude at 6-7.5 m (m)")
    a1.legend(fontsize=7)
    a2.set_ylabel("max |X_c| (mm)")
    a2.set_xlabel("block centre (s)")
    fig.tight_layout()
    save_figure("active_absorption", name, fig)


def main() -> None:
    ap = scene_parser(__doc__.splitlines()[0], "active_absorption", SEED)
    ap.add_argument("--duration", type=float, default=40.0, help="simulated time, s")
    args = ap.parse_args()
    if args.scene != SEED:
        raise SystemExit(f"--scene: this experiment runs {SEED!r} only (c = 100 m/s, as recorded)")
    over = {**BASE, **dict(parse_override(s) for s in args.sets), "time.duration": args.duration}
    rows = [run(over, True), run(over, False)]
    write_result("active_absorption", args.name, {
        "overrides": over, "gauges": list(REFLECTION_GAUGES), "block_periods": BLOCK_PERIODS,
        "runs": rows},
        scene={"with_absorption": load_scene(SEED, {**over, "wavemaker.absorption": True}),
               "without_absorption": load_scene(SEED, {**over,
                                                            "wavemaker.absorption": False})})
    plot(rows, args.name)


if __name__ == "__main__":
    main()
