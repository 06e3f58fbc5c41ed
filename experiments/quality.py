"""The quality harness (issue #20): one command scores a scheme configuration (a set of
``--set``s) on the figures that show whether the particles are quiet and the waves keep their
height, and writes one stamped JSON per configuration and part to
``experiments/results/quality/CONFIG.PART.json``; ``--table`` gathers every configuration into
``results/quality/table.json`` and ``table.md`` (the seed scheme's figures beside each).

Parts (each runs alone, so a long one can be rerun or skipped; x from the paddle or the left
wall's inner face, z = 0 at the bed; SI units):

- ``still`` (a): the ``hydrostatic`` tank (1.0 m x 0.5 m, l0 = 0.02 m, delta 0.05, dt 1 ms,
  c 100 m/s), 10 s (``--still-duration``; 60 for the long run, part name ``still60``): rms and
  max fluid speed after 2 s, the slosh amplitude (half the difference of the column-mass gauges
  at x = 0.1 and 0.9 m), the surface-particle count against the top row's, the fluid area (sum
  over columns of the highest fluid particle + l0/2, times l0) and its drift, the interior
  number density against n0, the minimum fluid pair distance (crossing / clustering), and the
  energy (kinetic; potential relative to the start).
- ``standing`` (b): the standing-wave tank of ``standing_wave.py`` at l0 = 0.016 m, dt = 2 ms,
  c = 50 m/s, delta 0.005, 3 s settling, 12 s: H = 0.03 / 0.06 / 0.15 m, i.e. 1.9 / 3.75 / 9.4
  particles per wave height: the damping gamma (1/s), mu = gamma / c_g, the energy remaining
  after 12 s (kinetic + potential, in units of the wave energy set) and the kinetic energy
  outside the mode. ``standing_coarse``: the same at l0 = 0.032 m (H = 0.06 / 0.12 m: 1.9 /
  3.75 per height), a quick screen (about a minute a case here).
- ``standing_coarse_ens``: ``standing_coarse`` on ``--members`` jittered lattices (1e-4 l0,
  seeds 1..members): the mean and standard deviation of gamma per height.
- ``linear`` (c): the ``linear`` flume with H = 0.03 m at the seed spacing (l0 = 0.016 m),
  20 s, gauges every 0.5 m from 1.5 to 6.5 m: the heights against linear theory at 2, 4, 6 m and
  the incident wave's spatial decay mu (``metrics.incident_decay_fit``).
- ``default``: the main job (the ``default`` flume, one run on the regular lattice): heights,
  R and RMSE at 2 / 4 / 6 m and its wall time.
- ``scatter_small`` / ``scatter_default`` (d): ``--members`` (default 8) runs of
  ``small_flume`` / ``default`` that differ only by ``particles.seed`` with
  ``particles.jitter = 1e-4`` (l0): the standard deviation over members of each gauge's mean
  zero-down-crossing height and of the incident height (two-gauge separation on small_flume,
  three-gauge on default), relative to the members' mean.
- ``seed`` / ``seed025`` (e): ``stokes2`` (the seed case, l0 = 0.016 m, dt = 2 ms) and the
  same at l0 = 0.025 m with dt = 4 ms (the speed study's front setting, about 18,000 particles):
  heights, R (unfitted and phase-fitted) and RMSE at 2 / 4 / 6 m. ``--reuse JSON`` takes a
  stamped stokes2 run of the same resolved scene instead of running it again.
- cost (f): every part records wall time, particle count, steps and CG iterations per step.

    python experiments/quality.py CONFIG [--set key=value ...] --part PART [--part ...]
        [--members 8] [--still-duration 10]
    python experiments/quality.py --table

The configuration's ``--set``s go on top of each part's base scene; ``seed`` (no ``--set``) is
the seed scheme as shipped. A configuration's JSONs record its sets, so ``--table`` needs
nothing else.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import RESULTS, write_result  # noqa: E402

from jaxmps import load_scene, metrics, simulate  # noqa: E402
from jaxmps.analysis import score_gauges, wave_case, window  # noqa: E402
from jaxmps.gauges import column_mass  # noqa: E402
from jaxmps.observables import OBSERVABLE  # noqa: E402
from jaxmps.scene import from_toml, parse_override  # noqa: E402
from jaxmps.simulate import SimulationError  # noqa: E402
from jaxmps.step import default_params, make_model  # noqa: E402
from jaxmps.trajectory import trajectory  # noqa: E402

FOLDER = "quality"
PARTS = ("still", "still60", "standing", "standing_coarse", "standing_coarse_ens", "linear",
         "default",
         "scatter_small", "scatter_default", "seed", "seed025")
STANDING = {"standing": (0.016, (0.03, 0.06, 0.15)), "standing_coarse": (0.032, (0.06, 0.12))}
JITTER = 1e-4


def _sets(pairs: list[str]) -> dict:
    return dict(parse_override(s) for s in pairs)


def _cost(res) -> dict:
    """Cost figures of a :class:`jaxmps.simulate.RunResult`."""
    return {"particles": res.n_particles, "steps": res.n_steps, "wall_time_s": res.wall_time_s,
            "cg_iterations_mean": float(np.mean(res.diagnostics["cg_iterations"])),
            "cg_nonconverged": int(res.cg_nonconverged)}


# -- (a) still tank ---------------------------------------------------------------------------
def part_still(config: str, sets: dict, duration: float) -> dict:
    """Still water in the hydrostatic tank: speeds, slosh, surface count, area drift."""
    over = {"time.duration": duration, "output.frame_interval": 0.0, **sets}
    scene = load_scene("hydrostatic", over)
    model = make_model(scene)
    params = default_params(scene)
    state = model.initial_state(params)
    nbrs = model.plan.allocate(state.position)
    step = model.make_step()
    fluid_np = model.fluid_np
    fluid = jnp.asarray(fluid_np)
    l0 = model.particles.l0
    nx = int(round(model.particles.length / l0))
    xg = jnp.asarray([0.1, 0.5, 0.9], model.dtype)
    width = scene["gauges.width"] * l0
    energy = OBSERVABLE["energy"](model)
    every = max(1, int(round(0.02 / model.dt)))
    n_samples = int(round(duration / (every * model.dt)))
    n0 = model.n0_lap if model.config.physics.source_radius == "re_lap" else model.n0_n

    def observe(s):
        u2 = jnp.sum(s.velocity**2, axis=1)
        ms = jnp.sum(jnp.where(fluid, u2, 0.0)) / jnp.sum(fluid)
        x, z = s.position[:, 0], s.position[:, 1]
        col = jnp.clip(jnp.floor(x / l0).astype(jnp.int32), 0, nx - 1)
        top = jax.ops.segment_max(jnp.where(fluid, z, -jnp.inf), col, num_segments=nx)
        area = jnp.sum(jnp.where(jnp.isfinite(top), top + 0.5 * l0, 0.0)) * l0
        # Interior number density: the state's n_prev (n at the start of the last step, at the
        # source radius), over fluid particles more than 3 l0 from the walls and the surface.
        inner = fluid & (x > 3 * l0) & (x < model.particles.length - 3 * l0) & (z > 3 * l0) \
            & (z < top[col] - 3 * l0)
        n_in = jnp.sum(jnp.where(inner, s.n_prev, 0.0)) / jnp.maximum(jnp.sum(inner), 1)
        return (jnp.stack([ms, area, n_in / n0]),
                column_mass(s.position, fluid, xg, l0, width), energy(s))

    obs0 = observe(state)
    run = jax.jit(trajectory(step, observe, n_samples, every))
    t0 = time.perf_counter()
    (state, nbrs), ((scal, gauges, en), d) = run((state, nbrs), params)
    jax.block_until_ready(scal)
    wall = time.perf_counter() - t0
    if bool(nbrs.did_buffer_overflow):
        # The particles compacted beyond the list's capacity (x1.5 of the lattice's): a failure
        # of the scheme in this tank, recorded as such.
        return {"scene_name": "hydrostatic", "overrides": over, "duration_s": duration,
                "particles": model.n, "wall_time_s": wall,
                "failed": "the neighbour list overflowed: the particles compacted beyond "
                          "solver.capacity_multiplier times the lattice's neighbour count"}, scene
    t = (np.arange(n_samples) + 1) * every * model.dt
    after = t > 2.0
    scal = np.asarray(scal, np.float64)
    g = np.asarray(gauges, np.float64) - np.asarray(obs0[1], np.float64)[None]
    slosh = 0.5 * (g[:, 0] - g[:, 2])
    en = np.asarray(en, np.float64)
    en0 = np.asarray(obs0[2], np.float64)
    area0 = float(obs0[0][1])
    max_speed = np.asarray(d.max_speed, np.float64).reshape(-1)
    n_surf = np.asarray(d.n_surface).reshape(-1)
    min_d = np.asarray(d.min_distance, np.float64).reshape(-1)
    steps_t = (np.arange(max_speed.size) + 1) * model.dt
    st_after = steps_t > 2.0
    return {
        "scene_name": "hydrostatic", "overrides": over, "duration_s": duration,
        "particles": model.n, "fluid": int(fluid_np.sum()), "l0": l0, "dt": model.dt,
        "steps": int(max_speed.size), "wall_time_s": wall,
        "cg_iterations_mean": float(np.mean(np.asarray(d.cg_iterations))),
        "cg_nonconverged": int(np.sum(~np.asarray(d.cg_converged))),
        "rms_speed_after_2s": float(np.sqrt(np.mean(scal[after, 0]))),
        "rms_speed_last_second": float(np.sqrt(np.mean(scal[t > t[-1] - 1.0, 0]))),
        "max_speed_after_2s": float(max_speed[st_after].max()),
        "slosh_amplitude_after_2s": float(np.max(np.abs(slosh[after] - slosh[after].mean()))),
        "surface_count_top_row": nx,
        "surface_count_mean_after_2s": float(n_surf[st_after].mean()),
        "surface_count_max_after_2s": int(n_surf[st_after].max()),
        "area_initial_m2": area0,
        "area_drift_end": float(scal[-1, 1] / area0 - 1.0),
        "area_drift_max_abs": float(np.max(np.abs(scal[:, 1] / area0 - 1.0))),
        "interior_n_over_n0_start": float(obs0[0][2]),
        "interior_n_over_n0_end": float(scal[-1, 2]),
        "min_pair_distance_over_l0_after_2s": float(min_d[st_after].min() / l0),
        "n_bad_max": int(np.max(np.asarray(d.n_bad))),
        "kinetic_energy_end_J_per_m": float(en[-1, 0]),
        "potential_energy_change_end_J_per_m": float(en[-1, 1] - en0[1]),
        "series": {"t": t[::5].round(3).tolist(),
                   "rms_speed": np.sqrt(scal[::5, 0]).round(6).tolist(),
                   "area_drift": (scal[::5, 1] / area0 - 1.0).round(6).tolist(),
                   "slosh": slosh[::5].round(6).tolist()},
    }, scene


# -- (b) standing wave ------------------------------------------------------------------------
def part_standing_ens(config: str, set_args: list[str], members: int) -> tuple[dict, dict]:
    """``standing_coarse`` on ``members`` jittered lattices (seeds 1..members): the mean and
    the standard deviation of gamma per height, since one run's gamma is a draw."""
    cases, scenes = {}, {}
    for seed in range(1, members + 1):
        extra = [f"particles.jitter={JITTER}", f"particles.seed={seed}"]
        out, sc = part_standing(config, {}, "standing_coarse", set_args + extra,
                                suffix=f"_seed{seed}")
        scenes.update(sc)
        for key, case in out["cases"].items():
            cases.setdefault(key, []).append(case)
    summary = {}
    for key, runs in cases.items():
        g = np.asarray([c["gamma"] for c in runs if c.get("gamma") is not None], np.float64)
        e = np.asarray([c["energy_remaining_end"] for c in runs
                        if c.get("energy_remaining_end") is not None], np.float64)
        summary[key] = {"height": runs[0]["height"],
                        "particles_per_height": runs[0]["particles_per_height"],
                        "members": len(runs), "failed": sum(c.get("gamma") is None for c in runs),
                        "gamma_mean": float(g.mean()) if g.size else None,
                        "gamma_std": float(g.std(ddof=1)) if g.size > 1 else None,
                        "gamma": g.tolist(),
                        "energy_remaining_mean": float(e.mean()) if e.size else None,
                        "wall_time_s": float(sum(c["wall_time_s"] for c in runs))}
    return {"l0": STANDING["standing_coarse"][0], "jitter_l0": JITTER, "cases": summary}, scenes


