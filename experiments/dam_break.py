"""Dam breaks: Martin & Moyce (1952) surge front and Lobovsky et al. (2014) levels and impact.

1. Martin & Moyce: column a x 2a (a = dam.width, a >= 40 l0) on a dry bed; the surge front
   x_f(t) (the third-largest fluid x, so a single detached particle does not count), as
   Z = x_f / a against T = t sqrt(2 g / a), compared with the 1952 data for 1 <= T <= 3
   (tolerance 10 %; numerical fronts lead slightly because the real gate opens in finite time).
2. Lobovsky: tank 1.61 m, column 0.6 m x 0.3 m; water levels at H1-H4 (column-mass gauges,
   h/H at t sqrt(g/H) = 1..6) and the first pressure rise at the 3 mm right-wall sensor
   (first time the probe exceeds 0.1 rho g H), against t sqrt(g/H) = 2.44.
Writes experiments/results/dam_break/dam_break.json and dam_break_front.png. ``--sensitivity``
runs only the Martin & Moyce variants (resolution, the experiment's scale, artificial viscosity,
wall friction) into dam_break/dam_break_sensitivity.json.

    python experiments/dam_break.py [--mm-spacing 0.005] [--lob-spacing 0.01]
    python experiments/dam_break.py --sensitivity [VARIANT ...]
"""

from __future__ import annotations

import argparse
import sys
from importlib import resources
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import save_figure, write_result  # noqa: E402

from jaxmps import load_scene  # noqa: E402
from jaxmps.geometry import Kind  # noqa: E402
from jaxmps.simulate import Runner, SimulationError  # noqa: E402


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


def front(frames, fluid, k: int = 3) -> tuple[np.ndarray, np.ndarray]:
    """Frame times (s) and the surge front x (m): the k-th largest fluid x of each frame."""
    t = np.array([f[0] for f in frames])
    xf = np.array([np.sort(f[1][fluid, 0])[-k] for f in frames])
    return t, xf


def martin_moyce_scene(spacing: float, a: float, extra: dict | None = None):
    return load_scene("dam_break", {"particles.spacing": spacing, "dam.width": a,
                                    "dam.height": 2 * a, "tank.length": 5.5 * a,
                                    "tank.height": 2.5 * a,
                                    "time.duration": 3.4 / np.sqrt(2 * 9.807 / a),
                                    "output.frame_interval": 0.005 * np.sqrt(a / 0.2),
                                    **(extra or {})})


def run_martin_moyce(spacing: float, a: float, extra: dict | None = None) -> dict:
    scene = martin_moyce_scene(spacing, a, extra)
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
        "front_definition_sensitivity": front_definitions(res.frames, fluid, T_sim, a, T_d[sel],
                                                          Z_d[sel]),
        "mean_rel_error": float(err.mean()),
        "within_10pct": bool(np.abs(err).max() <= 0.10),
    }


def front_definitions(frames, fluid, T_sim, a, T_d, Z_d) -> dict:
    """Max and mean relative front error over the scored points with the front taken as the
    k-th largest fluid x (k = 1, 3, 10): how much a thin leading tongue weighs in the score."""
    out = {}
    for k in (1, 3, 10):
        z = front(frames, fluid, k)[1] / a
        e = (np.interp(T_d, T_sim, z) - Z_d) / Z_d
        out[f"k{k}"] = {"max_abs_rel_error": float(np.abs(e).max()),
                        "mean_rel_error": float(e.mean())}
    return out


