"""Analysis: scores of flume gauges against wave theory (numpy, outside jit).

Owns the choice of the comparison window and the per-gauge figures the command line, the
experiments and the notebooks print. x from the paddle's mean face (m), time in s.

Window at gauge x: for a regular wave from t_ramp + x/c_g + 2 T (the ramp, the front and two
periods have passed) to the end of the record; for an irregular or focused signal from t_ramp +
x / c_g,min (the slowest band component's group velocity: no ramp transient is left) to the end;
for a file signal from x / c_g of the design wave.

Theory: second-order Stokes (or linear) for a regular wave; the linear superposition of the
signal's components (:func:`jaxmps.irregular.linear_elevation`) for an irregular or focused
signal, plus their bound sub- and superharmonics (:func:`jaxmps.second_order.bound_elevation`)
with wave.order = 2; none for a file signal.
"""

from __future__ import annotations

import numpy as np

from jaxmps import irregular, metrics, spectral, wavetheory
from jaxmps.config import Config
from jaxmps.scene import Scene

__all__ = ["wave_case", "theory_elevation", "window", "score_gauges", "score_sea"]


def _config(scene: Scene | Config) -> Config:
    cfg = scene if isinstance(scene, Config) else scene.compile()
    if cfg.wave is None:
        raise ValueError(f"type: {cfg.type!r}: wave analysis needs a 'flume' scene")
    return cfg


def wave_case(scene: Scene | Config) -> wavetheory.WaveCase:
    """Target wave at the simulated depth (whole particle rows): ``Config.wave.case``."""
    return _config(scene).wave.case


def theory_elevation(scene: Scene | Config, x: float, t: np.ndarray) -> np.ndarray:
    """Target elevation (m) at x: second-order Stokes (order 2) or linear (order 1) for a
    regular wave; the components' linear superposition (order 2: plus their bound waves) for
    an irregular or focused signal; the first-order solitary wave (:mod:`jaxmps.solitary`) for
    a solitary signal; NaN for a file signal (no theory)."""
    cfg = _config(scene)
    if cfg.wave.solitary is not None:
        return cfg.wave.solitary.elevation(x, np.asarray(t, float))
    if cfg.wave.components is not None:
        c = cfg.wave.components
        eta = irregular.linear_elevation(c, x, np.asarray(t, float))
        if cfg.wave.order == 2:
            from jaxmps import second_order

            eta = eta + second_order.bound_elevation(c.omega, c.amp, c.phase, x,
                                                     np.asarray(t, float), c.depth, c.g)
        return eta
    if cfg.wave.series is not None:
        return np.full(np.shape(t), np.nan)
    return wavetheory.stokes2_elevation(x, t, cfg.wave.case, order=cfg.wave.order)


def window(scene: Scene | Config, x: float, t_end: float) -> tuple[float, float]:
    """The comparison window (s) at gauge x (m) of a record ending at ``t_end``."""
    wave = _config(scene).wave
    if wave.components is not None:
        c = wave.components
        kh = c.k * c.depth
        cg = 0.5 * c.omega / c.k * (1.0 + 2.0 * kh / np.sinh(2.0 * kh))
        return float(wave.ramp_time + x / cg.min()), float(t_end)
    if wave.series is not None:
        return float(x / wave.case.cg), float(t_end)
    t0 = wave.ramp_periods * wave.case.period + x / wave.case.cg + 2.0 * wave.case.period
    return float(t0), float(t_end)


SEA_SEGMENT_S = 20.0
"""Welch segment (s) of :func:`score_sea`: 10 peak periods at Tp = 2 s."""


