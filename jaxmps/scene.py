"""Scenes: the validated, static description of a simulation.

A scene is data: its type (``tank``, ``dam_break`` or ``flume``), geometry, resolution, physics
switches and the components it declares (gauges, wavemaker, absorber, probes). It is resolved
once, outside ``jit``, from a built-in TOML file or a user's TOML file plus ``--set`` overrides,
and validated against :data:`SCHEMA`, the single source of truth for every key (type, unit,
default, allowed range or choices, meaning); the model-choice keys take their allowed names from
the registries of :mod:`jaxmps.models` and :mod:`jaxmps.absorber`. ``Scene.compile()`` turns a
resolved scene into the typed :class:`jaxmps.config.Config` that every module below this layer
takes. Nothing in this module computes with JAX.

Coordinates used by every key: x = 0 at the inner face of the left wall (the paddle's mean face in
a flume), z = 0 at the bed (inner face of the floor); SI units.
"""

from __future__ import annotations

import difflib
import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from jaxmps.absorber import ABSORBER
from jaxmps.models import (
    AV_FORM,
    GRADIENT_FORM,
    GRADIENT_REFERENCE,
    LAPLACIAN,
    PPE_SOURCE,
    SURFACE_BC,
    SURFACE_TEST,
    WARM_START,
)
from jaxmps.observables import OBSERVABLE
from jaxmps.stabilise import SHIFT_REST_DRIVE, STABILISER
from jaxmps.wavemaker import PADDLE_SIGNAL, SEA_SIGNALS, SOLITARY

__all__ = [
    "SCHEMA",
    "Key",
    "Scene",
    "SceneError",
    "builtin_scenes",
    "from_toml",
    "keys_markdown",
    "load_scene",
    "parse_override",
    "to_toml",
]


class SceneError(ValueError):
    """A scene that cannot be run: the message names the key, the value and what is allowed."""


@dataclass(frozen=True)
class Key:
    """One scene key: dotted name, python type, default, unit, bounds, choices, scene types."""

    name: str
    type: type
    default: Any
    unit: str
    doc: str
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    choices: tuple[Any, ...] | None = None
    types: tuple[str, ...] = ("tank", "dam_break", "flume")
    item_type: type | None = None  # for lists


ALL = ("tank", "dam_break", "flume")
TANKS = ("tank", "dam_break")


def _k(name, typ, default, unit, doc, lo=None, hi=None, lo_open=False, choices=None, types=ALL,
       item_type=None) -> Key:
    return Key(name, typ, default, unit, doc, lo, hi, lo_open, choices, types, item_type)


