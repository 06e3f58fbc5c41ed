"""Step: one MPS time step, composed of named sub-steps built from a compiled scene (REFERENCE
section 3).

Owns the order of operations of a step and the static model a scene compiles to; must not do
I/O or read scene keys (it takes the typed :class:`jaxmps.config.Config`). ``make_model(scene)``
captures every static choice (model names resolved through the registries of
:mod:`jaxmps.models`, radii, constants, components) in closures, so a scene without a
wavemaker, an absorber or gauges never traces them.

Sub-steps of one step k -> k+1 (time t -> t + dt), each a small pure function made by a
``make_*`` factory of this module:
 1. ``neighbours``: the neighbour-list update (rebuild when the skin criterion says so);
 2. ``predictor``: for fluid particles u* = u + dt (nu lap u + g + a_AV), r* = r + dt u*;
    paddle particles take their prescribed position and velocity at t + dt (with active
    absorption, plus the correction from the elevation at its gauge at r^k);
 3. ``collision_guard`` (optional) on close approaching fluid pairs;
 4. ``free_surface``: n* at r*, the surface test (``physics.surface_test``);
 5. ``pressure_solve``: the PPE (``physics.ppe_source``, ``physics.laplacian``,
    ``physics.surface_bc``) by
    warm-started (``solver.warm_start``) Jacobi CG; optional clamp of P < 0;
 6. ``correction``: the gradient (``physics.gradient_form``) with the reference
    ``physics.gradient_reference`` (its offset scaled by ``physics.reference_scale``) at r*;
    u, r corrected;
 7. ``boundaries``: a fluid particle behind the paddle's face is put back on it
    (``Paddle.keep_in_front``); the absorber on fluid velocities;
 7b. ``stabiliser`` (optional, ``physics.stabiliser``; :mod:`jaxmps.stabilise`): DS or particle
    shifting on the fluid; a shift (not a motion) is added to the kept n^k as well;
 8. ``diagnostics``; n^k (computed at the start from r^k) is kept as n^{k-1}.
Coordinates: x from the left wall's inner face (paddle mean face), z = 0 at the bed (m).
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from jax import Array
from jax.ad_checkpoint import checkpoint_name

from jaxmps import gauges as gauges_mod
from jaxmps import models
from jaxmps import operators as ops
from jaxmps.absorber import make_absorber
from jaxmps.config import Config
from jaxmps.geometry import Kind, Particles, build, column_top
from jaxmps.kernel import lattice_constants
from jaxmps.neighbors import NeighborPlan, make_plan
from jaxmps.observables import OBSERVABLE
from jaxmps.pressure import cg_solve, make_operator
from jaxmps.scene import Scene
from jaxmps.stabilise import STABILISER, StabiliserSetup, rebase_history
from jaxmps.state import Diagnostics, Params, State
from jaxmps.wavemaker import ActiveAbsorption, Paddle, make_paddle

__all__ = ["Model", "make_model", "model_for", "static_key", "default_params", "dtype_of"]


def _config(scene: Scene | Config) -> Config:
    return scene if isinstance(scene, Config) else scene.compile()


def default_params(scene: Scene | Config, dtype: Any | None = None) -> Params:
    """Params at the scene's defaults: delta = physics.delta, stroke_gain = 1."""
    cfg = _config(scene)
    dtype = dtype or dtype_of(cfg)
    return Params(delta=jnp.asarray(cfg.physics.delta, dtype),
                  stroke_gain=jnp.asarray(1.0, dtype))


def dtype_of(scene: Scene | Config):
    """The state's dtype for ``solver.dtype`` (float64 needs 64-bit JAX enabled)."""
    if _config(scene).solver.dtype == "float64":
        if not jax.config.jax_enable_x64:
            raise ValueError(
                "solver.dtype: 'float64' needs 64-bit JAX: call "
                "jax.config.update('jax_enable_x64', True) first or work inside "
                "`with jax.enable_x64(True):` (the command line does this itself)")
        return jnp.float64
    return jnp.float32


class _Pairless(NamedTuple):
    idx: Array


