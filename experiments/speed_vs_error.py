"""Speed against error on the seed case: particle spacing, time step and solver choices.

Every run is the built-in ``stokes2`` scene (15 m x 0.64 m, H = 0.15 m, T = 2 s, Madsen
second-order piston, damping zone) at c = 100 m/s (pinned in BASE: the study's rows were defined
when ``stokes2`` shipped c = 100 m/s, dt = 1 ms; it now ships c = 50 m/s, dt = 2 ms, and the rows
that want c = 50 m/s say so) for 19.2 s of simulated time with gauges at x = 2, 4, 6 m,
scored against second-order Stokes theory with no phase fitting over the steady window of
``jaxmps.analysis.window`` (t >= t_ramp + x/c_g + 2 T with the scene's one-period ramp:
6.0, 5.5 and 4.9 periods at x = 2, 4, 6 m), and differs from the base (float32, the scene's
solver defaults) in the overrides named in RUNS. Each run goes in its own process (a clean
compile cache and memory, float64 only where asked) and reports particles, steps, wall time
(end to end, compilation included: what a user waits), particle-steps/s, mean CG iterations
per step, the neighbour rebuild fraction, the time share of each stage
(``bench_step.stage_profile``: by difference on 100 compiled steps from the run's final
state), and R, RMSE and height error per gauge.

Two reference rows are scored over the same windows without being re-run: the
41,824-particle seed-resolution run (its stored series cut at 19.2 s, the wall time prorated by
steps): ``seed_l0_0.016_dt2ms_c50`` from ``stokes2_seed/stokes2_recommended.json`` (stamped;
``stokes2_seed.py --name stokes2_recommended``: dt = 2 ms, c = 50 m/s) where it exists, else,
for the full study's legacy file only, ``seed_l0_0.016_dt2ms`` from the legacy
``stokes2_seed/stokes2_seed_dt2ms.json`` (c = 100 m/s); and the peer (DualSPHysics 5.4 at
dp = 0.02 m, ``jaxmps/data/dualsphysics_seed_flume_dp002.csv``, also a one-period ramp, its 24 s
wall time prorated to 19.2 s).

Results are merged into experiments/results/speed_vs_error/NAME.json after every run (``--name``,
default speed_vs_error: the full study; a rerun of a row replaces it; each new row records the
commit, date and load average it was run at), so an interrupted study keeps what it finished;
the file carries the provenance stamp of ``_common.write_result`` (the resolved scene of every
row, as a dict row name -> TOML). The plot NAME.png beside it (max RMSE and max |height error|
over the gauges against wall time, the Pareto front marked) is redrawn each time. A run of some
rows under its own name (``--only ... --name NAME``) leaves the other files alone.

    python experiments/speed_vs_error.py [--only ROW ...] [--name NAME] [--skip-done] [--list]
    python experiments/speed_vs_error.py [--name NAME] --plot-only | --table
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import (  # noqa: E402
    RESULTS,
    git_commit,
    machine,
    result_path,
    save_figure,
    write_result,
)

DURATION = 19.2
GAUGES = [2.0, 4.0, 6.0]
# The skin is pinned at 0.3 l0 (the default before the derived skin): every row but the
# *_skin* ones changes one thing against the same neighbour-list settings. c is pinned at
# 100 m/s (stokes2's speed of sound when the rows were defined; it ships 50 m/s since): the rows
# that run at 50 m/s set it. dt and the spacing are set by every row.
BASE = {"time.duration": DURATION, "output.frame_interval": 0.0, "gauges.x": GAUGES,
        "solver.skin": 0.3, "physics.c": 100.0}
NAME = "speed_vs_error"  # the experiment's folder, and the full study's file
# The seed-resolution reference: the stamped run at the shipped settings where it exists; the
# legacy c = 100 m/s run only for the full study's (legacy) file.
SEED_REFERENCE = RESULTS / "stokes2_seed" / "stokes2_recommended.json"
SEED_REFERENCE_LEGACY = RESULTS / "stokes2_seed" / "stokes2_seed_dt2ms.json"

# name -> overrides on top of BASE. Order: cheapest first, so an interrupted study is useful.
RUNS: dict[str, dict] = {
    "l0_0.040_dt4ms": {"particles.spacing": 0.04, "time.dt": 0.004},
    "l0_0.032_dt4ms": {"particles.spacing": 0.032, "time.dt": 0.004},
    "l0_0.040_dt2ms": {"particles.spacing": 0.04, "time.dt": 0.002},
    "l0_0.032_dt2ms": {"particles.spacing": 0.032, "time.dt": 0.002},
    "l0_0.025_dt4ms": {"particles.spacing": 0.025, "time.dt": 0.004},
    "l0_0.025_dt2ms": {"particles.spacing": 0.025, "time.dt": 0.002},
    "l0_0.020_dt2ms": {"particles.spacing": 0.02, "time.dt": 0.002},
    "l0_0.040_dt1ms": {"particles.spacing": 0.04, "time.dt": 0.001},
    # The derived skin (solver.skin = 0: max(0.3, 3 u_ref dt / l0), 0.357, 0.446 and 0.571 l0),
    # against the pinned 0.3 l0 of the rows of the same name without the suffix.
    "l0_0.032_dt4ms_skinauto": {"particles.spacing": 0.032, "time.dt": 0.004,
                                "solver.skin": 0.0},
    "l0_0.025_dt4ms_skinauto": {"particles.spacing": 0.025, "time.dt": 0.004,
                                "solver.skin": 0.0},
    # c = 50 m/s was on the front at l0 = 0.04 m (fewer CG iterations, less artificial
    # viscosity, which scales with delta c): the same at l0 = 0.025 m.
    "l0_0.025_dt4ms_c50_skinauto": {"particles.spacing": 0.025, "time.dt": 0.004,
                                    "physics.c": 50.0, "solver.skin": 0.0},
    "l0_0.032_dt4ms_c50_skinauto": {"particles.spacing": 0.032, "time.dt": 0.004,
                                    "physics.c": 50.0, "solver.skin": 0.0},
    # The coarsest spacing with the same settings: is the default scene's l0 = 0.032 m on the
    # front, or does 0.04 m do as well in less time?
    "l0_0.040_dt4ms_c50_skinauto": {"particles.spacing": 0.04, "time.dt": 0.004,
                                    "physics.c": 50.0, "solver.skin": 0.0},
    # The time-to-solution run again with a no-op change (CG tolerance 1.01e-5 for 1e-5: the
    # trajectory diverges by round-off): is its margin under 10 mm more than one run's luck?
    "l0_0.025_dt4ms_c50_skinauto_repeat": {"particles.spacing": 0.025, "time.dt": 0.004,
                                           "physics.c": 50.0, "solver.skin": 0.0,
                                           "solver.cg_tol": 1.01e-5},
}
# Solver and physics choices, each one change against l0_0.040_dt4ms (the cheapest run). The
# artificial-viscosity rows were added after the first rows showed the coarse runs losing 12-16 %
# of the height along the flume: the term acts like a viscosity of order delta c l0.
_CHOICES = {
    "cgtol1e-4": {"solver.cg_tol": 1e-4},
    "cgtol1e-6": {"solver.cg_tol": 1e-6},
    "skin0.6": {"solver.skin": 0.6},
    "cap1.1": {"solver.capacity_multiplier": 1.1},
    "c50": {"physics.c": 50.0},
    "c200": {"physics.c": 200.0},
    "relap2.6": {"physics.re_lap": 2.6},
    "delta0.002": {"physics.delta": 0.002},
    "delta0": {"physics.delta": 0.0},
    "float64": {"solver.dtype": "float64"},
}
RUNS.update({f"l0_0.040_dt4ms_{k}": {"particles.spacing": 0.04, "time.dt": 0.004, **v}
             for k, v in _CHOICES.items()})


def _scores(scene, t, eta) -> list[dict]:
    from jaxmps.analysis import score_gauges

    keep = ("x", "window", "R", "RMSE", "height", "height_error", "R_phase_fitted",
            "RMSE_phase_fitted", "phase_lag_s")
    return [{k: s.get(k) for k in keep} for s in score_gauges(scene, t, eta)]


def run_one(name: str) -> dict:
    """Run one configuration in this process and return its row."""
    over = {**BASE, **RUNS[name]}
    if over.get("solver.dtype") == "float64":
        import jax

        jax.config.update("jax_enable_x64", True)
    from bench_step import stage_profile

    from jaxmps import load_scene, simulate
    from jaxmps.simulate import runner_for
    from jaxmps.step import default_params

    scene = load_scene("stokes2", over)
    load_start = os.getloadavg()
    t0 = time.perf_counter()
    res = simulate(scene)
    wall = time.perf_counter() - t0
    model = runner_for(scene).model  # the model simulate() just ran (cached)
    params = default_params(scene, model.dtype)
    nbrs = model.plan.allocate(res.state.position)
    prof = stage_profile(model, params, res.state, nbrs, 100)
    d = res.diagnostics
    gauges = _scores(scene, res.gauge_t, res.gauge_eta)
    return {
        "name": name, "overrides": RUNS[name], "particles": res.n_particles,
        "steps": res.n_steps, "dt": scene["time.dt"], "spacing": scene["particles.spacing"],
        "dtype": scene["solver.dtype"], "wall_time_s": wall,
        "particle_steps_per_s": res.n_particles * res.n_steps / wall,
        "particle_steps_per_s_steady": prof["particle_steps_per_s"],
        "cg_iterations_mean": float(np.mean(d["cg_iterations"])),
        "cg_iterations_max": int(np.max(d["cg_iterations"])),
        "rebuild_fraction": float(np.mean(d["rebuilt"])),
        "reallocations": res.reallocations, "neighbour_capacity": res.capacity,
        "stage_share": prof["share"], "ms_per_cg_iteration": prof["ms_per_cg_iteration"],
        "gauges": gauges, **_summary(gauges),
        "load_average": {"start": list(load_start), "end": list(os.getloadavg()),
                         "note": "os.getloadavg() (1, 5, 15 min) at the start of simulate() and "
                                 "after the stage profile"},
    }


def _summary(gauges: list[dict]) -> dict:
    ok = [g for g in gauges if g["RMSE"] is not None]
    return {"max_RMSE": max(g["RMSE"] for g in ok), "min_R": min(g["R"] for g in ok),
            "max_abs_height_error": max(abs(g["height_error"]) for g in ok)}


def _seed_scene(d: dict):
    """The scene the seed-resolution run ran (its stamped TOML, or for the legacy file the
    overrides on stokes2 at c = 100 m/s), cut to the study's duration and gauges."""
    from jaxmps import load_scene

    cut = {"time.duration": DURATION, "output.frame_interval": 0.0, "gauges.x": GAUGES}
    if isinstance(d.get("scene"), str):
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "seed.toml"
            path.write_text(d["scene"])
            return load_scene(path, cut)
    return load_scene("stokes2", {**d["scene_overrides"], **BASE})