def part_standing(config: str, sets: dict, part: str, set_args: list[str],
                  suffix: str = "") -> tuple[dict, dict]:
    """Runs standing_wave.py once per height (a process each); collects their figures."""
    l0, heights = STANDING[part]
    cases, scenes = {}, {}
    for h in heights:
        name = f"{config}.{part}_H{h:g}{suffix}"
        cmd = [sys.executable, str(Path(__file__).with_name("standing_wave.py")),
               "--duration", "12", "--settle", "3", "--height", str(h),
               "--set", f"particles.spacing={l0}", "--set", "time.dt=0.002",
               *[a for s in set_args for a in ("--set", s)],
               "--folder", FOLDER, "--name", name]
        print(" ".join(cmd), flush=True)
        done = subprocess.run(cmd)
        if done.returncode != 0:  # recorded as a failed case; the other heights still run
            cases[f"H{h:g}"] = {"height": h, "particles_per_height": h / l0, "gamma": None,
                                "failed": f"standing_wave.py exited {done.returncode}",
                                "wall_time_s": 0.0}
            continue
        r = json.loads((RESULTS / FOLDER / f"{name}.json").read_text())
        scenes[name] = r["scene"]
        cases[f"H{h:g}"] = {
            "json": f"{name}.json", "height": h, "particles_per_height": h / l0,
            "gamma": r["gamma"], "mu_equivalent": r["mu_equivalent"],
            "period_measured": r["period_measured"], "period_theory": r["period_theory"],
            "energy_remaining_end": r.get("energy_remaining_end"),
            "kinetic_fraction_outside_mode_mean": r.get("kinetic_fraction_outside_mode_mean"),
            "settle_max_speed_last_fifth": r["settle_max_speed_last_fifth"],
            "wall_time_s": r["wall_time_s"], "particles": r["particles"],
            "cg_iterations_mean": r["cg_iterations_mean"]}
    return {"l0": l0, "cases": cases}, scenes