class Pairs(NamedTuple):
    """Pair data of one step's neighbour list: idx (N, K); geometry at r^k; whether neighbour j
    carries a pressure (fluid or wall) and whether it is fluid, (N, K) bool."""

    idx: Array
    geom: ops.PairGeometry
    has_p_j: Array
    fluid_j: Array


class Predicted(NamedTuple):
    """The predictor's output: u*, r* (N, 2); n^k (N,) at the source radius; t^{k+1} () s;
    the paddle's state and its active-absorption correction (X_c, U_c) or None."""

    u_star: Array
    r_star: Array
    n_k: Array
    t1: Array
    paddle_state: Array
    correction: tuple[Array, Array] | None


@dataclass(frozen=True, eq=False)
class Model:
    """Everything static about a scene's simulation, and its pure step function."""

    scene: Scene
    config: Config
    particles: Particles
    plan: NeighborPlan
    dtype: Any
    n0_n: float
    n0_lap: float
    count0: int
    lap_coef_lap: float  # 2d/(lambda0 n0) for re_lap, 1/m^2
    paddle: Paddle | None

    # -- static values --------------------------------------------------------------------------
    @property
    def dt(self) -> float:
        return self.config.time.dt

    @property
    def sample_every(self) -> int:
        return self.config.time.sample_every

    @property
    def kind(self) -> np.ndarray:
        return self.particles.kind

    @property
    def n(self) -> int:
        return self.particles.n

    def _mask(self, *kinds: Kind) -> np.ndarray:
        return np.isin(self.kind, [int(k) for k in kinds])

    @property
    def fluid_np(self) -> np.ndarray:
        return self._mask(Kind.FLUID)

    @property
    def pressure_np(self) -> np.ndarray:
        return self._mask(Kind.FLUID, Kind.WALL, Kind.MOVING_WALL)

    @property
    def absorption(self) -> ActiveAbsorption | None:
        """The paddle's active absorption, or None (no paddle, or none declared)."""
        return self.paddle.absorption if self.paddle is not None else None

    @property
    def paddle_state_size(self) -> int:
        """Numbers in State.paddle: ActiveAbsorption.state_size with active absorption, else
        0 (then State.paddle is None)."""
        return self.absorption.state_size if self.absorption is not None else 0

    @property
    def moving_idx(self) -> np.ndarray:
        return np.nonzero(self._mask(Kind.MOVING_WALL, Kind.MOVING_DUMMY))[0]

    @property
    def re_n(self) -> float:
        return self.config.physics.re_n

    @property
    def re_lap(self) -> float:
        return self.config.physics.re_lap

    @property
    def re_source(self) -> float:
        """Radius (m) of the number density in the PPE source."""
        return self.config.physics.re_source

    # -- set-up -------------------------------------------------------------------------------
    def initial_state(self, params: Params, nbrs=None) -> State:
        """Particles at rest on the lattice with a hydrostatic initial pressure (Pa).

        Traceable in ``params`` when a neighbour list ``nbrs`` is given (allocation is not).
        """
        p0 = self.particles.position
        fluid = self.fluid_np
        rho, g = self.config.physics.rho, self.config.physics.g
        pressure = np.zeros(self.n)
        # Hydrostatic guess per column: rho g (top of the fluid column - z).
        l0 = self.particles.l0
        col = np.floor(p0[:, 0] / l0).astype(np.int64)
        zs = column_top(col, p0[:, 1], fluid)
        ok = fluid & np.isfinite(zs)
        pressure[ok] = rho * g * (zs[ok] - p0[ok, 1])
        position = jnp.asarray(p0, self.dtype)
        velocity = jnp.zeros_like(position)
        if self.paddle is not None:
            mi = self.moving_idx
            pos_m, vel_m = self.paddle.place(position[mi], jnp.asarray(0.0, self.dtype),
                                             params.stroke_gain)
            position = position.at[mi].set(pos_m)
            velocity = velocity.at[mi].set(vel_m)
        if nbrs is None:
            nbrs = self.plan.allocate(position)
        geom = ops.pair_geometry(position, nbrs.idx)
        n = ops.number_density(ops.weight(geom, self.re_source))
        state = State(position=position, velocity=velocity,
                      pressure=jnp.asarray(pressure, self.dtype),
                      pressure_prev=jnp.asarray(pressure, self.dtype), n_prev=n,
                      time=jnp.asarray(0.0, self.dtype), step=jnp.asarray(0, jnp.int32),
                      paddle=(self.absorption.initial_state(self.dtype)
                              if self.absorption is not None else None))
        return state

    def state_template(self, params: Params) -> State:
        """The state's shapes and dtypes (``jax.ShapeDtypeStruct`` leaves) without allocating
        a neighbour list: what a checkpoint declares and a resumed state must fit."""
        one = _Pairless(idx=jnp.full((self.n, 1), self.n, jnp.int32))  # no pairs: shapes only
        return jax.eval_shape(lambda p: self.initial_state(p, nbrs=one), params)

    # -- sub-steps ----------------------------------------------------------------------------
    def make_predictor(self):
        """predictor(state, params, pairs) -> Predicted: forces, the paddle's motion, r*."""
        ph = self.config.physics
        dt, g, nu, c = self.dt, ph.g, ph.nu, ph.c
        re_n, re_lap, re_src = self.re_n, self.re_lap, self.re_source
        n0_n, det_min, av_only, av_walls = self.n0_n, ph.det_min, ph.av_approaching_only, \
            ph.av_walls
        lap_w = models.LAPLACIAN[ph.laplacian]
        av_form = models.AV_FORM[ph.av_form]
        fluid = jnp.asarray(self.fluid_np)
        av_k = models.AVConstants(re_n, c, n0_n, det_min, av_only, fluid)
        moving = self.moving_idx
        paddle = self.paddle
        base = jnp.asarray(self.particles.position[moving], self.dtype) if paddle else None
        awas = self.absorption
        x_awas = jnp.asarray([awas.x], self.dtype) if awas is not None else None
        gvec = jnp.asarray([0.0, -g], self.dtype)
        l0 = self.particles.l0

        def predictor(state: State, params: Params, pairs: Pairs) -> Predicted:
            pos, vel = state.position, state.velocity
            idx, geom = pairs.idx, pairs.geom
            n_k = ops.number_density(ops.weight(geom, re_src))
            acc = jnp.broadcast_to(gvec, vel.shape)
            if nu > 0:
                acc = acc + nu * ops.laplacian(vel, idx, lap_w(geom, re_lap, l0),
                                               self.lap_coef_lap)
            # Artificial viscosity: always traced, since delta is a traced parameter.
            w_av = ops.weight(geom, re_n)
            av_mask = (w_av > 0) & (pairs.has_p_j if av_walls else pairs.fluid_j)
            acc = acc + av_form(vel, idx, geom, jnp.where(pairs.fluid_j, w_av, 0.0), av_mask,
                                params.delta, av_k)
            u_star = jnp.where(fluid[:, None], vel + dt * acc, vel)
            # Time from the integer step count: a float32 running sum would drift (~1e-6 s
            # per step, a visible phase error after 10^4 steps).
            t1 = (state.step + 1).astype(state.time.dtype) * dt
            paddle_state = state.paddle
            correction = None
            if awas is not None:
                tk = state.step.astype(state.time.dtype) * dt
                eta_m = gauges_mod.column_mass(pos, fluid, x_awas, l0, awas.width)[0]
                x1, u1 = paddle.first_harmonic(tk, params.stroke_gain)
                paddle_state = awas.update(state.paddle, eta_m - awas.reading0, x1, u1,
                                           state.step, params.stroke_gain, dt)
                correction = (paddle_state.x_c, paddle_state.u_c)
            if paddle is not None:
                pos_m, vel_m = paddle.place(base, t1, params.stroke_gain, correction)
                u_star = u_star.at[moving].set(vel_m)
            r_star = jnp.where(fluid[:, None], pos + dt * u_star, pos)
            if paddle is not None:
                r_star = r_star.at[moving].set(pos_m)
            return Predicted(u_star, r_star, n_k, t1, paddle_state, correction)

        return predictor

    def make_collision_guard(self):
        """collision_guard(u*, r*, pairs) -> (u*, r*): inelastic kicks of close approaching
        fluid pairs (``physics.collision``), or None when the scene has none."""
        ph = self.config.physics
        if not ph.collision:
            return None
        dt, coll_d, coll_e = self.dt, ph.collision_distance, ph.restitution
        fluid = jnp.asarray(self.fluid_np)

        def collision_guard(u_star: Array, r_star: Array, pairs: Pairs):
            g_c = ops.pair_geometry(r_star, pairs.idx)
            e = g_c.rij / g_c.r[..., None]
            uij = ops.gather(u_star, pairs.idx) - u_star[:, None, :]
            vn = jnp.sum(uij * e, axis=-1)
            hit = g_c.valid & (g_c.r < coll_d) & (vn < 0) & pairs.has_p_j & fluid[:, None]
            du = jnp.where(hit, 0.5 * (1.0 + coll_e) * vn, 0.0)
            du_i = jnp.einsum("nk,nka->na", du, e)
            u_new = jnp.where(fluid[:, None], u_star + du_i, u_star)
            r_new = jnp.where(fluid[:, None], r_star + dt * (u_new - u_star), r_star)
            return u_new, r_new

        return collision_guard

    def make_free_surface(self):
        """free_surface(r*, idx) -> (geom at r*, w at re_n, surface flags, n*)."""
        ph = self.config.physics
        test = models.SURFACE_TEST[ph.surface_test]
        has_p = jnp.asarray(self.pressure_np)
        re_n, n0_n, count0 = self.re_n, self.n0_n, self.count0

        def free_surface(r_star: Array, idx: Array):
            geom_s = ops.pair_geometry(r_star, idx)
            w_n = ops.weight(geom_s, re_n)
            surface, n_star = test(w_n, has_p, n0_n, count0, ph.beta, ph.count_ratio)
            return geom_s, w_n, surface, n_star

        return free_surface

    def make_pressure_solve(self):
        """pressure_solve(state, pairs, geom at r*, surface, n*, n^k, u*) -> (P (N,) Pa,
        CGInfo)."""
        ph, so = self.config.physics, self.config.solver
        dt, rho, c = self.dt, ph.rho, ph.c
        scale = 1e-3 / dt if ph.source_scaling == "dimensionless" else 1.0
        b_coef = ph.B * scale
        gamma_coef = ph.Gamma * scale * scale
        alpha_dt2 = 1.0 / (rho * c * c * dt * dt)
        memory = ph.compressibility_memory
        has_p = jnp.asarray(self.pressure_np)
        src_lap = ph.source_radius == "re_lap"
        re_src, re_lap = self.re_source, self.re_lap
        n0_src = self.n0_lap if src_lap else self.n0_n
        source = models.PPE_SOURCE[ph.ppe_source]
        lap_w = models.LAPLACIAN[ph.laplacian]
        surface_bc = models.SURFACE_BC[ph.surface_bc]
        guess_of = models.WARM_START[so.warm_start]
        l0 = self.particles.l0
        re_src_l0 = ph.re_lap_l0 if src_lap else ph.re_n_l0

        def pressure_solve(state: State, pairs: Pairs, geom_s: ops.PairGeometry,
                           surface: Array, n_star: Array, n_k: Array, u_star: Array):
            if src_lap:
                n_star = ops.number_density(ops.weight(geom_s, re_src))
            ctx = models.SourceContext(
                n_star=n_star, n_k=n_k, n_prev=state.n_prev, n0=n0_src, dt=dt, b_coef=b_coef,
                gamma_coef=gamma_coef, rho=rho, re=re_src, re_l0=re_src_l0, idx=pairs.idx,
                u_star=u_star, geom_star=geom_s, u_k=state.velocity, geom_k=pairs.geom)
            rhs = source(ctx)
            if memory > 0.0:
                # The compressibility term alpha P / dt^2 then acts on P - memory P^k only.
                rhs = rhs + (memory * alpha_dt2) * state.pressure
            rhs = jnp.where(has_p & ~surface, rhs, 0.0)
            w_lap = lap_w(geom_s, re_lap, l0)
            active, extra_diag = surface_bc(pairs.idx, geom_s, w_lap, surface, has_p, l0)
            op = make_operator(pairs.idx, w_lap, pairs.has_p_j, active,
                               self.lap_coef_lap, rho, alpha_dt2, extra_diag)
            guess = guess_of(state.pressure, state.pressure_prev)
            p, info = cg_solve(op, rhs, guess, tol=so.cg_tol, maxiter=so.cg_maxiter,
                               adjoint_tol=so.adjoint_tol, symmetric=so.adjoint_symmetric)
            # Named so a rollout's jax.checkpoint can keep the solution instead of re-solving.
            p = checkpoint_name(p, "ppe_pressure")
            p = jnp.where(active, p, 0.0)
            if ph.clamp_negative:
                p = jnp.maximum(p, 0.0)
            return p, info

        return pressure_solve

    def make_correction(self):
        """correction(P, u*, r*, pairs, geom at r*, w at re_n) -> (u, r) at k+1."""
        ph = self.config.physics
        dt, rho, g = self.dt, ph.rho, ph.g
        reference = models.GRADIENT_REFERENCE[ph.gradient_reference]
        scale = ph.reference_scale
        gradient = models.GRADIENT_FORM[ph.gradient_form]
        fluid = jnp.asarray(self.fluid_np)
        n0_n = self.n0_n

        def correction(p: Array, u_star: Array, r_star: Array, pairs: Pairs,
                       geom_s: ops.PairGeometry, w_n: Array):
            w_g = jnp.where(pairs.has_p_j, w_n, 0.0)
            p_hat = reference(p, r_star, pairs.idx, w_g, rho * g)
            p_hat = models.scale_reference(p, p_hat, scale)  # 1: not traced, the seed's graph
            grad = gradient(p, p_hat, pairs.idx, geom_s, w_g, n0_n, ph.gradient_correction,
                            ph.det_min)
            u_new = jnp.where(fluid[:, None], u_star - (dt / rho) * grad, u_star)
            r_new = jnp.where(fluid[:, None], r_star + dt * (u_new - u_star), r_star)
            return u_new, r_new

        return correction

    def make_boundaries(self):
        """boundaries(r, u, t^{k+1}, params, paddle correction) -> (r, u): the paddle guard
        and the absorber (each only where the scene has it)."""
        cfg = self.config
        fluid = jnp.asarray(self.fluid_np)
        paddle = self.paddle
        height = cfg.geometry.wall_height
        absorb = None
        if cfg.absorber is not None:
            absorb = make_absorber(cfg.absorber.kind, self.particles.length,
                                   cfg.absorber.length, cfg.absorber.strength, self.dt)

        def boundaries(r_new: Array, u_new: Array, t1: Array, params: Params, correction):
            if paddle is not None:
                r_new, u_new = paddle.keep_in_front(r_new, u_new, fluid, t1, params.stroke_gain,
                                                    height, correction)
            if absorb is not None:
                u_new = absorb(r_new, u_new, fluid)
            return r_new, u_new

        return boundaries

    def make_stabiliser(self):
        """stabiliser(r, u, r*, pairs, n^k) -> (r, u, n^k kept for the next source): the entry
        of ``physics.stabiliser`` (:mod:`jaxmps.stabilise`), or None for 'none' (not traced).

        A shift moves particles without a velocity: the change it makes to the source-radius
        number density is added to the kept n^k (:func:`jaxmps.stabilise.rebase_history`), so
        the next step's source sees the motion only. DS moves them through a velocity (kept
        as it is)."""
        ph = self.config.physics
        if ph.stabiliser == "none":
            return None
        remedy = STABILISER[ph.stabiliser]
        setup = StabiliserSetup(
            fluid=jnp.asarray(self.fluid_np), has_p=jnp.asarray(self.pressure_np), dt=self.dt,
            l0=self.particles.l0, re_n=self.re_n, n0_n=self.n0_n, count0=self.count0,
            det_min=ph.det_min, beta=ph.beta, count_ratio=ph.count_ratio,
            surface_test=models.SURFACE_TEST[ph.surface_test],
            shift_coefficient=ph.shift_coefficient, shift_max=ph.shift_max,
            ds_distance=ph.ds_distance, shift_rest=ph.shift_rest,
            shift_rest_drive=ph.shift_rest_drive, shift_speed_cap=ph.shift_speed_cap)
        re_src = self.re_source

        def stabiliser(r_new: Array, u_new: Array, r_star: Array, pairs: Pairs, n_k: Array):
            r_out, u_out, shift = remedy(setup, r_new, u_new, r_star, pairs.idx, pairs.has_p_j,
                                         pairs.fluid_j)
            if shift is not None:
                n_k = rebase_history(n_k, r_new, shift, pairs.idx, re_src)
            return r_out, u_out, n_k

        return stabiliser

    # -- the step -----------------------------------------------------------------------------
    def make_step(self):
        """Return step(state, params, nbrs) -> (state, nbrs, Diagnostics); pure and jittable."""
        g, dt = self.config.physics.g, self.dt
        fluid = jnp.asarray(self.fluid_np)
        has_p = jnp.asarray(self.pressure_np)
        x_min, z_min, x_max, z_max = self.particles.bounds
        re_n = self.re_n
        plan = self.plan
        awas = self.absorption is not None
        predictor = self.make_predictor()
        collision_guard = self.make_collision_guard()
        free_surface = self.make_free_surface()
        pressure_solve = self.make_pressure_solve()
        correction = self.make_correction()
        boundaries = self.make_boundaries()
        stabiliser = self.make_stabiliser()

        def step(state: State, params: Params, nbrs):
            # 1. neighbours
            vel = state.velocity
            speed = jnp.sqrt(jnp.sum(vel * vel, axis=1))
            vmax = jax.lax.stop_gradient(jnp.max(jnp.where(fluid, speed, 0.0)))
            nbrs, rebuilt = plan.update(state.position, nbrs, vmax + g * dt, dt)
            idx = nbrs.idx
            pairs = Pairs(idx=idx, geom=ops.pair_geometry(state.position, idx),
                          has_p_j=ops.gather(has_p, idx, fill=False),
                          fluid_j=ops.gather(fluid, idx, fill=False))
            # 2.-7.
            pr = predictor(state, params, pairs)
            u_star, r_star = pr.u_star, pr.r_star
            if collision_guard is not None:
                u_star, r_star = collision_guard(u_star, r_star, pairs)
            geom_s, w_n, surface, n_star = free_surface(r_star, idx)
            p, info = pressure_solve(state, pairs, geom_s, surface, n_star, pr.n_k, u_star)
            u_new, r_new = correction(p, u_star, r_star, pairs, geom_s, w_n)
            r_new, u_new = boundaries(r_new, u_new, pr.t1, params, pr.correction)
            n_kept = pr.n_k
            if stabiliser is not None:
                r_new, u_new, n_kept = stabiliser(r_new, u_new, r_star, pairs, n_kept)
            new = State(position=r_new, velocity=u_new, pressure=p,
                        pressure_prev=state.pressure, n_prev=n_kept, time=pr.t1,
                        step=state.step + 1, paddle=pr.paddle_state)
            # 8. diagnostics. Minimum fluid pair distance of the positions at r^k.
            geom = pairs.geom
            ff = geom.valid & fluid[:, None] & pairs.fluid_j & (geom.r < re_n)
            min_d = jnp.min(jnp.where(ff, geom.r, jnp.inf))
            x, z = r_new[:, 0], r_new[:, 1]
            bad = ~(jnp.isfinite(x) & jnp.isfinite(z) & jnp.isfinite(u_new).all(axis=1)
                    & (x > x_min) & (x < x_max) & (z > z_min) & (z < z_max))
            diag = Diagnostics(
                cg_iterations=info.iterations,
                cg_residual=info.residual,
                cg_converged=info.converged,
                n_surface=jnp.sum(surface & fluid),
                rebuilt=rebuilt,
                max_speed=jnp.max(jnp.where(fluid, jnp.sqrt(jnp.sum(u_new**2, axis=1)), 0.0)),
                min_distance=min_d,
                n_bad=jnp.sum(bad),
                paddle_offset=pr.paddle_state.x_c if awas else None,
            )
            return new, nbrs, diag

        return step

    def make_sample(self):
        """Return sample(state) -> dict of raw gauge readings ``gauges`` (G,) m, probe
        pressures ``probes`` (P,) Pa and each of ``output.observables`` by its name."""
        cfg = self.config
        fluid = jnp.asarray(self.fluid_np)
        has_p = jnp.asarray(self.pressure_np)
        l0 = self.particles.l0
        xg = jnp.asarray(cfg.gauges.x, self.dtype) if cfg.gauges is not None else None
        pts = jnp.asarray(cfg.probes.points, self.dtype) if cfg.probes is not None else None
        width = cfg.gauges.width if cfg.gauges is not None else None
        re_n = self.re_n
        extra = {name: OBSERVABLE[name](self) for name in cfg.output.observables}

        def sample(state: State) -> dict[str, Array]:
            out: dict[str, Array] = {}
            if xg is not None:
                out["gauges"] = gauges_mod.column_mass(state.position, fluid, xg, l0, width)
            if pts is not None:
                out["probes"] = gauges_mod.probe_pressure(state.position, state.pressure, has_p,
                                                          pts, re_n)
            for name, observe in extra.items():
                out[name] = observe(state)
            return out

        return sample


