"""Standing-wave decay: how fast the method damps a free linear wave, with no wavemaker, no
absorber and no gauge-to-gauge scatter. Writes experiments/results/standing_wave/NAME.json
(+ .png).

A closed tank of length L (default: half the flume wave's length, so mode 1 has the linear
case's wavenumber, k = pi / L = 1.405 1/m at h = 0.64 m and T = 2 s) starts flat, with the
hydrostatic pressure and the linear standing wave's velocity at its zero crossing
(``jaxmps.wavetheory.standing_wave_velocity``)
(z = 0 at the bed, x from the left wall's inner face):

    u = -(a g k / omega) cosh(k z) / cosh(k h) sin(k x),
    w =  (a g k / omega) sinh(k z) / cosh(k h) cos(k x),

so that eta(x, t) = a cos(k x) sin(omega t) e^{-gamma t} in linear theory (gamma = 2 nu k^2 =
4e-6 1/s for water, i.e. none). Column-mass gauges at a spread of x (away from the node at
L / 2) are sampled every 0.02 s; the mode amplitude A(t) is their least-squares fit to
A cos(k x); its first harmonic over each period, at the periodogram's peak frequency, gives an
envelope, and the envelope's log-linear fit after the first period the temporal damping rate
gamma (1/s); divided by the linear group velocity it is the equivalent spatial decay of a
progressive wave, mu = gamma / c_g (1/m), to compare with ``experiments/linear_amplitude.py``'s
flume fits. ``--settle S`` first runs S seconds of still water, so that the lattice's
compression transient has decayed when the wave is set (the runs quoted in the README use 3 s).
Every sample also records the fluid's kinetic and potential energy (J/m, relative to the settled
still water, in units of the wave energy set at t = 0) and the least-squares amplitude of the
mode's velocity shape in the particle velocities, so the kinetic energy outside the mode (the
background flow and particle noise) can be followed; a run with ``--height 1e-4`` measures the
still water's own.

    python experiments/standing_wave.py [--set particles.spacing=0.032 ...] [--height 0.03]
        [--settle 3] [--duration 20] [--mode 1] [--name standing_wave]
    python experiments/standing_wave.py --refit experiments/results/standing_wave/*.json
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import save_figure, write_refit, write_result  # noqa: E402

from jaxmps import load_scene, wavetheory  # noqa: E402
from jaxmps.gauges import column_mass  # noqa: E402
from jaxmps.observables import OBSERVABLE  # noqa: E402
from jaxmps.scene import parse_override  # noqa: E402
from jaxmps.step import default_params, make_model  # noqa: E402
from jaxmps.trajectory import trajectory  # noqa: E402

# The flume's numerics (the linear_amplitude probes): l0 = 0.032 m, dt = 4 ms, c = 50 m/s,
# delta = 0.005. Any of them can be changed with --set.
BASE = {"tank.depth": 0.64, "tank.height": 0.9, "particles.spacing": 0.032,
        "time.dt": 0.004, "physics.c": 50.0, "physics.delta": 0.005,
        "probes.points": [], "output.frame_interval": 0.0}


def envelope(t: np.ndarray, amp: np.ndarray, omega: float) -> tuple[np.ndarray, np.ndarray]:
    """First-harmonic magnitude of ``amp`` (T,) over consecutive whole periods of 2 pi / omega:
    (centre times, magnitudes), both (P,)."""
    period = 2 * math.pi / omega
    dt = t[1] - t[0]
    per = int(round(period / dt))
    centres, mags = [], []
    for s in range(0, len(t) - per + 1, per):
        tt, yy = t[s:s + per], amp[s:s + per]
        c = 2.0 / per * np.sum(yy * np.exp(-1j * omega * tt))
        centres.append(float(tt.mean()))
        mags.append(float(abs(c)))
    return np.asarray(centres), np.asarray(mags)


def measured_omega(t: np.ndarray, amp: np.ndarray, omega0: float) -> float:
    """Angular frequency (rad/s) of the periodogram peak of ``amp`` within 0.7-1.3 omega0
    (step 1e-4 omega0); unlike zero crossings, particle-scale noise does not move it."""
    grid = omega0 * np.linspace(0.7, 1.3, 6001)
    power = np.abs(np.exp(-1j * grid[:, None] * t[None, :]) @ (amp - amp.mean())) ** 2
    return float(grid[np.argmax(power)])


def analyse(t: np.ndarray, amp: np.ndarray, omega: float, cg: float) -> dict:
    """Figures of a mode amplitude record ``amp`` (T,) in units of a at times ``t`` (T,) s:
    measured frequency, per-period envelope, and its log-linear decay fit after the first
    period (gamma 1/s; mu = gamma / c_g 1/m, ``cg`` the linear group velocity m/s)."""
    om = measured_omega(t, amp, omega)
    tc, mag = envelope(t, amp, om)
    keep = tc > 2 * math.pi / om  # the first period holds the start-up transient
    slope, icpt = np.polyfit(tc[keep], np.log(mag[keep]), 1)
    gamma = -float(slope)
    return {
        "omega_measured": om, "period_measured": 2 * math.pi / om,
        "amplitude_start": float(math.exp(icpt)),
        "gamma": gamma, "mu_equivalent": gamma / cg,
        "loss_over_6m_equivalent": 1 - math.exp(-6 * gamma / cg),
        "amplitude_ratio_end": float(mag[-1]),
        "envelope": {"t": tc.tolist(), "amplitude": mag.tolist()},
    }


def plot(res: dict, name: str, folder: str = "standing_wave") -> None:
    """results/standing_wave/NAME.png: the mode amplitude, its per-period envelope and the
    decay fit."""
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return
    t = np.asarray(res["series"]["t"])
    env = res["envelope"]
    fig, ax = plt.subplots(figsize=(8, 3.5))
    ax.plot(t, res["series"]["mode_amplitude"], lw=0.8, label="mode amplitude A(t) / a")
    ax.plot(env["t"], env["amplitude"], "o", ms=3, label="first harmonic per period")
    ax.plot(t, res["amplitude_start"] * np.exp(-res["gamma"] * t), "--",
            label=f"fit: gamma = {res['gamma']:.4f} 1/s (mu = {res['mu_equivalent']:.4f} 1/m)")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("A / a")
    ax.legend(fontsize=8, loc="lower left")
    ax.set_title(f"standing wave, mode {res['mode']}, L = {res['tank_length']:.3f} m, "
                 f"l0 = {res['l0']} m, dt = {res['dt']} s, H = {res['height']} m")
    fig.tight_layout()
    save_figure(folder, name, fig)


def summary(res: dict) -> str:
    return (f"N={res['particles']}, {res['wall_time_s']:.0f} s, T {res['period_measured']:.4f} s "
            f"(theory {res['period_theory']:.4f}), gamma {res['gamma']:.4f} 1/s, mu = gamma/c_g "
            f"{res['mu_equivalent']:.4f} 1/m, start {res['amplitude_start']:.3f} a, end "
            f"{res['amplitude_ratio_end']:.3f} a")


def refit(path: Path) -> None:
    """Recompute a result's figures from its stored series (after an analysis change), in
    place: the run's provenance stays, the refit's own goes under ``refit``."""
    res = json.loads(path.read_text())
    t = np.asarray(res["series"]["t"])
    res.update(analyse(t, np.asarray(res["series"]["mode_amplitude"]), res["omega_theory"],
                       res["group_velocity"]))
    print(summary(res))
    write_refit(path, res)
    plot(res, path.stem, path.parent.name)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--set", dest="sets", action="append", default=[])
    ap.add_argument("--height", type=float, default=0.03, help="wave height 2a (m)")
    ap.add_argument("--period", type=float, default=2.0,
                    help="sets L = mode x half the linear wavelength at this period (s)")
    ap.add_argument("--mode", type=int, default=1, help="mode number: k = mode pi / L")
    ap.add_argument("--duration", type=float, default=20.0)
    ap.add_argument("--interval", type=float, default=0.02)
    ap.add_argument("--settle", type=float, default=0.0,
                    help="seconds of still water before the wave is set (s)")
    ap.add_argument("--settle-delta", type=float, default=None,
                    help="artificial-viscosity delta during --settle only (default: the "
                         "scene's, as for the wave)")
    ap.add_argument("--name", default="standing_wave")
    ap.add_argument("--folder", default="standing_wave",
                    help="results/FOLDER/ receives NAME.json and NAME.png (experiments/quality.py "
                         "writes its cases to results/quality/)")
    ap.add_argument("--refit", type=Path, nargs="+", default=None,
                    help="recompute the figures of these result JSONs from their series")
    args = ap.parse_args()
    if args.refit:
        for path in args.refit:
            refit(path)
        return
    over = dict(BASE)
    over.update(dict(parse_override(s) for s in args.sets))
    if over.get("solver.dtype") == "float64":
        jax.config.update("jax_enable_x64", True)
    h = over["tank.depth"]
    k_target = wavetheory.wavenumber(args.period, h)
    over.setdefault("tank.length", round(args.mode * math.pi / k_target, 4))
    over["time.duration"] = args.duration
    scene = load_scene("hydrostatic", over)
    model = make_model(scene)
    g = scene["physics.g"]
    length = model.particles.length  # a whole number of spacings
    k = args.mode * math.pi / length
    omega = math.sqrt(g * k * math.tanh(k * h))
    cg = wavetheory.describe(args.height, 2 * math.pi / omega, h, g=g).cg
    if args.duration < 3.2 * 2 * math.pi / omega:
        raise SystemExit(f"--duration: {args.duration} s is too short; the decay fit needs at "
                         f"least 3.2 periods (>= {3.2 * 2 * math.pi / omega:.2f} s)")
    a = 0.5 * args.height
    params = default_params(scene)
    state = model.initial_state(params)
    fluid_np = model.fluid_np
    nbrs = model.plan.allocate(state.position)
    step = model.make_step()
    settle_steps = int(round(args.settle / model.dt))
    settle_params = params if args.settle_delta is None else params.replace(
        delta=jnp.asarray(args.settle_delta, params.delta.dtype))
    if settle_steps:
        # Still water first: the lattice's compression transient decays before the wave starts.
        settle = trajectory(step, lambda s: (), settle_steps, 1)
        (state, nbrs), (_, d) = jax.jit(settle)((state, nbrs), settle_params)
        vmax, bad = d.max_speed.reshape(-1), d.n_bad.reshape(-1)
        if bool(nbrs.did_buffer_overflow) or int(np.max(np.asarray(bad))) > 0:
            raise SystemExit("the still water did not settle: neighbour list overflow or "
                             "particles leaving the domain during --settle")
        settle_speed = float(np.asarray(vmax)[-settle_steps // 5:].max())
    else:
        settle_speed = None
    fluid = jnp.asarray(fluid_np)
    l0 = model.particles.l0
    rho = scene["physics.rho"]
    amp_u = g * k / omega / math.cosh(k * h)  # velocity scale of a unit-amplitude mode, 1/s

    kinetic_potential = OBSERVABLE["energy"](model)  # [E_k, E_p] J/m, z = 0 at the bed

    def energies(s):
        """Fluid kinetic and potential energy (J/m, z = 0 at the bed) and the least-squares
        amplitude (m) of the mode's velocity shape in the particles' velocities."""
        u, r = s.velocity, s.position
        # wavetheory.standing_wave_velocity at unit amplitude (z from the bed here), in jnp:
        # it is evaluated at the moving particles inside the scan.
        phi = amp_u * jnp.stack([-jnp.cosh(k * r[:, 1]) * jnp.sin(k * r[:, 0]),
                                 jnp.sinh(k * r[:, 1]) * jnp.cos(k * r[:, 0])], axis=1)
        phi = jnp.where(fluid[:, None], phi, 0.0)
        b = jnp.sum(u * phi) / jnp.sum(phi * phi)
        return jnp.concatenate([kinetic_potential(s), b[None]])

    settled_ke = float(energies(state)[0])  # J/m; replaced by the mode's velocity below
    vel = np.zeros((model.n, 2))
    pos_f = np.asarray(state.position, np.float64)[fluid_np]
    vel[fluid_np] = np.stack(wavetheory.standing_wave_velocity(
        pos_f[:, 0], pos_f[:, 1] - h, a, k, h, g=g), axis=1)
    state = state.replace(velocity=jnp.asarray(vel, model.dtype),
                          step=jnp.zeros_like(state.step), time=jnp.zeros_like(state.time))
    # Gauges every L / 24 (mode 1: 24 of them), kept where |cos k x| > 0.4 (off the nodes) and
    # at least 4 l0 from the walls.
    xg_np = (np.arange(24 * args.mode) + 0.5) * length / (24 * args.mode)
    xg_np = xg_np[(np.abs(np.cos(k * xg_np)) > 0.4) & (xg_np > 4 * model.particles.l0)
                  & (xg_np < length - 4 * model.particles.l0)]
    xg = jnp.asarray(xg_np, model.dtype)
    width = scene["gauges.width"] * l0
    every = max(1, int(round(args.interval / model.dt)))
    n_samples = int(round(args.duration / (every * model.dt)))

    def observe(s):
        return column_mass(s.position, fluid, xg, l0, width), energies(s)

    reading0 = np.asarray(column_mass(state.position, fluid, xg, l0, width))
    energy0 = np.asarray(energies(state), np.float64)
    t0 = time.perf_counter()
    run = jax.jit(trajectory(step, observe, n_samples, every))
    (state, nbrs), ((readings, energy), d) = run((state, nbrs), params)
    jax.block_until_ready(readings)
    wall = time.perf_counter() - t0
    its, bad = d.cg_iterations, d.n_bad
    if bool(nbrs.did_buffer_overflow):
        raise SystemExit("neighbour list overflowed: rerun with a larger "
                         "solver.capacity_multiplier")
    if int(np.max(np.asarray(bad))) > 0:
        raise SystemExit("particles left the domain or went non-finite")
    eta = np.asarray(readings, np.float64) - reading0[None, :]
    t = (np.arange(n_samples) + 1) * every * model.dt
    basis = np.cos(k * xg_np)
    amp = eta @ basis / (basis @ basis)  # (T,) least-squares mode amplitude, m
    resid = eta - amp[:, None] * basis[None, :]
    energy = np.asarray(energy, np.float64)
    # Energy relative to the settled still water's potential energy, in units of the wave
    # energy set at t = 0 (all kinetic at the zero crossing). A still-water control run
    # (--height 1e-4) measures how much the potential energy itself drifts as the lattice settles.
    ke0, pe_rest = energy0[0], energy0[1]
    e_rel = (energy[:, 0] + energy[:, 1] - pe_rest) / ke0
    ke_mode = 0.5 * energy[:, 2] ** 2 / energy0[2] ** 2 * ke0  # mode-shape part of the KE, J/m
    energy_fig = {
        "wave_energy_set_J_per_m": float(ke0),
        "wave_energy_theory_J_per_m": 0.25 * rho * g * a * a * length,
        "energy_remaining_end": float(np.mean(e_rel[t > t[-1] - 2 * math.pi / omega])),
        "kinetic_fraction_outside_mode_mean": float(np.mean(
            (energy[:, 0] - ke_mode)[t > 2.0] / ke0)),
    }
    res = {
        "scene_name": "hydrostatic", "overrides": dict(over),
        "particles": model.n, "fluid": int(fluid_np.sum()), "l0": l0,
        "dt": model.dt, "steps": n_samples * every, "wall_time_s": wall,
        "cg_iterations_mean": float(np.sum(np.asarray(its)) / (n_samples * every)),
        "settle_s": args.settle, "settle_delta": args.settle_delta,
        "settle_max_speed_last_fifth": settle_speed,
        "settled_kinetic_energy_J_per_m": settled_ke,
        "tank_length": length, "mode": args.mode, "k": k, "height": args.height,
        "omega_theory": omega, "period_theory": 2 * math.pi / omega, "group_velocity": cg,
        **analyse(t, amp / a, omega, cg),
        "mode_residual_rms": float(np.sqrt(np.mean(resid[t > 2.0] ** 2))),
        **energy_fig,
        "gauges_x": xg_np.tolist(),
        "series": {"t": t.round(4).tolist(), "mode_amplitude": (amp / a).round(5).tolist(),
                   "energy_over_wave_energy": e_rel.round(5).tolist(),
                   "velocity_mode_amplitude": (energy[:, 2] / a).round(5).tolist(),
                   "kinetic_outside_mode_over_wave_energy": ((energy[:, 0] - ke_mode)
                                                             / ke0).round(5).tolist()},
    }
    print(summary(res))
    write_result(args.folder, args.name, res, scene=scene)
    plot(res, args.name, args.folder)


if __name__ == "__main__":
    main()