# -- (c), (e) flume scoring -------------------------------------------------------------------
def _flume(scene_name: str, over: dict) -> tuple[dict, object]:
    """Run and score a flume scene; a run that stops (SimulationError: overflow, escaped or
    non-finite particles) is returned as ``{"failed": message}``, not raised, so that the
    configuration keeps its failing figure."""
    scene = load_scene(scene_name, over)
    try:
        res = simulate(scene)
    except SimulationError as err:
        return {"scene_name": scene_name, "overrides": over, "failed": str(err)}, scene
    t, eta = res.gauge_t, res.gauge_eta
    scores = score_gauges(scene, t, eta)
    return {"scene_name": scene_name, "overrides": over, **_cost(res), "gauges": scores,
            "t": t, "eta": eta}, scene


def part_linear(config: str, sets: dict) -> tuple[dict, object]:
    xs = [round(1.5 + 0.5 * i, 2) for i in range(11)]
    over = {"wave.height": 0.03, "gauges.x": xs, "output.frame_interval": 0.0, **sets}
    out, scene = _flume("linear", over)
    if "failed" in out:
        return out, scene
    t, eta = out.pop("t"), out.pop("eta")
    case = wave_case(scene)
    t0 = max(window(scene, x, t[-1])[0] for x in xs)
    m = t >= t0
    z = [complex(metrics.harmonic_fit(t[m], eta[m, g], case.omega, 2)["complex"][0])
         for g in range(len(xs))]
    fit = metrics.incident_decay_fit(np.asarray(xs), np.asarray(z), case.k)
    out["gauges"] = [s for s in out["gauges"] if s["x"] in (2.0, 4.0, 6.0)]
    out["decay_fit"] = {**fit, "window": [float(t0), float(t[-1])], "gauges": xs}
    return out, scene