def reference_rows(name: str = NAME) -> list[dict]:
    """The seed-resolution run (where one is recorded: ``SEED_REFERENCE``, or for the full
    study's file ``SEED_REFERENCE_LEGACY``) and the DualSPHysics peer, scored over the study's
    windows."""
    from stokes2_seed import peer

    from jaxmps import load_scene

    rows = []
    seed = SEED_REFERENCE if SEED_REFERENCE.exists() else (
        SEED_REFERENCE_LEGACY if name == NAME and SEED_REFERENCE_LEGACY.exists() else None)
    if seed is not None:
        d = json.loads(seed.read_text())
        t = np.asarray(d["series"]["t"])
        eta = np.asarray(d["series"]["eta"])
        xs = d["series"]["x"]
        m = t <= DURATION + 1e-9
        cols = [xs.index(x) for x in GAUGES]
        scene = _seed_scene(d)
        g = _scores(scene, t[m], eta[m][:, cols])
        steps = round(DURATION / scene["time.dt"])
        c = scene["physics.c"]
        rel = seed.relative_to(RESULTS).as_posix()
        rows.append({
            "name": f"seed_l0_{scene['particles.spacing']:.3f}_dt{1e3 * scene['time.dt']:g}ms"
                    + ("" if c == 100.0 else f"_c{c:g}"),
            "reference": True, "particles": d["particles"],
            "steps": steps, "dt": scene["time.dt"], "spacing": scene["particles.spacing"],
            "c": c, "dtype": scene["solver.dtype"],
            "wall_time_s": d["wall_time_s"] * steps / d["steps"],
            "particle_steps_per_s": d["particle_steps_per_s"],
            "cg_iterations_mean": d["cg_iterations_mean"], "gauges": g, **_summary(g),
            "source": {"file": f"experiments/results/{rel}", "commit": d.get("commit"),
                       "date": d.get("date"), "command": d.get("command")},
            "note": f"{rel} ({d['steps'] * scene['time.dt']:g} s run) cut at 19.2 s and scored "
                    "on its stored series (every 0.04 s); wall time prorated by steps",
        })
    t, eta, cols = peer()
    m = t <= DURATION + 1e-9
    idx = [cols.index(f"eta_x{x:g}") for x in GAUGES]
    scene = load_scene("stokes2", {**BASE, "particles.spacing": 0.02, "wave.ramp_periods": 1.0})
    g = _scores(scene, t[m], eta[m][:, idx])
    rows.append({
        "name": "peer_dualsphysics_dp0.02", "reference": True, "particles": 28543,
        "steps": round(175967 * DURATION / 24.0), "dt": 1.364e-4, "spacing": 0.02,
        "dtype": "float32 (DualSPHysics 5.4 CPU, OpenMP 2 threads)",
        "wall_time_s": 5107.0 * DURATION / 24.0, "particle_steps_per_s": 28543 * 175967 / 5107.0,
        "gauges": g, **_summary(g),
        "note": "DualSPHysics 5.4 on this machine kind (24 s in 5,107 s; wall time prorated to "
                "19.2 s); its ramp is one period too, so the windows are the same",
    })
    return rows