SCHEMA: dict[str, Key] = {
    k.name: k
    for k in [
        _k("type", str, "tank", "-", "scene type", choices=ALL),
        _k("name", str, "custom", "-", "scene name; the default output file is NAME.h5"),
        # time
        _k("time.duration", float, 1.0, "s", "simulated time", 0.0, 1e5, lo_open=True),
        _k("time.dt", float, 1e-3, "s", "time step", 0.0, 0.05, lo_open=True),
        # particles
        _k("particles.spacing", float, 0.02, "m", "initial particle spacing l0", 1e-4, 1.0),
        _k("particles.wall_layers", int, 2, "-", "wall particle layers (in the PPE)", 1, 4),
        _k("particles.dummy_layers", int, 2, "-", "dummy particle layers (number density only)",
           0, 6),
        _k("particles.jitter", float, 0.0, "l0",
           "seeded random offset of each fluid particle's initial position, uniform in "
           "[-jitter, jitter] l0 per component (0: the regular lattice)", 0.0, 0.25),
        _k("particles.seed", int, 0, "-", "seed of particles.jitter's random offsets", 0,
           2**31 - 1),
        _k("particles.settle", float, 0.0, "s",
           "still-water settling before t = 0: the particles (the paddle signal at stroke gain 0) "
           "run this long from the lattice, and their positions, at rest, are the initial "
           "state (0: the lattice itself); derivatives do not flow through it", 0.0, 600.0,
           types=("tank", "flume")),
        # physics
        _k("physics.rho", float, 1000.0, "kg/m^3", "fluid density", 1.0, 1e5),
        _k("physics.g", float, 9.807, "m/s^2", "gravity (acts along -z)", 0.0, 100.0),
        _k("physics.nu", float, 1e-6, "m^2/s", "kinematic viscosity", 0.0, 1.0),
        _k("physics.c", float, 100.0, "m/s",
           "numerical sound speed (alpha = 1/(rho c^2)); sets compressibility and CG cost",
           0.1, 1e4),
        _k("physics.delta", float, 0.05, "-",
           "artificial viscosity coefficient of the seed (default of Params.delta)", 0.0, 10.0),
        _k("physics.av_approaching_only", bool, False, "-",
           "apply the artificial viscosity to approaching pairs only"),
        _k("physics.av_form", str, "seed", "-",
           "'seed': the seed's term on u_ji; 'filtered': on u_ji minus its linear part; "
           "'residual': on what the local linear fit leaves of u, symmetrised (R^T A R; its "
           "largest damping rate is 1.6 times the seed's, so delta c dt must stay 0.6 times "
           "the seed's explicit limit)",
           choices=AV_FORM),
        _k("physics.av_walls", bool, False, "-",
           "include fluid-wall pairs in the artificial viscosity (acts as strong wall friction)"),
        _k("physics.B", float, 500.0, "1/s", "Kondo-Koshizuka B at dt = 1 ms", 0.0, 1e6),
        _k("physics.Gamma", float, 50000.0, "1/s^2", "Kondo-Koshizuka Gamma at dt = 1 ms",
           0.0, 1e9),
        _k("physics.source_scaling", str, "dimensionless", "-",
           "'dimensionless' keeps B dt and Gamma dt^2 at their 1 ms values; 'fixed' keeps B, Gamma",
           choices=("dimensionless", "fixed")),
        _k("physics.re_n", float, 2.1, "l0",
           "radius for number density, free surface and gradient", 1.5, 4.5),
        _k("physics.re_lap", float, 3.1, "l0", "radius for the Laplacian (PPE, viscosity)",
           1.5, 4.5),
        _k("physics.source_radius", str, "re_n", "-",
           "radius of the number density in the PPE source: 're_n' or 're_lap'",
           choices=("re_n", "re_lap")),
        _k("physics.ppe_source", str, "kondo_koshizuka", "-",
           "PPE source term: 'kondo_koshizuka' (the seed's B, Gamma source), 'hs' (Khayyer-Gotoh "
           "2009 Dn/Dt from u*, lattice-normalised), 'ecs' (HS plus the 2011 error-compensating "
           "terms), 'hs_gamma' (HS plus the Gamma term), 'hs_raw'/'ecs_raw' (without the lattice "
           "factor)",
           choices=PPE_SOURCE),
        _k("physics.compressibility_memory", float, 0.0, "-",
           "theta: the PPE's weak-compressibility term alpha P / dt^2 acts on P - theta P^k "
           "(0: the seed's compressible form, whose still water must compress by (n - n0)/n0 = "
           "P / (rho c^2 Gamma dt^2) at rest; 1: on the change only, Chorin-like, n = n0 at rest)",
           0.0, 1.0),
        _k("physics.laplacian", str, "standard", "-",
           "Laplacian model of the PPE and the viscosity: 'standard' (Koshizuka's, "
           "w = re/r - 1) or 'hl' (Khayyer-Gotoh 2010, 3 re/r^3, lattice-normalised)",
           choices=LAPLACIAN),
        _k("physics.surface_test", str, "density_count", "-",
           "free-surface test: 'density_count' (n* < beta n0 and the count test)",
           choices=SURFACE_TEST),
        _k("physics.surface_bc", str, "dirichlet", "-",
           "free-surface pressure condition: 'dirichlet' (P = 0 on the surface particles) or "
           "'ghost' (P = 0 l0/2 beyond them, extrapolated to the missing neighbours)",
           choices=SURFACE_BC),
        _k("physics.beta", float, 0.97, "-", "free surface if n* < beta n0 (and count test)",
           0.5, 1.0),
        _k("physics.count_ratio", float, 0.85, "-",
           "auxiliary surface test: neighbour count < count_ratio N0 (0 disables)", 0.0, 1.0),
        _k("physics.clamp_negative", bool, True, "-", "clamp negative PPE pressures to zero"),
        _k("physics.gradient_reference", str, "min", "-",
           "reference pressure of the gradient: 'min' (the seed's P^), 'self' (P_i) or "
           "'min_piezometric' (P_i less the neighbourhood's drop in P + rho g z)",
           choices=GRADIENT_REFERENCE),
        _k("physics.reference_scale", float, 1.0, "-",
           "scale s of the gradient reference's offset: P^_i -> P_i - s (P_i - P^_i) (1: the "
           "reference as it is; 0: P_i, no repulsion)", 0.0, 4.0),
        _k("physics.gradient_form", str, "seed", "-",
           "pressure-gradient form: 'seed' (C_i^-1 (1/n0) sum (P_j - P^_i) ...) or 'cmps' "
           "(Khayyer-Gotoh 2008, (d/n0) sum (P_i + P_j - P^_i - P^_j) ...)",
           choices=GRADIENT_FORM),
        _k("physics.gradient_correction", bool, True, "-", "use the corrective matrix C_i"),
        _k("physics.det_min", float, 0.2, "-",
           "fall back to the uncorrected gradient where det(C_i) < det_min / d^2", 0.0, 1.0),
        _k("physics.collision", bool, False, "-", "inelastic collision guard for close pairs"),
        _k("physics.collision_distance", float, 0.5, "l0", "collision guard distance", 0.1, 1.0),
        _k("physics.restitution", float, 0.2, "-", "collision guard restitution", 0.0, 1.0),
        _k("physics.stabiliser", str, "none", "-",
           "position-level remedy after the pressure correction (jaxmps/stabilise.py): 'none', "
           "'ds' (dynamic stabilisation, Tsuruta et al. 2013), 'shift_fickian' (Fickian "
           "shifting of inner particles, Taylor-corrected u) or 'shift_ops' (shifting, "
           "tangential at the free surface, Khayyer et al. 2017)", choices=STABILISER),
        _k("physics.shift_coefficient", float, 2.0, "-",
           "shifting: A of the diffusion D = A l0 |u_i| dt (Skillen et al. 2013)", 0.0, 100.0),
        _k("physics.shift_max", float, 0.2, "l0", "shifting: cap on one step's |dr|", 0.0, 1.0),
        _k("physics.shift_rest", float, 0.0, "-",
           "shifting: A0 of a diffusion A0 l0^2 added to A l0 |u_i| dt off the surface layer "
           "(not on the surface particles and their fluid neighbours), so that the interior is "
           "also shifted at rest (Lind et al. 2012's constant D); a displaced particle returns "
           "by about 4 A0 of its offset per step at physics.re_n = 2.1 (over 0.25 it would "
           "overshoot); only with a shifting stabiliser", 0.0, 0.25),
        _k("physics.shift_rest_drive", str, "gradient", "-",
           "shifting: what the rest term (physics.shift_rest) acts on: 'gradient' (grad C, as "
           "the speed term) or 'residual' (grad C less its average over the fluid neighbours "
           "off the surface layer: a smooth gradient such as the still water's weakly "
           "compressible compression is left to the pressure, only the particle-scale part is "
           "shifted at rest) or 'difference' (the MPS gradient (2/n0) sum (C_j - C_i) r w / r^2, "
           "whose fixed point is a uniform n, as the pressure's)", choices=SHIFT_REST_DRIVE),
        _k("physics.shift_speed_cap", float, 0.0, "l0^2",
           "shifting: cap on the speed term A l0 |u_i| dt (0: none), so that a large "
           "physics.shift_coefficient shifts slow flow without overshooting in fast flow (a "
           "displaced particle returns by about 4 D / l0^2 of its offset per step at "
           "physics.re_n = 2.1)", 0.0, 0.25),
        _k("physics.ds_distance", float, 0.9, "l0",
           "DS: pairs closer than d_s are separated (openmps: l0 (1 - Courant number), 0.9 at "
           "its Courant number 0.1)", 0.1, 1.0),
        # solver
        _k("solver.dtype", str, "float32", "-", "floating point precision",
           choices=("float32", "float64")),
        _k("solver.cg_tol", float, 1e-5, "-", "CG relative residual tolerance", 1e-14, 1e-1),
        _k("solver.cg_maxiter", int, 500, "-", "CG iteration cap", 1, 100000),
        _k("solver.adjoint_tol", float, 0.0, "-",
           "relative residual of the adjoint CG solve in reverse mode (0: 10 solver.cg_tol)",
           0.0, 1e-1),
        _k("solver.adjoint_symmetric", bool, True, "-",
           "adjoint CG on the forward matvec (A is symmetric) instead of its JAX transpose"),
        _k("solver.warm_start", str, "previous", "-",
           "CG initial guess: 'previous' pressure or linear 'extrapolate' from two levels",
           choices=WARM_START),
        _k("solver.nonconverged", str, "warn", "-",
           "a CG solve that ends above solver.cg_tol at solver.cg_maxiter: 'warn' (once, "
           "then counted) or 'error' (the run stops)", choices=("warn", "error")),
        _k("solver.skin", float, 0.0, "l0",
           "neighbour-list skin (0: derived, max(0.3, 3 u_ref dt / l0))", 0.0, 3.0),
        _k("solver.capacity_multiplier", float, 1.3, "-", "neighbour-list capacity margin",
           1.0, 4.0),
        _k("solver.chunk_steps", int, 250, "-", "steps per lax.scan chunk", 1, 100000),
        # output
        _k("output.frame_interval", float, 0.1, "s", "interval between saved frames (0: none)",
           0.0, 1e5),
        _k("output.observables", list, [], "-",
           "observables recorded at every sample into /observables/NAME ('energy': fluid "
           "kinetic and potential energy, J/m; 'body_loads': [F_x, F_z, M] on each of bodies, "
           "N/m and N m/m; 'wall_loads': the same on the bed, the left wall or paddle and the "
           "end wall; 'runup': [R, x] the highest wet point of the bed and end wall, m above "
           "the still-water level and its x; 'overtopping': the fluid volume per metre that "
           "has passed output.overtopping_x since t = 0, m^2/m)", choices=OBSERVABLE,
           item_type=str),
        _k("output.overtopping_x", float, 0.0, "m",
           "x of the crest the 'overtopping' observable counts past (0: derived, the seaward "
           "end of the highest point of flume.bed and the bodies)", 0.0, 1000.0),
        # tank geometry
        _k("tank.length", float, 1.0, "m", "inner length of the tank", 0.0, 100.0, lo_open=True,
           types=TANKS),
        _k("tank.height", float, 0.6, "m", "height of the side walls", 0.0, 100.0, lo_open=True,
           types=TANKS),
        _k("tank.depth", float, 0.5, "m", "still-water depth filling the tank", 0.0, 100.0,
           lo_open=True, types=("tank",)),
        _k("dam.width", float, 0.2, "m", "water column width (against the left wall)", 0.0,
           100.0, lo_open=True, types=("dam_break",)),
        _k("dam.height", float, 0.4, "m", "water column height", 0.0, 100.0, lo_open=True,
           types=("dam_break",)),
        # flume geometry and waves
        _k("flume.length", float, 15.0, "m", "flume length from the paddle's mean face (0: "
           "derived with beach.slope > 0: the end wall at the beach's top)", 0.0, 1000.0,
           types=("flume",)),
        _k("flume.depth", float, 0.64, "m", "still-water depth", 0.0, 100.0, lo_open=True,
           types=("flume",)),
        _k("flume.height", float, 1.0, "m", "height of the walls and paddle", 0.0, 100.0,
           lo_open=True, types=("flume",)),
        _k("flume.bed", list, [], "m",
           "bed profile [[x, z_b], ...]: piecewise linear, x strictly increasing from 0 (the "
           "paddle's mean face) to at most flume.length (level from the last point to the end "
           "wall), z_b from 0 (the deep bed, also over the paddle's travel) up to below "
           "flume.height; segments at least particles.spacing long; plane beaches, bars, steps "
           "(empty: the flat bed z = 0)", item_type=list, types=("flume",)),
        _k("beach.slope", float, 0.0, "-",
           "cot beta of a plane beach rising from beach.toe (0: no beach); with a beach, "
           "flume.bed is derived (level to the toe, the slope up to beach.top, level to the end "
           "wall; a different flume.bed beside it is refused)", 0.0, 1000.0, types=("flume",)),
        _k("beach.toe", float, 0.0, "m",
           "x of the beach's toe (0: derived; a solitary wave: the NTHMP BP04 placement, the "
           "crest L = d arccosh(sqrt(20)) / gamma offshore of the toe at the benchmark's t = 0 "
           "with its back, at 1 % of H, clear of the paddle's final position; other signals: "
           "the paddle's reach + 2 particles.spacing + one design wavelength)", 0.0, 1000.0,
           types=("flume",)),
        _k("beach.top", float, 0.0, "m",
           "height of the beach's top above the still-water level (0: derived, min(flume.depth, "
           "flume.height - flume.depth - 2 particles.spacing))", 0.0, 100.0, types=("flume",)),
        _k("wave.height", float, 0.15, "m", "target wave height H", 0.0, 100.0, lo_open=True,
           types=("flume",)),
        _k("wave.period", float, 2.0, "s", "wave period T", 0.0, 1000.0, lo_open=True,
           types=("flume",)),
        _k("wave.order", int, 2, "-", "wavemaker theory order (2: Madsen)", choices=(1, 2),
           types=("flume",)),
        _k("wave.ramp_periods", float, 2.0, "T", "raised-cosine ramp of the paddle", 0.0, 100.0,
           types=("flume",)),
        # irregular seas (wavemaker.signal = 'irregular', 'focused' or 'file'; jaxmps.irregular)
        _k("wave.spectrum", str, "jonswap", "-",
           "target spectrum of an irregular or focused signal: 'jonswap', 'pierson_moskowitz', "
           "'components' (the wave.components_* lists) or a CSV file of (f Hz, S m^2/Hz) rows",
           types=("flume",)),
        _k("wave.hm0", float, 0.1, "m", "significant wave height Hm0 = 4 sqrt(m0) of the target "
           "spectrum (a CSV spectrum is rescaled to it; 0: the file's own)", 0.0, 100.0,
           types=("flume",)),
        _k("wave.tp", float, 2.0, "s", "peak period Tp of the target spectrum (0 with a CSV "
           "spectrum: its peak)", 0.0, 1000.0, types=("flume",)),
        _k("wave.gamma", float, 3.3, "-", "JONSWAP peak enhancement factor", 1.0, 20.0,
           types=("flume",)),
        _k("wave.seed", int, 0, "-", "seed of the components' random phases (and amplitudes)",
           0, 2**31 - 1, types=("flume",)),
        _k("wave.f_min", float, 0.0, "Hz", "lowest component frequency (0: derived, where "
           "S >= 0.01 S(fp) below the peak)", 0.0, 1000.0, types=("flume",)),
        _k("wave.f_max", float, 0.0, "Hz", "highest component frequency (0: derived, where "
           "S >= 0.01 S(fp) above the peak)", 0.0, 1000.0, types=("flume",)),
        _k("wave.repeat_period", float, 0.0, "s",
           "repeat period 1/df of the equal-df components (0: derived, the duration rounded up "
           "to a whole second, and at least 50 components over the band); at least the "
           "duration less the ramp and the slowest component's travel to the farthest gauge",
           0.0, 1e6,
           types=("flume",)),
        _k("wave.random_amplitudes", bool, False, "-",
           "Rayleigh-distributed component amplitudes (false: deterministic sqrt(2 S df))",
           types=("flume",)),
        _k("wave.focus_x", float, 0.0, "m", "focused group: focus position from the paddle",
           0.0, 1000.0, types=("flume",)),
        _k("wave.focus_t", float, 0.0, "s", "focused group: focus time", 0.0, 1e5,
           types=("flume",)),
        _k("wave.focus_amplitude", float, 0.0, "m",
           "focused group: linear crest amplitude A at the focus (0: derived, sqrt(2 m0 ln "
           "1000), the most probable largest crest of 1000 waves)", 0.0, 100.0,
           types=("flume",)),
        _k("wave.components_f", list, [], "Hz", "wave.spectrum = 'components': frequencies",
           item_type=float, types=("flume",)),
        _k("wave.components_a", list, [], "m",
           "wave.spectrum = 'components': elevation amplitudes", item_type=float,
           types=("flume",)),
        _k("wave.components_phase", list, [], "rad",
           "wave.spectrum = 'components': phases (empty: 0)", item_type=float,
           types=("flume",)),
        _k("wave.gain_f", list, [], "Hz", "frequencies of the paddle gain curve (increasing; "
           "empty: gain 1)", item_type=float, types=("flume",)),
        _k("wave.gain", list, [], "-", "paddle gains at wave.gain_f (piecewise linear, constant "
           "beyond the ends): per-band calibration", item_type=float, types=("flume",)),
        _k("wave.second_order", str, "subharmonic", "-",
           "with wave.order = 2, the irregular or focused piston's second-order correction "
           "(Schaffer 1996, evanescent modes included): 'subharmonic' (no spurious free long "
           "wave) or 'full' (also no spurious free sum-frequency waves)",
           choices=("subharmonic", "full"), types=("flume",)),
        _k("wave.paddle_file", str, "", "-", "wavemaker.signal = 'file': a CSV of (t s, X m) "
           "rows from t = 0 (X at the still-water level; linear between rows)",
           types=("flume",)),
        _k("wavemaker.kind", str, "piston", "-", "paddle type", choices=("piston", "flap"),
           types=("flume",)),
        _k("wavemaker.signal", str, "regular", "-",
           "paddle signal: 'regular' (the wave.height / wave.period regular wave, first or "
           "second order), 'irregular' (components of wave.spectrum), 'focused' (a NewWave "
           "group of wave.spectrum), 'file' (wave.paddle_file), 'solitary' (Goring's 1978 "
           "piston path for a solitary wave of wave.height on flume.depth, H/h <= 0.6; "
           "wave.period and wave.order are not used)",
           choices=PADDLE_SIGNAL, types=("flume",)),
        _k("wavemaker.max_stroke", float, 0.0, "m",
           "the paddle's largest stroke (peak to peak; 0: derived, flume.depth); checked for the "
           "irregular, focused and file signals, and for the solitary signal when given (its "
           "stroke is about sqrt(16 H h / 3), above h for H/h > 3/16)", 0.0, 100.0,
           types=("flume",)),
        _k("wavemaker.max_speed", float, 0.0, "m/s",
           "the paddle's largest speed at the still-water level (0: derived, 0.5 sqrt(g "
           "flume.depth)); checked for the irregular, focused, file and solitary signals", 0.0,
           100.0,
           types=("flume",)),
        _k("wavemaker.absorption", bool, False, "-",
           "active absorption of returning waves at the paddle (piston; tuned to wave.period)",
           types=("flume",)),
        _k("wavemaker.absorption_x", float, 0.0, "m",
           "active absorption's gauge, from the paddle's mean face (0: derived)", 0.0, 1000.0,
           types=("flume",)),
        _k("absorber.kind", str, "damping", "-", "far-end absorber",
           choices=ABSORBER, types=("flume",)),
        _k("absorber.length", float, 0.0, "m", "absorber length (0: one wavelength)", 0.0, 1000.0,
           types=("flume",)),
        _k("absorber.strength", float, 10.0, "1/s",
           "damping rate beta_d (damping) or relaxation rate coef/dt (relaxation)", 0.0, 1e6,
           types=("flume",)),
        # gauges and probes
        _k("gauges.x", list, [], "m", "free-surface gauge positions", item_type=float),
        _k("gauges.interval", float, 0.02, "s", "gauge sampling interval", 0.0, 1e5,
           lo_open=True),
        _k("gauges.width", float, 3.0, "l0", "half-width of the gauges' smooth kernel", 0.5,
           10.0),
        _k("probes.points", list, [], "m", "pressure probes [[x, z], ...]", item_type=list),
        # fixed bodies
        _k("bodies", list, [], "m",
           "fixed bodies, TOML [[bodies]] tables {name = \"...\", points = [[x, z], ...]}: "
           "simple polygons (at least 3 points, edges at least particles.spacing long, closed "
           "from the last point to the first) of wall and dummy particles inside the tank, off "
           "the paddle's travel, the bed and each other; loads in the 'body_loads' observable "
           "(moment about each body's first point); optional probes = N: N pressure probes on "
           "each wetted face (edge j from point j to point j + 1, at (i + 1/2)/N along it), "
           "recorded with probes.points and named BODY.e{j}.{i} in /probes/names",
           item_type=dict),
    ]
}


def _type_name(t: type) -> str:
    return {float: "a number", int: "an integer", bool: "true or false", str: "a string",
            list: "a list"}[t]