def make_model(scene: Scene, settled: np.ndarray | None = None) -> Model:
    """Compile-time model of a scene: particles, constants, neighbour plan, components.

    ``settled`` (N, 2) m, optional: the initial particle positions a model of this scene had
    (``Model.particles.position``, as a run's file stores them in ``/particles/position0``).
    Where the scene settles its water (``particles.settle`` > 0) the fluid is placed there
    instead of being settled again, so a resumed run continues on its own model without the
    settling's cost. Raises ValueError if its shape differs from the scene's particle count or
    a wall, paddle or body particle is not at the scene's lattice position (the positions
    belong to another scene)."""
    cfg = scene.compile()
    dtype = dtype_of(cfg)
    paddle = (make_paddle(cfg.wave, cfg.wavemaker, cfg.time.dt)
              if cfg.wavemaker is not None else None)  # reading0 = 0: travel only
    travel = paddle.max_travel if paddle is not None else 0.0
    particles = build(cfg.geometry, paddle_travel=travel)
    l0 = particles.l0
    ph = cfg.physics
    kn = lattice_constants(ph.re_n_l0)
    kl = lattice_constants(ph.re_lap_l0)
    centre = particles.kind != Kind.DUMMY
    centre &= particles.kind != Kind.MOVING_DUMMY
    bounds = particles.bounds
    if paddle is not None:
        x_min, z_min, x_max, z_max = bounds
        bounds = (x_min - travel, z_min, x_max, z_max)
    plan = make_plan(ph.cutoff, cfg.solver.skin, bounds, centre,
                     cfg.solver.capacity_multiplier)
    particles = Particles(position=particles.position, kind=particles.kind, l0=l0,
                          length=particles.length, bounds=bounds, panels=particles.panels,
                          wall_panels=particles.wall_panels)
    model = Model(scene=scene, config=cfg, particles=particles, plan=plan, dtype=dtype,
                  n0_n=kn.n0, n0_lap=kl.n0, count0=kn.count, lap_coef_lap=kl.lap_coef / l0**2,
                  paddle=paddle)
    if cfg.geometry.settle > 0.0:
        fluid_position = (_settled_fluid(model) if settled is None
                          else _given_fluid(model, np.asarray(settled, np.float64)))
        model = replace(model, particles=_with_fluid(model, fluid_position))
    if paddle is not None and paddle.absorption is not None:
        # The absorption gauge's reading at rest, computed as the step computes it, from the
        # particles the paddle's travel decided; the paddle is made again with it.
        fluid = model.particles.kind == Kind.FLUID
        raw0 = gauges_mod.column_mass(jnp.asarray(model.particles.position, dtype),
                                      jnp.asarray(fluid), jnp.asarray([paddle.absorption.x],
                                                                      dtype),
                                      l0, paddle.absorption.width)[0]
        model = replace(model, paddle=make_paddle(cfg.wave, cfg.wavemaker, cfg.time.dt,
                                                  reading0=float(raw0)))
    return model


