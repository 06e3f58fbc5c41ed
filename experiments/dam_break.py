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
wall friction) into dam_break/dam_break_sensitivity.json. ``--part lobovsky`` runs only the
Lobovsky impact at several resolutions (``--lob-spacings``; dt scales with l0 from the scene's
0.5 ms at 0.01 m, c stays 100 m/s) with the wall probes sampled every step (gauges.interval =
dt) into dam_break/lobovsky.json and lobovsky_pressure.png: per resolution the first rise at the
3 mm sensor (thresholds 0.05 / 0.1 / 0.2 rho g H; 0.1 scored against 2.44, target 5 %), the
first-impact peak against the 100-run scatter of Lobovsky et al. (2014, Table 2) and the levels.

    python experiments/dam_break.py [--mm-spacing 0.005] [--lob-spacing 0.01] [--set K=V ...]
        [--name dam_break]
    python experiments/dam_break.py --sensitivity [VARIANT ...]
    python experiments/dam_break.py --part lobovsky [--lob-spacings 0.01 0.005] [--lob-name N]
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
from jaxmps.scene import parse_override  # noqa: E402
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


def lobovsky_levels(res, H: float, g: float) -> list[dict]:
    """Water levels h/H at H1-H4 against Lobovsky et al.'s table, at t sqrt(g/H) = 1..6."""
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
    return table


def first_rise(tau: np.ndarray, p: np.ndarray, threshold: float) -> float | None:
    """The first sample time where p (in rho g H) exceeds ``threshold``; None if never."""
    hit = np.nonzero(p > threshold)[0]
    return float(tau[hit[0]]) if len(hit) else None


def run_lobovsky(spacing: float, extra: dict | None = None) -> dict:
    scene = load_scene("lobovsky", {"particles.spacing": spacing, **(extra or {})})
    H, g, rho = scene["dam.height"], scene["physics.g"], scene["physics.rho"]
    runner = Runner(scene)
    res = runner.run()
    table = lobovsky_levels(res, H, g)
    p = res.probe_pressure[:, 0]
    tau_p = res.probe_t * np.sqrt(g / H)
    arrival = first_rise(tau_p, p / (rho * g * H), 0.1)
    return {
        "spacing": spacing, "particles": runner.model.n, "steps": res.n_steps,
        "wall_time_s": res.wall_time_s, "levels": table,
        "levels_mean_abs_error": float(np.mean([abs(r["abs_error"]) for r in table])),
        "pressure_arrival_tau_sim": arrival, "pressure_arrival_tau_data": 2.44,
        "pressure_arrival_rel_error": None if arrival is None else (arrival - 2.44) / 2.44,
        "probe_tau": tau_p.tolist(), "probe_p_over_rhogH": (p / (rho * g * H)).tolist(),
    }


# --- Lobovsky impact at several resolutions (--part lobovsky) -------------------------------
#
# The reference figures and where they come from. Lobovsky et al. (2014), J. Fluids Struct. 48,
# 407-434 (preprint arXiv:1308.0115), H = 300 mm, 100 repeats, sensor 1 at 3 mm on the impact
# wall. The peak statistics are their Table 2 (median and the 2.5 % / 97.5 % percentiles of the
# per-run peak, mbar) as transcribed in wi-re/warpSPH, scripts/probe_acsphDambreakLobovsky.py
# (commit b471cf9); the mean of the peaks was not found in any source at hand. Normalised here
# by the scene's rho g H (1000 x 9.807 x 0.3 = 29.42 mbar; warpSPH uses 997 x 9.81 x 0.3 =
# 29.34 mbar: 0.27 % apart). The first rise at t sqrt(g/H) = 2.44 is the project's reference
# (docs REFERENCE section 11); the sensor-1 signal digitised in pypr/pysph
# (pysph/examples/db_exp_data.py, lobovsky_exp_data_p1) rises between 2.382 (0.004) and 2.427
# (0.173), i.e. crosses 0.1 rho g H at about 2.41, and peaks at 2.84 at 2.45.
LOB_ARRIVAL_TAU = 2.44
LOB_FRONT_SPEED = 1.56  # v / sqrt(g H), mean for t sqrt(g/H) > 1, H = 300 mm: their Table 1
LOB_TARGET = 0.05
LOB_THRESHOLDS = (0.05, 0.1, 0.2)  # rho g H; 0.1 is the scored one
LOB_SCORED_THRESHOLD = 0.1
LOB_SENSOR1_MBAR = {"median": 91.44, "p2_5": 75.06, "p97_5": 130.98}
LOB_SOURCES = {
    "paper": "Lobovsky, Botia-Vera, Castellana, Mas-Soler, Souto-Iglesias (2014), Experimental "
             "investigation of dynamic pressure loads during dam break, J. Fluids Struct. 48, "
             "407-434, doi:10.1016/j.jfluidstructs.2014.03.009 (preprint arXiv:1308.0115); "
             "H = 300 mm, 100 repeats, sensor 1 at 3 mm above the bed on the impact wall",
    "peak_statistics": "Table 2 of the paper (median, 2.5 % and 97.5 % percentiles of the peak "
                       "pressure, mbar), as transcribed in github.com/wi-re/warpSPH, "
                       "scripts/probe_acsphDambreakLobovsky.py (commit b471cf9)",
    "peak_mean": None,
    "peak_mean_reason": "not found: the sources at hand quote the median and the 2.5 / 97.5 % "
                        "percentiles only",
    "front_speed": "Table 1 of the paper (average front speed v / sqrt(g H) for t sqrt(g/H) > 1: "
                   "1.56 at H = 300 mm), as checked against the preprint in "
                   "github.com/aravindkrishnaswamy/RISE, docs/SIMULATION_M7_REFERENCES.md "
                   "(commit cc01626), row 1d; the same file (row 1f) confirms that Tables 2 "
                   "and 4 give the median and 2.5 / 97.5 % percentiles of the peaks in mbar",
    "arrival": "t sqrt(g/H) = 2.44 (the project's reference, REFERENCE.md section 11); "
               "cross-check: the sensor-1 signal digitised in github.com/pypr/pysph, "
               "pysph/examples/db_exp_data.py (lobovsky_exp_data_p1) rises between 2.382 "
               "(0.004 rho g H) and 2.427 (0.173), crossing 0.1 at about 2.41 (1.3 % earlier)",
}
LOB_IMPACT_WINDOW = 0.5  # t sqrt(g/H) after the first rise: the first impact's peak