def _coerce(key: Key, value: Any) -> Any:
    """Return the value converted to the key's type or raise SceneError naming the problem."""
    name = key.name
    if key.type is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise SceneError(f"{name}: {value!r} is not a number")
        value = float(value)
        if not math.isfinite(value):
            raise SceneError(f"{name}: {value!r} is not finite")
    elif key.type is int:
        if isinstance(value, bool) or not isinstance(value, int):
            if isinstance(value, float) and value.is_integer():
                value = int(value)
            else:
                raise SceneError(f"{name}: {value!r} is not an integer")
    elif key.type is bool:
        if not isinstance(value, bool):
            raise SceneError(f"{name}: {value!r} is not true or false")
    elif key.type is str:
        if not isinstance(value, str):
            raise SceneError(f"{name}: {value!r} is not a string")
    elif key.type is list:
        if not isinstance(value, list):
            raise SceneError(f"{name}: {value!r} is not a list")
        if key.item_type is str:
            for v in value:
                if not isinstance(v, str):
                    raise SceneError(f"{name}: {v!r} in {value!r} is not a string")
                if key.choices is not None and v not in key.choices:
                    allowed = ", ".join(repr(c) for c in key.choices)
                    raise SceneError(f"{name}: {v!r} is not one of {allowed}")
            if len(set(value)) != len(value):
                raise SceneError(f"{name}: {value!r} names an observable twice")
            return list(value)
        if key.item_type is dict:
            return _coerce_bodies(name, value)
        if key.name in ("probes.points", "flume.bed"):
            out = []
            for p in value:
                if (not isinstance(p, list) or len(p) != 2
                        or not all(isinstance(v, int | float) and not isinstance(v, bool)
                                   for v in p)):
                    raise SceneError(f"{name}: {p!r} is not a point [x, z] in metres")
                out.append([float(p[0]), float(p[1])])
            value = out
        else:
            for v in value:
                if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
                    raise SceneError(f"{name}: {v!r} in {value!r} is not a number")
            value = [float(v) for v in value]
    if key.choices is not None and value not in key.choices:
        allowed = ", ".join(repr(c) for c in key.choices)
        raise SceneError(f"{name}: {value!r} is not one of {allowed}")
    if key.type in (float, int) and (key.lo is not None or key.hi is not None):
        lo, hi = key.lo, key.hi
        bad = (lo is not None and (value <= lo if key.lo_open else value < lo)) or (
            hi is not None and value > hi)
        if bad:
            left = "(" if key.lo_open else "["
            raise SceneError(f"{name}: {value!r} is outside the allowed range {left}{lo}, {hi}] "
                             f"{key.unit}")
    return value


def _coerce_bodies(name: str, value: list) -> list[dict[str, Any]]:
    """The ``bodies`` tables as [{"name": str, "points": [[x, z], ...]}] (floats), or a
    SceneError naming the body and what is wrong."""
    out, names = [], set()
    for i, b in enumerate(value):
        if not isinstance(b, Mapping):
            raise SceneError(f"{name}: {b!r} is not a table {{name = \"...\", points = "
                             "[[x, z], ...]}")
        extra = sorted(set(b) - {"name", "points", "probes"})
        if extra:
            raise SceneError(f"{name}[{i}]: unknown key {extra[0]!r}; a body has 'name', "
                             "'points' and optionally 'probes'")
        label = b.get("name")
        if not isinstance(label, str) or not label.strip():
            raise SceneError(f"{name}[{i}].name: {label!r}; allowed: a non-empty string")
        if label in names:
            raise SceneError(f"{name}[{i}].name: {label!r} names two bodies")
        names.add(label)
        pts = b.get("points")
        if not isinstance(pts, list) or len(pts) < 3:
            raise SceneError(f"{name}[{i}].points ({label!r}): {pts!r}; allowed: a list of at "
                             "least 3 points [x, z] (m)")
        for p in pts:
            if (not isinstance(p, list) or len(p) != 2
                    or not all(isinstance(v, int | float) and not isinstance(v, bool)
                               and math.isfinite(v) for v in p)):
                raise SceneError(f"{name}[{i}].points ({label!r}): {p!r} is not a point [x, z] "
                                 "in metres")
        body = {"name": label, "points": [[float(p[0]), float(p[1])] for p in pts]}
        probes = b.get("probes", 0)
        if (isinstance(probes, bool) or not isinstance(probes, int)
                or not 0 <= probes <= MAX_FACE_PROBES):
            raise SceneError(f"{name}[{i}].probes ({label!r}): {probes!r}; allowed: an integer "
                             f"in [0, {MAX_FACE_PROBES}], the pressure probes on each wetted face")
        if probes:  # 0, the default, is left out so that the table round-trips as given
            body["probes"] = probes
        out.append(body)
    return out


MAX_FACE_PROBES = 50
"""The most pressure probes a body's ``probes`` puts on each of its faces."""


def _extent(v: Mapping[str, Any]) -> tuple[bool, float, float, np.ndarray | None]:
    """(is a flume, inner length m, wall height m, the flume.bed profile (P, 2) or None)."""
    flume = v["type"] == "flume"
    length = v["flume.length"] if flume else v["tank.length"]
    height = v["flume.height"] if flume else v["tank.height"]
    bed = np.asarray(v["flume.bed"], float) if flume and v["flume.bed"] else None
    return flume, length, height, bed


def _sampled(v: Mapping[str, Any]) -> bool:
    """Whether the run records samples: gauges, probes (given or on bodies) or observables."""
    return bool(v["gauges.x"] or v["probes.points"] or v["output.observables"]
                or any(b.get("probes") for b in v["bodies"]))


def body_probes(v: Mapping[str, Any]) -> list[tuple[str, tuple[float, float]]]:
    """The pressure probes of the bodies' ``probes`` keys: [(name, (x, z) m)], names
    ``BODY.e{j}.{i}`` (:func:`jaxmps.bodies.face_probes`: on each wetted face, edge j from the
    body's point j to point j + 1), in the order of the bodies. x from the paddle's mean face,
    z = 0 at the deep bed."""
    return [(f"{v['bodies'][k]['name']}.{n}", q)
            for k in range(len(v["bodies"])) for n, q in _face_probes_of(v, k)]


def _face_probes_of(v: Mapping[str, Any], k: int) -> list[tuple[str, tuple[float, float]]]:
    """bodies[k]'s face probes, named by edge and index only (:func:`body_probes`)."""
    from jaxmps import bodies as bm

    b = v["bodies"][k]
    if not b.get("probes"):
        return []
    _, length, height, bed = _extent(v)
    others = [bm.polygon(o["points"]) for j, o in enumerate(v["bodies"]) if j != k]
    return bm.face_probes(b["points"], b["probes"], v["particles.spacing"], length, height,
                          bed, others)


def _body_warnings(v: Mapping[str, Any]) -> list[str]:
    """Bodies a run can resolve badly: thinner than its wall and dummy layers, a gap to the
    bed (or the floor), the end wall, a tank's left wall or another body narrower than 2
    particles.spacing (touching is fine), probes asked for on a body with no wetted face."""
    from jaxmps import bodies as bm

    out: list[str] = []
    if not v["bodies"]:
        return out
    l0 = v["particles.spacing"]
    layers = v["particles.wall_layers"] + v["particles.dummy_layers"]
    flume, length, height, bed = _extent(v)
    polys = [bm.polygon(b["points"]) for b in v["bodies"]]
    for i, (b, p) in enumerate(zip(v["bodies"], polys, strict=True)):
        what = f"bodies[{i}] ({b['name']!r})"
        thick, edge = bm.thinnest(p)
        if thick < layers * l0 * (1 - 1e-9):
            reach = (max(v["physics.re_n"], v["physics.re_lap"]) - 1.0) * l0
            through = (f"; under (re - 1) particles.spacing = {reach:.4g} m the fluid on one "
                       "side is inside the kernel of the fluid on the other: they interact "
                       "through the body" if thick < reach else "")
            out.append(f"{what}: {thick:.4g} m thick at its edge {edge}, thinner than its "
                       f"wall_layers + dummy_layers = {layers} particle layers "
                       f"({layers * l0:.4g} m): the layers behind its faces overlap{through}")
        x = np.linspace(p[:, 0].min(), p[:, 0].max(), 64)
        walls = [("the bed", np.stack([x, bm.bed_height(bed, x) if bed is not None
                                       else np.zeros_like(x)], axis=1)),
                 ("the end wall", np.stack([np.full(64, length),
                                            np.linspace(0.0, height, 64)], axis=1))]
        if not flume:
            walls.append(("the left wall", np.stack([np.zeros(64),
                                                     np.linspace(0.0, height, 64)], axis=1)))
        for label, line in walls:  # sampled lines: gaps well under l0 are found
            gap = bm.segment_distance(line, p, np.roll(p, -1, axis=0)).min()
            if 1e-9 < gap < 2.0 * l0:
                out.append(f"{what}: a gap of {gap:.4g} m to {label}, under 2 "
                           f"particles.spacing = {2 * l0:.4g} m: too narrow for the fluid "
                           "lattice (touch it or leave 2 spacings)")
        for k in range(i):
            q = polys[k]
            gap = min(bm.segment_distance(p, q, np.roll(q, -1, axis=0)).min(),
                      bm.segment_distance(q, p, np.roll(p, -1, axis=0)).min())
            if 1e-9 < gap < 2.0 * l0:
                out.append(f"{what}: a gap of {gap:.4g} m to bodies[{k}] "
                           f"({v['bodies'][k]['name']!r}), under 2 particles.spacing = "
                           f"{2 * l0:.4g} m: too narrow for the fluid lattice")
        if b.get("probes") and not _face_probes_of(v, i):
            out.append(f"{what}.probes: {b['probes']!r} per face, but no face of the body is "
                       "wetted (it touches the bed, the walls or other bodies on every side); "
                       "no probe is placed")
    return out


SECTIONS: tuple[str, ...] = tuple(dict.fromkeys(k.split(".")[0] for k in SCHEMA if "." in k))
"""The TOML tables of a scene file (``[time]``, ``[particles]``, ...), in schema order."""


