"""Config: a resolved scene compiled once into frozen, typed values.

Owns every value derived from a scene's keys (radii in metres, the simulated water depth, the one
:class:`~jaxmps.wavetheory.WaveCase` at that depth, the sampling schedule, the derived skin in
metres); must not touch JAX or run physics (numpy and wave theory only). Every module below the
scene layer takes these typed values; none indexes a scene by string. ``Scene.compile()`` returns
the :class:`Config` (cached on the scene).

A component a scene does not have is ``None`` (a tank has no ``wave``, ``wavemaker`` or
``absorber``; a scene without gauges has ``gauges = None``), so a step built from the config
never traces it.

Coordinates: x = 0 at the inner face of the left wall (the paddle's mean face in a flume), z = 0
at the bed; SI units throughout.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from jaxmps import irregular, solitary, wavetheory

if TYPE_CHECKING:
    from jaxmps.scene import Scene

__all__ = [
    "AbsorberConfig",
    "BodyConfig",
    "Config",
    "GaugesConfig",
    "GeometryConfig",
    "OutputConfig",
    "PhysicsConfig",
    "ProbesConfig",
    "SolverConfig",
    "TimeConfig",
    "WaveConfig",
    "WavemakerConfig",
    "compile_scene",
]


@dataclass(frozen=True)
class PhysicsConfig:
    """Fluid constants and model choices. Radii in metres (``*_l0``: in spacings)."""

    # fluid
    rho: float  # kg/m^3
    g: float  # m/s^2, along -z
    nu: float  # m^2/s
    c: float  # m/s, numerical sound speed
    delta: float  # -, default of Params.delta
    # radii
    re_n: float  # m
    re_lap: float  # m
    re_n_l0: float
    re_lap_l0: float
    source_radius: str  # 're_n' or 're_lap'
    # model choices (names of the registries in jaxmps.models)
    gradient_reference: str
    reference_scale: float  # -, P^_i -> P_i - s (P_i - P^_i)
    gradient_form: str
    surface_test: str
    surface_bc: str
    ppe_source: str
    laplacian: str
    av_form: str
    # switches and constants
    av_approaching_only: bool
    av_walls: bool
    B: float  # 1/s at dt = 1 ms (see source_scaling)
    Gamma: float  # 1/s^2 at dt = 1 ms
    source_scaling: str
    beta: float
    count_ratio: float
    clamp_negative: bool
    gradient_correction: bool
    det_min: float
    collision: bool
    collision_distance: float  # m
    restitution: float
    # position-level remedy after the correction (jaxmps.stabilise.STABILISER; 'none': off)
    stabiliser: str = "none"
    shift_coefficient: float = 2.0  # A of D = A l0 |u| dt
    shift_max: float = 0.0  # m, cap on a shift
    shift_rest: float = 0.0  # m^2, A0 l0^2: the diffusion at rest
    shift_rest_drive: str = "gradient"  # the rest term's drive (SHIFT_REST_DRIVE)
    shift_speed_cap: float = 0.0  # m^2, cap on A l0 |u| dt (0: none)
    ds_distance: float = 0.0  # m, DS pair distance d_s
    # theta: alpha P / dt^2 acts on P - theta P^k (0: the seed's compressible form)
    compressibility_memory: float = 0.0

    @property
    def re_source(self) -> float:
        """Radius (m) of the number density in the PPE source."""
        return self.re_lap if self.source_radius == "re_lap" else self.re_n

    @property
    def cutoff(self) -> float:
        """The neighbour list's cut-off (m): the largest radius."""
        return max(self.re_n, self.re_lap)


@dataclass(frozen=True)
class SolverConfig:
    """Pressure solve, neighbour list and chunking. ``skin`` in metres (derived when 0)."""

    dtype: str  # 'float32' or 'float64'
    cg_tol: float
    cg_maxiter: int
    adjoint_tol: float
    adjoint_symmetric: bool
    warm_start: str
    nonconverged: str  # 'warn' or 'error'
    skin: float  # m
    capacity_multiplier: float
    chunk_steps: int


@dataclass(frozen=True)
class TimeConfig:
    """Time stepping and the sampling schedule.

    ``sample_every`` steps lie between two gauge/probe samples (or frames, or chunks, for a
    scene with neither); ``n_samples`` samples cover ``duration``; ``chunk_samples`` samples
    make one chunk of the driver (one frame interval when frames are saved).
    """

    duration: float  # s
    dt: float  # s
    n_steps: int
    sample_every: int
    n_samples: int
    chunk_samples: int
    frames_chunk_samples: int  # chunk length in samples when frames are written

    @property
    def sample_interval(self) -> float:
        """Time between samples (s): ``sample_every`` steps."""
        return self.sample_every * self.dt