# Rows that change only the numerics of l0_0.040_dt4ms, not its physics: their spread is the
# scatter of one run's scores (the particle dynamics amplify round-off), the yardstick for every
# other difference in the study.
NUMERICS_ONLY = ["l0_0.040_dt4ms", "l0_0.040_dt4ms_float64", "l0_0.040_dt4ms_cgtol1e-4",
                 "l0_0.040_dt4ms_cgtol1e-6", "l0_0.040_dt4ms_skin0.6", "l0_0.040_dt4ms_cap1.1"]


def scatter(rows: list[dict]) -> dict | None:
    """Spread of the scores over the NUMERICS_ONLY rows present."""
    sel = [r for r in rows if r["name"] in NUMERICS_ONLY]
    if len(sel) < 2:
        return None
    out: dict = {"rows": [r["name"] for r in sel]}
    for key in ("max_RMSE", "min_R", "max_abs_height_error"):
        out[key] = [min(r[key] for r in sel), max(r[key] for r in sel)]
    for i, x in enumerate(GAUGES):
        out[f"RMSE_x{x:g}"] = [min(r["gauges"][i]["RMSE"] for r in sel),
                               max(r["gauges"][i]["RMSE"] for r in sel)]
        out[f"height_error_x{x:g}"] = [min(r["gauges"][i]["height_error"] for r in sel),
                                       max(r["gauges"][i]["height_error"] for r in sel)]
    return out