def _flatten(d: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Dotted keys of nested TOML tables; a table where a value belongs (or the reverse) is a
    :class:`SceneError` naming the key."""
    out: dict[str, Any] = {}
    for k, v in d.items():
        name = f"{prefix}{k}"
        if isinstance(v, Mapping):
            if name in SCHEMA:
                raise SceneError(f"{name}: a table is not {_type_name(SCHEMA[name].type)} "
                                 f"(write {name} = value)")
            out.update(_flatten(v, name + "."))
        elif name in SECTIONS:
            keys = ", ".join(n.split(".", 1)[1] for n in SCHEMA if n.startswith(name + "."))
            what = "an array of tables" if isinstance(v, list) and v and all(
                isinstance(x, Mapping) for x in v) else repr(v)
            raise SceneError(f"{name}: {what} is not a table; expected a [{name}] table with "
                             f"keys {keys}")
        else:
            out[name] = v
    return out


def _unknown(name: str, scene_type: str) -> SceneError:
    valid = [k for k, key in SCHEMA.items() if scene_type in key.types]
    near = difflib.get_close_matches(name, valid, n=1, cutoff=0.6)
    hint = f" (did you mean {near[0]!r}?)" if near else ""
    if name in SCHEMA:
        return SceneError(f"{name}: not a key of a {scene_type!r} scene{hint}")
    return SceneError(f"{name}: unknown key{hint}; `jaxmps show` lists the keys")


def parse_override(text: str) -> tuple[str, Any]:
    """Parse one ``key=value`` override; the value is a TOML value (``1.5``, ``"a"``, ``[1, 2]``).

    A bare word that is not valid TOML (``piston``) is taken as a string.
    """
    if "=" not in text:
        raise SceneError(f"--set {text!r}: expected key=value")
    key, raw = text.split("=", 1)
    key, raw = key.strip(), raw.strip()
    if not key:
        raise SceneError(f"--set {text!r}: empty key")
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        if raw and all(ch.isalnum() or ch in "_-" for ch in raw) and not raw[0].isdigit():
            value = raw
        else:
            raise SceneError(f"{key}: {raw!r} is not a TOML value") from None
    return key, value


@dataclass(frozen=True)
class Scene:
    """A resolved, validated scene. ``values`` maps every applicable dotted key to its value;
    ``warnings`` lists legal but doubtful choices, each naming its key and criterion."""

    values: Mapping[str, Any] = field(repr=False)
    warnings: tuple[str, ...] = ()
    #: keys whose value ``resolve`` derived (given as 0, or absent) rather than read: what
    #: :meth:`replace` derives again from the new values instead of keeping.
    derived: frozenset[str] = field(default=frozenset(), repr=False, compare=False)

    def __getitem__(self, key: str) -> Any:
        return self.values[key]

    @property
    def type(self) -> str:
        return self.values["type"]

    @property
    def name(self) -> str:
        return self.values["name"]

    @property
    def l0(self) -> float:
        return self.values["particles.spacing"]

    @property
    def n_steps(self) -> int:
        return int(round(self["time.duration"] / self["time.dt"]))

    @property
    def has_gauges(self) -> bool:
        return len(self["gauges.x"]) > 0

    @property
    def has_probes(self) -> bool:
        return len(self["probes.points"]) > 0 or bool(body_probes(self.values))

    @property
    def has_wavemaker(self) -> bool:
        return self.type == "flume"

    @property
    def has_absorber(self) -> bool:
        return self.type == "flume" and self["absorber.kind"] != "none"

    @property
    def inner_length(self) -> float:
        return self["flume.length"] if self.type == "flume" else self["tank.length"]

    @property
    def wall_height(self) -> float:
        return self["flume.height"] if self.type == "flume" else self["tank.height"]

    @property
    def water_depth(self) -> float:
        """Depth of the water actually simulated (m): a whole number of particle rows."""
        return round(self.still_depth / self.l0) * self.l0

    @property
    def still_depth(self) -> float:
        """Still-water depth (m); for a dam break the column height."""
        if self.type == "flume":
            return self["flume.depth"]
        if self.type == "tank":
            return self["tank.depth"]
        return self["dam.height"]

    def replace(self, **overrides: Any) -> Scene:
        """A new validated scene with dotted-key overrides (use ``__`` for ``.`` in names).

        The same scene as resolving this one's given values with the overrides: a value this
        scene derived (``derived``: the absorber's length from the wavelength, the neighbour
        skin from the time step, a sea's band and repeat period, a beach's bed, ...) is derived
        again from the new values unless the overrides set it. A scene read back from a stored
        TOML has no derived keys: every value in it counts as given."""
        flat = {k.replace("__", "."): v for k, v in overrides.items()}
        base = {k: v for k, v in self.values.items() if k not in self.derived or k in flat}
        for k in self.derived - set(flat):
            if not isinstance(SCHEMA[k].default, list):  # flume.bed: absent, so derived
                base[k] = 0.0  # every other derived key is derived from 0
        return resolve({**base, **flat})

    def to_toml(self, units: bool = False) -> str:
        return to_toml(self.values, units=units)

    def compile(self):
        """The typed :class:`jaxmps.config.Config` of this scene (computed once, cached)."""
        cfg = self.__dict__.get("_config")
        if cfg is None:
            from jaxmps.config import compile_scene

            cfg = compile_scene(self)
            object.__setattr__(self, "_config", cfg)
        return cfg


RULES: tuple[str, ...] = (
    "particles.wall_layers + particles.dummy_layers >= the largest radius (physics.re_n, "
    "physics.re_lap) in spacings; particles.wall_layers >= ceil(physics.re_n) - 1",
    "every length and depth (and dam.width) >= 4 particles.spacing; tank.depth <= tank.height; "
    "dam.width <= tank.length; dam.height <= tank.height; flume.height >= flume.depth + 2 "
    "wave.height",
    "gauges.x inside the water (0, length) and beyond the paddle's stroke; probes.points inside "
    "the tank",
    "absorber.length (derived: one wavelength) leaves at least one depth of flume before it",
    "wavemaker.absorption: piston only; wavemaker.absorption_x (derived when 0: the paddle's "
    "largest excursion + the gauge kernel's half-width + 2 l0) keeps the gauge's kernel off the "
    "paddle and out of the absorber",
    "time.duration >= time.dt; gauges.interval >= time.dt; output.frame_interval = 0 or "
    ">= time.dt, a whole multiple of gauges.interval when there are gauges or probes",
    "time.dt <= 0.2 l0 / u_ref (u_ref: sqrt(g l0) still tank, sqrt(2 g dam.height) dam break, "
    "2 (u_orbital + u_paddle) flume, 2 (u_crest + u_paddle) = 4 c H / (h + H) solitary)",
    "artificial viscosity: physics.delta physics.c time.dt / l0 <= 0.4; viscosity: physics.nu "
    "time.dt / l0^2 <= lambda0 / (2 d) at physics.re_lap (forward-Euler bound)",
    "waves: physics.g > 0; wave.height / L < 0.142 tanh(k h) (Miche) and wave.height / "
    "flume.depth < 0.78 (McCowan)",
    "name: not empty, no path separators",
    "solver.skin (derived when 0): max(0.3, 3 u_ref time.dt / l0) with the u_ref of the "
    "time-step rule: a particle at u_ref/2 needs 3 steps to cross skin/2",
    "solver.adjoint_tol (derived when 0): 10 solver.cg_tol, capped at 0.1",
    "flume.bed: at least 2 points, x strictly increasing from 0 to at most flume.length, z_b = 0 "
    "at the paddle and over its travel (its face's largest excursion + 2 particles.spacing; a "
    "flap's scaled to flume.height), below flume.height and the still water above the bed at "
    "the paddle (flume.depth > z_b(0)), segments >= particles.spacing",
    "bodies: simple polygons (edges >= particles.spacing), inside the tank [0, length] x [0, "
    "height], beyond the paddle's travel + 2 particles.spacing, not below the bed (touching it "
    "is allowed) and not overlapping each other (touching is allowed)",
    "beach.slope > 0: flume.bed derived (a different one given beside it is refused), "
    "beach.toe beyond the paddle's travel + 2 particles.spacing and before the end wall, the "
    "beach's top (flume.depth + beach.top) below flume.height; flume.length = 0 only with a "
    "beach (derived: the end wall at the top of the slope)",
    "output.overtopping_x inside the tank (derived when 0 with the 'overtopping' observable: "
    "the seaward end of the highest point of flume.bed and the bodies)",
    "wavemaker.signal = 'solitary': wavemaker.kind = 'piston', wavemaker.absorption = false, "
    "0 < wave.height / flume.depth <= 0.6, flume.length >= S/2 + arccosh(10)/K (the crest "
    "leaves the paddle at S/2 and the wave's front, at 1 % of H, fits in the flume; K = sqrt(3 H"
    " / (4 h^3)), S the stroke); warned: a gauge within arccosh(10)/(2 K) of the end wall (its "
    "reflection over 1 % of H as the crest passes), a crest after time.duration",
    "physics.shift_rest > 0 only with physics.stabiliser = 'shift_fickian' or 'shift_ops'",
    "physics.shift_speed_cap > 0 only with a shifting physics.stabiliser; "
    "physics.shift_rest_drive other than 'gradient' only with physics.shift_rest > 0",
)
"""Cross-key rules checked at load time (documentation: :func:`keys_markdown`)."""


def velocity_scale(v: Mapping[str, Any]) -> tuple[float, str]:
    """The scene's velocity scale u_ref (m/s) of the time-step rule, and how it is defined: free
    fall of the column (dam break), twice the surface orbital plus paddle velocity (flume), the
    gravity scale sqrt(g l0) (still tank)."""
    g = v["physics.g"]
    if v["type"] == "dam_break":
        return math.sqrt(2.0 * g * v["dam.height"]), "sqrt(2 g dam.height)"
    if v["type"] == "flume":
        from jaxmps import wavetheory

        if v["wavemaker.signal"] == SOLITARY:  # the crest's and the paddle's largest speed
            return 4.0 * solitary_wave(v).u_max, "2 (u_crest + u_paddle)"
        if v["wavemaker.signal"] not in SEA_SIGNALS:
            case = wavetheory.describe(v["wave.height"], v["wave.period"], v["flume.depth"],
                                       g=g)
            paddle = 0.5 * case.stroke_piston * case.omega
        else:  # the design wave's orbital velocity and the signal's fastest paddle speed
            case = design_case(v)
            paddle = signal_extent(v)[1]
        return 2.0 * (case.surface_orbital_velocity + paddle), "2 (u_orbital + u_paddle)"
    return math.sqrt(max(g, 0.0) * v["particles.spacing"]), "sqrt(g l0)"


def _check_geometry(v: dict[str, Any], derived: frozenset[str] = frozenset()) -> None:
    t = v["type"]
    l0 = v["particles.spacing"]
    name = v["name"]
    if not name.strip() or any(ch in name for ch in "/\\\0") or name in (".", ".."):
        raise SceneError(f"name: {name!r} is not usable as a file name (no path separators, "
                         "not empty)")
    if v["time.duration"] < v["time.dt"]:
        raise SceneError(f"time.duration: {v['time.duration']!r} s is shorter than one step, "
                         f"time.dt = {v['time.dt']!r} s")
    layers = v["particles.wall_layers"] + v["particles.dummy_layers"]
    need = math.ceil(max(v["physics.re_n"], v["physics.re_lap"]) - 1e-9)
    if layers < need:
        raise SceneError(
            f"particles.wall_layers + particles.dummy_layers: {layers} layers is fewer than the "
            f"{need} required by the largest radius {max(v['physics.re_n'], v['physics.re_lap'])}"
            " l0")
    if v["particles.wall_layers"] < math.ceil(v["physics.re_n"] - 1e-9) - 1:
        raise SceneError(f"particles.wall_layers: {v['particles.wall_layers']} is fewer than the "
                         f"{math.ceil(v['physics.re_n']) - 1} needed by re_n")
    if t == "flume":
        length, height, depth = v["flume.length"], v["flume.height"], v["flume.depth"]
    else:
        length, height = v["tank.length"], v["tank.height"]
        depth = v["tank.depth"] if t == "tank" else v["dam.height"]
    for name, size in (("length", length), ("depth" if t != "dam_break" else "height", depth)):
        if size < 4 * l0:
            raise SceneError(f"{'flume' if t == 'flume' else 'tank'}.{name}: {size!r} m is under "
                             f"4 particle spacings ({4 * l0:g} m)")
    if t == "tank" and depth > height:
        raise SceneError(f"tank.depth: {depth!r} m is above tank.height = {height!r} m")
    if t == "dam_break":
        if v["dam.width"] > length:
            raise SceneError(f"dam.width: {v['dam.width']!r} m is wider than tank.length = "
                             f"{length!r} m")
        if v["dam.height"] > height:
            raise SceneError(f"dam.height: {v['dam.height']!r} m is above tank.height = "
                             f"{height!r} m")
        if v["dam.width"] < 4 * l0:
            raise SceneError(f"dam.width: {v['dam.width']!r} m is under 4 particle spacings")
    for x in v["gauges.x"]:
        if not 0.0 < x < length:
            raise SceneError(f"gauges.x: {x!r} m is outside the water (0, {length!r}) m")
    if t == "flume" and v["gauges.x"]:
        reach = paddle_reach(v, at_top=False)
        for x in v["gauges.x"]:
            if x <= reach:
                raise SceneError(f"gauges.x: {x!r} m is within the paddle's stroke (its face "
                                 f"reaches x = {reach:.3g} m); place gauges beyond it")
    for p in v["probes.points"]:
        if not (-l0 <= p[0] <= length + l0 and -l0 <= p[1] <= height):
            raise SceneError(f"probes.points: {p!r} is outside the tank [0, {length}] x "
                             f"[0, {height}] m")
    if v["output.frame_interval"] > 0 and v["output.frame_interval"] < v["time.dt"]:
        raise SceneError(f"output.frame_interval: {v['output.frame_interval']!r} s is shorter "
                         f"than time.dt = {v['time.dt']!r} s (0 disables frames)")
    fi, gi = v["output.frame_interval"], v["gauges.interval"]
    if _sampled(v) and fi > 0 and abs(fi / gi - round(fi / gi)) > 1e-6:
        raise SceneError(f"output.frame_interval: {fi!r} s is not a whole multiple of "
                         f"gauges.interval = {gi!r} s (the sampling interval)")
    if v["gauges.interval"] < v["time.dt"]:
        raise SceneError(f"gauges.interval: {v['gauges.interval']!r} s is shorter than time.dt = "
                         f"{v['time.dt']!r} s")
    # Time-step limit of the explicit parts (advection, gravity): 0.2 l0 per step at the
    # scene's velocity scale: free fall of the column (dam break), twice the surface orbital
    # plus paddle velocity (flume), the gravity scale sqrt(g l0) (still tank).
    u_ref, what = velocity_scale(v)
    dt_max = 0.2 * l0 / u_ref if u_ref > 0 else math.inf  # no gravity: nothing moves
    if v["time.dt"] > dt_max:
        raise SceneError(f"time.dt: {v['time.dt']!r} s is above the stability limit "
                         f"0.2 l0 / {what} = {dt_max:.3g} s for this scene")
    # Explicit artificial viscosity: its rate is about delta c / l0 per pair; measured here,
    # delta c dt / l0 = 0.25 ran and 0.75 blew up within 40 steps (dam break).
    av_number = v["physics.delta"] * v["physics.c"] * v["time.dt"] / l0
    if av_number > 0.4:
        raise SceneError(f"physics.delta: {v['physics.delta']!r} gives delta c dt / l0 = "
                         f"{av_number:.3g}, above the explicit viscosity limit 0.4 (lower delta, "
                         "c or dt)")
    # Explicit viscous term: forward Euler on the MPS Laplacian 2d/(lambda0 n0) sum w (u_j - u_i)
    # is stable while nu dt / l0^2 <= lambda0 / (2 d) (its spectral radius is at most
    # 4 d / (lambda0 l0^2) with sum w = n0).
    from jaxmps.kernel import lattice_constants  # numpy only

    lam = lattice_constants(v["physics.re_lap"]).lambda0
    diff_number = v["physics.nu"] * v["time.dt"] / l0**2
    if diff_number > lam / 4.0:
        raise SceneError(f"physics.nu: {v['physics.nu']!r} m^2/s gives nu dt / l0^2 = "
                         f"{diff_number:.3g}, above the explicit viscosity limit lambda0 / (2 d) "
                         f"= {lam / 4.0:.3g} (lower nu or dt)")
    if t == "flume":
        if height < depth + 2 * v["wave.height"]:
            raise SceneError(f"flume.height: {height!r} m is below depth + 2 H = "
                             f"{depth + 2 * v['wave.height']:.3g} m (waves would overtop)")
        absorber_len = v["absorber.length"]
        if v["absorber.kind"] != "none" and absorber_len >= length - 1.0 * depth:
            given = (f"0 (derived: one wavelength = {absorber_len!r} m)"
                     if "absorber.length" in derived else f"{absorber_len!r} m")
            raise SceneError(f"absorber.length: {given} leaves less than one depth of flume "
                             f"before it (flume.length = {length!r} m, flume.depth = {depth!r} m)"
                             "; shorten the absorber or lengthen the flume")


def resolve(values: Mapping[str, Any]) -> Scene:
    """Fill defaults, coerce, validate and derive; return a :class:`Scene`."""
    raw = dict(values)
    if "type" in raw:
        raw["type"] = _coerce(SCHEMA["type"], raw["type"])
    scene_type = raw.get("type", "tank")
    for name in raw:
        if name not in SCHEMA or scene_type not in SCHEMA[name].types:
            raise _unknown(name, scene_type)
    out: dict[str, Any] = {}
    derived: set[str] = set()
    for name, key in SCHEMA.items():
        if scene_type not in key.types:
            continue
        out[name] = _coerce(key, raw[name]) if name in raw else (
            list(key.default) if isinstance(key.default, list) else key.default)
    if out["physics.shift_rest"] > 0.0 and not out["physics.stabiliser"].startswith("shift"):
        raise SceneError(f"physics.shift_rest: {out['physics.shift_rest']!r} acts only with "
                         "physics.stabiliser = 'shift_fickian' or 'shift_ops' (it is "
                         f"{out['physics.stabiliser']!r})")
    if out["physics.shift_speed_cap"] > 0.0 and not out["physics.stabiliser"].startswith("shift"):
        raise SceneError(f"physics.shift_speed_cap: {out['physics.shift_speed_cap']!r} acts only "
                         "with physics.stabiliser = 'shift_fickian' or 'shift_ops' (it is "
                         f"{out['physics.stabiliser']!r})")
    if out["physics.shift_rest_drive"] != "gradient" and out["physics.shift_rest"] <= 0.0:
        raise SceneError(f"physics.shift_rest_drive: {out['physics.shift_rest_drive']!r} acts "
                         "only with physics.shift_rest > 0 (it is "
                         f"{out['physics.shift_rest']!r}); 'gradient' is the default")
    if scene_type == "flume":
        from jaxmps import wavetheory  # numpy only

        if out["physics.g"] <= 0.0:
            raise SceneError(f"physics.g: {out['physics.g']!r} m/s^2: a flume needs gravity > 0 "
                             "(waves)")
        _resolve_beach(out, raw, derived)
        if out["wavemaker.signal"] == SOLITARY:
            case = _resolve_solitary(out)
        elif out["wavemaker.signal"] not in SEA_SIGNALS:
            case = wavetheory.describe(out["wave.height"], out["wave.period"],
                                       out["flume.depth"], g=out["physics.g"])
            try:
                wavetheory.check_breaking(case)
            except ValueError as err:
                h_max = min(case.miche_limit * case.L, wavetheory.MCCOWAN_LIMIT * case.depth)
                raise SceneError(f"wave.height: {out['wave.height']!r} m: {err}; allowed: "
                                 f"wave.height < {h_max:.4g} m at wave.period = "
                                 f"{out['wave.period']!r} s, flume.depth = "
                                 f"{out['flume.depth']!r} m") from None
        else:
            case = _resolve_signal(out, derived)
        if out["absorber.length"] == 0.0 and out["absorber.kind"] != "none":
            out["absorber.length"] = round(float(case.L), 3)
            derived.add("absorber.length")
        if out["wavemaker.absorption"]:
            _check_absorption(out, case, derived)
    _check_geometry(out, frozenset(derived))
    _check_bed(out)
    _check_bodies(out)
    _resolve_overtopping(out, derived)
    if out["solver.skin"] == 0.0:
        # The list is rebuilt when a particle may have moved skin/2 (neighbors.py: the check
        # adds 2 dt max|u|): with a skin of 0.3 l0 at large time steps that is nearly every
        # step (experiments/speed_vs_error.py: 86-93 % of the steps at dt = 4 ms).
        u_ref, _ = velocity_scale(out)
        out["solver.skin"] = round(max(0.3, 3.0 * u_ref * out["time.dt"]
                                       / out["particles.spacing"]), 3)
        derived.add("solver.skin")
    if out["solver.adjoint_tol"] == 0.0:
        # A gradient's accuracy follows the forward solve's: 10x looser costs 1e-3 of a
        # float32 gradient and saves 16 % of its time (experiments/grad_cost.py --adjoint).
        out["solver.adjoint_tol"] = min(10.0 * out["solver.cg_tol"], 0.1)
        derived.add("solver.adjoint_tol")
    warnings: list[str] = _body_warnings(out)
    if scene_type == "flume":
        warnings += (_solitary_warnings(out) if out["wavemaker.signal"] == SOLITARY
                     else [f"wave: {msg}" for msg in wavetheory.validity(case)])
        h_ref, h_name = ((out["wave.height"], "wave height")
                         if out["wavemaker.signal"] not in ("irregular", "focused")
                         else (out["wave.hm0"], "Hm0"))
        if out["wavemaker.signal"] == "irregular" and out["wave.spectrum"] == "components":
            h_ref, h_name = 2.0 * max(out["wave.components_a"]), "largest component's height"
        if h_ref / out["particles.spacing"] < 8:
            warnings.append(f"particles.spacing: {out['particles.spacing']!r} m gives "
                            f"{h_ref / out['particles.spacing']:.1f} particles per {h_name} "
                            "(< 8: expect a damped, noisy wave)")
    if (scene_type == "flume" and not out["wavemaker.absorption"]
            and out["wavemaker.absorption_x"] != 0.0):
        warnings.append(f"wavemaker.absorption_x: {out['wavemaker.absorption_x']!r} m has no "
                        "effect while wavemaker.absorption = false")
    if scene_type == "flume" and out["absorber.kind"] != "none":
        x_abs = out["flume.length"] - out["absorber.length"]
        for x in out["gauges.x"]:
            if x > x_abs:
                warnings.append(f"gauges.x: {x!r} m lies inside the absorber (x > {x_abs:g} m): "
                                "it records damped waves")
    if _sampled(out):
        from jaxmps.config import sample_steps

        gi, dt = out["gauges.interval"], out["time.dt"]
        every = sample_steps(gi, dt)
        if abs(every * dt - gi) > 1e-3 * gi:  # over 0.1 % off
            warnings.append(f"gauges.interval: {gi!r} s is not a whole multiple of time.dt = "
                            f"{dt!r} s: gauges, probes and observables are sampled every "
                            f"{every} steps, {every * dt:.6g} s apart (the files' times are the "
                            "steps' own)")
    if scene_type == "flume" and out["flume.bed"]:
        from jaxmps.bodies import bed_height

        bed = np.asarray(out["flume.bed"], float)
        for x in out["gauges.x"]:
            zb = float(bed_height(bed, np.asarray([x]))[0])
            if zb >= out["flume.depth"]:
                warnings.append(f"gauges.x: {x!r} m is on dry bed at rest (the bed is at "
                                f"z = {zb:.4g} m, the still water at {out['flume.depth']!r} m): "
                                "it reads zero until the water reaches it, and its elevation is "
                                "a depth on the bed there, not a surface about still water")
    fi = out["output.frame_interval"]
    if fi > out["time.duration"]:
        warnings.append(f"output.frame_interval: {fi!r} s is longer than time.duration = "
                        f"{out['time.duration']!r} s: only the initial frame is saved, and the "
                        "run is one chunk (one checkpoint, at the end)")
    depth_key = {"flume": "flume.depth", "tank": "tank.depth", "dam_break": "dam.height"}
    for key in (depth_key[scene_type], "flume.length" if scene_type == "flume" else
                "tank.length"):
        rows = out[key] / out["particles.spacing"]
        if abs(rows - round(rows)) > 1e-3 * max(rows, 1.0):  # over 0.1 % off
            warnings.append(f"{key}: {out[key]!r} m is not a whole number of spacings; the "
                            f"simulated value is {round(rows) * out['particles.spacing']:.6g} m")
    return Scene(out, tuple(warnings), frozenset(derived))


def _simulated_depth(v: Mapping[str, Any]) -> float:
    """The flume's still-water depth as simulated (m): whole particle rows of flume.depth, as
    :class:`~jaxmps.config.GeometryConfig` builds it (at least one row)."""
    return max(round(v["flume.depth"] / v["particles.spacing"]), 1) * v["particles.spacing"]


def paddle_reach(v: Mapping[str, Any], at_top: bool = True) -> float:
    """How far (m) the paddle's face moves beyond its mean face at stroke gain 1: at the
    still-water level for a piston; a flap's, hinged at the bed, at the still-water level with
    ``at_top=False`` (the rule of ``gauges.x``), else scaled to the top of the paddle
    (flume.height / flume.depth: the rules of ``flume.bed`` and ``bodies``). 0 outside a
    flume."""
    from jaxmps import wavetheory

    if v["type"] != "flume":
        return 0.0
    depth = _simulated_depth(v)
    if v["wavemaker.signal"] == SOLITARY:
        return float(solitary_wave(v, depth).stroke)
    if v["wavemaker.signal"] in SEA_SIGNALS:
        reach = signal_extent(v)[0]
    else:
        case = wavetheory.describe(v["wave.height"], v["wave.period"], depth, g=v["physics.g"])
        if v["wavemaker.kind"] == "piston":
            return float(0.5 * case.stroke_piston
                         + (abs(case.madsen_x2) if v["wave.order"] == 2 else 0.0))
        reach = 0.5 * wavetheory.flap_stroke(case)
    if v["wavemaker.kind"] == "flap" and at_top:
        reach *= v["flume.height"] / v["flume.depth"]
    return float(reach)


def _check_bed(v: Mapping[str, Any]) -> None:
    """flume.bed against the rules (see RULES): a function of x inside the flume, level at the
    paddle and over its travel, under the still water there."""
    if v["type"] != "flume" or not v["flume.bed"]:
        return
    bed = v["flume.bed"]
    l0, length, height = v["particles.spacing"], v["flume.length"], v["flume.height"]
    depth = v["flume.depth"]
    if len(bed) < 2:
        raise SceneError(f"flume.bed: {bed!r} has {len(bed)} point; allowed: at least 2 points "
                         "[x, z_b] from x = 0 (or an empty list: the flat bed)")
    x0, z0 = bed[0]
    if abs(x0) > 1e-9:
        raise SceneError(f"flume.bed: the profile starts at x = {x0!r} m; allowed: its first "
                         "point at x = 0 (the paddle's mean face)")
    if z0 >= depth:
        raise SceneError(f"flume.bed: the bed at the paddle, z_b = {z0!r} m, is at or above the "
                         f"still-water level flume.depth = {depth!r} m; allowed: z_b(0) = 0 "
                         "(the deep bed)")
    for (xa, za), (xb, zb) in zip(bed, bed[1:], strict=False):
        if xb <= xa:
            raise SceneError(f"flume.bed: x = {xb!r} m follows x = {xa!r} m; allowed: x "
                             "strictly increasing (the bed is a function of x)")
        if math.hypot(xb - xa, zb - za) < l0 * (1.0 - 1e-9):
            raise SceneError(f"flume.bed: the segment from {[xa, za]!r} to {[xb, zb]!r} is "
                             f"{math.hypot(xb - xa, zb - za):.4g} m long; allowed: at least "
                             f"particles.spacing = {l0!r} m")
    for x, z in bed:
        if x > length + 1e-9:
            raise SceneError(f"flume.bed: the point {[x, z]!r} lies beyond the end wall; "
                             f"allowed: 0 <= x <= flume.length = {length!r} m")
        if z < 0.0:
            raise SceneError(f"flume.bed: the point {[x, z]!r} lies below the deep bed; "
                             "allowed: z_b >= 0 (z = 0 at the deep bed)")
        if z >= height:
            raise SceneError(f"flume.bed: the point {[x, z]!r} is at or above the flume's top; "
                             f"allowed: z_b < flume.height = {height!r} m")
    if z0 != 0.0:
        raise SceneError(f"flume.bed: the bed at the paddle is z_b = {z0!r} m; allowed: z_b(0) "
                         "= 0 (z = 0 at the deep bed, on which the paddle slides)")
    reach = paddle_reach(v)
    x_flat = reach + 2.0 * l0
    xs = np.array([p[0] for p in bed])
    zs = np.array([p[1] for p in bed])
    probe = np.concatenate([xs[xs < x_flat], [x_flat]])
    zb = np.interp(probe, xs, zs)
    if np.any(zb != 0.0):
        i = int(np.argmax(zb != 0.0))
        raise SceneError(f"flume.bed: the bed is at z_b = {zb[i]:.4g} m at x = {probe[i]:.4g} "
                         f"m, within the paddle's travel (its face reaches "
                         f"{reach:.4g} m) plus 2 particles.spacing; allowed: z_b = 0 "
                         f"for x <= {x_flat:.4g} m")


def _resolve_beach(out: dict[str, Any], raw: Mapping[str, Any], derived: set[str]) -> None:
    """Derive flume.bed (and flume.length when 0) from the beach.* keys (see RULES), and refuse
    flume.length = 0 without a beach. Every error names its key, the value and the limit."""
    from jaxmps import beach

    cot, l0 = out["beach.slope"], out["particles.spacing"]
    if cot == 0.0:
        for key in ("beach.toe", "beach.top"):
            if out[key] != 0.0:
                raise SceneError(f"{key}: {out[key]!r} m has no beach to act on; allowed: set "
                                 "beach.slope (cot beta > 0) or leave it 0")
        if out["flume.length"] == 0.0:
            raise SceneError("flume.length: 0 m; allowed: > 0 m (0 derives the length only "
                             "with a beach, beach.slope > 0)")
        return
    given_bed = out["flume.bed"] if "flume.bed" in raw else []
    depth, height = out["flume.depth"], out["flume.height"]
    reach = paddle_reach(out)
    toe = out["beach.toe"]
    if toe == 0.0:
        sol = solitary_wave(out, _simulated_depth(out))
        toe = (beach.derived_toe(sol, l0) if sol is not None
               else reach + 2.0 * l0 + float(design_case(out).L))
        out["beach.toe"] = round(toe, 4)
        derived.add("beach.toe")
    elif toe < reach + 2.0 * l0:
        raise SceneError(f"beach.toe: {toe!r} m is within the paddle's travel (its face reaches "
                         f"{reach:.4g} m) plus 2 particles.spacing; allowed: beach.toe >= "
                         f"{reach + 2.0 * l0:.4g} m")
    top = out["beach.top"]
    if top == 0.0:
        top = min(depth, height - depth - 2.0 * l0)
        if top <= 0.0:
            raise SceneError(f"beach.top: 0 (derived: min(flume.depth, flume.height - "
                             f"flume.depth - 2 l0) = {top:.4g} m) leaves no dry beach under "
                             f"flume.height = {height!r} m; raise flume.height")
        out["beach.top"] = round(top, 4)
        derived.add("beach.top")
    elif depth + top >= height:
        raise SceneError(f"beach.top: {top!r} m puts the beach's top at z = {depth + top:.4g} m, "
                         f"at or above flume.height = {height!r} m; allowed: beach.top < "
                         f"{height - depth:.4g} m")
    if out["flume.length"] == 0.0:
        out["flume.length"] = round(out["beach.toe"] + cot * (depth + out["beach.top"]), 4)
        derived.add("flume.length")
    if out["beach.toe"] >= out["flume.length"] - l0:
        raise SceneError(f"beach.toe: {out['beach.toe']!r} m is at or beyond the end wall "
                         f"(flume.length = {out['flume.length']!r} m); allowed: beach.toe < "
                         f"{out['flume.length'] - l0:.4g} m")
    bed = [[round(x, 6), round(z, 6)] for x, z in beach.plane_beach(
        out["beach.toe"], cot, depth + out["beach.top"], out["flume.length"])]
    # a resolved scene read back (its stored TOML) carries the derived bed: accepted as such
    if given_bed and (len(given_bed) != len(bed)
                      or not np.allclose(np.asarray(given_bed, float), bed, atol=1e-6)):
        raise SceneError(f"flume.bed: {given_bed!r} given with beach.slope = {cot!r}, which "
                         f"derives the bed {bed!r}; allowed: one of them")
    out["flume.bed"] = bed
    derived.add("flume.bed")


def _resolve_overtopping(out: dict[str, Any], derived: set[str]) -> None:
    """output.overtopping_x: inside the tank; derived when 0 and 'overtopping' is observed."""
    flume = out["type"] == "flume"
    length = out["flume.length"] if flume else out["tank.length"]
    x_c = out["output.overtopping_x"]
    if x_c != 0.0 and not 0.0 < x_c < length:
        raise SceneError(f"output.overtopping_x: {x_c!r} m is not inside the tank; allowed: 0 < "
                         f"x < {length!r} m (or 0: derived)")
    if "overtopping" not in out["output.observables"] or x_c != 0.0:
        return
    pts = [(float(x), float(z)) for x, z in (out["flume.bed"] if flume else [])]
    pts += [(float(x), float(z)) for b in out["bodies"] for x, z in b["points"]]
    if not pts or max(z for _, z in pts) <= 0.0:
        raise SceneError("output.overtopping_x: 0 (derived: the highest point of flume.bed and "
                         "the bodies) but there is no raised bed or body; allowed: give the "
                         "crest's x (0 < x < length)")
    z_max = max(z for _, z in pts)
    x_c = min(x for x, z in pts if z == z_max)
    if x_c >= length - 1e-9:
        raise SceneError(f"output.overtopping_x: 0 (derived: the highest point of flume.bed and "
                         f"the bodies) is at the end wall, x = {x_c:.4g} m, where nothing passes; "
                         f"allowed: give the crest's x (0 < x < {length!r} m)")
    out["output.overtopping_x"] = x_c
    derived.add("output.overtopping_x")


def beach_attributes(v: Mapping[str, Any]) -> dict[str, float]:
    """The output file's benchmark attributes of a flume with a beach (beach.slope > 0):
    ``shoreline_x`` (m, the initial shoreline at the simulated depth, x from the paddle's mean
    face; absent when the slope meets the end wall under the water) and, for a solitary wave,
    ``benchmark_t0`` (s, the simulated time of the BP04 t = 0: :mod:`jaxmps.beach`),
    ``benchmark_T`` (s, sqrt(d / g)) and ``benchmark_crest_x`` (m, the crest at
    benchmark_t0). Empty without a beach."""
    from jaxmps import beach

    if v["type"] != "flume" or v["beach.slope"] == 0.0:
        return {}
    depth = _simulated_depth(v)
    x_sh = beach.shoreline(np.asarray(v["flume.bed"], float), depth)
    out = {} if x_sh is None else {"shoreline_x": x_sh}
    sol = solitary_wave(v, depth)
    if sol is not None:
        place = beach.solitary_placement(sol, v["beach.toe"])
        out.update(benchmark_t0=place.t0, benchmark_T=math.sqrt(depth / v["physics.g"]),
                   benchmark_crest_x=place.crest_x)
    return out


def _check_bodies(v: Mapping[str, Any]) -> None:
    """bodies against the rules (see RULES): simple polygons inside the tank, off the
    paddle's travel, the bed and each other. Each error names the body, the value and the
    limit."""
    from jaxmps import bodies as bm

    if not v["bodies"]:
        if "body_loads" in v["output.observables"]:
            raise SceneError("output.observables: 'body_loads' with no bodies; allowed: it "
                             "needs at least one [[bodies]] table")
        return
    l0 = v["particles.spacing"]
    flume, length, height, bed = _extent(v)
    reach = paddle_reach(v) if flume else 0.0
    polys = []
    for i, b in enumerate(v["bodies"]):
        what = f"bodies[{i}] ({b['name']!r})"
        p = bm.polygon(b["points"])
        problem = bm.simple_polygon_problem(p, l0)
        if problem is not None:
            raise SceneError(f"{what}.points: {b['points']!r}: {problem}; allowed: a simple "
                             "polygon, closed from the last point to the first")
        lo, hi = p.min(axis=0), p.max(axis=0)
        if lo[0] < -1e-9 or hi[0] > length + 1e-9 or lo[1] < -1e-9 or hi[1] > height + 1e-9:
            raise SceneError(f"{what}.points: the body spans x in [{lo[0]:.4g}, {hi[0]:.4g}], "
                             f"z in [{lo[1]:.4g}, {hi[1]:.4g}] m; allowed: inside the tank "
                             f"[0, {length!r}] x [0, {height!r}] m")
        if flume:
            x_min = reach + 2.0 * l0
            if lo[0] < x_min:
                raise SceneError(f"{what}.points: the body reaches x = {lo[0]:.4g} m, within the "
                                 f"paddle's travel (its face reaches {reach:.4g} m) "
                                 f"plus 2 particles.spacing; allowed: x >= {x_min:.4g} m")
        if bed is not None:
            zb = bm.bed_height(bed, p[:, 0])
            below = p[:, 1] < zb - 1e-9
            inner = bm.interior_probes(p)
            cross = any(bm.crossing(p[j], p[(j + 1) % len(p)], bed[k], bed[k + 1])
                        for j in range(len(p)) for k in range(len(bed) - 1))
            if (below.any() or cross
                    or np.any(inner[:, 1] < bm.bed_height(bed, inner[:, 0]))):
                j = int(np.argmax(below)) if below.any() else None
                where = (f"its point {p[j].tolist()} is below the bed z_b = {zb[j]:.4g} m"
                         if j is not None else "its outline crosses the bed profile")
                raise SceneError(f"{what}.points: the body overlaps the bed: {where}; allowed: "
                                 "on or above flume.bed")
        for k, (name_k, q) in enumerate(polys):
            if bm.polygons_overlap(p, q):
                raise SceneError(f"{what}.points: the body overlaps bodies[{k}] ({name_k!r}); "
                                 "allowed: bodies apart or touching")
        polys.append((b["name"], p))


def design_case(v: Mapping[str, Any], depth: float | None = None):
    """The flume's design wave (:class:`~jaxmps.wavetheory.WaveCase`) at ``depth`` (m; default
    flume.depth): the regular wave (wave.height, wave.period) for the 'regular' and 'file'
    signals; for an irregular sea H = 1.86 wave.hm0 at wave.tp (the most probable largest of
    1000 waves); for a focused group H = 2 wave.focus_amplitude at wave.tp; for a list of
    components H = 2 sum a_i at the largest component's period; for a solitary wave H =
    wave.height at the period 2 arccosh(10) / (K c) whose wavelength is about the solitary
    wave's length between its 1 % points. It sets the derived absorber length (one design
    wavelength), the time-step rule's orbital velocity and the breaking check (not the solitary
    wave's: :func:`solitary_wave`)."""
    from jaxmps import irregular, wavetheory

    depth = v["flume.depth"] if depth is None else depth
    g = v["physics.g"]
    signal = v["wavemaker.signal"]
    if signal == SOLITARY:
        sol = solitary_wave(v, depth)
        return wavetheory.describe(v["wave.height"], 2.0 * sol.half_length / sol.c, depth, g=g)
    if signal not in ("irregular", "focused"):
        return wavetheory.describe(v["wave.height"], v["wave.period"], depth, g=g)
    if v["wave.spectrum"] == "components":
        a = list(v["wave.components_a"])
        i = max(range(len(a)), key=lambda j: abs(a[j]))
        return wavetheory.describe(2.0 * sum(abs(x) for x in a),
                                   1.0 / v["wave.components_f"][i], depth, g=g)
    if signal == "focused":
        return wavetheory.describe(2.0 * v["wave.focus_amplitude"], v["wave.tp"], depth, g=g)
    return wavetheory.describe(irregular.HMAX_FACTOR * v["wave.hm0"], v["wave.tp"], depth, g=g)