def lobovsky_scene(spacing: float, interval: float | None = None):
    """The lobovsky scene at ``spacing``: dt = 0.5 ms x spacing / 0.01 m (the scene's Courant
    numbers), c = 100 m/s as in the scene, gauges and probes sampled every ``interval`` s
    (default: every step), frames every 5 ms (for the surge front's arrival at the wall)."""
    dt = 0.0005 * spacing / 0.01
    return load_scene("lobovsky", {"particles.spacing": spacing, "time.dt": dt,
                                   "gauges.interval": dt if interval is None else interval,
                                   "output.frame_interval": 0.005})


def run_lobovsky_impact(spacing: float, interval: float | None = None) -> dict:
    """One resolution of the Lobovsky impact: the first rise and the first-impact peak at the
    3 mm sensor, and the levels."""
    scene = lobovsky_scene(spacing, interval)
    H, g, rho = scene["dam.height"], scene["physics.g"], scene["physics.rho"]
    runner = Runner(scene)
    res = runner.run(keep_frames=True)
    rhogh = rho * g * H
    # The surge front (3rd-largest fluid x) against the wall's inner face: the kinematics,
    # apart from how the probe sees the thin tongue (its surface particles carry P = 0).
    t_f, xf = front(res.frames, runner.model.kind == Kind.FLUID)
    at_wall = np.nonzero(xf >= scene["tank.length"] - 1.5 * spacing)[0]
    front_tau = float(t_f[at_wall[0]] * np.sqrt(g / H)) if len(at_wall) else None
    tau_f = t_f * np.sqrt(g / H)
    sel = (tau_f >= 1.0) & (tau_f < (front_tau if front_tau is not None else np.inf))
    front_speed = (float(np.polyfit(tau_f[sel], xf[sel] / H, 1)[0]) if sel.sum() >= 2
                   else None)
    tau = res.probe_t * np.sqrt(g / H)
    p = res.probe_pressure[:, 0] / rhogh
    arrivals = {f"{th:g}": first_rise(tau, p, th) for th in LOB_THRESHOLDS}
    arrival = arrivals[f"{LOB_SCORED_THRESHOLD:g}"]
    dt_s = scene["gauges.interval"]
    out = {
        "spacing": spacing, "H_over_l0": H / spacing, "dt": scene["time.dt"],
        "c": scene["physics.c"], "particles": runner.model.n,
        "fluid_particles": int(np.sum(runner.model.kind == Kind.FLUID)),
        "steps": res.n_steps, "wall_time_s": res.wall_time_s,
        "cg_iterations_mean": float(res.diagnostics["cg_iterations"].mean()),
        "cg_nonconverged": res.cg_nonconverged, "rho_g_H_mbar": rhogh / 100.0,
        "probe_sampling_s": dt_s,
        "probe_radius_m": scene["physics.re_n"] * spacing,
        "arrival_tau": {k: v for k, v in arrivals.items()},
        "arrival_tau_scored": arrival,
        "arrival_rel_error": None if arrival is None
        else (arrival - LOB_ARRIVAL_TAU) / LOB_ARRIVAL_TAU,
        "arrival_within_target": None if arrival is None
        else bool(abs(arrival - LOB_ARRIVAL_TAU) <= LOB_TARGET * LOB_ARRIVAL_TAU),
        "arrival_threshold_spread_tau": None if None in arrivals.values()
        else max(arrivals.values()) - min(arrivals.values()),
        "front_at_wall_tau": front_tau,
        "front_at_wall_definition": "first 5 ms frame where the 3rd-largest fluid x reaches "
                                    "tank.length - 1.5 l0",
        "front_gap_at_data_arrival_m": float(scene["tank.length"] - np.interp(
            LOB_ARRIVAL_TAU, tau_f, xf)),
        "front_speed": front_speed, "front_speed_data": LOB_FRONT_SPEED,
        "front_speed_definition": "least-squares slope of x_front / H against t sqrt(g/H) over "
                                  "the frames from t sqrt(g/H) = 1 until the front reaches the "
                                  "wall (v / sqrt(g H))",
    }
    out["peak"] = impact_peak(tau, p, arrival, dt_s, scene["time.dt"], rhogh / 100.0)
    table = lobovsky_levels(res, H, g)
    out["levels"] = table
    out["levels_mean_abs_error"] = float(np.mean([abs(r["abs_error"]) for r in table]))
    out["probe_tau"] = np.round(tau, 5).tolist()
    out["probe_p_over_rhogH"] = np.round(p, 4).tolist()
    return out