def pareto(rows: list[dict]) -> list[str]:
    """Names of the rows no other row beats in both wall time and max RMSE."""
    front = []
    for r in rows:
        if not any(o is not r and o["wall_time_s"] <= r["wall_time_s"]
                   and o["max_RMSE"] <= r["max_RMSE"]
                   and (o["wall_time_s"] < r["wall_time_s"] or o["max_RMSE"] < r["max_RMSE"])
                   for o in rows):
            front.append(r["name"])
    return sorted(front, key=lambda n: next(r["wall_time_s"] for r in rows if r["name"] == n))


def plot(data: dict, name: str = NAME) -> None:
    import matplotlib
    import matplotlib.ticker

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = data["runs"] + data["references"]
    front = set(data["pareto_front"])
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.8))
    for ax, key, unit, lim in ((axes[0], "max_RMSE", 1e3, 10.0),
                               (axes[1], "max_abs_height_error", 1e2, 5.0)):
        for r in rows:
            ref = r.get("reference", False)
            color = "0.5" if "peer" in r["name"] else ("tab:red" if r["name"] in front
                                                       else "tab:blue")
            ax.scatter(r["wall_time_s"] / 60, r[key] * unit, c=color,
                       marker="s" if ref else "o", s=30, zorder=3)
            ax.annotate(r["name"], (r["wall_time_s"] / 60, r[key] * unit), fontsize=6,
                        xytext=(3, 2), textcoords="offset points")
        sc = data.get("scatter")
        base = [r for r in rows if r["name"] == "l0_0.040_dt4ms"]
        if sc and base:
            lo, hi = sc[key]
            ax.errorbar([base[0]["wall_time_s"] / 60 * 0.93], [0.5 * (lo + hi) * unit],
                        yerr=[[0.5 * (hi - lo) * unit]], color="tab:green", capsize=3, lw=1,
                        label="spread of numerics-only changes at l0 = 0.04 m")
        fr = sorted((r for r in rows if r["name"] in front), key=lambda r: r["wall_time_s"])
        if key == "max_RMSE":
            ax.plot([r["wall_time_s"] / 60 for r in fr], [r[key] * unit for r in fr], "r-",
                    lw=0.8, zorder=2, label="Pareto front (max RMSE, wall time)")
            ax.axvline(15, color="0.6", ls=":", lw=0.8, label="15 min")
        ax.axhline(lim, color="0.6", ls="--", lw=0.8,
                   label="target: RMSE 10 mm" if key == "max_RMSE" else "target: 5 %")
        ax.set_xscale("log")
        ticks = [2, 3, 5, 10, 15, 30, 60, 90]
        ax.set_xticks(ticks)
        ax.set_xticklabels([str(t) for t in ticks])
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.set_xlabel("wall time for 19.2 s simulated (min, log)")
        ax.set_ylabel("max RMSE over x = 2, 4, 6 m (mm)" if key == "max_RMSE"
                      else "max |height error| over x = 2, 4, 6 m (%)")
        ax.legend(fontsize=7, loc="lower left")
    fig.suptitle(f"jaxmps seed case, speed against error ({machine()}); squares: "
                 "references (seed-resolution run, DualSPHysics peer in grey)", fontsize=8)
    fig.tight_layout()
    save_figure(NAME, name, fig)