def solitary_wave(v: Mapping[str, Any], depth: float | None = None):
    """The :class:`~jaxmps.solitary.Solitary` wave of a 'solitary' signal (wave.height) at
    ``depth`` (m; default flume.depth), or None for any other signal."""
    from jaxmps.solitary import Solitary

    if v["wavemaker.signal"] != SOLITARY:
        return None
    depth = v["flume.depth"] if depth is None else depth
    return Solitary(height=v["wave.height"], depth=depth, g=v["physics.g"])


def _resolve_solitary(out: dict[str, Any]):
    """Check the keys of a 'solitary' signal (see RULES); return its design wave
    (:func:`design_case`). Every error names its key, the value and the limit."""
    from jaxmps.solitary import MAX_RELATIVE_HEIGHT

    depth, height, length = out["flume.depth"], out["wave.height"], out["flume.length"]
    if out["wavemaker.kind"] != "piston":
        raise SceneError(f"wavemaker.kind: {out['wavemaker.kind']!r} with wavemaker.signal = "
                         "'solitary'; allowed: 'piston' (Goring's path moves a piston)")
    if out["wavemaker.absorption"]:
        raise SceneError("wavemaker.absorption: true is tuned to a regular wave; the 'solitary' "
                         "signal needs wavemaker.absorption = false")
    eps = height / depth
    if not 0.0 < eps <= MAX_RELATIVE_HEIGHT:
        raise SceneError(f"wave.height: {height!r} m gives H/h = {eps:.4g} on flume.depth = "
                         f"{depth!r} m; allowed for a solitary wave: 0 < H/h <= "
                         f"{MAX_RELATIVE_HEIGHT} (wave.height <= "
                         f"{MAX_RELATIVE_HEIGHT * depth:.4g} m)")
    sol = solitary_wave(out)
    need = 0.5 * sol.stroke + sol.half_length
    if length < need:
        raise SceneError(f"flume.length: {length!r} m is too short for the solitary wave "
                         f"(wave.height = {height!r} m, flume.depth = {depth!r} m) to form: "
                         f"its crest leaves the paddle at S/2 = {0.5 * sol.stroke:.4g} m and "
                         f"its front (1 % of H) is {sol.half_length:.4g} m ahead of it; "
                         f"allowed: flume.length >= {need:.4g} m")
    given = out["wavemaker.max_stroke"]
    if given > 0.0 and sol.stroke > given:
        raise SceneError(f"wavemaker.signal: the 'solitary' signal's stroke is "
                         f"{sol.stroke:.4g} m (about sqrt(16 H h / 3)), beyond "
                         f"wavemaker.max_stroke = {given!r} m; lower wave.height or raise "
                         "wavemaker.max_stroke")
    speed = out["wavemaker.max_speed"] or 0.5 * math.sqrt(out["physics.g"] * depth)
    if sol.u_max > speed:
        what = (f"{speed!r} m/s" if out["wavemaker.max_speed"]
                else f"0 (derived: 0.5 sqrt(g h) = {speed:.4g} m/s)")
        raise SceneError(f"wavemaker.signal: the 'solitary' signal moves the paddle at "
                         f"{sol.u_max:.4g} m/s (c H / (h + H)), beyond wavemaker.max_speed = "
                         f"{what}")
    return design_case(out)