def _physics_values(toml_text: str) -> dict:
    """A resolved scene's values (``from_toml``: keys added since it ran take their
    defaults, which keep the behaviour it had) without its name and output keys, the ones a
    run's figures do not depend on."""
    values = from_toml(toml_text).values
    return {k: v for k, v in values.items() if k != "name" and not k.startswith("output.")}


def part_seed(config: str, sets: dict, spacing: float | None,
              reuse: Path | None = None) -> tuple[dict, object]:
    coarse = {"particles.spacing": spacing, "time.dt": 0.004} if spacing else {}
    over = {"output.frame_interval": 0.0, **coarse, **sets}
    if reuse is not None:
        # A stamped run of the same scene (e.g. stokes2_seed.py's) scored by the same
        # score_gauges: its figures are this part's; nothing is rerun.
        scene = load_scene("stokes2", over)
        src = json.loads(Path(reuse).read_text())
        a, b = _physics_values(src["scene"]), _physics_values(scene.to_toml())
        differ = sorted(k for k in set(a) | set(b) if a.get(k) != b.get(k))
        if differ:
            raise SystemExit(f"--reuse: {reuse} ran another scene than this part's: {differ}")
        keep = ("particles", "steps", "wall_time_s", "cg_iterations_mean", "gauges")
        return {"scene_name": "stokes2", "overrides": over, **{k: src[k] for k in keep},
                "reused_from": {"json": str(reuse), "commit": src["commit"],
                                "command": src["command"], "date": src["date"]}}, scene
    out, scene = _flume("stokes2", over)
    out.pop("t", None), out.pop("eta", None)
    return out, scene