def _settled_fluid(model: Model) -> np.ndarray:
    """The fluid's positions (F, 2) m where ``particles.settle`` seconds of still water put
    it: the scene's step from the lattice at rest, the paddle at rest (stroke gain 0: every
    paddle signal scales with it), the default delta. Walls, the paddle and bodies keep their
    lattice positions; the initial state then starts these positions at rest. A host-side
    computation at model construction (numpy out): no derivative flows through it.

    Raises ValueError, naming the key, when the settling water overflows the neighbour list
    or loses a particle."""
    from jaxmps.trajectory import trajectory

    params = default_params(model.scene, model.dtype)
    params = params.replace(stroke_gain=jnp.zeros_like(params.stroke_gain))
    steps = int(round(model.config.geometry.settle / model.dt))
    state = model.initial_state(params)
    nbrs = model.plan.allocate(state.position)
    run = jax.jit(trajectory(model.make_step(), lambda s: (), steps, 1))
    (state, nbrs), (_, d) = run((state, nbrs), params)
    settle = model.config.geometry.settle
    if bool(nbrs.did_buffer_overflow):
        raise ValueError(f"particles.settle: {settle!r} s: the settling water overflowed the "
                         "neighbour list; raise solver.capacity_multiplier")
    if int(np.max(np.asarray(d.n_bad))) > 0:
        raise ValueError(f"particles.settle: {settle!r} s: particles left the domain or went "
                         "non-finite while the water settled")
    return np.asarray(state.position, np.float64)[model.fluid_np]