def _solitary_warnings(out: Mapping[str, Any]) -> list[str]:
    """Legal but doubtful choices of a 'solitary' signal: a gauge whose crest record the end
    wall's reflection reaches, a gauge the crest reaches after the run."""
    sol = solitary_wave(out)
    length, msgs = out["flume.length"], []
    clear = 0.5 * sol.half_length
    for x in out["gauges.x"]:
        if length - x < clear:
            msgs.append(f"gauges.x: {x!r} m is within arccosh(10) / (2 K) = {clear:.3g} m of "
                        "the end wall: the reflected front exceeds 1 % of H there as the crest "
                        "passes")
    if out["gauges.x"]:
        x_far = max(out["gauges.x"])
        t_far = float(sol.crest_time(x_far))
        if t_far > out["time.duration"]:
            msgs.append(f"time.duration: {out['time.duration']!r} s ends before the crest "
                        f"reaches the gauge at x = {x_far!r} m (t = {t_far:.3g} s at c = "
                        "sqrt(g (h + H)))")
    return msgs


def paddle_components(v: Mapping[str, Any], depth: float | None = None):
    """The :class:`~jaxmps.irregular.Components` of an 'irregular' or 'focused' signal at
    ``depth`` (m; default flume.depth) from a resolved scene's values, or None for the
    'regular' and 'file' signals. Deterministic in the keys (wave.seed)."""
    from jaxmps import irregular

    signal = v["wavemaker.signal"]
    if signal not in ("irregular", "focused"):
        return None
    depth = v["flume.depth"] if depth is None else depth
    g = v["physics.g"]
    if v["wave.spectrum"] == "components":
        return irregular.components_from_lists(v["wave.components_f"], v["wave.components_a"],
                                               v["wave.components_phase"], depth, g)
    spectrum, _, _ = irregular.target_spectrum(v["wave.spectrum"], v["wave.hm0"], v["wave.tp"],
                                               v["wave.gamma"])
    if signal == "focused":
        return irregular.focused(spectrum, v["wave.f_min"], v["wave.f_max"],
                                 v["wave.repeat_period"], v["wave.focus_amplitude"],
                                 v["wave.focus_x"], v["wave.focus_t"], depth, g)
    return irregular.discretise(spectrum, v["wave.f_min"], v["wave.f_max"],
                                v["wave.repeat_period"], v["wave.seed"], depth, g,
                                random_amplitudes=v["wave.random_amplitudes"])