def impact_peak(tau: np.ndarray, p: np.ndarray, arrival: float | None, dt_s: float,
                dt: float, rhogh_mbar: float) -> dict:
    """The first-impact peak (max within LOB_IMPACT_WINDOW after the first rise), the whole
    run's max, the same peak seen at the scene's default 5 ms sampling, and where the peak sits
    against the experiment's 2.5-97.5 % band of peaks."""
    band = {k: v / rhogh_mbar for k, v in LOB_SENSOR1_MBAR.items()}
    out: dict = {"window_tau": LOB_IMPACT_WINDOW, "whole_run_max": float(p.max()),
                 "whole_run_max_tau": float(tau[int(np.argmax(p))])}
    if arrival is None:
        return {**out, "first_impact": None}
    win = (tau >= arrival) & (tau <= arrival + LOB_IMPACT_WINDOW)
    j = int(np.argmax(np.where(win, p, -np.inf)))
    peak = float(p[j])
    stride = max(1, round(0.005 / dt_s))  # the scene's own gauges.interval, 5 ms
    tau5, p5 = tau[::stride], p[::stride]  # sample 0 is t = 0: every stride-th is on 5 ms
    win5 = (tau5 >= arrival) & (tau5 <= arrival + LOB_IMPACT_WINDOW)
    out.update({
        "first_impact": peak, "first_impact_tau": float(tau[j]),
        "sampled_every_s": dt_s, "steps_per_sample": round(dt_s / dt),
        "first_impact_at_5ms_sampling": float(p5[win5].max()) if win5.any() else None,
        "data_median": band["median"], "data_p2_5": band["p2_5"], "data_p97_5": band["p97_5"],
        "over_median": peak / band["median"],
        "against_band": "below" if peak < band["p2_5"] else
        ("above" if peak > band["p97_5"] else "within"),
    })
    return out