# -- (d) scatter ------------------------------------------------------------------------------
def part_scatter(config: str, sets: dict, scene_name: str, members: int) -> tuple[dict, dict]:
    rows, scenes, failed = [], {}, []
    for seed in range(1, members + 1):
        over = {"particles.jitter": JITTER, "particles.seed": seed,
                "output.frame_interval": 0.0, **sets}
        r, scene = _flume(scene_name, over)
        scenes[f"seed{seed}"] = scene
        if "failed" in r:
            failed.append({"seed": seed, "failed": r["failed"]})
            print(f"member {seed}: failed: {r['failed']}", flush=True)
            continue
        t, eta = r.pop("t"), r.pop("eta")
        case = wave_case(scene)
        xs = list(scene["gauges.x"])
        t0 = max(window(scene, x, t[-1])[0] for x in xs)
        m = t >= t0
        if len(xs) >= 3:
            inc = metrics.reflection_three_gauge(t[m], eta[m].T, np.asarray(xs), case.k,
                                                 case.omega)
        else:
            inc = metrics.reflection_two_gauge(t[m], eta[m, 0], eta[m, 1], xs[1] - xs[0],
                                               case.k, case.omega)
        rows.append({"seed": seed, "heights": [s["height"] for s in r["gauges"]],
                     "height_errors": [s["height_error"] for s in r["gauges"]],
                     "incident_height": 2 * inc["a_incident"], "Kr": inc["Kr"],
                     "wall_time_s": r["wall_time_s"],
                     "cg_iterations_mean": r["cg_iterations_mean"]})
        print(f"member {seed}: heights {rows[-1]['heights']}, incident "
              f"{rows[-1]['incident_height']:.5f} m", flush=True)
    if len(rows) < 2:  # no spread to report
        return {"scene_name": scene_name, "members": members, "jitter_l0": JITTER,
                "failed": f"{len(failed)} of {members} members failed",
                "failed_members": failed, "rows": rows}, scenes
    h = np.asarray([r["heights"] for r in rows], np.float64)
    hi = np.asarray([r["incident_height"] for r in rows], np.float64)
    out = {"scene_name": scene_name, "members": members, "jitter_l0": JITTER,
           "gauges_x": xs, "particles": r["particles"], "steps": r["steps"],
           "height_mean": h.mean(0).tolist(),
           "height_std_relative": (h.std(0, ddof=1) / h.mean(0)).tolist(),
           "height_error_mean": (h.mean(0) / scene["wave.height"] - 1).tolist(),
           "incident_height_mean": float(hi.mean()),
           "incident_height_std_relative": float(hi.std(ddof=1) / hi.mean()),
           "wall_time_s": float(sum(r["wall_time_s"] for r in rows)),
           "cg_iterations_mean": float(np.mean([r["cg_iterations_mean"] for r in rows])),
           "rows": rows, "failed_members": failed}
    return out, scenes