def paddle_series(v: Mapping[str, Any]):
    """The user's paddle series (t s, X m) of the 'file' signal, or None."""
    from jaxmps import irregular

    if v["wavemaker.signal"] != "file":
        return None
    return irregular.read_paddle_csv(v["wave.paddle_file"])


def _resolve_signal(out: dict[str, Any], derived: set[str]):
    """Check and derive the keys of an 'irregular', 'focused' or 'file' signal (``out`` is
    updated in place); return the design wave (:func:`design_case`). Every error names its key,
    the value and the limit; nothing here writes a file."""
    from jaxmps import irregular, wavetheory

    signal = out["wavemaker.signal"]
    depth = out["flume.depth"]
    if out["wavemaker.absorption"]:
        raise SceneError(f"wavemaker.absorption: true is tuned to a regular wave; the "
                         f"{signal!r} signal needs wavemaker.absorption = false")
    for key in ("wave.gain_f", "wave.gain"):
        if len(out["wave.gain_f"]) != len(out["wave.gain"]):
            raise SceneError(f"{key}: wave.gain_f has {len(out['wave.gain_f'])} entries and "
                             f"wave.gain {len(out['wave.gain'])}; allowed: equal lengths")
    gf = out["wave.gain_f"]
    if any(b <= a for a, b in zip(gf, gf[1:], strict=False)):
        raise SceneError(f"wave.gain_f: {gf!r} Hz; allowed: strictly increasing")
    if any(x < 0 for x in out["wave.gain"]):
        raise SceneError(f"wave.gain: {out['wave.gain']!r}; allowed: >= 0")
    if signal == "file":
        if not out["wave.paddle_file"]:
            raise SceneError("wave.paddle_file: '' ; wavemaker.signal = 'file' needs a CSV of "
                             "(t s, X m) rows")
        path = Path(out["wave.paddle_file"]).expanduser()
        try:
            t, x = irregular.read_paddle_csv(path)
        except ValueError as err:
            raise SceneError(str(err)) from None
        out["wave.paddle_file"] = str(path.resolve())
        if t[-1] < out["time.duration"]:
            raise SceneError(f"wave.paddle_file: {str(path)!r} ends at t = {float(t[-1])!r} "
                             f"s, before time.duration = {out['time.duration']!r} s")
        if abs(x[0]) > 1e-3 * out["particles.spacing"]:
            raise SceneError(f"wave.paddle_file: {str(path)!r} starts at X = {float(x[0])!r} "
                             "m; allowed: X(0) = 0 (the paddle starts at its mean face)")
        _check_paddle_limits(out, *signal_extent(out))
        return design_case(out)
    spectrum_name = out["wave.spectrum"]
    if spectrum_name == "components":
        fs, amps = out["wave.components_f"], out["wave.components_a"]
        if not fs or len(fs) != len(amps):
            raise SceneError(f"wave.components_f, wave.components_a: {len(fs)} and {len(amps)} "
                             "entries; allowed: equal lengths, at least one component")
        if out["wave.components_phase"] and len(out["wave.components_phase"]) != len(fs):
            raise SceneError(f"wave.components_phase: {len(out['wave.components_phase'])} "
                             f"entries for {len(fs)} components; allowed: as many, or none")
        if any(f <= 0 for f in fs) or any(a < 0 for a in amps):
            raise SceneError(f"wave.components_f, wave.components_a: {fs!r} Hz, {amps!r} m; "
                             "allowed: frequencies > 0, amplitudes >= 0")
        if signal == "focused":
            raise SceneError("wave.spectrum: 'components' is for wavemaker.signal = "
                             "'irregular'; a focused group needs a spectrum")
    else:
        if spectrum_name not in ("jonswap", "pierson_moskowitz"):
            path = Path(spectrum_name).expanduser()
            if not path.is_file():
                raise SceneError(f"wave.spectrum: {spectrum_name!r} is neither one of 'jonswap', "
                                 "'pierson_moskowitz', 'components' nor an existing CSV file")
            out["wave.spectrum"] = str(path.resolve())
        if out["wave.hm0"] <= 0 and spectrum_name in ("jonswap", "pierson_moskowitz"):
            raise SceneError(f"wave.hm0: {out['wave.hm0']!r} m; allowed: > 0")
        if out["wave.tp"] <= 0 and spectrum_name in ("jonswap", "pierson_moskowitz"):
            raise SceneError(f"wave.tp: {out['wave.tp']!r} s; allowed: > 0")
        try:
            spectrum, hm0, tp = irregular.target_spectrum(out["wave.spectrum"], out["wave.hm0"],
                                                          out["wave.tp"], out["wave.gamma"])
        except ValueError as err:
            raise SceneError(str(err)) from None
        for key in ("wave.hm0", "wave.tp"):  # a CSV spectrum's own, when given as 0
            if out[key] <= 0.0:
                derived.add(key)
        out["wave.hm0"], out["wave.tp"] = round(hm0, 6), round(tp, 6)
        lo, hi = irregular.band_of(spectrum, tp)
        for key, val in (("wave.f_min", lo), ("wave.f_max", hi)):
            if out[key] == 0.0:
                out[key] = round(val, 4)
                derived.add(key)
        if out["wave.f_max"] <= out["wave.f_min"]:
            raise SceneError(f"wave.f_max: {out['wave.f_max']!r} Hz is not above wave.f_min = "
                             f"{out['wave.f_min']!r} Hz")
        band = out["wave.f_max"] - out["wave.f_min"]
        if out["wave.repeat_period"] == 0.0:
            out["wave.repeat_period"] = float(math.ceil(max(out["time.duration"], 50.0 / band)
                                                        - 1e-9))
            derived.add("wave.repeat_period")
        rp = out["wave.repeat_period"]
        # A gauge's record after its transient (the ramp and the slowest band component's
        # travel, as jaxmps.analysis.window) may hold at most one repeat period: no repeated
        # waves in any analysis window (one whole period is the exact one: each component on
        # its own periodogram bin).
        k_hi = wavetheory.wavenumber(1.0 / out["wave.f_max"], depth, g=out["physics.g"])
        kh_hi = k_hi * depth
        cg_min = (0.5 * 2.0 * math.pi * out["wave.f_max"] / k_hi
                  * (1.0 + 2.0 * kh_hi / math.sinh(2.0 * kh_hi)))
        x_far = max(out["gauges.x"], default=0.0)
        t_clean = (out["wave.ramp_periods"] * out["wave.tp"] if spectrum_name != "components"
                   else 0.0) + x_far / cg_min
        need = out["time.duration"] - t_clean
        if rp < need - out["gauges.interval"] - 1e-9:  # one sample of slack
            given = f"0 (derived: {rp!r} s)" if "wave.repeat_period" in derived else f"{rp!r} s"
            raise SceneError(f"wave.repeat_period: {given} is shorter than time.duration = "
                             f"{out['time.duration']!r} s less the ramp and the slowest "
                             f"component's travel to the farthest gauge ({t_clean:.4g} s): the "
                             f"signal would repeat within a gauge's analysis window; allowed: "
                             f">= {need - out['gauges.interval']:.4g} s")
        if signal == "focused":
            if out["wave.focus_amplitude"] == 0.0:
                out["wave.focus_amplitude"] = round(math.sqrt(2.0 * hm0**2 / 16.0
                                                              * math.log(1000.0)), 5)
                derived.add("wave.focus_amplitude")
            if not 0.0 < out["wave.focus_x"] < out["flume.length"]:
                raise SceneError(f"wave.focus_x: {out['wave.focus_x']!r} m is outside the flume "
                                 f"(0, {out['flume.length']!r}) m")
            if not 0.0 < out["wave.focus_t"] <= out["time.duration"]:
                raise SceneError(f"wave.focus_t: {out['wave.focus_t']!r} s is outside the run "
                                 f"(0, {out['time.duration']!r}] s")
    if out["wave.order"] == 2 and out["wavemaker.kind"] != "piston":
        raise SceneError(f"wave.order: 2 with wavemaker.signal = {signal!r} needs "
                         f"wavemaker.kind = 'piston' (got {out['wavemaker.kind']!r}); the "
                         "second-order correction of irregular waves is the piston's; set "
                         "wave.order = 1 for a flap")
    case = design_case(out)
    try:
        wavetheory.check_breaking(case)
    except ValueError as err:
        what = {"focused": "wave.focus_amplitude", "irregular": "wave.hm0"}[signal]
        if spectrum_name == "components":
            what = "wave.components_a"
        raise SceneError(f"{what}: the design wave H = {case.height:.4g} m at T = "
                         f"{case.period:.4g} s (1.86 Hm0 at Tp for a sea, 2 A for a focused "
                         f"group, 2 sum a_i for components) breaks: {err}") from None
    try:
        comp = paddle_components(out)
    except ValueError as err:
        raise SceneError(str(err)) from None
    steep = 2.0 * comp.amp * comp.k / (2.0 * np.pi)
    limit = wavetheory.MICHE_COEFF * np.tanh(comp.k * depth)
    if np.any(steep >= limit):
        i = int(np.argmax(steep / limit))
        raise SceneError(f"wave.spectrum: the component at f = {comp.f[i]:.4g} Hz has H/L = "
                         f"{steep[i]:.3g}, above Miche's {limit[i]:.3g}: it breaks")
    kh = comp.k * depth
    l0 = out["particles.spacing"]
    lengths = 2.0 * np.pi / comp.k
    if np.any(kh < KH_MIN):
        i = int(np.argmin(kh))
        raise SceneError(f"wave.f_min: the component at f = {comp.f[i]:.4g} Hz has k h = "
                         f"{kh[i]:.3g}; allowed: k h >= {KH_MIN} (the paddle's linear transfer "
                         "needs a wave shorter than ten depths); raise wave.f_min")
    if np.any(lengths < L_MIN_SPACINGS * l0):
        i = int(np.argmin(lengths))
        raise SceneError(f"wave.f_max: the component at f = {comp.f[i]:.4g} Hz is "
                         f"{lengths[i]:.3g} m long, under {L_MIN_SPACINGS} particle spacings "
                         f"({L_MIN_SPACINGS * l0:.3g} m); lower wave.f_max or particles.spacing")
    _check_paddle_limits(out, *signal_extent(out))
    return case