@dataclass(frozen=True)
class BodyConfig:
    """A fixed body (``[[bodies]]``): its ``name`` and polygon ``points`` ((x, z) m, as given;
    the outline closes from the last point to the first, either orientation). Its moment is
    taken about the first point."""

    name: str
    points: tuple[tuple[float, float], ...]


@dataclass(frozen=True)
class GeometryConfig:
    """The domain. ``length`` is the inner length as simulated (whole spacings), ``depth`` the
    simulated still-water depth (whole rows; for a dam break the column height). ``bed``: the
    flume's bed profile ((x, z_b) m, x increasing from 0 at the paddle, z_b(0) = 0; empty: the
    flat bed z = 0); ``bodies``: the fixed bodies (empty: none)."""

    type: str  # 'tank', 'dam_break' or 'flume'
    l0: float  # m
    wall_layers: int
    dummy_layers: int
    length: float  # m, whole spacings
    wall_height: float  # m
    depth: float  # m, whole rows
    nominal_length: float  # m, as given
    nominal_depth: float  # m, as given
    dam_width: float | None = None  # m
    jitter: float = 0.0  # m, half-width of the fluid's uniform initial offsets
    seed: int = 0  # seed of the offsets
    settle: float = 0.0  # s of still-water settling that place the initial particles
    bed: tuple[tuple[float, float], ...] = ()  # m, flume.bed
    bodies: tuple[BodyConfig, ...] = ()  # [[bodies]]


@dataclass(frozen=True)
class WaveConfig:
    """The target wave. ``case`` is the design wave's theory at the simulated depth: the
    regular wave itself, or an irregular signal's design wave
    (:func:`jaxmps.scene.design_case`). An 'irregular' or 'focused' signal has its
    ``components`` (:class:`~jaxmps.irregular.Components` at the simulated depth) and the
    per-component paddle ``gains`` (N,); a 'file' signal its ``series`` (t s (M,), X m (M,));
    a 'solitary' signal its ``solitary`` wave (:class:`~jaxmps.solitary.Solitary` of
    wave.height at the simulated depth; ``case`` is then the regular wave whose length is the
    solitary wave's, :func:`jaxmps.scene.design_case`).
    """

    height: float  # m
    period: float  # s
    order: int  # 1 or 2
    ramp_periods: float
    case: wavetheory.WaveCase
    components: irregular.Components | None = field(default=None, compare=False)
    gains: np.ndarray | None = field(default=None, compare=False)
    series: tuple[np.ndarray, np.ndarray] | None = field(default=None, compare=False)
    gain_nodes: tuple[float, ...] = ()  # Hz, wave.gain_f
    # the target sea of an irregular or focused signal (wave.spectrum, wave.hm0 m, wave.tp s,
    # wave.gamma); spectrum '' for a regular or file signal
    spectrum: str = ""
    hm0: float = 0.0
    tp: float = 0.0
    gamma: float = 3.3
    solitary: solitary.Solitary | None = None

    def target_spectrum(self):
        """The target S(f) (f Hz -> m^2/Hz) of an irregular or focused signal from a spectrum,
        else None (a regular wave, a file, a list of components)."""
        if self.spectrum in ("", "components"):
            return None
        return irregular.target_spectrum(self.spectrum, self.hm0, self.tp, self.gamma)[0]

    @property
    def ramp_time(self) -> float:
        """Duration of the paddle's raised-cosine ramp (s): ramp_periods design periods."""
        return float(self.ramp_periods * self.case.period)


@dataclass(frozen=True)
class WavemakerConfig:
    """The paddle: ``kind`` 'piston' or 'flap'; active absorption's gauge at ``absorption_x``
    (m from the paddle's mean face) with kernel half-width ``absorption_width`` (m)."""

    kind: str
    signal: str  # an entry of jaxmps.wavemaker.PADDLE_SIGNAL
    absorption: bool
    absorption_x: float
    absorption_width: float
    second_order: str = "subharmonic"  # wave.second_order (irregular piston, wave.order 2)


@dataclass(frozen=True)
class AbsorberConfig:
    """The far-end absorber (``kind`` 'damping' or 'relaxation'); length m, strength 1/s."""

    kind: str
    length: float
    strength: float