# -- the table --------------------------------------------------------------------------------
def _at(part: dict, x: float) -> dict:
    """The gauge score at x (m) of a part's ``gauges`` list."""
    return next(g for g in part["gauges"] if abs(g["x"] - x) < 1e-9)


def _fmt(v, spec=".3g") -> str:
    if isinstance(v, str):
        return v
    return "-" if v is None else format(v, spec)


def table() -> None:
    """results/quality/table.json and table.md: one row per configuration and figure."""
    folder = RESULTS / FOLDER
    data: dict[str, dict] = {}
    for p in sorted(folder.glob("*.json")):
        if p.stem == "table" or p.stem.count(".") != 1:
            continue
        config, part = p.stem.split(".")
        if part not in PARTS or config in SUPERSEDED:
            continue
        data.setdefault(config, {})[part] = json.loads(p.read_text())
    rows = []  # (figure, target, {config: value})

    def add(figure, target, fn):
        vals = {}
        for c, parts in data.items():
            try:
                vals[c] = fn(parts)
            except (KeyError, TypeError, IndexError):
                vals[c] = None
        rows.append((figure, target, vals))

    for part in ("still", "linear", "default", "scatter_small", "scatter_default", "seed",
                 "seed025"):
        add(f"{part}: failed", "-", lambda p, part=part: p[part].get("failed") and "FAILED")
    add("still: rms speed after 2 s (mm/s)", "<= 1",
        lambda p: 1e3 * p["still"]["rms_speed_after_2s"])
    add("still: max speed after 2 s (mm/s)", "<= 5",
        lambda p: 1e3 * p["still"]["max_speed_after_2s"])
    add("still: area drift over 10 s (%)", "abs <= 0.3",
        lambda p: 100 * p["still"]["area_drift_end"])
    add("still: slosh amplitude (mm)", "-", lambda p: 1e3 * p["still"]["slosh_amplitude_after_2s"])
    add("still: surface particles (mean / top row)", "1",
        lambda p: p["still"]["surface_count_mean_after_2s"] / p["still"]["surface_count_top_row"])
    add("still: min pair distance (l0)", "no clustering",
        lambda p: p["still"]["min_pair_distance_over_l0_after_2s"])
    add("still60: area drift over 60 s (%)", "abs <= 0.3",
        lambda p: 100 * p["still60"]["area_drift_end"])
    for h, per in ((0.03, 1.9), (0.06, 3.75), (0.15, 9.4)):
        tgt = {0.03: "<= 0.01", 0.06: "<= 0.005"}.get(h, "-")
        add(f"standing: gamma, {per} per H (1/s)", tgt,
            lambda p, h=h: p["standing"]["cases"][f"H{h:g}"]["gamma"])
        add(f"standing: energy left after 12 s, {per} per H", "1",
            lambda p, h=h: p["standing"]["cases"][f"H{h:g}"]["energy_remaining_end"])
    for h, per in ((0.06, 1.9), (0.12, 3.75)):
        add(f"standing_coarse: gamma, {per} per H (1/s)", "-",
            lambda p, h=h: p["standing_coarse"]["cases"][f"H{h:g}"]["gamma"])
        add(f"standing_coarse_ens: gamma mean, {per} per H (1/s)", "-",
            lambda p, h=h: p["standing_coarse_ens"]["cases"][f"H{h:g}"]["gamma_mean"])
        add(f"standing_coarse_ens: gamma std, {per} per H (1/s)", "-",
            lambda p, h=h: p["standing_coarse_ens"]["cases"][f"H{h:g}"]["gamma_std"])
    for x in (2, 4, 6):
        add(f"linear H=0.03: height error at {x} m (%)", "abs <= 5",
            lambda p, x=x: 100 * _at(p["linear"], x)["height_error"])
    add("linear H=0.03: decay mu (1/m)", "-", lambda p: p["linear"]["decay_fit"]["mu"])
    for x in (2, 4, 6):
        add(f"default: height error at {x} m (%)", "abs <= 4",
            lambda p, x=x: 100 * _at(p["default"], x)["height_error"])
    add("default: wall time (s)", "<= today's", lambda p: p["default"]["wall_time_s"])
    add("scatter small_flume: incident height std (%)", "<= 0.5",
        lambda p: 100 * p["scatter_small"]["incident_height_std_relative"])
    add("scatter default: max gauge height std (%)", "<= 1",
        lambda p: 100 * max(p["scatter_default"]["height_std_relative"]))
    add("default: max abs height error of the members' mean (%)", "<= 4",
        lambda p: 100 * max(abs(e) for e in p["scatter_default"]["height_error_mean"]))
    for part, lab in (("seed", "seed l0=0.016"), ("seed025", "seed l0=0.025")):
        for x in (2, 4, 6):
            add(f"{lab}: height error at {x} m (%)", "abs <= 2" if part == "seed" else "abs <= 4",
                lambda p, x=x, part=part: 100 * _at(p[part], x)["height_error"])
            add(f"{lab}: R phase-fitted at {x} m", ">= 0.997" if part == "seed" else "-",
                lambda p, x=x, part=part: _at(p[part], x)["R_phase_fitted"])
            add(f"{lab}: RMSE at {x} m (mm)", "<= 6" if part == "seed" else "<= 7.5",
                lambda p, x=x, part=part: 1e3 * _at(p[part], x)["RMSE"])
    for part in ("still", "standing", "scatter_default", "seed"):
        add(f"cost: {part} wall time (s)", "-", lambda p, part=part: (
            sum(c["wall_time_s"] for c in p[part]["cases"].values()) if part == "standing"
            else p[part]["wall_time_s"]))
    add("cost: still CG iterations per step", "-", lambda p: p["still"]["cg_iterations_mean"])
    configs = sorted(data, key=lambda c: (c != "seed", c))
    lines = ["| figure | target | " + " | ".join(configs) + " |",
             "|---|---|" + "---|" * len(configs)]
    for fig, tgt, vals in rows:
        if all(vals[c] is None for c in configs):
            continue
        lines.append(f"| {fig} | {tgt} | " + " | ".join(_fmt(vals[c]) for c in configs) + " |")
    sets = {c: next(iter(p.values())).get("config_sets", []) for c, p in data.items()}
    md = "\n".join(lines) + "\n\nConfigurations:\n" + "\n".join(
        f"- `{c}`: " + (" ".join(f"`--set {s}`" for s in sets[c]) or "the seed scheme as shipped")
        for c in configs) + "\n"
    (folder / "table.md").write_text(md)
    scenes = {f"{c}.{part}": (v["scene"] if isinstance(v["scene"], str)
                              else next(iter(v["scene"].values())))
              for c, parts in data.items() for part, v in parts.items()}
    path = write_result(FOLDER, "table", {
        "configs": configs, "config_sets": sets,
        "rows": [{"figure": f, "target": t, "values": v} for f, t, v in rows],
        "sources": sorted(f"{c}.{p}.json" for c, ps in data.items() for p in ps)},
        scene=scenes)
    print(md)
    index(path)