def signal_extent(v: Mapping[str, Any]) -> tuple[float, float]:
    """The largest excursion (m) and speed (m/s) of the paddle at the still-water level at
    stroke gain 1 over the run: the regular wave's amplitudes; an irregular or focused signal
    sampled at 20 points per period of its highest component (over the run, or one repeat
    period); a file's rows (its slopes)."""
    from jaxmps import irregular, wavetheory

    signal = v["wavemaker.signal"]
    if signal == SOLITARY:
        sol = solitary_wave(v)
        return sol.stroke, sol.u_max
    if signal not in SEA_SIGNALS:
        case = design_case(v)
        if v["wavemaker.kind"] == "piston":
            x2 = abs(case.madsen_x2) if v["wave.order"] == 2 else 0.0
            return (0.5 * case.stroke_piston + x2,
                    0.5 * case.stroke_piston * case.omega + 2.0 * case.omega * x2)
        s = 0.5 * wavetheory.flap_stroke(case)
        return s, s * case.omega
    if signal == "file":
        t, x = irregular.read_paddle_csv(v["wave.paddle_file"])
        return float(np.max(np.abs(x))), float(np.max(np.abs(np.diff(x) / np.diff(t))))
    comp = paddle_components(v)
    x_amp = comp.paddle_amplitudes(v["wavemaker.kind"]) * irregular.component_gains(
        comp.f, v["wave.gain_f"], v["wave.gain"])
    span = min(v["time.duration"], comp.repeat_period)
    t = np.arange(0.0, span + 1e-9, 1.0 / (20.0 * float(comp.f.max())))
    ramp = v["wave.ramp_periods"] * design_case(v).period
    x, u = irregular.paddle_motion(x_amp, comp.omega, comp.phase, t, ramp)
    if v["wave.order"] == 2 and v["wavemaker.kind"] == "piston":
        from jaxmps.wavemaker import second_order_terms

        t2, _, _ = second_order_terms(comp, x_amp / comp.paddle_amplitudes("piston"),
                                      v["wave.second_order"])
        x2, u2 = irregular.paddle_motion(t2.amplitude, t2.omega, t2.phase, t, 0.0)
        r, dr = irregular.ramp(t, ramp)  # the second order goes with the ramp squared
        x, u = x + r**2 * x2, u + 2.0 * r * dr * x2 + r**2 * u2
    return float(np.max(np.abs(x))), float(np.max(np.abs(u)))


KH_MIN = 0.1
"""The smallest k h of an irregular signal's component (``_resolve_signal``)."""
L_MIN_SPACINGS = 16
"""The shortest component wavelength of an irregular signal, in particle spacings."""


def _check_paddle_limits(out: dict[str, Any], x_max: float, u_max: float) -> None:
    """The signal's largest excursion ``x_max`` (m) and speed ``u_max`` (m/s) at stroke gain 1
    against wavemaker.max_stroke / max_speed (derived when 0); both are kept in ``out`` as
    given, the derived limits are stated in the error."""
    depth, g = out["flume.depth"], out["physics.g"]
    stroke = out["wavemaker.max_stroke"] or depth
    speed = out["wavemaker.max_speed"] or 0.5 * math.sqrt(g * depth)
    what_s = ("wavemaker.max_stroke = " + (f"{stroke!r} m" if out["wavemaker.max_stroke"]
                                           else f"0 (derived: flume.depth = {stroke:.4g} m)"))
    what_u = ("wavemaker.max_speed = " + (f"{speed!r} m/s" if out["wavemaker.max_speed"]
                                          else f"0 (derived: 0.5 sqrt(g h) = {speed:.4g} m/s)"))
    if 2.0 * x_max > stroke:
        raise SceneError(f"wavemaker.signal: the {out['wavemaker.signal']!r} signal moves the "
                         f"paddle {x_max:.4g} m from its mean face (stroke {2.0 * x_max:.4g} m), "
                         f"beyond {what_s}")
    if u_max > speed:
        raise SceneError(f"wavemaker.signal: the {out['wavemaker.signal']!r} signal moves the "
                         f"paddle at {u_max:.4g} m/s, beyond {what_u}")


def from_toml(text: str) -> Scene:
    """Resolve a scene from TOML text (such as the ``scene`` attribute of an output file)."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise SceneError(f"scene: invalid TOML: {_one_line(str(err))}") from None
    return resolve(_flatten(data))


def builtin_scenes() -> dict[str, str]:
    """Names of the built-in scenes mapped to their one-line descriptions."""
    out = {}
    for entry in sorted(resources.files("jaxmps.scenes").iterdir(), key=lambda p: p.name):
        if entry.name.endswith(".toml"):
            first = entry.read_text().splitlines()[0].lstrip("# ").strip()
            out[entry.name[:-5]] = first
    return out


def _read_source(name_or_path: str | Path) -> dict[str, Any]:
    text: str
    s = str(name_or_path)
    if s in builtin_scenes():
        text = resources.files("jaxmps.scenes").joinpath(f"{s}.toml").read_text()
    else:
        p = Path(s)
        if p.is_dir():
            raise SceneError(f"scene: {s!r} is a directory, not a scene file")
        if not p.is_file():
            names = ", ".join(builtin_scenes())
            raise SceneError(f"scene: {s!r} is neither a built-in scene ({names}) nor a file")
        try:
            text = p.read_text(encoding="utf-8")
        except UnicodeDecodeError as err:
            raise SceneError(f"scene {s!r}: not UTF-8 text (byte {err.start}); a scene file is "
                             "TOML") from None
        except OSError as err:
            raise SceneError(f"scene {s!r}: cannot be read: {err.strerror}") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise SceneError(f"scene {s!r}: invalid TOML: {_one_line(str(err))}") from None
    return _flatten(data)


def _one_line(text: str) -> str:
    return " ".join(text.split())


def load_scene(name_or_path: str | Path = "default",
               overrides: Mapping[str, Any] | None = None) -> Scene:
    """Load a built-in scene by name or a TOML file, apply dotted-key overrides, validate.

    Raises :class:`SceneError` (a ``ValueError``) naming the key, value and what is allowed.
    """
    values = _read_source(name_or_path)
    for k, v in (overrides or {}).items():
        values.update(_flatten({k: v}))  # an inline table sets its keys
    return resolve(values)


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, Mapping):
        return "{" + ", ".join(f"{k} = {_toml_value(x)}" for k, x in v.items()) + "}"
    return str(v)


def to_toml(values: Mapping[str, Any], units: bool = False) -> str:
    """Write flat dotted values as TOML text (tables by first component)."""
    top = [k for k in values if "." not in k]
    lines = [f"{k} = {_toml_value(values[k])}" for k in top]
    sections: dict[str, list[str]] = {}
    for k, v in values.items():
        if "." in k:
            sec, name = k.split(".", 1)
            line = f"{name} = {_toml_value(v)}"
            if units and k in SCHEMA:
                key = SCHEMA[k]
                line += f"  # [{key.unit}] {key.doc}"
            sections.setdefault(sec, []).append(line)
    for sec, body in sections.items():
        lines += ["", f"[{sec}]", *body]
    return "\n".join(lines) + "\n"


def _fmt_number(x: float) -> str:
    return f"{x:g}"


def _allowed(key: Key) -> str:
    """What a key accepts, in words (the Markdown table's 'allowed' column)."""
    if key.choices is not None:
        return ", ".join(f"`{_toml_value(c)}`" for c in key.choices)
    if key.type is bool:
        return "`true`, `false`"
    if key.type is str:
        return "text"
    if key.type is list:
        if key.item_type is str:
            names = ", ".join(f"`{_toml_value(c)}`" for c in key.choices or ())
            return f"list of names: {names}"
        if key.item_type is dict:
            return "list of tables {name, points}"
        return "list of [x, z] points" if key.item_type is list else "list of numbers"
    if key.lo is None and key.hi is None:
        return "any"
    left = "(" if key.lo_open else "["
    lo = "-inf" if key.lo is None else _fmt_number(key.lo)
    hi = "inf" if key.hi is None else _fmt_number(key.hi)
    kind = "integer in " if key.type is int else ""
    return f"{kind}{left}{lo}, {hi}]"


def _check_absorption(out: dict[str, Any], case, derived: set[str]) -> None:
    """Derive and check wavemaker.absorption_x (see RULES); ``out`` is updated in place."""
    from jaxmps import wavetheory

    if out["wavemaker.kind"] != "piston":
        raise SceneError(f"wavemaker.absorption: true needs wavemaker.kind = 'piston' (got "
                         f"{out['wavemaker.kind']!r}); set wavemaker.absorption = false")
    l0 = out["particles.spacing"]
    b = out["gauges.width"] * l0
    amp1 = 0.5 * case.stroke_piston
    amp2 = case.madsen_x2 if out["wave.order"] == 2 else 0.0
    # Paddle.max_travel: the correction is clipped at amp1.
    travel = wavetheory.max_paddle_travel(amp1, amp2, amp1)
    x_min = travel + b + l0
    if out["wavemaker.absorption_x"] == 0.0:
        out["wavemaker.absorption_x"] = round(travel + b + 2.0 * l0, 3)
        derived.add("wavemaker.absorption_x")
    x = out["wavemaker.absorption_x"]
    given = (f"0 (derived: {x!r} m)" if "wavemaker.absorption_x" in derived else f"{x!r} m")
    if x < x_min:
        raise SceneError(f"wavemaker.absorption_x: {given} puts the gauge's kernel (half-width "
                         f"{b:.3g} m) within l0 of the paddle's largest excursion "
                         f"({travel:.3g} m); allowed: >= {x_min:.3g} m")
    x_end = out["flume.length"] - (out["absorber.length"] if out["absorber.kind"] != "none"
                                   else 0.0)
    if x + b >= x_end:
        raise SceneError(f"wavemaker.absorption_x: {given} puts the gauge's kernel beyond x = "
                         f"{x_end:g} m (the absorber or the end wall); allowed: < "
                         f"{x_end - b:.4g} m")


def keys_markdown() -> str:
    """Every scene key as a Markdown table (key, unit, default, allowed, scene types, meaning),
    followed by the cross-key rules; generated from :data:`SCHEMA` and :data:`RULES`
    (docs/scene_keys.md holds this text verbatim, and a test keeps them equal)."""

    def cell(text: str) -> str:
        return text.replace("|", "\\|")

    lines = ["| key | unit | default | allowed | scenes | meaning |",
             "|---|---|---|---|---|---|"]
    for key in SCHEMA.values():
        scenes = "all" if key.types == ALL else ", ".join(key.types)
        lines.append(f"| `{key.name}` | {cell(key.unit)} | `{cell(_toml_value(key.default))}` | "
                     f"{cell(_allowed(key))} | {scenes} | {cell(key.doc)} |")
    lines += ["", "Checked across keys at load time:", ""]
    lines += [f"- {cell(rule)}" for rule in RULES]
    return "\n".join(lines) + "\n"