@dataclass(frozen=True)
class GaugesConfig:
    """Free-surface gauges at ``x`` (m), sampled every ``interval`` s, kernel half-width
    ``width`` (m)."""

    x: tuple[float, ...]
    interval: float
    width: float


@dataclass(frozen=True)
class ProbesConfig:
    """Pressure probes at ``points`` ((x, z) m): ``probes.points`` first (named ``p0``, ``p1``,
    ...), then the bodies' face probes (``BODY.e{j}.{i}``, :func:`jaxmps.scene.body_probes`);
    ``names`` one per point."""

    points: tuple[tuple[float, float], ...]
    names: tuple[str, ...] = ()


@dataclass(frozen=True)
class OutputConfig:
    """Frames every ``frame_interval`` s (0: none); ``observables``: names recorded at every
    sample (entries of :data:`jaxmps.observables.OBSERVABLE`); ``overtopping_x``: the crest (m
    from the paddle's mean face or the left wall) the 'overtopping' observable counts past."""

    frame_interval: float
    observables: tuple[str, ...] = ()
    overtopping_x: float = 0.0


@dataclass(frozen=True)
class Config:
    """A compiled scene: typed sections, derived values filled in once."""

    name: str
    type: str
    physics: PhysicsConfig
    solver: SolverConfig
    time: TimeConfig
    geometry: GeometryConfig
    output: OutputConfig
    wave: WaveConfig | None = None
    wavemaker: WavemakerConfig | None = None
    absorber: AbsorberConfig | None = None
    gauges: GaugesConfig | None = None
    probes: ProbesConfig | None = None

    @property
    def l0(self) -> float:
        return self.geometry.l0


def sample_steps(interval: float, dt: float) -> int:
    """Steps between two samples of ``interval`` s at a step of ``dt`` s: the nearest whole
    number, at least 1 (the scene warns when that is over 0.1 % off the interval)."""
    return max(1, int(round(interval / dt)))


def _schedule(v, has_samples: bool) -> TimeConfig:
    dt = v["time.dt"]
    if has_samples:
        sample_every = sample_steps(v["gauges.interval"], dt)
    elif v["output.frame_interval"] > 0:
        sample_every = max(1, int(round(v["output.frame_interval"] / dt)))
    else:
        sample_every = v["solver.chunk_steps"]
    fi = v["output.frame_interval"]
    frames_chunk = max(1, int(round(fi / (sample_every * dt)))) if fi > 0 else 0
    return TimeConfig(
        duration=v["time.duration"], dt=dt,
        n_steps=int(round(v["time.duration"] / dt)),
        sample_every=sample_every,
        n_samples=max(1, int(round(v["time.duration"] / (sample_every * dt)))),
        chunk_samples=max(1, int(math.ceil(v["solver.chunk_steps"] / sample_every))),
        frames_chunk_samples=frames_chunk)