def save(rows: list[dict], failed: dict | None = None, name: str = NAME) -> dict:
    """Merge ``rows`` (and a ``failed`` run: unstable or crashed, kept apart from the scored
    runs) into results/speed_vs_error/<name>.json; a later success of a failed row removes its
    failure. New rows record the commit and date they were run at (the file's stamp is that of
    its last write)."""
    from datetime import UTC, datetime

    from jaxmps import load_scene

    path = result_path(NAME, name)
    for r in rows:
        r.setdefault("recorded", {"commit": git_commit(),
                                  "date": datetime.now(UTC).isoformat(timespec="seconds")})
    old = json.loads(path.read_text()) if path.exists() else {"runs": []}
    by_name = {r["name"]: r for r in old["runs"]}
    by_name.update({r["name"]: r for r in rows})
    fails = {f["name"]: f for f in old.get("failed", [])
             if f["name"] not in by_name and f["name"] in RUNS}
    if failed is not None:
        fails[failed["name"]] = failed
        by_name.pop(failed["name"], None)
    runs = [by_name[n] for n in RUNS if n in by_name]
    refs = reference_rows(name)
    meets = [r for r in runs + refs if r["max_RMSE"] <= 0.010]
    data = {
        "duration_s": DURATION, "gauges_x": GAUGES,
        "window_rule": "per gauge: t >= t_ramp + x/c_g + 2 T to 19.2 s (6.0, 5.5, 4.9 periods "
                       "at x = 2, 4, 6 m: the ramp is one period); no phase fitting",
        "base": "stokes2 (float32, re_lap = 3.1 l0, cg_tol 1e-5, delta 0.005) with c = 100 m/s "
                "and skin 0.3 l0 pinned (BASE), then the overrides of each run",
        "base_overrides": BASE,
        "wall_time_note": "end to end, compilation included; particle_steps_per_s_steady "
                          "excludes compilation (100 compiled steps from the final state)",
        "runs": runs, "references": refs, "failed": list(fails.values()),
        "pareto_front": pareto(runs + refs),
        "scatter": scatter(runs),
        "fastest_to_rmse_10mm": min(meets, key=lambda r: r["wall_time_s"])["name"]
        if meets else None,
        "commands_note": "rows merged from runs of python experiments/speed_vs_error.py (every "
                         "run; --only NAME ... for some); 'command' is the last one, rows "
                         "without 'recorded' predate the provenance stamp",
    }
    ran = [r["name"] for r in runs] + [f["name"] for f in fails.values()]
    if not ran:
        raise SystemExit(f"{path}: no runs to write")
    write_result(NAME, name, data, scene={
        n: load_scene("stokes2", {**BASE, **RUNS[n]}) for n in ran})
    return data