def plot_lobovsky(runs: list[dict], name: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    band = {k: v / runs[0]["rho_g_H_mbar"] for k, v in LOB_SENSOR1_MBAR.items()}
    fig, axes = plt.subplots(1, 2, figsize=(11, 4), gridspec_kw={"width_ratios": [1.4, 1]})
    for ax, (lo, hi) in zip(axes, [(0.0, 6.4), (2.2, 3.4)], strict=True):
        ax.axhspan(band["p2_5"], band["p97_5"], color="0.88", zorder=0,
                   label="peak 2.5-97.5 % (100 runs)")
        ax.axhline(band["median"], color="0.45", ls="--", lw=1, label="peak median")
        ax.axvline(LOB_ARRIVAL_TAU, color="k", ls=":", lw=1.2, label="arrival 2.44")
        for r in runs:
            ax.plot(r["probe_tau"], r["probe_p_over_rhogH"], lw=0.8,
                    label=f"l0 = {r['spacing'] * 1000:g} mm (H = {r['H_over_l0']:.0f} l0)")
        ax.set_xlim(lo, hi)
        ax.set_xlabel("t sqrt(g/H)")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("p / (rho g H) at the 3 mm sensor")
    axes[0].set_title("Lobovsky et al. (2014), H = 300 mm, sensor 1")
    axes[1].set_title("the first impact")
    axes[1].legend(fontsize=7, loc="upper right")
    fig.tight_layout()
    save_figure("dam_break", f"{name}_pressure", fig)


def main_lobovsky(spacings: list[float], interval: float | None, name: str) -> None:
    runs = []
    for s in spacings:
        r = run_lobovsky_impact(s, interval)
        pk = r["peak"]
        err = r["arrival_rel_error"]
        print(f"Lobovsky l0 = {s:g} m: {r['particles']} particles, {r['steps']} steps, "
              f"{r['wall_time_s']:.0f} s; first rise tau = {r['arrival_tau']} "
              f"({'none' if err is None else f'{100 * err:+.1f} %'} at 0.1 rho g H), front at "
              f"the wall {r['front_at_wall_tau']}, front speed {r['front_speed']}; "
              f"first-impact peak {pk.get('first_impact')} rho g H "
              f"({pk.get('against_band')} the band); levels mean |error| "
              f"{r['levels_mean_abs_error']:.3f} H", flush=True)
        runs.append(r)
    finer = min(runs, key=lambda r: r["spacing"])
    plot_lobovsky(runs, name)
    write_result("dam_break", name, {
        "case": "Lobovsky et al. (2014) dam break, H = 300 mm: first rise and first-impact peak "
                "at sensor 1 (3 mm above the bed, impact wall)",
        "sources": LOB_SOURCES,
        "arrival_tau_data": LOB_ARRIVAL_TAU, "arrival_target_rel": LOB_TARGET,
        "rise_definition": f"first probe sample with p > {LOB_SCORED_THRESHOLD:g} rho g H "
                           f"(also reported: {', '.join(f'{t:g}' for t in LOB_THRESHOLDS)})",
        "peak_definition": f"max of p / (rho g H) within {LOB_IMPACT_WINDOW:g} of t sqrt(g/H) "
                           "after the first rise, the probe sampled every probe_sampling_s; "
                           "the probe is the w-weighted mean pressure of the pressure particles "
                           "within re_n l0 of (1.61, 0.003) m",
        "sensor1_peak_mbar": LOB_SENSOR1_MBAR,
        "finer": {"spacing": finer["spacing"], "arrival_tau": finer["arrival_tau_scored"],
                  "arrival_rel_error": finer["arrival_rel_error"],
                  "arrival_within_target": finer["arrival_within_target"],
                  "first_impact_peak": finer["peak"].get("first_impact"),
                  "peak_against_band": finer["peak"].get("against_band")},
        "resolutions": runs,
    }, scene={f"l0_{s:g}": lobovsky_scene(s, interval) for s in spacings})


def plot(mm: dict, name: str = "dam_break") -> None:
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
    save_figure("dam_break", f"{name}_front", fig)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mm-spacing", type=float, default=0.005)
    ap.add_argument("--mm-a", type=float, default=0.2)
    ap.add_argument("--lob-spacing", type=float, default=0.01)
    ap.add_argument("--part", choices=["all", "lobovsky"], default="all",
                    help="all (default): Martin & Moyce and Lobovsky into dam_break.json; "
                         "lobovsky: the Lobovsky impact at --lob-spacings into lobovsky.json")
    ap.add_argument("--lob-spacings", type=float, nargs="+", default=[0.01, 0.005],
                    metavar="L0", help="--part lobovsky: particle spacings (m)")
    ap.add_argument("--lob-interval", type=float, default=None, metavar="S",
                    help="--part lobovsky: probe sampling interval (s; default every step)")
    ap.add_argument("--lob-name", default="lobovsky",
                    help="--part lobovsky: the stem of the JSON (and NAME_pressure.png)")
    ap.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE",
                    help="the default part: a scene key set in both dam breaks (a scheme "
                         "option of docs/quality.md, say)")
    ap.add_argument("--name", default="dam_break",
                    help="the default part: the stem of the JSON (and NAME_front.png)")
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
    if args.part == "lobovsky":
        main_lobovsky(args.lob_spacings, args.lob_interval, args.lob_name)
        return
    extra = dict(parse_override(s) for s in args.sets)
    mm = run_martin_moyce(args.mm_spacing, args.mm_a, extra)
    print(f"Martin & Moyce: max |error| {100 * mm['max_abs_rel_error']:.1f} % over 1 <= T <= 3")
    lob = run_lobovsky(args.lob_spacing, extra)
    print(f"Lobovsky: level mean |error| {lob['levels_mean_abs_error']:.3f} H, pressure arrival "
          f"tau = {lob['pressure_arrival_tau_sim']} (data 2.44)")
    plot(mm, args.name)
    write_result("dam_break", args.name, {"martin_moyce": mm, "lobovsky": lob}, scene={
        "martin_moyce": martin_moyce_scene(args.mm_spacing, args.mm_a, extra),
        "lobovsky": load_scene("lobovsky", {"particles.spacing": args.lob_spacing, **extra})})


if __name__ == "__main__":
    main()