def _given_fluid(model: Model, settled: np.ndarray) -> np.ndarray:
    """The fluid rows of ``settled`` (N, 2) m, checked against ``model``'s lattice."""
    lattice = np.asarray(model.particles.position, np.float64)
    if settled.shape != lattice.shape:
        raise ValueError(f"settled positions: shape {settled.shape} is not this scene's "
                         f"{lattice.shape} (N particles, 2)")
    fixed = ~model.fluid_np
    if not np.array_equal(settled[fixed], lattice[fixed]):
        raise ValueError("settled positions: the walls, paddle or bodies are not at this "
                         "scene's lattice positions (positions of another scene)")
    if not np.all(np.isfinite(settled)):
        raise ValueError("settled positions: non-finite values")
    return settled[model.fluid_np]


def _with_fluid(model: Model, fluid_position: np.ndarray) -> Particles:
    """``model``'s particles with the fluid at ``fluid_position`` (F, 2) m."""
    p = model.particles
    position = np.array(p.position, np.float64, copy=True)
    position[model.fluid_np] = fluid_position
    return Particles(position=position, kind=p.kind, l0=p.l0, length=p.length, bounds=p.bounds,
                     panels=p.panels, wall_panels=p.wall_panels)


_MODELS: OrderedDict[str, Model] = OrderedDict()
_MODELS_KEPT = 8


