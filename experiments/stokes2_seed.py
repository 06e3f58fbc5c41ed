"""The seed case: second-order Stokes waves in the 15 m x 0.64 m flume (REFERENCE section 7).

Runs the built-in ``stokes2`` scene at the numerics the speed study found best (``DEFAULTS``:
dt = 2 ms instead of the seed's 1 ms, c = 50 m/s; --set overrides these and anything else),
scores every gauge against second-order Stokes theory (no phase fitting; the phase-fitted
figures are reported too) over
the window t_ramp + x/c_g + 2 T .. end (at least 8 periods at x = 6 m for the default 26 s),
measures the reflection coefficient with the three-gauge method (Mansard & Funke) at the gauges
x = 6.0, 6.7, 7.5 m over their common window, and writes
experiments/results/stokes2_seed/NAME.json (figures, with the provenance stamp) and NAME.png
(Figure 1 style, x = 4 m, with the DualSPHysics peer).

    python experiments/stokes2_seed.py [--set key=value ...] [--name stokes2_seed]
"""

from __future__ import annotations

import sys
from importlib import resources
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import save_figure, scene_parser, write_result  # noqa: E402

from jaxmps import load_scene, metrics, simulate  # noqa: E402
from jaxmps.analysis import score_gauges, theory_elevation, wave_case, window  # noqa: E402
from jaxmps.scene import parse_override  # noqa: E402

# The seed leaves c and (within the stability limit) dt to us: measured in
# experiments/speed_vs_error.py and at this spacing (README, "The seed case").
DEFAULTS = {"time.dt": 0.002, "physics.c": 50.0}


def reflection(scene, t, eta, xs=(6.0, 6.7, 7.5)) -> dict | None:
    gx = list(scene["gauges.x"])
    if not all(x in gx for x in xs):
        return None
    case = wave_case(scene)
    t0 = max(window(scene, x, t[-1])[0] for x in xs)
    m = t >= t0
    if t[-1] - t0 < 2 * case.period:
        return None
    series = np.stack([eta[m, gx.index(x)] for x in xs])
    r = metrics.reflection_three_gauge(t[m], series, np.asarray(xs), case.k, case.omega)
    return {"Kr": float(r["Kr"]), "gauges": list(xs), "window": [float(t0), float(t[-1])],
            "method": "three-gauge least squares (Mansard & Funke 1980), fundamental"}


def peer() -> tuple[np.ndarray, np.ndarray, list[str]]:
    text = resources.files("jaxmps.data").joinpath("dualsphysics_seed_flume_dp002.csv")
    lines = text.read_text().splitlines()
    cols = [ln for ln in lines if ln.startswith("# columns:")][0].split(":")[1].strip()
    data = np.loadtxt([ln for ln in lines if not ln.startswith("#")], delimiter=",")
    return data[:, 0], data[:, 1:], cols.split(",")[1:]


def plot(scene, t, eta, name: str, x_plot: float = 4.0, with_peer: bool = True) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    gx = list(scene["gauges.x"])
    g = gx.index(x_plot)
    t0, t1 = window(scene, x_plot, t[-1])
    fig, ax = plt.subplots(figsize=(9, 3.5))
    m = (t >= t0 - 4) & (t <= t1)
    ax.plot(t[m], eta[m, g], "b-", lw=1.2, label="jaxmps (MPS)")
    ax.plot(t[m], theory_elevation(scene, x_plot, t[m]), "k--", lw=1,
            label="Stokes 2nd order" if scene["wave.order"] == 2 else "linear theory")
    pt, pe, pc = peer()
    col = f"eta_x{x_plot:g}"
    if with_peer and col in pc:
        mp = (pt >= t0 - 4) & (pt <= t1)
        ax.plot(pt[mp], pe[mp, pc.index(col)], color="0.6", lw=0.8,
                label="DualSPHysics 5.4, dp 0.02 m (peer)")
    ax.axvspan(t0, t1, color="0.95", zorder=0)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("eta (m)")
    ax.set_title(f"x = {x_plot:g} m: H = {scene['wave.height']} m, T = {scene['wave.period']} s, "
                 f"h = {scene['flume.depth']} m")
    ax.legend(loc="lower left", fontsize=8)
    fig.tight_layout()
    save_figure("stokes2_seed", name, fig)


def main() -> None:
    ap = scene_parser(__doc__.splitlines()[0], "stokes2_seed")
    args = ap.parse_args()
    over = {**(DEFAULTS if args.scene == "stokes2" else {}),
            **dict(parse_override(s) for s in args.sets)}
    scene = load_scene(args.scene, over)
    res = simulate(scene, progress=lambda i: print(
        f"t = {i['time']:.2f} s, wall {i['wall']:.0f} s, CG {i['cg_iterations']:.1f}",
        flush=True))
    t, eta = res.gauge_t, res.gauge_eta
    scores = score_gauges(scene, t, eta)
    case = wave_case(scene)
    out = {
        "gauges": scores,
        "window": [min(s["window"][0] for s in scores), float(t[-1])],
        "window_rule": "per gauge: t >= t_ramp + x/c_g + 2 T, to the end of the record",
        "particles": res.n_particles, "steps": res.n_steps, "wall_time_s": res.wall_time_s,
        "particle_steps_per_s": res.n_particles * res.n_steps / res.wall_time_s,
        "cg_iterations_mean": float(res.diagnostics["cg_iterations"].mean()),
        "reflection": reflection(scene, t, eta),
        "scene_overrides": over,
        "theory": {"k": case.k, "L": case.L, "a2": case.a2, "crest": case.crest,
                   "trough": case.trough},
        "series": {"t": t[::2].tolist(), "eta": eta[::2].tolist(), "x": scene["gauges.x"]},
    }
    for s in scores:
        if s["R"] is not None:
            print(f"x = {s['x']:g} m: R = {s['R']:.4f}, RMSE = {s['RMSE']:.4f} m, H = "
                  f"{s['height']:.4f} m ({100 * s['height_error']:+.1f} %)")
    print("reflection", out["reflection"])
    write_result("stokes2_seed", args.name, out, scene=scene)
    if 4.0 in scene["gauges.x"]:
        # The peer ran the seed's wave only (H = 0.15 m, T = 2 s, h = 0.64 m).
        seed_wave = (scene["wave.height"], scene["wave.period"], scene["flume.depth"]) == (
            0.15, 2.0, 0.64)
        plot(scene, t, eta, args.name, with_peer=seed_wave)


if __name__ == "__main__":
    main()
