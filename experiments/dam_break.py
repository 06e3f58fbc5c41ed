"""Dam breaks: Martin & Moyce (1952) surge front and Lobovsky et al. (2014) levels and impact.

1. Martin & Moyce: column a x 2a (a = dam.width, a >= 40 l0) on a dry bed; the surge front
   x_f(t) (the third-largest fluid x, so a single detached particle does not count), as
   Z = x_f / a against T = t sqrt(2 g / a), compared with the 1952 data for 1 <= T <= 3
   (tolerance 10 %; numerical fronts lead slightly because the real gate opens in finite time).
2. Lobovsky: tank 1.61 m, column 0.6 m x 0.3 m; water levels at H1-H4 (column-mass gauges,
   h/H at t sqrt(g/H) = 1..6) and the first pressure rise at the 3 mm right-wall sensor
   (first time the probe exceeds 0.1 rho g H), against t sqrt(g/H) = 2.44.
Writes experiments/results/dam_break.json and dam_break_front.png.

    python experiments/dam_break.py [--mm-spacing 0.005] [--lob-spacing 0.01]
"""

from __future__ import annotations

import argparse
import sys
from importlib import resources
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import RESULTS, machine, write_json  # noqa: E402

from jaxmps import load_scene  # noqa: E402
from jaxmps.geometry import Kind  # noqa: E402
from jaxmps.simulate import Runner  # noqa: E402


def read_csv(name: str) -> list[list[str]]:
    text = resources.files("jaxmps.data").joinpath(name).read_text()
    return [line.split(",") for line in text.splitlines() if line and not line.startswith("#")]


def martin_moyce_data() -> tuple[np.ndarray, np.ndarray]:
    rows = [r for r in read_csv("martin_moyce_1952.csv") if r[0] in ("front_table",
                                                                     "front_figure")]
    T = np.array([float(r[2]) for r in rows])
    Z = np.array([float(r[3]) for r in rows])
    o = np.argsort(T)
    return T[o], Z[o]


def front(frames, fluid) -> tuple[np.ndarray, np.ndarray]:
    t = np.array([f[0] for f in frames])
    xf = np.array([np.sort(f[1][fluid, 0])[-3] for f in frames])
    return t, xf


def run_martin_moyce(spacing: float, a: float) -> dict:
    scene = load_scene("dam_break", {"particles.spacing": spacing, "dam.width": a,
                                     "dam.height": 2 * a, "tank.length": 5.5 * a,
                                     "tank.height": 2.5 * a,
                                     "time.duration": 3.4 / np.sqrt(2 * 9.807 / a),
                                     "output.frame_interval": 0.005})
    runner = Runner(scene)
    res = runner.run(keep_frames=True)
    fluid = runner.model.kind == Kind.FLUID
    t, xf = front(res.frames, fluid)
    g = scene["physics.g"]
    T_sim, Z_sim = t * np.sqrt(2 * g / a), xf / a
    T_d, Z_d = martin_moyce_data()
    sel = (T_d >= 1.0) & (T_d <= 3.0)
    Z_at = np.interp(T_d[sel], T_sim, Z_sim)
    err = (Z_at - Z_d[sel]) / Z_d[sel]
    return {
        "a": a, "spacing": spacing, "a_over_l0": a / spacing, "particles": runner.model.n,
        "steps": res.n_steps, "wall_time_s": res.wall_time_s,
        "cg_iterations_mean": float(res.diagnostics["cg_iterations"].mean()),
        "T_sim": T_sim.tolist(), "Z_sim": Z_sim.tolist(),
        "error_curve": [{"T": float(a_), "Z_data": float(b_), "Z_sim": float(c_),
                         "rel_error": float(e_)}
                        for a_, b_, c_, e_ in zip(T_d[sel], Z_d[sel], Z_at, err, strict=True)],
        "max_abs_rel_error": float(np.abs(err).max()),
        "mean_rel_error": float(err.mean()),
        "within_10pct": bool(np.abs(err).max() <= 0.10),
    }


def run_lobovsky(spacing: float) -> dict:
    scene = load_scene("lobovsky", {"particles.spacing": spacing})
    H, g, rho = scene["dam.height"], scene["physics.g"], scene["physics.rho"]
    runner = Runner(scene)
    res = runner.run()
    tau = res.gauge_t * np.sqrt(g / H)
    levels = res.gauge_eta / H  # offsets: reading(0) is the column (H1) or 0 (H2-H4)
    levels = levels + res.gauge_raw0[None, :] / H
    rows = read_csv("lobovsky_2014_levels.csv")
    names = ["H1", "H2", "H3", "H4"]
    table = []
    for r in rows:
        gi = names.index(r[0])
        data = [float(v) for v in r[3:] if v.strip()]
        sim = float(np.interp(float(r[2]), tau, levels[:, gi]))
        ref = float(np.mean(data))
        table.append({"gauge": r[0], "x": float(r[1]), "tau": float(r[2]), "h_over_H_data":
                      data, "h_over_H_sim": sim, "abs_error": sim - ref})
    p = res.probe_pressure[:, 0]
    tau_p = res.probe_t * np.sqrt(g / H)
    hit = np.nonzero(p > 0.1 * rho * g * H)[0]
    arrival = float(tau_p[hit[0]]) if len(hit) else None
    return {
        "spacing": spacing, "particles": runner.model.n, "steps": res.n_steps,
        "wall_time_s": res.wall_time_s, "levels": table,
        "levels_mean_abs_error": float(np.mean([abs(r["abs_error"]) for r in table])),
        "pressure_arrival_tau_sim": arrival, "pressure_arrival_tau_data": 2.44,
        "pressure_arrival_rel_error": None if arrival is None else (arrival - 2.44) / 2.44,
        "probe_tau": tau_p.tolist(), "probe_p_over_rhogH": (p / (rho * g * H)).tolist(),
    }


def plot(mm: dict) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    T_d, Z_d = martin_moyce_data()
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(mm["T_sim"], mm["Z_sim"], "-", label=f"jaxmps (a = {mm['a_over_l0']:.0f} l0)")
    ax.plot(T_d, Z_d, "ko", ms=4, label="Martin & Moyce (1952)")
    ax.fill_between([1, 3], 0, 6, color="0.9", zorder=0, label="scored window")
    ax.set_xlabel("T = t sqrt(2g/a)")
    ax.set_ylabel("Z = x_front / a")
    ax.set_xlim(0, 3.5)
    ax.set_ylim(0.8, 5)
    ax.legend()
    fig.tight_layout()
    RESULTS.mkdir(exist_ok=True)
    fig.savefig(RESULTS / "dam_break_front.png", dpi=120)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mm-spacing", type=float, default=0.005)
    ap.add_argument("--mm-a", type=float, default=0.2)
    ap.add_argument("--lob-spacing", type=float, default=0.01)
    args = ap.parse_args()
    mm = run_martin_moyce(args.mm_spacing, args.mm_a)
    print(f"Martin & Moyce: max |error| {100 * mm['max_abs_rel_error']:.1f} % over 1 <= T <= 3")
    lob = run_lobovsky(args.lob_spacing)
    print(f"Lobovsky: level mean |error| {lob['levels_mean_abs_error']:.3f} H, pressure arrival "
          f"tau = {lob['pressure_arrival_tau_sim']} (data 2.44)")
    plot(mm)
    write_json("dam_break.json", {"martin_moyce": mm, "lobovsky": lob, "machine": machine(),
                                  "command": "python " + " ".join(sys.argv)})


if __name__ == "__main__":
    main()