def compile_scene(scene: Scene) -> Config:
    """The typed :class:`Config` of a resolved ``scene`` (use ``scene.compile()``)."""
    v = scene.values
    t = v["type"]
    l0 = v["particles.spacing"]
    physics = PhysicsConfig(
        rho=v["physics.rho"], g=v["physics.g"], nu=v["physics.nu"], c=v["physics.c"],
        delta=v["physics.delta"],
        re_n=v["physics.re_n"] * l0, re_lap=v["physics.re_lap"] * l0,
        re_n_l0=v["physics.re_n"], re_lap_l0=v["physics.re_lap"],
        source_radius=v["physics.source_radius"],
        gradient_reference=v["physics.gradient_reference"],
        reference_scale=v["physics.reference_scale"],
        gradient_form=v["physics.gradient_form"], surface_bc=v["physics.surface_bc"],
        surface_test=v["physics.surface_test"], ppe_source=v["physics.ppe_source"],
        laplacian=v["physics.laplacian"], av_form=v["physics.av_form"],
        av_approaching_only=v["physics.av_approaching_only"], av_walls=v["physics.av_walls"],
        B=v["physics.B"], Gamma=v["physics.Gamma"], source_scaling=v["physics.source_scaling"],
        beta=v["physics.beta"], count_ratio=v["physics.count_ratio"],
        clamp_negative=v["physics.clamp_negative"],
        gradient_correction=v["physics.gradient_correction"], det_min=v["physics.det_min"],
        collision=v["physics.collision"],
        collision_distance=v["physics.collision_distance"] * l0,
        restitution=v["physics.restitution"],
        stabiliser=v["physics.stabiliser"], shift_coefficient=v["physics.shift_coefficient"],
        shift_max=v["physics.shift_max"] * l0, shift_rest=v["physics.shift_rest"] * l0**2,
        shift_rest_drive=v["physics.shift_rest_drive"],
        shift_speed_cap=v["physics.shift_speed_cap"] * l0**2,
        ds_distance=v["physics.ds_distance"] * l0,
        compressibility_memory=v["physics.compressibility_memory"])
    solver = SolverConfig(
        dtype=v["solver.dtype"], cg_tol=v["solver.cg_tol"], cg_maxiter=v["solver.cg_maxiter"],
        adjoint_tol=v["solver.adjoint_tol"], adjoint_symmetric=v["solver.adjoint_symmetric"],
        warm_start=v["solver.warm_start"], nonconverged=v["solver.nonconverged"],
        skin=v["solver.skin"] * l0, capacity_multiplier=v["solver.capacity_multiplier"],
        chunk_steps=v["solver.chunk_steps"])
    if t == "flume":
        length, wall_height, depth = v["flume.length"], v["flume.height"], v["flume.depth"]
    else:
        length, wall_height = v["tank.length"], v["tank.height"]
        depth = v["tank.depth"] if t == "tank" else v["dam.height"]
    geometry = GeometryConfig(
        type=t, l0=l0, wall_layers=v["particles.wall_layers"],
        dummy_layers=v["particles.dummy_layers"],
        length=int(round(length / l0)) * l0, wall_height=wall_height,
        depth=round(depth / l0) * l0, nominal_length=length, nominal_depth=depth,
        dam_width=v["dam.width"] if t == "dam_break" else None,
        jitter=v["particles.jitter"] * l0, seed=v["particles.seed"],
        settle=v["particles.settle"] if t != "dam_break" else 0.0,
        bed=(tuple((float(x), float(z)) for x, z in v["flume.bed"]) if t == "flume" else ()),
        bodies=tuple(BodyConfig(name=b["name"], points=tuple((float(x), float(z))
                                                             for x, z in b["points"]))
                     for b in v["bodies"]))
    gauges = (GaugesConfig(x=tuple(v["gauges.x"]), interval=v["gauges.interval"],
                           width=v["gauges.width"] * l0) if v["gauges.x"] else None)
    from jaxmps.scene import body_probes

    named = ([(f"p{i}", (float(p[0]), float(p[1]))) for i, p in enumerate(v["probes.points"])]
             + body_probes(v))
    probes = (ProbesConfig(points=tuple(q for _, q in named), names=tuple(n for n, _ in named))
              if named else None)
    wave = wavemaker = absorber = None
    if t == "flume":
        from jaxmps.scene import design_case, paddle_components, paddle_series, solitary_wave

        case = design_case(v, geometry.depth)
        comp = paddle_components(v, geometry.depth)
        gains = (irregular.component_gains(comp.f, v["wave.gain_f"], v["wave.gain"])
                 if comp is not None else None)
        wave = WaveConfig(height=v["wave.height"], period=v["wave.period"],
                          order=v["wave.order"], ramp_periods=v["wave.ramp_periods"], case=case,
                          components=comp, gains=gains, series=paddle_series(v),
                          gain_nodes=tuple(v["wave.gain_f"]),
                          spectrum=(v["wave.spectrum"] if comp is not None else ""),
                          hm0=v["wave.hm0"], tp=v["wave.tp"], gamma=v["wave.gamma"],
                          solitary=solitary_wave(v, geometry.depth))
        wavemaker = WavemakerConfig(kind=v["wavemaker.kind"], signal=v["wavemaker.signal"],
                                    absorption=v["wavemaker.absorption"],
                                    absorption_x=v["wavemaker.absorption_x"],
                                    absorption_width=v["gauges.width"] * l0,
                                    second_order=v["wave.second_order"])
        if v["absorber.kind"] != "none":
            absorber = AbsorberConfig(kind=v["absorber.kind"], length=v["absorber.length"],
                                      strength=v["absorber.strength"])
    return Config(name=v["name"], type=t, physics=physics, solver=solver,
                  time=_schedule(v, gauges is not None or probes is not None
                                 or bool(v["output.observables"])),
                  geometry=geometry,
                  output=OutputConfig(v["output.frame_interval"], tuple(v["output.observables"]),
                                     v["output.overtopping_x"]),
                  wave=wave, wavemaker=wavemaker, absorber=absorber, gauges=gauges,
                  probes=probes)