INDEX = Path(__file__).resolve().parent / "README.md"
START, END = "<!-- quality-index: start -->\n", "<!-- quality-index: end -->"

# Configurations whose option changed form after they ran: their JSONs stay (the measurement
# that led to the change), indexed as superseded, with what replaced them.
_REST_FIRST = ("superseded by the `*_restin*` configurations: measured with physics.shift_rest's "
               "first form (1d14f8a), which also shifted the surface layer at rest; the form "
               "since leaves the surface layer to the speed term")
SUPERSEDED = {"consistent_ops_rest02": _REST_FIRST, "consistent_ops_rest005": _REST_FIRST,
              "ops_rest02": _REST_FIRST}


def index(table_path: Path) -> None:
    """Rewrite the rows of experiments/README.md's quality section (between its markers): one
    row per JSON under results/quality/, with its command, run time and status."""
    rows = ["| JSON | recorded command | run time here | status |", "|---|---|---|---|"]
    for p in sorted((RESULTS / FOLDER).glob("*.json")):
        d = json.loads(p.read_text())
        png = p.with_suffix(".png")
        link = f"[{p.name}](results/{FOLDER}/{p.name})" + (
            f" ([png](results/{FOLDER}/{png.name}))" if png.is_file() else "")
        wall = d.get("wall_time_s")
        if wall is None and "cases" in d:
            wall = sum(c["wall_time_s"] for c in d["cases"].values())
        run = f"{wall:,.0f} s" if isinstance(wall, int | float) else "-"
        what = ("the combined table" if p.stem == "table" else
                f"configuration `{d.get('config')}`, part `{d.get('part')}`"
                if "part" in d else "a case of a standing part")
        if "part" not in d and "_seed" in p.stem:
            what = "a member of a standing_coarse_ens part"
        if "reused_from" in d:
            what += f" (figures of {d['reused_from']['json']}, not rerun)"
        cmd = d["command"].replace("|", "\\|")
        config = p.stem.split(".", 1)[0]
        status = (f"{SUPERSEDED[config]} ({what})" if config in SUPERSEDED
                  else f"current: {what}")
        rows.append(f"| {link} | `{cmd}` | {run} | {status} |")
    text = INDEX.read_text()
    if START not in text or END not in text:
        raise SystemExit(f"{INDEX}: the quality section's markers are missing")
    pre, rest = text.split(START, 1)
    post = rest.split(END, 1)[1]
    INDEX.write_text(pre + START + "\n".join(rows) + "\n" + END + post)
    print(f"wrote {INDEX} (quality rows)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("config", nargs="?", help="the configuration's name (file stem)")
    ap.add_argument("--set", dest="sets", action="append", default=[])
    ap.add_argument("--part", action="append", choices=PARTS, default=[])
    ap.add_argument("--members", type=int, default=8)
    ap.add_argument("--table", action="store_true")
    ap.add_argument("--reuse", type=Path, default=None,
                    help="seed / seed025: take the figures of this stamped stokes2 result "
                         "(same resolved scene but output keys) instead of running it")
    args = ap.parse_args()
    if args.table:
        table()
        return
    if not args.config or "." in args.config or "/" in args.config:
        raise SystemExit("quality.py: give a configuration name without '.' or '/', e.g. seed")
    if not args.part:
        raise SystemExit(f"quality.py: give at least one --part of {', '.join(PARTS)}")
    sets = _sets(args.sets)
    if sets.get("solver.dtype") == "float64":
        jax.config.update("jax_enable_x64", True)
    for part in args.part:
        print(f"== {args.config}: {part}", flush=True)
        if part in ("still", "still60"):
            out, scene = part_still(args.config, sets, 10.0 if part == "still" else 60.0)
        elif part == "standing_coarse_ens":
            out, scene = part_standing_ens(args.config, args.sets, args.members)
        elif part in STANDING:
            out, scene = part_standing(args.config, sets, part, args.sets)
        elif part == "linear":
            out, scene = part_linear(args.config, sets)
        elif part == "default":
            out, scene = _flume("default", {"output.frame_interval": 0.0, **sets})
            out.pop("t", None), out.pop("eta", None)
        elif part == "scatter_small":
            out, scene = part_scatter(args.config, sets, "small_flume", args.members)
        elif part == "scatter_default":
            out, scene = part_scatter(args.config, sets, "default", args.members)
        else:
            out, scene = part_seed(args.config, sets, 0.025 if part == "seed025" else None,
                                   args.reuse)
        out = {"config": args.config, "config_sets": args.sets, "part": part, **out}
        write_result(FOLDER, f"{args.config}.{part}", out, scene=scene)
        keys = [k for k, v in out.items() if isinstance(v, int | float) and not isinstance(v, bool)]
        print({k: out[k] for k in keys})


if __name__ == "__main__":
    main()
