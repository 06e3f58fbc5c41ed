"""Still tank: a 1.0 m x 0.5 m tank at rest for 10 s (REFERENCE section 11).

Checks: time-averaged bottom pressure within 2 % of rho g (z_s - z) (z_s: the top fluid row of
the particle's column, which carries P = 0); RMS pressure fluctuation of the bottom row below
5 % of rho g h; max |u| below 0.01 sqrt(g h) after 2 s; no fluid particle crosses a wall face;
minimum fluid pair distance above 0.5 l0 throughout; surface-particle count stable (within
+-10 % of the top row's particle count after 1 s). Averages are over t >= 1 s (after the
start-up acoustic transient). Writes experiments/results/hydrostatic/NAME.json.

    python experiments/hydrostatic.py [--spacing 0.02] [--duration 10]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import write_result  # noqa: E402

from jaxmps import load_scene  # noqa: E402
from jaxmps.geometry import Kind, column_top  # noqa: E402
from jaxmps.simulate import Runner  # noqa: E402


def analyse(scene, runner, result, t_avg: float = 1.0, t_still: float = 2.0) -> dict:
    m = runner.model
    rho, g = scene["physics.rho"], scene["physics.g"]
    l0, h, length = scene.l0, scene["tank.depth"], m.particles.length
    fluid = m.kind == Kind.FLUID
    times = np.array([f[0] for f in result.frames])
    pos = np.stack([f[1] for f in result.frames])
    prs = np.stack([f[3] for f in result.frames])
    x0 = m.particles.position[:, 0]
    col = np.floor(x0 / l0).astype(int)
    bottom = fluid & (m.particles.position[:, 1] < l0)
    ratios, p_bot = [], []
    for k in np.nonzero(times >= t_avg)[0]:
        z = pos[k, :, 1]
        zs = column_top(col, z, fluid)[bottom]
        ref = rho * g * (zs - z[bottom])
        ratios.append(prs[k, bottom] / ref)
        p_bot.append(prs[k, bottom])
    ratios = np.array(ratios)
    p_bot = np.array(p_bot)
    mean_ratio = float(ratios.mean())
    fluct = float(np.sqrt(np.mean((p_bot - p_bot.mean(axis=0)) ** 2)) / (rho * g * h))
    d = result.diagnostics
    t_step = scene["time.dt"] * np.arange(1, len(d["max_speed"]) + 1)
    umax_late = float(d["max_speed"][t_step >= t_still].max())
    u_lim = 0.01 * np.sqrt(g * h)
    min_d = float(d["min_distance"].min() / l0)
    ns = d["n_surface"][t_step >= t_avg]
    top_row = int(round(length / l0))
    xs, zs_all = pos[:, fluid, 0], pos[:, fluid, 1]
    crossed = int(((xs < 0) | (xs > length) | (zs_all < 0)).any(axis=0).sum())
    out = {
        "particles": int(m.n), "fluid_particles": int(fluid.sum()), "spacing": l0,
        "duration_s": float(result.state.time), "steps": result.n_steps,
        "wall_time_s": result.wall_time_s,
        "particle_steps_per_s": m.n * result.n_steps / result.wall_time_s,
        "bottom_pressure_ratio_mean": mean_ratio,
        "bottom_pressure_error": abs(mean_ratio - 1.0),
        "bottom_pressure_rms_fluctuation_rel": fluct,
        "max_speed_after_2s": umax_late, "max_speed_limit": float(u_lim),
        "min_pair_distance_over_l0": min_d,
        "particles_crossing_walls": crossed,
        "surface_count": {"min": int(ns.min()), "max": int(ns.max()),
                          "mean": float(ns.mean()), "top_row": top_row},
        "cg_iterations_mean": float(d["cg_iterations"].mean()),
        "cg_residual_max": float(d["cg_residual"].max()),
        "neighbour_rebuilds": int(d["rebuilt"].sum()),
    }
    out["checks"] = {
        "bottom_pressure_within_2pct": out["bottom_pressure_error"] < 0.02,
        "fluctuation_below_5pct": fluct < 0.05,
        "max_speed_below_limit": umax_late < u_lim,
        "no_wall_crossing": crossed == 0,
        "min_distance_above_half_l0": min_d > 0.5,
        "surface_count_stable": bool(ns.min() >= 0.9 * top_row and ns.max() <= 1.1 * top_row),
    }
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--spacing", type=float, default=0.02)
    ap.add_argument("--duration", type=float, default=10.0)
    ap.add_argument("--set", dest="sets", action="append", default=[])
    ap.add_argument("--name", default="hydrostatic.json")
    args = ap.parse_args()
    from jaxmps.scene import parse_override

    over = {"particles.spacing": args.spacing, "time.duration": args.duration,
            **dict(parse_override(s) for s in args.sets)}
    scene = load_scene("hydrostatic", over)
    runner = Runner(scene)
    result = runner.run(keep_frames=True)
    out = analyse(scene, runner, result)
    out["scene_overrides"] = over
    for k, v in out["checks"].items():
        print(f"{k:32s} {'PASS' if v else 'FAIL'}")
    write_result("hydrostatic", args.name, out, scene=scene)


if __name__ == "__main__":
    main()