def score_sea(scene: Scene, t: np.ndarray, eta: np.ndarray,
              segment_s: float | None = None) -> list[dict]:
    """Per gauge of an irregular, focused or file signal: x, window, Hm0 (m), Tp, Tm01, Tm02
    (s), their errors against the target (wave.hm0, wave.tp; irregular), and R and RMSE (m)
    against the linear theory of the components (irregular, focused).

    The spectrum is the periodogram of exactly one repeat period from the window's start when
    the record holds one (equal-df components: each on its own bin, so the estimate has no
    leakage and no realisation bias; ``estimator`` says which), else a Welch spectrum (Hann
    segments of ``segment_s``, default the shorter of :data:`SEA_SEGMENT_S` and the window / 2:
    for a deterministic sea its Hann weighting of the record's ends biases Hm0 by a few %). A
    window shorter than two segments gives a note instead."""
    cfg = _config(scene)
    dt = float(t[1] - t[0]) if len(t) > 1 else 0.0
    comp = cfg.wave.components
    rep = comp.repeat_period if comp is not None else np.inf
    out = []
    for g, x in enumerate(cfg.gauges.x if cfg.gauges is not None else ()):
        t0, t1 = window(scene, x, float(t[-1]))
        seg = segment_s or min(SEA_SEGMENT_S, 0.5 * (t1 - t0))
        mask = metrics.window_mask(t, t0, t1) if t1 > t0 else np.zeros(len(t), bool)
        whole = np.isfinite(rep) and dt > 0 and mask.sum() * dt >= rep - 0.5 * dt
        if whole:
            i0 = int(np.argmax(mask))
            mask = np.zeros(len(t), bool)
            mask[i0:i0 + int(round(rep / dt))] = True
        elif seg <= 0 or mask.sum() * dt < 2 * seg or mask.sum() < 16:
            out.append({"x": x, "window": [t0, t1], "Hm0": None,
                        "note": "record too short for the window (ramp, slowest travel)"})
            continue
        e = eta[mask, g]
        f, s = (spectral.periodogram(e, dt) if whole
                else spectral.welch_spectrum(e, dt, segment_s=seg))
        ss = spectral.sea_state(f, s)
        row = {"x": x, "window": [float(t[mask][0]), float(t[mask][-1])], "Hm0": ss["Hm0"],
               "Tp": ss["Tp"], "Tm01": ss["Tm01"], "Tm02": ss["Tm02"], "df": ss["df"],
               "estimator": ("periodogram over one repeat period" if whole
                             else f"Welch, {seg:g} s segments")}
        if cfg.wave.components is not None:
            ref = irregular.linear_elevation(cfg.wave.components, x, t[mask])
            row["R"] = metrics.pearson_r(e, ref)
            row["RMSE"] = metrics.rmse(e, ref)
            if cfg.wavemaker.signal == "irregular" and cfg.wave.target_spectrum() is not None:
                row["Hm0_error"] = ss["Hm0"] / cfg.wave.hm0 - 1.0
                row["Tp_error"] = ss["Tp"] / cfg.wave.tp - 1.0
        out.append(row)
    return out


def score_gauges(scene: Scene, t: np.ndarray, eta: np.ndarray) -> list[dict]:
    """Per gauge: x, window, R, RMSE (m), height (m), height_error (relative to wave.height),
    and the same R/RMSE after fitting the phase. ``phase_lag_s`` is the shift d (s) for which
    theory(t - d) fits best: negative when the simulated wave arrives early (runs ahead)."""
    out = []
    cfg = _config(scene)
    case = cfg.wave.case
    height = cfg.wave.height
    for g, x in enumerate(cfg.gauges.x if cfg.gauges is not None else ()):
        t0, t1 = window(scene, x, float(t[-1]))
        mask = metrics.window_mask(t, t0, t1) if t1 >= t0 else np.zeros(len(t), bool)
        if mask.sum() < 4 or t1 - t0 < case.period:
            out.append({"x": x, "window": [t0, t1], "R": None, "RMSE": None, "height": None,
                        "height_error": None, "note": "record too short for the window"})
            continue
        ref = theory_elevation(scene, x, t)
        s = metrics.gauge_scores(t, eta[:, g], ref, (t0, t1))
        # Phase-fitted comparison: best shift of the theory within one period.
        shifts = np.linspace(-0.5, 0.5, 201) * case.period
        best = max(shifts, key=lambda d: metrics.pearson_r(
            eta[mask, g], theory_elevation(scene, x, t[mask] - d)))
        ref_fit = theory_elevation(scene, x, t - best)
        out.append({
            "x": x, "window": [t0, t1], "R": s["R"], "RMSE": s["RMSE"], "height": s["height"],
            "height_error": (s["height"] - height) / height,
            "R_phase_fitted": metrics.pearson_r(eta[mask, g], ref_fit[mask]),
            "RMSE_phase_fitted": metrics.rmse(eta[mask, g], ref_fit[mask]),
            "phase_lag_s": float(best),
        })
    return out