# Variants of the Martin & Moyce run (a = 0.2 m unless stated): resolution, the experiment's own
# scale (a = 2.25 in, Froude-scaled dt and c), artificial viscosity, wall friction by the
# artificial viscosity on wall pairs. dt scales as l0 / sqrt(a) from the scene's 0.25 ms at
# a = 40 l0 = 0.2 m (the same Courant numbers), c as sqrt(a) (the same Mach number).
SENSITIVITY = {
    "a_20l0": {"n": 20},
    "a_40l0": {"n": 40},
    "a_60l0": {"n": 60},
    "a_40l0_experiment_scale": {"n": 40, "a": 0.05715},
    "a_40l0_delta0.01": {"n": 40, "extra": {"physics.delta": 0.01}},
    "a_40l0_av_walls": {"n": 40, "extra": {"physics.av_walls": True}},
}


def sensitivity_case(name: str) -> tuple[float, float, dict]:
    """(spacing, a, extra overrides) of a SENSITIVITY variant."""
    v = SENSITIVITY[name]
    a, n = v.get("a", 0.2), v["n"]
    extra = {"time.dt": 0.00025 * (40 / n) * np.sqrt(a / 0.2),
             "physics.c": 100.0 * np.sqrt(a / 0.2), **v.get("extra", {})}
    return a / n, a, extra


def run_sensitivity(names: list[str]) -> dict:
    out = {}
    for name in names:
        spacing, a, extra = sensitivity_case(name)
        n = SENSITIVITY[name]["n"]
        try:
            r = run_martin_moyce(spacing, a, extra)
        except SimulationError as err:
            out[name] = {"overrides": extra, "error": str(err)}
            print(f"{name}: stopped: {err}", flush=True)
            continue
        out[name] = {"overrides": extra, "a": a, "a_over_l0": n, "particles": r["particles"],
                     "wall_time_s": r["wall_time_s"],
                     "max_abs_rel_error": r["max_abs_rel_error"],
                     "mean_rel_error": r["mean_rel_error"],
                     "front_definition_sensitivity": r["front_definition_sensitivity"],
                     "Z_at_data_T": {f"{e['T']:g}": e["Z_sim"] for e in r["error_curve"]}}
        print(f"{name}: max |error| {100 * r['max_abs_rel_error']:.1f} %, mean "
              f"{100 * r['mean_rel_error']:+.1f} %", flush=True)
    return out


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
    save_figure("dam_break", "dam_break_front", fig)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mm-spacing", type=float, default=0.005)
    ap.add_argument("--mm-a", type=float, default=0.2)
    ap.add_argument("--lob-spacing", type=float, default=0.01)
    ap.add_argument("--sensitivity", nargs="*", metavar="VARIANT",
                    help="only run Martin & Moyce variants (all without names: "
                         + ", ".join(SENSITIVITY) + ") and write dam_break_sensitivity.json")
    args = ap.parse_args()
    if args.sensitivity is not None:
        names = args.sensitivity or list(SENSITIVITY)
        bad = [n for n in names if n not in SENSITIVITY]
        if bad:
            ap.error(f"--sensitivity: unknown variant(s) {bad}; allowed: {list(SENSITIVITY)}")
        write_result("dam_break", "dam_break_sensitivity", {
            "variants": run_sensitivity(names), "scored": "1 <= T <= 3, front = 3rd-largest x"},
            scene={n: martin_moyce_scene(*sensitivity_case(n)) for n in names})
        return
    mm = run_martin_moyce(args.mm_spacing, args.mm_a)
    print(f"Martin & Moyce: max |error| {100 * mm['max_abs_rel_error']:.1f} % over 1 <= T <= 3")
    lob = run_lobovsky(args.lob_spacing)
    print(f"Lobovsky: level mean |error| {lob['levels_mean_abs_error']:.3f} H, pressure arrival "
          f"tau = {lob['pressure_arrival_tau_sim']} (data 2.44)")
    plot(mm)
    write_result("dam_break", "dam_break", {"martin_moyce": mm, "lobovsky": lob}, scene={
        "martin_moyce": martin_moyce_scene(args.mm_spacing, args.mm_a),
        "lobovsky": load_scene("lobovsky", {"particles.spacing": args.lob_spacing})})


if __name__ == "__main__":
    main()
