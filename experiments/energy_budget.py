"""Energy budget of the standing wave by force term (issue #20): where a wave's energy goes.

The standing-wave tank of ``standing_wave.py`` (mode 1, k = pi / L, still water settled first,
then the linear mode's velocity set at its zero crossing; x from the left wall's inner face,
z = 0 at the bed), run step by step with the model's own sub-steps (predictor, free surface,
pressure solve, correction, stabiliser: :class:`jaxmps.step.Model`), so that each step's
velocity change of the fluid is split into

- ``av``: the predictor's change less gravity (the artificial viscosity delta and the
  viscosity nu);
- ``p_reference``: the part of the pressure gradient that the reference P^_i adds
  (``physics.gradient_reference``; the seed's neighbourhood minimum), i.e. the gradient
  with P^ less the same gradient form with P^_i = P_i;
- ``p_consistent``: the rest of the pressure gradient (the same form with P^_i = P_i);
- ``stabiliser``: DS or shifting (``physics.stabiliser``), if any;
- ``gravity``.

Each term's work on the fluid, m du . (u^k + u^{k+1}) / 2 summed over fluid particles (J/m,
m = rho l0^2), is exact in the sense that the terms add up to the change in kinetic energy.
The report gives each term's cumulative work, the mode's velocity amplitude per period (the
least-squares amplitude of the mode's velocity shape, so particle noise does not enter it),
its decay rate, and the kinetic energy outside the mode, all in units of the wave energy set
at t = 0 (E0, J/m). Run the same tank with ``--height`` near zero (e.g. 0.0012) for the still
water's own budget: a term's work over the wave's is the still water's part plus the wave's.
Each term's work is also split by layer (the flagged surface particles, the fluid with a
flagged neighbour within re_n, the rest), with the number of flag changes per second;
``--surface frozen`` keeps the settled tank's flags in every step (a Lagrangian surface, no
flag changes) and ``--surface kept`` adds them to the test's, to ask whether the surface
set's changes are what the wave loses to.

    python experiments/energy_budget.py --height 0.12 [--set physics.delta=0 ...]
        [--name NAME] [--settle 3] [--duration 12] [--surface test|frozen|kept]
        [--reference-scale 1]

Defaults: the harness's ``standing_coarse`` tank (l0 = 0.032 m, dt = 2 ms, c = 50 m/s, delta
0.005, h = 0.64 m, L = 2.24 m). Writes ``experiments/results/energy_budget/NAME.json``.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import write_result  # noqa: E402
from standing_wave import BASE  # noqa: E402

from jaxmps import load_scene, models, wavetheory  # noqa: E402
from jaxmps import operators as ops  # noqa: E402
from jaxmps.scene import parse_override  # noqa: E402
from jaxmps.step import Pairs, default_params, make_model  # noqa: E402
from jaxmps.trajectory import trajectory  # noqa: E402

TERMS = ("av", "p_reference", "p_consistent", "stabiliser", "gravity")
LAYERS = ("surface", "near_surface", "interior")
COARSE = {"particles.spacing": 0.032, "time.dt": 0.002}


def budget_step(model, params, surface0=None, mode="test", reference_scale=1.0):
    """step((state, nbrs, surface^{k-1}), _) -> ((state, nbrs, surface^k), (works (5, 3) J/m
    by term and layer, kinetic J/m, u, r, flag changes)), the model's step order without its
    diagnostics (no collision guard, no paddle, no absorber: a closed tank).

    Layers (per step, from the flags at r*): 0 the flagged surface particles, 1 the fluid
    particles with a flagged neighbour within re_n, 2 the rest of the fluid. ``mode``: "test"
    the surface test's flags (the model's step); "frozen" the flags ``surface0`` (N,) in every
    step (a Lagrangian surface: no flag changes); "kept" the test's flags and ``surface0``'s
    (no particle of the settled surface leaves the Dirichlet set). ``reference_scale`` s
    scales the reference's offset: P^_i -> P_i - s (P_i - P^_i), on top of the scene's
    ``physics.reference_scale`` (1: the model's gradient)."""
    cfg = model.config
    ph = cfg.physics
    if ph.collision or model.paddle is not None or cfg.absorber is not None:
        raise SystemExit("energy_budget.py: a closed tank without the collision guard only")
    fluid = jnp.asarray(model.fluid_np)
    has_p = jnp.asarray(model.pressure_np)
    predictor, free_surface = model.make_predictor(), model.make_free_surface()
    pressure_solve, stabiliser = model.make_pressure_solve(), model.make_stabiliser()
    reference = models.GRADIENT_REFERENCE[ph.gradient_reference]
    gradient = models.GRADIENT_FORM[ph.gradient_form]
    rho, g, dt = ph.rho, ph.g, model.dt
    mass = rho * model.particles.l0 ** 2
    gvec = jnp.asarray([0.0, -g], model.dtype)

    def step(carry, _):
        state, nbrs, prev_surface = carry
        speed = jnp.sqrt(jnp.sum(state.velocity ** 2, axis=1))
        vmax = jax.lax.stop_gradient(jnp.max(jnp.where(fluid, speed, 0.0)))
        nbrs, _ = model.plan.update(state.position, nbrs, vmax + g * dt, dt)
        idx = nbrs.idx
        pairs = Pairs(idx=idx, geom=ops.pair_geometry(state.position, idx),
                      has_p_j=ops.gather(has_p, idx, fill=False),
                      fluid_j=ops.gather(fluid, idx, fill=False))
        pr = predictor(state, params, pairs)
        geom_s, w_n, surface, n_star = free_surface(pr.r_star, idx)
        if mode == "frozen":
            surface = surface0
        elif mode == "kept":
            surface = surface | surface0
        changes = jnp.sum(fluid & (surface != prev_surface))
        near = jnp.any(ops.gather(surface, idx, fill=False) & (w_n > 0), axis=1) & ~surface
        layers = jnp.stack([surface & fluid, near & fluid, ~surface & ~near & fluid], axis=1)
        p, _ = pressure_solve(state, pairs, geom_s, surface, n_star, pr.n_k, pr.u_star)
        w_g = jnp.where(pairs.has_p_j, w_n, 0.0)
        p_hat = reference(p, pr.r_star, idx, w_g, rho * g)
        p_hat = models.scale_reference(p, p_hat, reference_scale * ph.reference_scale)
        full = gradient(p, p_hat, idx, geom_s, w_g, model.n0_n, ph.gradient_correction,
                        ph.det_min)
        consistent = gradient(p, p, idx, geom_s, w_g, model.n0_n, ph.gradient_correction,
                              ph.det_min)
        du_ref = -(dt / rho) * (full - consistent)
        du_con = -(dt / rho) * consistent
        u_new = jnp.where(fluid[:, None], pr.u_star + du_ref + du_con, pr.u_star)
        r_new = jnp.where(fluid[:, None], pr.r_star + dt * (u_new - pr.u_star), pr.r_star)
        u_corr, n_kept = u_new, pr.n_k
        if stabiliser is not None:
            r_new, u_new, n_kept = stabiliser(r_new, u_new, pr.r_star, pairs, n_kept)
        du_grav = jnp.broadcast_to(dt * gvec, u_new.shape)
        du_av = pr.u_star - state.velocity - du_grav
        mid = 0.5 * (state.velocity + u_new)

        def work(du):
            per = mass * jnp.sum(du * mid, axis=1)
            return jnp.sum(jnp.where(layers, per[:, None], 0.0), axis=0)

        works = jnp.stack([work(du_av), work(du_ref), work(du_con), work(u_new - u_corr),
                           work(du_grav)])
        kinetic = 0.5 * mass * jnp.sum(jnp.where(fluid[:, None], u_new ** 2, 0.0))
        new = state.replace(position=r_new, velocity=u_new, pressure=p,
                            pressure_prev=state.pressure, n_prev=n_kept, time=pr.t1,
                            step=state.step + 1)
        return (new, nbrs, surface), (works, kinetic, u_new, r_new, changes)

    return step


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--set", dest="sets", action="append", default=[])
    ap.add_argument("--height", type=float, default=0.12, help="wave height 2a (m)")
    ap.add_argument("--settle", type=float, default=3.0, help="still water first (s)")
    ap.add_argument("--duration", type=float, default=12.0)
    ap.add_argument("--name", default=None)
    ap.add_argument("--surface", choices=("test", "frozen", "kept"), default="test",
                    help="the surface flags: the test's (the model), the settled tank's in "
                         "every step, or both")
    ap.add_argument("--reference-scale", type=float, default=1.0,
                    help="scale of the gradient reference's offset P_i - P^_i, times the scene's "
                         "physics.reference_scale (1: the model)")
    args = ap.parse_args()
    over = dict(BASE)
    over.update(COARSE)
    over.update(dict(parse_override(s) for s in args.sets))
    h = over["tank.depth"]
    over.setdefault("tank.length", round(math.pi / wavetheory.wavenumber(2.0, h), 4))
    over["time.duration"] = args.duration
    scene = load_scene("hydrostatic", over)
    model = make_model(scene)
    g = scene["physics.g"]
    length = model.particles.length
    k = math.pi / length
    omega = math.sqrt(g * k * math.tanh(k * h))
    period = 2 * math.pi / omega
    params = default_params(scene)
    state = model.initial_state(params)
    nbrs = model.plan.allocate(state.position)
    settle = trajectory(model.make_step(), lambda s: (), int(round(args.settle / model.dt)), 1)
    (state, nbrs), _ = jax.jit(settle)((state, nbrs), params)
    fl = model.fluid_np
    a = 0.5 * args.height
    vel = np.zeros((model.n, 2))
    pos_f = np.asarray(state.position, np.float64)[fl]
    vel[fl] = np.stack(wavetheory.standing_wave_velocity(pos_f[:, 0], pos_f[:, 1] - h, a, k, h,
                                                         g=g), axis=1)
    state = state.replace(velocity=jnp.asarray(vel, model.dtype),
                          step=jnp.zeros_like(state.step), time=jnp.zeros_like(state.time))
    mass = scene["physics.rho"] * model.particles.l0 ** 2
    e0 = 0.5 * mass * float(np.sum(vel[fl] ** 2))  # J/m: the wave energy set, all kinetic
    fluid = jnp.asarray(fl)
    free_surface = model.make_free_surface()
    surface0 = free_surface(state.position, nbrs.idx)[2]
    step = budget_step(model, params, surface0, args.surface, args.reference_scale)

    def reduced(carry, x):
        carry, (works, kinetic, u, r, changes) = step(carry, x)
        phi = jnp.stack([-jnp.cosh(k * r[:, 1]) * jnp.sin(k * r[:, 0]),
                         jnp.sinh(k * r[:, 1]) * jnp.cos(k * r[:, 0])], axis=1)
        phi = jnp.where(fluid[:, None], phi, 0.0)
        b = jnp.sum(u * phi) / jnp.sum(phi * phi)
        mode_ke = 0.5 * mass * b * b * jnp.sum(phi * phi)
        return carry, (works, kinetic, mode_ke, b, changes)

    n = int(round(args.duration / model.dt))
    t0 = time.perf_counter()
    (_, nbrs, _), out = jax.jit(lambda c: jax.lax.scan(reduced, c, None, length=n))(
        (state, nbrs, surface0))
    works_layer, kinetic, mode_ke, b, changes = (np.asarray(o, np.float64) for o in out)
    works = works_layer.sum(axis=2)
    wall = time.perf_counter() - t0
    if bool(nbrs.did_buffer_overflow):
        raise SystemExit("neighbour list overflowed")
    t = (np.arange(n) + 1) * model.dt
    cum = np.cumsum(works, axis=0) / e0
    periods = int(args.duration / period)
    amp, noise = [], []
    for j in range(periods):
        sl = (t >= j * period) & (t < (j + 1) * period)
        amp.append(float(np.sqrt(2.0 * np.mean(b[sl] ** 2))))
        noise.append(float(np.mean(kinetic[sl] - mode_ke[sl]) / e0))
    amp = np.asarray(amp)
    centres = (np.arange(periods) + 0.5) * period
    gamma = -float(np.polyfit(centres, np.log(amp), 1)[0]) if periods >= 2 else None
    closure = float((kinetic[-1] - e0) / e0 - cum[-1].sum())
    every = max(1, int(round(0.1 / model.dt)))
    res = {
        "scene_name": "hydrostatic", "overrides": over, "particles": model.n,
        "fluid": int(fl.sum()), "l0": model.particles.l0, "dt": model.dt, "steps": n,
        "wall_time_s": wall, "height": args.height,
        "particles_per_height": args.height / model.particles.l0, "settle_s": args.settle,
        "tank_length": length, "k": k, "period_theory": period,
        "wave_energy_set_J_per_m": e0,
        "work_end_over_E0": {name: float(cum[-1, i]) for i, name in enumerate(TERMS)},
        "work_end_J_per_m": {name: float(cum[-1, i] * e0) for i, name in enumerate(TERMS)},
        "surface_flags": args.surface, "reference_scale": args.reference_scale,
        "surface_flags_at_start": int(np.sum(np.asarray(surface0) & fl)),
        "work_end_over_E0_by_layer": {
            name: dict(zip(LAYERS, (works_layer[:, i].sum(axis=0) / e0).round(5).tolist(),
                           strict=True))
            for i, name in enumerate(TERMS)},
        "flag_changes_per_s": float(changes.sum() / args.duration),
        "kinetic_closure_over_E0": closure,
        "mode_velocity_amplitude_per_period": (amp / amp[0]).round(5).tolist(),
        "gamma_velocity_mode": gamma,
        "kinetic_outside_mode_over_E0_per_period": np.round(noise, 5).tolist(),
        "series": {"t": t[every - 1::every].round(4).tolist(),
                   **{name: cum[every - 1::every, i].round(5).tolist()
                      for i, name in enumerate(TERMS)}},
    }
    name = args.name or f"H{args.height:g}"
    print(f"{name}: E0 = {e0:.4g} J/m; work over {args.duration:g} s in E0: "
          + ", ".join(f"{k_} {v:+.3f}" for k_, v in res["work_end_over_E0"].items())
          + "; gamma (velocity mode) "
          + (f"{gamma:.4f} 1/s" if gamma is not None else "not fitted (too few periods)")
          + f"; closure {closure:+.1e}"
          + f"; flag changes {res['flag_changes_per_s']:.1f}/s")
    for name_, by in res["work_end_over_E0_by_layer"].items():
        print(f"  {name_:13s} " + "  ".join(f"{k_} {v:+.3f}" for k_, v in by.items()))
    write_result("energy_budget", name, res, scene=scene)


if __name__ == "__main__":
    main()