def static_key(scene: Scene) -> str:
    """The compiled model's cache key: the scene without its duration and name (neither is
    part of the model), and whether 64-bit JAX is on."""
    from jaxmps.scene import to_toml

    static = {k: v for k, v in scene.values.items() if k not in ("time.duration", "name")}
    return to_toml(static) + f"x64={bool(jax.config.jax_enable_x64)}"


def cached(cache: OrderedDict, key: str, make: Callable[[], Any], kept: int) -> Any:
    """``cache[key]``, made by ``make()`` when absent; the ``kept`` most recent are kept."""
    value = cache.pop(key, None)
    if value is None:
        value = make()
    cache[key] = value
    while len(cache) > kept:
        cache.popitem(last=False)
    return value


def model_for(scene: Scene, settled: np.ndarray | None = None) -> Model:
    """The compiled :class:`Model` of ``scene``, shared by every driver (the one compile cache
    of models; the last few are kept). With ``settled`` (see :func:`make_model`) a cached
    model is used only if its particles are at those positions; otherwise the model is made
    from them and replaces it in the cache."""
    key = static_key(scene)
    model = cached(_MODELS, key, lambda: make_model(scene, settled), _MODELS_KEPT)
    if settled is not None and model.config.geometry.settle > 0.0 and not _at(model, settled):
        model = _MODELS[key] = make_model(scene, settled)
    return model


def _at(model: Model, position: np.ndarray) -> bool:
    """Whether ``model``'s particles are at ``position`` (N, 2) m, bit for bit."""
    p = np.asarray(model.particles.position, np.float64)
    position = np.asarray(position, np.float64)
    return p.shape == position.shape and bool(np.array_equal(p, position))
