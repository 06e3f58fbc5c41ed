"""Irregular seas: target spectra, their discrete components, the paddle's motion per component
and the linear theory of the same components.

Owns the target spectra (JONSWAP, Pierson-Moskowitz, a user's CSV spectrum), their
discretisation into components (equal df, seeded random phases, optional random amplitudes),
NewWave focused groups, user component sets (a bichromatic pair), user paddle time series, the
first-order (Biesel) paddle amplitude of each component and the linear superposition of the
components at a gauge; must not touch particles or JAX (numpy only: the wavemaker turns a
:class:`Components` into the traced paddle signal, the theory is evaluated on the host).

Conventions: x from the paddle's mean face (m), z = 0 at the bed, t (s). Component i has
frequency f_i (Hz), omega_i = 2 pi f_i, wavenumber k_i (omega_i^2 = g k_i tanh k_i h), elevation
amplitude a_i (m) and phase phi_i (rad); its elevation is

    eta_i(x, t) = a_i cos(omega_i t - k_i x + phi_i)          (travels towards +x)

and the piston displacement that makes it (first order) is X_i(t) = (a_i / T_i) sin(omega_i t +
phi_i) with Biesel's T_i = H/S at k_i h (the regular wave's convention in
:mod:`jaxmps.wavemaker`: X = (S/2) sin(omega t) makes eta = (H/2) cos(k x - omega t)). For a flap
the displacement is at the still-water level with the flap's Biesel ratio.

Sources (``REFERENCE.md`` section 15): JONSWAP (Hasselmann et al. 1973) with sigma = 0.07 / 0.09,
normalised numerically to m0 = Hm0^2 / 16 (as ``wavespectra`` does: Goda's closed-form beta
targets H1/3 and overshoots 4 sqrt(m0) by 3-5 %); Pierson-Moskowitz in its Hm0, fp form;
equal-df components a_i = sqrt(2 S(f_i) df) on f_i = n_i df, so the signal repeats every 1/df;
random amplitudes a_i = sqrt(2 S df E_i) with E_i standard exponential (Rayleigh amplitudes of
the same expected energy, Tuah & Hudspeth 1982); NewWave (Tromans et al. 1991): a_i = A S_i df /
sum S df with phases that focus every component at (x_f, t_f).
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from jaxmps import wavetheory

__all__ = [
    "HMAX_FACTOR",
    "SPECTRA",
    "Components",
    "band_of",
    "components_from_lists",
    "discretise",
    "focused",
    "jonswap",
    "linear_elevation",
    "pierson_moskowitz",
    "read_paddle_csv",
    "read_spectrum_csv",
    "target_spectrum",
    "wavenumbers",
]

SPECTRA = ("jonswap", "pierson_moskowitz", "components")
"""Named spectra of ``wave.spectrum`` (anything else is a CSV file of (f Hz, S m^2/Hz))."""

HMAX_FACTOR = 1.86
"""The design wave of an irregular sea is H = 1.86 Hm0 at Tp: the most probable largest of
about 1000 Rayleigh-distributed waves (Goda 2000). It sets the time-step rule's velocity scale
and the breaking check."""

BAND_FRACTION = 0.01
"""The derived band is where S(f) >= 0.01 S(fp) (DualSPHysics' rule, REFERENCE.md 15)."""


def _jonswap_shape(f: np.ndarray, tp: float, gamma: float) -> np.ndarray:
    """JONSWAP's shape f^-5 exp(-1.25 (fp/f)^4) gamma^r (unnormalised); f (Hz) > 0."""
    fp = 1.0 / tp
    f = np.asarray(f, dtype=float)
    out = np.zeros_like(f)
    pos = f > 0
    fq = f[pos]
    sigma = np.where(fq <= fp, 0.07, 0.09)
    r = np.exp(-((fq - fp) ** 2) / (2.0 * sigma**2 * fp**2))
    out[pos] = fq**-5 * np.exp(-1.25 * (fp / fq) ** 4) * gamma**r
    return out


def _normalised(shape, hm0: float, tp: float):
    """``shape`` (f -> unnormalised S) scaled so that its integral over (0, inf) is
    hm0^2 / 16. The integral is taken over [0.2 fp, 20 fp] on 40,000 points (trapezoid) plus
    the f^-5 tail beyond, (20 fp)^-4 / 4 (exp(-1.25 (fp/f)^4) and gamma^r are 1 there to
    1e-5); below 0.2 fp the shape is under 1e-270 of its peak."""
    fp = 1.0 / tp
    f = np.linspace(0.2 * fp, 20.0 * fp, 40_001)
    m0 = float(np.trapezoid(shape(f), f)) + (20.0 * fp) ** -4 / 4.0
    scale = hm0**2 / 16.0 / m0
    return lambda x: scale * shape(np.asarray(x, dtype=float))


def jonswap(f, hm0: float, tp: float, gamma: float = 3.3) -> np.ndarray:
    """JONSWAP spectral density S(f) (m^2/Hz) at frequencies ``f`` (Hz), significant height
    ``hm0`` (m), peak period ``tp`` (s) and peak enhancement ``gamma`` (1: Pierson-Moskowitz);
    sigma = 0.07 below fp and 0.09 above; normalised so that m0 = hm0^2 / 16."""
    return _normalised(lambda x: _jonswap_shape(x, tp, gamma), hm0, tp)(f)


def pierson_moskowitz(f, hm0: float, tp: float) -> np.ndarray:
    """Pierson-Moskowitz S(f) = (5/16) Hm0^2 fp^4 f^-5 exp(-1.25 (fp/f)^4) (m^2/Hz), normalised
    numerically to m0 = hm0^2 / 16 (the closed form's m0 is exactly that)."""
    return _normalised(lambda x: _jonswap_shape(x, tp, 1.0), hm0, tp)(f)


def _read_csv(path: str | Path, key: str, names: tuple[str, str]) -> tuple[np.ndarray, np.ndarray]:
    """Two numeric columns (a header row of non-numbers is skipped; '#' lines are comments)."""
    p = Path(path)
    if not p.is_file():
        raise ValueError(f"{key}: {str(path)!r} is not a file; allowed: a CSV of two columns "
                         f"({names[0]}, {names[1]})")
    rows: list[tuple[float, float]] = []
    with p.open(newline="") as fh:
        for n, row in enumerate(csv.reader(fh), start=1):
            cells = [c.strip() for c in row if c.strip()]
            if not cells or cells[0].startswith("#"):
                continue
            if len(cells) != 2:
                raise ValueError(f"{key}: {str(path)!r} line {n} has {len(cells)} columns "
                                 f"{cells!r}; allowed: two ({names[0]}, {names[1]})")
            try:
                a, b = float(cells[0]), float(cells[1])
            except ValueError:
                if rows:
                    raise ValueError(f"{key}: {str(path)!r} line {n}: {cells!r} is not two "
                                     "numbers") from None
                continue  # a header
            if not (math.isfinite(a) and math.isfinite(b)):
                raise ValueError(f"{key}: {str(path)!r} line {n}: {cells!r} is not finite")
            rows.append((a, b))
    if len(rows) < 2:
        raise ValueError(f"{key}: {str(path)!r} has {len(rows)} data rows; allowed: at least 2")
    x = np.array([r[0] for r in rows])
    y = np.array([r[1] for r in rows])
    bad = np.nonzero(np.diff(x) <= 0)[0]
    if bad.size:
        i = int(bad[0])
        raise ValueError(f"{key}: {str(path)!r}: {names[0]} is not strictly increasing "
                         f"({float(x[i])!r} then {float(x[i + 1])!r} at data rows {i + 1}-{i + 2})")
    return x, y


def read_spectrum_csv(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """A user spectrum: (f Hz, S m^2/Hz) rows, f strictly increasing and > 0, S >= 0, with a
    positive m0. Errors name ``wave.spectrum``."""
    f, s = _read_csv(path, "wave.spectrum", ("f Hz", "S m^2/Hz"))
    if f[0] <= 0:
        raise ValueError(f"wave.spectrum: {str(path)!r}: frequency {float(f[0])!r} Hz; "
                         "allowed: > 0")
    if np.any(s < 0):
        i = int(np.nonzero(s < 0)[0][0])
        raise ValueError(f"wave.spectrum: {str(path)!r}: S = {float(s[i])!r} m^2/Hz at f = "
                         f"{float(f[i])!r} Hz; allowed: >= 0")
    if not np.trapezoid(s, f) > 0:
        raise ValueError(f"wave.spectrum: {str(path)!r} has no energy (m0 = 0)")
    return f, s


def read_paddle_csv(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """A user paddle series: (t s, X m) rows, t strictly increasing from t = 0. Errors name
    ``wave.paddle_file``."""
    t, x = _read_csv(path, "wave.paddle_file", ("t s", "X m"))
    if abs(t[0]) > 1e-12:
        raise ValueError(f"wave.paddle_file: {str(path)!r} starts at t = {float(t[0])!r} s; "
                         "allowed: t = 0 first")
    return t, x


def target_spectrum(kind: str, hm0: float, tp: float, gamma: float = 3.3):
    """The target S(f) (m^2/Hz) as a function of f (Hz), and its (hm0, tp) as used.

    ``kind``: 'jonswap', 'pierson_moskowitz', or a CSV file path (linear interpolation, zero
    outside its range; rescaled to ``hm0`` when hm0 > 0, else its own m0; tp is its peak when
    ``tp`` is 0).
    """
    if kind == "jonswap":
        return (lambda f: jonswap(f, hm0, tp, gamma)), hm0, tp
    if kind == "pierson_moskowitz":
        return (lambda f: pierson_moskowitz(f, hm0, tp)), hm0, tp
    if kind == "components":
        raise ValueError("wave.spectrum: 'components' has no spectral density (it is a list of "
                         "components: wave.components_f, wave.components_a)")
    f_csv, s_csv = read_spectrum_csv(kind)
    m0 = float(np.trapezoid(s_csv, f_csv))
    scale = (hm0**2 / 16.0 / m0) if hm0 > 0 else 1.0
    own_tp = 1.0 / float(f_csv[int(np.argmax(s_csv))])

    def fn(f):
        f = np.asarray(f, dtype=float)
        return scale * np.interp(f, f_csv, s_csv, left=0.0, right=0.0)

    return fn, (hm0 if hm0 > 0 else 4.0 * math.sqrt(m0)), (tp if tp > 0 else own_tp)


def band_of(spectrum, tp: float, fraction: float = BAND_FRACTION) -> tuple[float, float]:
    """The band (Hz) where S >= ``fraction`` S(peak) around the peak, on a 0.1 %-of-fp grid
    from 0.1 fp to 10 fp."""
    fp = 1.0 / tp
    f = np.linspace(0.1 * fp, 10.0 * fp, 9901)
    s = spectrum(f)
    ip = int(np.argmax(s))
    keep = s >= fraction * s[ip]
    lo = ip
    while lo > 0 and keep[lo - 1]:
        lo -= 1
    hi = ip
    while hi < f.size - 1 and keep[hi + 1]:
        hi += 1
    return float(f[lo]), float(f[hi])


def wavenumbers(f, depth: float, g: float = wavetheory.G_SEED) -> np.ndarray:
    """Linear wavenumbers k (rad/m) of frequencies ``f`` (Hz, > 0) at depth ``depth`` (m)."""
    f = np.atleast_1d(np.asarray(f, dtype=float))
    return np.array([wavetheory.wavenumber(1.0 / fi, depth, g=g) for fi in f])


@dataclass(frozen=True, eq=False)
class Components:
    """A set of linear wave components (numpy arrays of shape (N,)).

    f (Hz), amp (m, elevation amplitude a_i), phase (rad), k (rad/m) at ``depth`` (m) and ``g``;
    ``df`` (Hz): the equal spacing (the signal repeats every 1/df; 0 for a user list);
    ``kind``: how they were made ('irregular', 'focused', 'components'). See the module
    docstring for the phase convention.
    """

    f: np.ndarray
    amp: np.ndarray
    phase: np.ndarray
    k: np.ndarray
    depth: float
    g: float
    df: float
    kind: str

    @property
    def omega(self) -> np.ndarray:
        """Angular frequencies (rad/s)."""
        return 2.0 * np.pi * self.f

    @property
    def n(self) -> int:
        return int(self.f.size)

    @property
    def m0(self) -> float:
        """Variance of the elevation sum a_i^2 / 2 (m^2)."""
        return float(np.sum(self.amp**2) / 2.0)

    @property
    def hm0(self) -> float:
        """4 sqrt(m0) (m) of the components."""
        return 4.0 * math.sqrt(self.m0)

    @property
    def repeat_period(self) -> float:
        """The signal's repeat period 1/df (s); inf for a user list of components."""
        return 1.0 / self.df if self.df > 0 else math.inf

    def transfer(self, paddle: str) -> np.ndarray:
        """Biesel's H/S per component for a 'piston' or a 'flap' (at the still-water level)."""
        kh = self.k * self.depth
        if paddle == "piston":
            return np.asarray(wavetheory.biesel_piston(kh), dtype=float)
        if paddle == "flap":
            return np.asarray(wavetheory.biesel_flap(kh), dtype=float)
        raise ValueError(f"paddle: {paddle!r}; allowed: 'piston', 'flap'")

    def paddle_amplitudes(self, paddle: str) -> np.ndarray:
        """First-order paddle displacement amplitude a_i / (H/S)_i (m) per component."""
        return self.amp / self.transfer(paddle)

    def as_dict(self, paddle: str | None = None) -> dict[str, list[float] | float | str]:
        """The components as plain lists (for a JSON or an HDF5 file)."""
        out: dict[str, list[float] | float | str] = {
            "f": self.f.tolist(), "amplitude": self.amp.tolist(), "phase": self.phase.tolist(),
            "k": self.k.tolist(), "df": self.df, "depth": self.depth, "kind": self.kind}
        if paddle is not None:
            out["paddle_amplitude"] = self.paddle_amplitudes(paddle).tolist()
        return out


def _grid(f_min: float, f_max: float, repeat_period: float) -> tuple[np.ndarray, float]:
    """Frequencies n df in [f_min, f_max] with df = 1 / repeat_period."""
    df = 1.0 / repeat_period
    n = np.arange(math.ceil(f_min / df - 1e-9), math.floor(f_max / df + 1e-9) + 1)
    n = n[n > 0]
    if n.size == 0:
        raise ValueError(f"wave.repeat_period: {repeat_period!r} s gives df = {df:.4g} Hz, and no "
                         f"multiple of it lies in the band [{f_min:.4g}, {f_max:.4g}] Hz")
    return n * df, df


def discretise(spectrum, f_min: float, f_max: float, repeat_period: float, seed: int,
               depth: float, g: float = wavetheory.G_SEED,
               random_amplitudes: bool = False) -> Components:
    """Equal-df components of ``spectrum`` (f Hz -> S m^2/Hz) over [f_min, f_max] Hz:
    f_i = n_i / repeat_period, a_i = sqrt(2 S(f_i) df), phases uniform in [0, 2 pi) from
    ``numpy.random.default_rng(seed)``; with ``random_amplitudes`` each a_i^2 is multiplied by a
    standard exponential draw from the same generator after the phases (so the phases do not
    change with the option)."""
    f, df = _grid(f_min, f_max, repeat_period)
    s = spectrum(f)
    amp = np.sqrt(2.0 * s * df)
    rng = np.random.default_rng(seed)
    phase = rng.uniform(0.0, 2.0 * np.pi, f.size)
    if random_amplitudes:
        amp = amp * np.sqrt(rng.exponential(1.0, f.size))
    return Components(f=f, amp=amp, phase=phase, k=wavenumbers(f, depth, g), depth=float(depth),
                      g=float(g), df=df, kind="irregular")


def focused(spectrum, f_min: float, f_max: float, repeat_period: float, amplitude: float,
            x_f: float, t_f: float, depth: float, g: float = wavetheory.G_SEED) -> Components:
    """NewWave: components a_i = A S(f_i) df / sum_j S(f_j) df with phases phi_i = k_i x_f -
    omega_i t_f, so that every crest meets at (x_f m, t_f s) with the linear crest elevation
    sum a_i = ``amplitude`` (m)."""
    f, df = _grid(f_min, f_max, repeat_period)
    s = spectrum(f)
    if not np.sum(s) > 0:
        raise ValueError(f"wave.f_min, wave.f_max: the band [{f_min:.4g}, {f_max:.4g}] Hz holds no "
                         "energy of the spectrum")
    amp = amplitude * s / np.sum(s)
    k = wavenumbers(f, depth, g)
    phase = np.mod(k * x_f - 2.0 * np.pi * f * t_f, 2.0 * np.pi)
    return Components(f=f, amp=amp, phase=phase, k=k, depth=float(depth), g=float(g), df=df,
                      kind="focused")


def components_from_lists(f, amp, phase, depth: float,
                          g: float = wavetheory.G_SEED) -> Components:
    """A user's list of components (``wave.components_f`` Hz, ``wave.components_a`` m,
    ``wave.components_phase`` rad; phases default to 0)."""
    f = np.asarray(f, dtype=float)
    amp = np.asarray(amp, dtype=float)
    phase = np.zeros_like(f) if phase is None or len(phase) == 0 else np.asarray(phase, float)
    if f.shape != amp.shape or f.shape != phase.shape:
        raise ValueError(f"wave.components_f, wave.components_a, wave.components_phase: lengths "
                         f"{f.size}, {amp.size}, {phase.size}; allowed: equal lengths (phases may "
                         "be left empty)")
    return Components(f=f, amp=amp, phase=phase, k=wavenumbers(f, depth, g), depth=float(depth),
                      g=float(g), df=0.0, kind="components")


def linear_elevation(comp: Components, x: float, t, chunk: int = 4096) -> np.ndarray:
    """The linear superposition sum a_i cos(omega_i t - k_i x + phi_i) (m) at ``x`` (m) for the
    times ``t`` (s, shape (M,)), float64, evaluated in chunks of ``chunk`` times."""
    t = np.asarray(t, dtype=float)
    out = np.empty_like(t)
    w, kx = comp.omega, comp.k * x
    for s in range(0, t.size, chunk):
        tt = t[s:s + chunk]
        out[s:s + chunk] = np.cos(tt[:, None] * w[None, :] - kx + comp.phase) @ comp.amp
    return out


def component_gains(f, gain_f, gain) -> np.ndarray:
    """Per-component paddle gains (-) at frequencies ``f`` (Hz): the piecewise-linear curve
    through (``gain_f`` Hz, ``gain``), constant beyond its ends; all 1 when the lists are
    empty (``wave.gain_f``, ``wave.gain``)."""
    f = np.asarray(f, dtype=float)
    if len(gain_f) == 0:
        return np.ones_like(f)
    return np.interp(f, np.asarray(gain_f, float), np.asarray(gain, float))


def ramp(t, ramp_time: float, xp=np):
    """The paddle's raised-cosine ramp r(t) (0 -> 1 over ``ramp_time`` s) and dr/dt (1/s).
    ``xp`` is the array module: numpy (float64, the default) or jax.numpy (traced, t's dtype;
    :func:`jaxmps.wavemaker._ramp`), so both evaluate the one formula."""
    if xp is np:
        t = np.asarray(t, dtype=float)
    if ramp_time <= 0:
        return xp.ones_like(t), xp.zeros_like(t)
    ph = xp.clip(t / ramp_time, 0.0, 1.0)
    r = 0.5 - 0.5 * xp.cos(xp.pi * ph)
    dr = xp.where(t < ramp_time, 0.5 * xp.pi / ramp_time * xp.sin(xp.pi * ph), 0.0)
    return r, dr


def paddle_motion(x_amp, omega, phase, t, ramp_time: float,
                  chunk: int = 4096) -> tuple[np.ndarray, np.ndarray]:
    """Paddle displacement X(t) (m) and velocity (m/s) of sum X_i sin(omega_i t + phi_i) under
    the raised-cosine ramp, at the times ``t`` (s), numpy float64 (what the traced signal
    computes, for checks and theory)."""
    t = np.asarray(t, dtype=float)
    x = np.empty_like(t)
    u = np.empty_like(t)
    for s in range(0, t.size, chunk):
        arg = t[s:s + chunk, None] * omega[None, :] + phase[None, :]
        x[s:s + chunk] = np.sin(arg) @ x_amp
        u[s:s + chunk] = np.cos(arg) @ (x_amp * omega)
    r, dr = ramp(t, ramp_time)
    return r * x, dr * x + r * u
