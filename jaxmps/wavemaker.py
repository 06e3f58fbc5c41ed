"""Wavemaker: the paddle's prescribed motion as a traced function of time and stroke gain.

Owns the paddle kinematics (piston first or second order after Madsen 1971, flap first order;
Goring's 1978 solitary-wave piston, tabulated from :mod:`jaxmps.solitary`), the raised-cosine
ramp and the piston's active absorption; must not touch fluid particles. The
paddle is a dynamic boundary: its wall and dummy particles take the prescribed positions and
velocities every step.

x from the paddle's mean face, z = 0 at the bed (metres). Displacement X(t) > 0 moves the paddle
towards the waves. With X = (S0/2) sin(omega t) the elevation at the paddle is
eta = (H/2) cos(k x - omega t): in phase with the paddle velocity.

Active absorption (``wavemaker.absorption``, piston only): the paddle also absorbs the waves that
come back to it (reflected by the far end) instead of re-reflecting them, as physical flumes do.
A column-mass gauge at x_a (``wavemaker.absorption_x``) reads eta_M. What linear theory says
the paddle's own motion makes there is subtracted: the progressive wave and the evanescent
modes of the first-harmonic motion (:func:`~jaxmps.wavetheory.piston_near_field`, target plus
correction) and the target's bound second harmonic. The rest is the incoming wave standing
against the paddle, 2 cos(k x_a) eta_in(0, t), and the paddle adds U_c = -(omega / F)
eta_in(0, t): the velocity whose wave cancels the incoming wave's reflection (Schaffer & Klopman
2000; DualSPHysics' AWAS, Altomare et al. 2017). Because the paddle's own response is
subtracted, the loop gain is only the model's error. Tuned to the design frequency (regular
waves). The correction starts once the generated wave is established at the gauge (the
near-field theory is for a steady wave, not for the ramp's transient): it is ramped in
(raised cosine) over 2 T from the end of the paddle's ramp + 2 T; no reflected wave is back by
then. Only the design frequency drives the paddle: eta_in's first harmonic over the last
period (a sliding discrete Fourier transform over T / dt steps, exact for DC and every harmonic
of omega) is what the correction absorbs, so a slowly changing mean level, which would be
integrated into a drifting paddle, and reflected harmonics are left alone. The near field is
applied to X_c minus its mean over the last period (a slow displacement spreads away as a long
wave and raises nothing locally). X_c is pulled back to zero over 4 T (drift) and clipped to
+-S0/2 (what absorbing a fully reflected wave takes at gain 1). It moves the paddle only: its
state (:class:`~jaxmps.state.AbsorptionState`: X_c, U_c, the eta_in and X_c histories) is
carried in :class:`~jaxmps.state.State` ``paddle``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import jax.numpy as jnp
import numpy as np
from jax import Array

from jaxmps import irregular, wavetheory
from jaxmps.config import WaveConfig, WavemakerConfig
from jaxmps.registry import Registry
from jaxmps.state import AbsorptionState

__all__ = ["ActiveAbsorption", "PADDLE_SIGNAL", "Paddle", "SEA_SIGNALS", "SOLITARY",
           "make_paddle"]

SEA_SIGNALS = ("irregular", "focused", "file")
"""The built-in signals that are not the regular wave: their keys, checks and analysis are the
sea's (jaxmps.irregular); any other signal (a user's) is treated as the regular wave's, except
:data:`SOLITARY`."""

SOLITARY = "solitary"
"""The solitary-wave signal (Goring 1978, :mod:`jaxmps.solitary`): its checks and analysis are
its own, neither the regular wave's nor the sea's."""

PADDLE_SIGNAL = Registry(
    "wavemaker.signal",
    "the paddle's motion at the still-water level: fn(paddle: Paddle, t () s, gain ()) -> "
    "(X m, dX/dt m/s); the paddle's constants (omega, amp1, amp2, ramp_time, depth) are "
    "set from the wave keys at gain 1")


def _ramp(t: Array, ramp_time: float) -> tuple[Array, Array]:
    """Raised-cosine ramp r(t) (0 -> 1 over ramp_time s) and dr/dt (1/s), traced
    (:func:`jaxmps.irregular.ramp` with jax.numpy)."""
    return irregular.ramp(t, ramp_time, jnp)


@dataclass(frozen=True)
class ActiveAbsorption:
    """Constants of the piston's active absorption (numpy floats; see the module docstring).

    x (m), width (m): the gauge's position from the paddle's mean face and its kernel
    half-width; alpha (s), beta (-): the kernel-averaged first-harmonic near field, eta = alpha U
    + beta X; standing (-): 2 <cos k (x + s)> over the kernel; bound (-): <cos 2 k s>, so that
    the target's bound harmonic there is a2 bound cos 2 (k x - omega t); a2 (m) at stroke gain 1;
    k (1/m), omega (rad/s); gain = omega / F (1/s); n_mean: steps per period (the ring
    buffers' length); tau_drift (s); clip (m);
    ramp_time (s): the paddle's ramp; start, ramp_in (s): the correction is ramped in over
    [start, start + ramp_in]; reading0 (m): the gauge's column-mass reading at rest.
    """

    x: float
    width: float
    alpha: float
    beta: float
    standing: float
    bound: float
    a2: float
    k: float
    omega: float
    gain: float
    n_mean: int
    tau_drift: float
    clip: float
    ramp_time: float
    start: float
    ramp_in: float
    reading0: float

    @property
    def state_size(self) -> int:
        """Numbers in the paddle state: X_c, U_c and two ring buffers of n_mean steps."""
        return 2 + 2 * self.n_mean

    def initial_state(self, dtype) -> AbsorptionState:
        """The state at rest: no correction, empty histories."""
        return AbsorptionState(x_c=jnp.zeros((), dtype), u_c=jnp.zeros((), dtype),
                               eta_in=jnp.zeros(self.n_mean, dtype),
                               x_hist=jnp.zeros(self.n_mean, dtype))

    def update(self, paddle_state: AbsorptionState, eta_m: Array, x1: Array, u1: Array,
               step: Array, stroke_gain: Array, dt: float) -> AbsorptionState:
        """Advance the paddle state from level k = ``step`` to k + 1.

        ``eta_m`` (m): the gauge's elevation at level k (time t = k dt); ``x1`` (m), ``u1``
        (m/s): the ramped first-harmonic target displacement and velocity at t;
        ``stroke_gain``: the target's bound harmonic scales with its square. U_c is returned
        as the displacement change over dt, so that the paddle's position and velocity stay
        consistent when the clip acts.
        """
        nb = self.n_mean
        xc, uc = paddle_state.x_c, paddle_state.u_c
        e_buf, x_buf = paddle_state.eta_in, paddle_state.x_hist
        t = step.astype(eta_m.dtype) * dt
        i = jnp.mod(step, nb)
        x_buf = x_buf.at[i].set(xc)
        r_t, _ = _ramp(t, self.ramp_time)
        on, _ = _ramp(t + dt - self.start, self.ramp_in)  # 0 before start
        bound = (self.a2 * self.bound * stroke_gain**2 * r_t**2
                 * jnp.cos(2.0 * (self.k * self.x - self.omega * t)))
        own = (self.alpha * (u1 + uc) + self.beta * (x1 + xc - jnp.mean(x_buf)) + bound)
        e = (eta_m - own) / self.standing  # the incoming wave at the paddle face, m
        e_buf = e_buf.at[i].set(e)
        # First harmonic of the last period, evaluated now (slot i holds the present step): a
        # sliding DFT at the bin 2 pi / (n_mean dt), omega to within dt / (2 T).
        phase = (2.0 * jnp.pi / nb) * jnp.arange(nb, dtype=e.dtype)
        c, s = jnp.sum(e_buf * jnp.cos(phase)), jnp.sum(e_buf * jnp.sin(phase))
        e1 = (2.0 / nb) * (c * jnp.cos(phase[i]) + s * jnp.sin(phase[i]))
        uc_new = -self.gain * on * e1 - xc / self.tau_drift
        xc_new = jnp.clip(xc + dt * uc_new, -self.clip, self.clip)
        return AbsorptionState(x_c=xc_new, u_c=(xc_new - xc) / dt, eta_in=e_buf, x_hist=x_buf)


@dataclass(frozen=True)
class Paddle:
    """Paddle motion constants (numpy floats) and the jittable motion function."""

    kind: str
    omega: float
    amp1: float  # first-harmonic amplitude at gain 1 (m; at the still-water level for a flap)
    amp2: float  # second-harmonic amplitude at gain 1 (m), piston order 2 only
    ramp_time: float  # s
    depth: float  # m, flap hinge-to-SWL distance
    absorption: ActiveAbsorption | None = None
    signal_name: str = "regular"  # an entry of PADDLE_SIGNAL
    # An irregular or focused signal: per component, the paddle amplitude at gain 1 (m, with
    # the wave.gain curve), angular frequency (rad/s) and phase (rad), shape (N,).
    comp_amp: np.ndarray | None = field(default=None, compare=False)
    comp_omega: np.ndarray | None = field(default=None, compare=False)
    comp_phase: np.ndarray | None = field(default=None, compare=False)
    # A file signal: its times (s) and displacements (m), shape (M,); a solitary signal also
    # its velocities (m/s), tabulated at setup (jaxmps.solitary.Solitary.paddle_table).
    series_t: np.ndarray | None = field(default=None, compare=False)
    series_x: np.ndarray | None = field(default=None, compare=False)
    series_u: np.ndarray | None = field(default=None, compare=False)
    reach: float = 0.0  # m, the signal's largest excursion at gain 1 (irregular, file)
    # Irregular: the hat-function weights (N, B) of the components' frequencies on the
    # wave.gain_f nodes, so that a stroke gain of shape (B,) is a per-band gain (traced).
    gain_weights: np.ndarray | None = field(default=None, compare=False)
    # Irregular, wave.order = 2: the second-order correction's terms (P,): amplitude (m at
    # gain 1), angular frequency (rad/s), phase (rad), and the components (i, j) of each pair.
    comp2_amp: np.ndarray | None = field(default=None, compare=False)
    comp2_omega: np.ndarray | None = field(default=None, compare=False)
    comp2_phase: np.ndarray | None = field(default=None, compare=False)
    comp2_i: np.ndarray | None = field(default=None, compare=False)
    comp2_j: np.ndarray | None = field(default=None, compare=False)

    @property
    def max_travel(self) -> float:
        """Largest excursion (m) at gain 1.5 (room for calibration), plus the active
        absorption's largest correction."""
        if self.signal_name in SEA_SIGNALS or self.signal_name == SOLITARY:
            return 1.5 * self.reach
        extra = self.absorption.clip if self.absorption is not None else 0.0
        return wavetheory.max_paddle_travel(self.amp1, self.amp2, extra)

    def first_harmonic(self, t: Array, gain: Array) -> tuple[Array, Array]:
        """Ramped first-harmonic displacement (m) and velocity (m/s) at the still-water level."""
        w = self.omega
        s = gain * self.amp1 * jnp.sin(w * t)
        ds = gain * self.amp1 * w * jnp.cos(w * t)
        r, dr = _ramp(t, self.ramp_time)
        return r * s, dr * s + r * ds

    def signal(self, t: Array, gain: Array) -> tuple[Array, Array]:
        """Paddle displacement X(t) (m) and velocity dX/dt (m/s) at the still-water level:
        the registered signal ``self.signal_name`` (``wavemaker.signal``)."""
        return PADDLE_SIGNAL[self.signal_name](self, t, gain)

    def _flap_angle(self, x: Array, dx: Array) -> tuple[Array, Array]:
        """Flap hinged at the bed (0, 0): angle theta (rad) with tan(theta) = X / h, and its
        rate (rad/s), from the displacement X (m) and velocity (m/s) at the still-water level."""
        theta = jnp.arctan(x / self.depth)
        return theta, dx / self.depth / (1.0 + (x / self.depth) ** 2)

    def place(self, base: Array, t: Array, gain: Array,
              correction: tuple[Array, Array] | None = None) -> tuple[Array, Array]:
        """Positions and velocities (M, 2) of paddle particles with rest positions ``base``.

        ``correction``: the active absorption's (X_c m, U_c m/s), added to a piston's motion.
        """
        x, dx = self.signal(t, gain)
        if correction is not None:
            x, dx = x + correction[0], dx + correction[1]
        if self.kind == "piston":
            pos = base + jnp.stack([x, 0.0 * x])[None, :]
            vel = jnp.broadcast_to(jnp.stack([dx, 0.0 * dx]), base.shape)
            return pos, vel
        theta, dtheta = self._flap_angle(x, dx)
        c, s = jnp.cos(theta), jnp.sin(theta)
        px = base[:, 0] * c + base[:, 1] * s
        pz = -base[:, 0] * s + base[:, 1] * c
        pos = jnp.stack([px, pz], axis=1)
        vel = dtheta * jnp.stack([pz, -px], axis=1)
        return pos, vel

    def keep_in_front(self, position: Array, velocity: Array, mask: Array, t: Array,
                      gain: Array, height: float,
                      correction: tuple[Array, Array] | None = None) -> tuple[Array, Array]:
        """Fluid particles (``mask`` (N,)) behind the paddle's face at time t moved onto it.

        The face is the plane through the paddle's front (x = X(t) for a piston; the line
        through the hinge at angle theta for a flap), from the bed up to ``height`` (m). A
        particle behind it is inside the paddle, which the pressure alone does not always
        prevent: at l0 = 0.008 m a fluid particle slipped into the half-spacing slot between the
        paddle's lowest particles and the bed and was squeezed out behind the paddle. Such a
        particle is put on the face and its velocity relative to the face made non-negative
        along the normal. A particle in front of the face is returned bit for bit.
        ``position``, ``velocity`` (N, 2) m, m/s.
        """
        x, dx = self.signal(t, gain)
        if correction is not None:
            x, dx = x + correction[0], dx + correction[1]
        if self.kind == "piston":
            normal = jnp.stack([jnp.ones_like(x), jnp.zeros_like(x)])
            dist = position[:, 0] - x
            along = position[:, 1]
            v_face = jnp.broadcast_to(dx, dist.shape)
        else:
            theta, dtheta = self._flap_angle(x, dx)
            c, s = jnp.cos(theta), jnp.sin(theta)
            normal = jnp.stack([c, -s])
            dist = position[:, 0] * c - position[:, 1] * s
            along = position[:, 0] * s + position[:, 1] * c
            v_face = dtheta * along
        behind = mask & (dist < 0.0) & (along < height)
        pos = jnp.where(behind[:, None], position - dist[:, None] * normal[None, :], position)
        u_rel = velocity @ normal - v_face
        vel = jnp.where((behind & (u_rel < 0.0))[:, None],
                        velocity - u_rel[:, None] * normal[None, :], velocity)
        return pos, vel


@PADDLE_SIGNAL.register("regular")
def regular_signal(paddle: Paddle, t: Array, gain: Array) -> tuple[Array, Array]:
    """The regular wave's first harmonic (gain amp1) and Madsen's second (gain^2 amp2), under
    the raised-cosine ramp."""
    w = paddle.omega
    s = gain * paddle.amp1 * jnp.sin(w * t) + gain**2 * paddle.amp2 * jnp.sin(2 * w * t)
    ds = gain * paddle.amp1 * w * jnp.cos(w * t) + gain**2 * paddle.amp2 * 2 * w * jnp.cos(
        2 * w * t)
    if paddle.ramp_time <= 0:
        return s, ds
    r, dr = _ramp(t, paddle.ramp_time)
    return r * s, dr * s + r * ds


@PADDLE_SIGNAL.register("irregular")
def irregular_signal(paddle: Paddle, t: Array, gain: Array) -> tuple[Array, Array]:
    """An irregular sea's components (:mod:`jaxmps.irregular`): gain sum X_i sin(omega_i t +
    phi_i) under the raised-cosine ramp; X_i the first-order (Biesel) paddle amplitudes times
    the wave.gain curve. A ``gain`` of shape (B,), B = len(wave.gain_f), multiplies that curve
    by the piecewise-linear curve through (wave.gain_f, gain): a traced per-band gain."""
    amp = jnp.asarray(paddle.comp_amp, t.dtype)
    gain_i = gain
    if jnp.ndim(gain) == 1:
        if paddle.gain_weights is None or paddle.gain_weights.shape[1] != jnp.shape(gain)[0]:
            nodes = 0 if paddle.gain_weights is None else paddle.gain_weights.shape[1]
            raise ValueError(f"stroke_gain: shape {jnp.shape(gain)}; a per-band gain needs "
                             f"one value per wave.gain_f node ({nodes})")
        gain_i = jnp.asarray(paddle.gain_weights, t.dtype) @ gain
    w = jnp.asarray(paddle.comp_omega, t.dtype)
    ph = jnp.asarray(paddle.comp_phase, t.dtype)
    arg = w * t + ph
    s = jnp.sum(gain_i * amp * jnp.sin(arg))
    ds = jnp.sum(gain_i * amp * w * jnp.cos(arg))
    r, dr = _ramp(t, paddle.ramp_time)
    x, u = r * s, dr * s + r * ds
    if paddle.comp2_amp is not None:  # second order: pair (i, j) scales with g_i g_j and r^2
        g2 = (gain_i[paddle.comp2_i] * gain_i[paddle.comp2_j] if jnp.ndim(gain_i) == 1
              else gain_i**2)
        a2 = g2 * jnp.asarray(paddle.comp2_amp, t.dtype)
        w2 = jnp.asarray(paddle.comp2_omega, t.dtype)
        arg2 = w2 * t + jnp.asarray(paddle.comp2_phase, t.dtype)
        s2, ds2 = jnp.sum(a2 * jnp.sin(arg2)), jnp.sum(a2 * w2 * jnp.cos(arg2))
        x, u = x + r**2 * s2, u + 2.0 * r * dr * s2 + r**2 * ds2
    return x, u


def second_order_terms(comp: irregular.Components, gains: np.ndarray, which: str):
    """The piston's second-order correction (:func:`jaxmps.second_order.paddle_correction`,
    evanescent modes included) of ``comp`` generated with the per-component ``gains`` (N,), and
    its pairs: (:class:`~jaxmps.second_order.PaddleTerms`, i (P,), j (P,)). ``which``:
    wave.second_order ('subharmonic' or 'full')."""
    from jaxmps import second_order

    kind = {"subharmonic": "sub", "full": "both"}[which]
    terms = second_order.paddle_correction(comp.omega, comp.amp * gains, comp.phase,
                                           comp.depth, comp.g, which=kind)
    i, j, _ = second_order.pair_indices(comp.omega, kind)
    return terms, i, j


PADDLE_SIGNAL.register("focused")(irregular_signal)


@PADDLE_SIGNAL.register("file")
def file_signal(paddle: Paddle, t: Array, gain: Array) -> tuple[Array, Array]:
    """A user's paddle series (wave.paddle_file): gain X(t) linear between its rows, and the
    row interval's slope as the velocity (no ramp: the series is the motion)."""
    ts = jnp.asarray(paddle.series_t, t.dtype)
    xs = jnp.asarray(paddle.series_x, t.dtype)
    x = jnp.interp(t, ts, xs)
    i = jnp.clip(jnp.searchsorted(ts, t, side="right") - 1, 0, ts.shape[0] - 2)
    slope = (xs[i + 1] - xs[i]) / (ts[i + 1] - ts[i])
    return gain * x, gain * slope


@PADDLE_SIGNAL.register(SOLITARY)
def solitary_signal(paddle: Paddle, t: Array, gain: Array) -> tuple[Array, Array]:
    """Goring's (1978) solitary-wave piston path (:mod:`jaxmps.solitary`): gain X(t) and gain
    dX/dt, each linear between the nodes of the table made once at paddle construction (every
    time step is a node, so they are exact at the step's times); at rest at X = 0 before the
    motion and at X = gain S after it. Piston only."""
    ts = jnp.asarray(paddle.series_t, t.dtype)
    x = jnp.interp(t, ts, jnp.asarray(paddle.series_x, t.dtype))
    u = jnp.interp(t, ts, jnp.asarray(paddle.series_u, t.dtype))
    return gain * x, gain * u


def absorption_constants(case: wavetheory.WaveCase, x: float, width: float, amp1: float,
                         ramp_time: float, dt: float, reading0: float = 0.0
                         ) -> ActiveAbsorption:
    """The active absorption's constants for gauge position ``x`` and kernel half-width
    ``width`` (m): near-field response averaged over the gauges' kernel
    K(s) = 35/(32 b) (1 - (s/b)^2)^3 by 64-point Gauss-Legendre quadrature."""
    nodes, weights = np.polynomial.legendre.leggauss(64)
    s = nodes * width
    wk = weights * width * 35.0 / (32.0 * width) * (1.0 - nodes**2) ** 3
    alpha, beta = wavetheory.piston_near_field(case, x + s)
    return ActiveAbsorption(
        x=float(x), width=float(width), alpha=float(np.sum(wk * alpha)),
        beta=float(np.sum(wk * beta)),
        standing=float(2.0 * np.sum(wk * np.cos(case.k * (x + s)))),
        bound=float(np.sum(wk * np.cos(2.0 * case.k * s))), a2=float(case.a2),
        k=float(case.k), omega=float(case.omega), gain=float(case.omega / case.biesel_piston),
        n_mean=max(1, round(case.period / dt)), tau_drift=4.0 * case.period,
        clip=float(amp1),
        ramp_time=float(ramp_time), start=float(ramp_time + 2.0 * case.period),
        ramp_in=2.0 * case.period, reading0=float(reading0))


def make_paddle(wave: WaveConfig, wavemaker: WavemakerConfig, dt: float,
                reading0: float = 0.0) -> Paddle:
    """Paddle of a flume from its typed wave and wavemaker values (theoretical stroke at gain 1;
    ``wave.case`` is the theory at the simulated depth). With active absorption, ``reading0``
    (m) is its gauge's raw reading at rest (the model computes it from the particles)."""
    case = wave.case
    kind = wavemaker.kind
    ramp_time = wave.ramp_time
    if wavemaker.signal == SOLITARY:
        return _solitary_paddle(wave, wavemaker, dt)
    if wavemaker.signal in SEA_SIGNALS:
        return _signal_paddle(wave, wavemaker)
    if kind == "piston":
        amp1 = 0.5 * case.stroke_piston
        amp2 = case.madsen_x2 if wave.order == 2 else 0.0
    else:
        amp1, amp2 = 0.5 * wavetheory.flap_stroke(case), 0.0
    absorption = None
    if wavemaker.absorption:
        absorption = absorption_constants(case, wavemaker.absorption_x,
                                          wavemaker.absorption_width, amp1, ramp_time, dt,
                                          reading0)
    return Paddle(kind=kind, omega=float(case.omega), amp1=float(amp1), amp2=float(amp2),
                  ramp_time=ramp_time, depth=float(case.depth), absorption=absorption,
                  signal_name=wavemaker.signal)


def _solitary_paddle(wave: WaveConfig, wavemaker: WavemakerConfig, dt: float) -> Paddle:
    """The piston of a 'solitary' signal: Goring's path of ``wave.solitary`` (the wave at the
    simulated depth) tabulated once at the step's times (no active absorption)."""
    if wavemaker.kind != "piston" or wavemaker.absorption or wave.solitary is None:
        raise ValueError(f"wavemaker.signal: 'solitary' needs wavemaker.kind = 'piston' without "
                         f"active absorption and a solitary wave (got {wavemaker.kind!r}, "
                         f"absorption {wavemaker.absorption}, wave {wave.solitary})")
    sol = wave.solitary
    t, x, u = sol.paddle_table(dt)
    return Paddle(kind="piston", omega=float(wave.case.omega), amp1=0.0, amp2=0.0,
                  ramp_time=0.0, depth=float(sol.depth), signal_name=SOLITARY,
                  series_t=t, series_x=x, series_u=u, reach=float(sol.stroke))


def _signal_paddle(wave: WaveConfig, wavemaker: WavemakerConfig) -> Paddle:
    """The paddle of an 'irregular', 'focused' or 'file' signal (no active absorption)."""
    case = wave.case
    common = dict(kind=wavemaker.kind, omega=float(case.omega), amp1=0.0, amp2=0.0,
                  ramp_time=wave.ramp_time, depth=float(case.depth),
                  signal_name=wavemaker.signal)
    if wave.series is not None:
        t, x = wave.series
        return Paddle(**common, series_t=np.asarray(t, float), series_x=np.asarray(x, float),
                      reach=float(np.max(np.abs(x))))
    comp = wave.components
    amp = comp.paddle_amplitudes(wavemaker.kind) * wave.gains
    # The largest excursion at gain 1, sampled as jaxmps.scene.signal_extent samples it, over
    # one repeat period (a list of components: 200 s).
    span = comp.repeat_period if np.isfinite(comp.repeat_period) else 200.0
    t = np.arange(0.0, span, 1.0 / (20.0 * float(comp.f.max())))
    x, _ = irregular.paddle_motion(amp, comp.omega, comp.phase, t, wave.ramp_time)
    extra = {}
    if wave.order == 2 and wavemaker.kind == "piston":
        terms, i, j = second_order_terms(comp, wave.gains, wavemaker.second_order)
        # At gain 1 the static gains are in the pair amplitudes; a traced gain multiplies them.
        extra = dict(comp2_amp=terms.amplitude, comp2_omega=terms.omega,
                     comp2_phase=terms.phase, comp2_i=i, comp2_j=j)
        r, _ = irregular.ramp(t, wave.ramp_time)
        x = x + r**2 * irregular.paddle_motion(terms.amplitude, terms.omega, terms.phase, t,
                                               0.0)[0]
    weights = None
    if wave.gain_nodes:
        nodes = np.asarray(wave.gain_nodes, float)
        weights = np.stack([np.interp(comp.f, nodes, np.eye(nodes.size)[b])
                            for b in range(nodes.size)], axis=1)
    return Paddle(**common, comp_amp=amp, comp_omega=comp.omega, comp_phase=comp.phase,
                  reach=float(np.max(np.abs(x))), gain_weights=weights, **extra)