def table(data: dict) -> str:
    """The study as a markdown table (the README quotes it), the Pareto front in bold."""
    front = set(data["pareto_front"])
    lines = ["| run | particles | steps | wall (s) | p-steps/s | CG it/step | rebuilds "
             "| max RMSE (mm) | min R | max abs dH (%) |", "|---" * 10 + "|"]
    for r in sorted(data["runs"] + data["references"], key=lambda r: r["wall_time_s"]):
        name = f"**{r['name']}**" if r["name"] in front else r["name"]
        cg = r.get("cg_iterations_mean")
        rb = r.get("rebuild_fraction")
        lines.append(
            f"| {name} | {r['particles']:,} | {r['steps']:,} | {r['wall_time_s']:.0f} "
            f"| {r['particle_steps_per_s']:.3g} | {'-' if cg is None else f'{cg:.1f}'} "
            f"| {'-' if rb is None else f'{100 * rb:.0f} %'} | {1e3 * r['max_RMSE']:.1f} "
            f"| {r['min_R']:.4f} | {100 * r['max_abs_height_error']:.1f} |")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", nargs="+", default=None, help="run these names (see --list)")
    ap.add_argument("--skip-done", action="store_true", help="skip names already in the JSON")
    ap.add_argument("--list", action="store_true")
    ap.add_argument("--plot-only", action="store_true")
    ap.add_argument("--table", action="store_true", help="print the JSON as a markdown table")
    ap.add_argument("--name", default=NAME,
                    help="results/speed_vs_error/NAME.json and .png (default: the full study's)")
    ap.add_argument("--one", help=argparse.SUPPRESS)  # the child process: run one, print JSON
    args = ap.parse_args()
    if args.list:
        for n, o in RUNS.items():
            print(n, o)
        return
    if args.one:
        print("ROW " + json.dumps(run_one(args.one), default=float), flush=True)
        return
    if args.table:
        print(table(json.loads(result_path(NAME, args.name).read_text())))
        return
    if args.plot_only:
        plot(save([], name=args.name), args.name)
        return
    names = args.only or list(RUNS)
    bad = [n for n in names if n not in RUNS]
    if bad:
        sys.exit(f"--only: unknown run {bad[0]!r}; allowed: {', '.join(RUNS)}")
    done = set()
    path = result_path(NAME, args.name)
    if args.skip_done and path.exists():
        done = {r["name"] for r in json.loads(path.read_text())["runs"]}
    for n in names:
        if n in done:
            continue
        print(f"== {n}: {RUNS[n]}", flush=True)
        proc = subprocess.run([sys.executable, __file__, "--one", n], capture_output=True,
                              text=True)
        rows = [ln[4:] for ln in proc.stdout.splitlines() if ln.startswith("ROW ")]
        if proc.returncode != 0 or not rows:
            err = proc.stderr.strip().splitlines()
            print(f"   {n} failed (exit {proc.returncode}): {err[-1] if err else ''}",
                  flush=True)
            save([], failed={"name": n, "overrides": RUNS[n], "exit": proc.returncode,
                             "error": err[-1] if err else ""}, name=args.name)
            continue
        row = json.loads(rows[-1])
        print(f"   {row['particles']} particles, {row['steps']} steps, "
              f"{row['wall_time_s']:.0f} s, {row['particle_steps_per_s']:.3g} p-steps/s, "
              f"CG {row['cg_iterations_mean']:.1f}, max RMSE {1e3 * row['max_RMSE']:.2f} mm, "
              f"min R {row['min_R']:.4f}, max |dH| {100 * row['max_abs_height_error']:.1f} %",
              flush=True)
        plot(save([row], name=args.name), args.name)


if __name__ == "__main__":
    main()
