"""Analysis: scores of flume gauges against wave theory (numpy, outside jit).

Owns the choice of the comparison window and the per-gauge figures the command line, the
experiments and the notebooks print. x from the paddle's mean face (m), time in s.

Window at gauge x: from t_ramp + x/c_g + 2 T (the ramp, the front and two periods have passed)
to the end of the record.
"""

from __future__ import annotations

import numpy as np

from jaxmps import metrics, wavetheory
from jaxmps.config import Config
from jaxmps.scene import Scene

__all__ = ["wave_case", "theory_elevation", "window", "score_gauges"]


def _config(scene: Scene | Config) -> Config:
    cfg = scene if isinstance(scene, Config) else scene.compile()
    if cfg.wave is None:
        raise ValueError(f"type: {cfg.type!r}: wave analysis needs a 'flume' scene")
    return cfg


def wave_case(scene: Scene | Config) -> wavetheory.WaveCase:
    """Target wave at the simulated depth (whole particle rows): ``Config.wave.case``."""
    return _config(scene).wave.case


def theory_elevation(scene: Scene | Config, x: float, t: np.ndarray) -> np.ndarray:
    """Target elevation (m) at x: second-order Stokes (order 2) or linear (order 1)."""
    cfg = _config(scene)
    return wavetheory.stokes2_elevation(x, t, cfg.wave.case, order=cfg.wave.order)


def window(scene: Scene | Config, x: float, t_end: float) -> tuple[float, float]:
    """The comparison window (s) at gauge x (m) of a record ending at ``t_end``."""
    wave = _config(scene).wave
    t0 = wave.ramp_periods * wave.case.period + x / wave.case.cg + 2.0 * wave.case.period
    return float(t0), float(t_end)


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
