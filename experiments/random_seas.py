"""Random seas and focused groups: the irregular wavemaker against its target and theory.
Writes experiments/results/random_seas/NAME.json (+ .png).

Parts (``--part``):

* ``jonswap``: the ``jonswap`` scene (JONSWAP Hm0 = 0.10 m, Tp = 2 s, gamma = 3.3, h = 0.64 m,
  10 m flume, l0 = 0.02 m, first-order generation, 72.06 s). At each gauge, over the window
  from the end of the ramp plus the slowest band component's travel (its group velocity):
  Hm0, Tp, Tm01, Tm02 against the target, from the periodogram of one whole repeat period
  when the record holds one (each component on its own bin: no leakage, no realisation
  noise), else from a Welch spectrum (20 s Hann segments, 50 % overlap; also reported); the
  measured-to-target variance per band of 0.1 fp centred on 0.7-1.5 fp, against the
  analytic target spectrum and against the same estimator applied to the deterministic linear
  record of the same components (:func:`jaxmps.irregular.linear_elevation`); the record
  against that theory (Pearson R, RMSE); wave-by-wave heights and crests (zero down-crossing)
  against Rayleigh; and the reflection (Mansard & Funke) on the 3.0 / 3.45 / 4.0 m gauges over
  the components' band. With ``--gains-from NAME [--gains-at X,...]`` the paddle's per-band
  gains are one step of the laboratory's ratio iteration from the stamped result NAME's band
  ratios (against the linear record of the same components; the geometric mean over the
  gauges ``--gains-at``), recorded in the JSON's ``calibration``.
* ``focused``: the ``focused`` scene (NewWave, linear crest 0.06 m at x = 4 m, t = 20 s): where
  and when the crest is highest over the gauge array (parabolic refinement in x and t) against
  the target, the crest against the target and against the linear theory at the measured focus;
  then one correction step, a rerun with the focus shifted by the measured error and the
  amplitude scaled by the crest's ratio (``--correct``), and the new errors.

The simulation writes ``runs/NAME.h5`` (kept: a rerun of the script reuses a complete file whose
scene is the same, and resumes an interrupted one).

    python experiments/random_seas.py --part jonswap [--set KEY=VALUE ...] [--name jonswap]
        [--gains-from jonswap --gains-at 2,3,4]
    python experiments/random_seas.py --part focused [--correct] [--name focused]
    python experiments/random_seas.py --part bichromatic [--name bichromatic]
    python experiments/random_seas.py --part calibrate [--methods ratio,gauss-newton]
        [--truncate K] [--name calibrate]

* ``bichromatic``: two components (0.45 and 0.6 Hz, 0.04 m each, h = 0.64 m) in a 20 m flume
  (l0 = 0.0256 m: 25 rows) with first-order generation and with the subharmonic correction
  (wave.order = 2, Schaffer 1996): the difference-frequency amplitude at the gauges against
  the bound-wave theory (:func:`jaxmps.second_order.bound_terms`), and the free long wave from
  an array least-squares split (bound wavenumber k1 - k2, free +-k), inside the window before
  the long waves released at the absorber come back.
* ``calibrate``: per-band paddle gains at x = 3 m (:mod:`jaxmps.spectral_calibration`) on the
  coarse jonswap flume (l0 = 0.04 m, 48.84 s), by the ratio iteration and by Gauss-Newton through
  the rollout, from flat unit gains to 5 % per band over 0.7-1.5 fp; runs and wall time of
  each; the gains confirmed on another seed.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import ROOT, result_path, save_figure, write_result  # noqa: E402

from jaxmps import irregular, spectral  # noqa: E402
from jaxmps.metrics import pearson_r, rmse  # noqa: E402
from jaxmps.scene import from_toml, load_scene, parse_override  # noqa: E402

EXPERIMENT = "random_seas"
SEGMENT_S = 20.0  # Welch segment (s): df = 0.05 Hz = 0.1 fp at Tp = 2 s
MF_GAUGES = (3.0, 3.45, 4.0)


def run_or_reuse(scene, h5: Path) -> dict:
    """The gauge records of ``scene``: from ``h5`` when it holds a complete run of the same
    scene, resumed when it holds an interrupted one, else simulated into it."""
    import h5py

    from jaxmps.io import inspect
    from jaxmps.simulate import resume, simulate

    h5.parent.mkdir(parents=True, exist_ok=True)
    reused = False
    if h5.exists():
        info = inspect(h5)
        same = from_toml(info.scene_toml).values == scene.values
        if same and info.complete:
            reused = True
        elif same and info.checkpoint_step is not None:
            resume(h5)
        else:
            simulate(scene, out=h5)
    else:
        simulate(scene, out=h5)
    with h5py.File(h5, "r") as f:
        return {"t": f["gauges/t"][:], "eta": f["gauges/eta"][:], "x": f["gauges/x"][:],
                "wall_time_s": float(f.attrs["wall_time_s"]),
                "n_particles": int(f.attrs["n_particles"]), "n_steps": int(f.attrs["n_steps"]),
                "h5": str(h5.relative_to(ROOT)) if h5.is_relative_to(ROOT) else str(h5),
                "reused": reused}


def window_start(scene, comp, x: float) -> float:
    """The end of the ramp plus the slowest band component's travel to ``x`` (its linear group
    velocity): from then on the record holds no ramp transient."""
    kh = comp.k * comp.depth
    c = comp.omega / comp.k
    cg = 0.5 * c * (1.0 + 2.0 * kh / np.sinh(2.0 * kh))
    ramp = scene["wave.ramp_periods"] * scene["wave.tp"]
    return float(ramp + x / cg.min())


def _bands(tp: float) -> np.ndarray:
    """Bands of 0.1 fp centred on 0.7, ..., 1.5 fp: each one cell of the 20 s Welch estimate
    (:func:`jaxmps.spectral_calibration.band_edges`)."""
    from jaxmps.spectral_calibration import band_edges

    return band_edges(tp)


def ratio_step(name: str, xs: list[float]) -> dict:
    """One step of the laboratory's ratio iteration from a stamped ``jonswap`` result ``name``:
    the gain of each band (nodes at the band centres) times sqrt(E_theory / E_measured) of that
    band against the linear record of the same components (``ratio_vs_theory_record``), the
    ratio a geometric mean over the gauges ``xs`` (m; over an array the partial standing wave
    of the reflection averages out); the previous gains are that run's ``wave.gain_f`` /
    ``wave.gain`` at the nodes (1 when it had none). Returns the overrides and the record."""
    import json

    path = result_path(EXPERIMENT, name)
    if not path.exists():
        raise SystemExit(f"--gains-from: {name!r} has no result {path.name} in {path.parent}")
    prev = json.loads(path.read_text())
    ratios, edges = [], None
    for x in xs:
        gauge = next((g for g in prev["gauges"] if abs(g["x"] - x) < 1e-9), None)
        if gauge is None:
            raise SystemExit(f"--gains-at: {x!r} m is not a gauge of {path.name} "
                             f"(gauges: {[g['x'] for g in prev['gauges']]})")
        ratios.append(gauge["ratio_vs_theory_record"])
        edges = np.asarray(gauge["band_edges_hz"])
    nodes = 0.5 * (edges[1:] + edges[:-1])
    pv = from_toml(prev["scene"])
    g0 = irregular.component_gains(nodes, pv["wave.gain_f"], pv["wave.gain"])
    ratio = np.exp(np.mean(np.log(np.asarray(ratios)), axis=0))
    gains = g0 / np.sqrt(ratio)
    return {"overrides": {"wave.gain_f": [round(float(f), 6) for f in nodes],
                          "wave.gain": [round(float(v), 4) for v in gains]},
            "record": {"from": path.name, "from_commit": prev["commit"], "gauges_x": list(xs),
                       "nodes_hz": nodes.tolist(), "previous_gains": g0.tolist(),
                       "ratio_per_gauge": ratios, "ratio_geometric_mean": ratio.tolist(),
                       "gains": gains.tolist()}}


def jonswap(args, overrides) -> None:
    calibration = None
    if args.gains_from:
        step = ratio_step(args.gains_from, [float(v) for v in args.gains_at.split(",")])
        clash = sorted(set(step["overrides"]) & set(overrides))
        if clash:
            raise SystemExit(f"--gains-from sets {clash}; do not --set them as well")
        overrides = {**overrides, **step["overrides"]}
        calibration = step["record"]
    scene = load_scene("jonswap", overrides)
    cfg = scene.compile()
    comp = cfg.wave.components
    rec = run_or_reuse(scene, ROOT / "runs" / f"{args.name}.h5")
    t, eta, xs = rec["t"], rec["eta"], rec["x"]
    dt = float(t[1] - t[0])
    hm0_t, tp_t = scene["wave.hm0"], scene["wave.tp"]
    fp = 1.0 / tp_t
    spec_fn, _, _ = irregular.target_spectrum(scene["wave.spectrum"], hm0_t, tp_t,
                                              scene["wave.gamma"])
    f_fine = np.linspace(0.01, 5.0, 50_000)
    s_fine = spec_fn(f_fine)
    edges = _bands(tp_t)
    gauges = []
    n_rep = int(round(comp.repeat_period / dt))
    for j, x in enumerate(xs):
        t0 = window_start(scene, comp, float(x))
        i0 = int(np.searchsorted(t, t0))
        whole = i0 + n_rep <= t.size  # one whole repeat period: the periodogram is exact
        w = np.zeros(t.size, bool)
        w[i0:i0 + n_rep if whole else t.size] = True
        e = eta[w, j]
        theory = irregular.linear_elevation(comp, float(x), t[w])
        if whole:
            f, s = spectral.periodogram(e, dt)
            ft, st = spectral.periodogram(theory, dt)
        else:
            f, s = spectral.welch_spectrum(e, dt, segment_s=SEGMENT_S)
            ft, st = spectral.welch_spectrum(theory, dt, segment_s=SEGMENT_S)
        fw, sw = spectral.welch_spectrum(e, dt, segment_s=SEGMENT_S)
        band = (float(scene["wave.f_min"]), float(scene["wave.f_max"]))
        ss = spectral.sea_state(f, s, band=band)
        ss_th = spectral.sea_state(ft, st, band=band)
        ratio_target = spectral.band_ratio(f, s, f_fine, s_fine, edges)
        ratio_theory = spectral.band_ratio(f, s, ft, st, edges)
        waves = spectral.zero_crossing_waves(e, dt)
        stats = spectral.wave_statistics(waves.H, waves.crest)
        ray = spectral.rayleigh_statistics(ss["m0"], max(2, int(stats["n_waves"])))
        ss_w = spectral.sea_state(fw, sw, band=band)
        gauges.append({
            "x": float(x), "window_s": [float(t[w][0]), float(t[w][-1])],
            "estimator": ("periodogram over one repeat period" if whole else
                          f"Welch, {SEGMENT_S:g} s Hann segments"),
            "welch_20s": {"Hm0": ss_w["Hm0"], "Tp": ss_w["Tp"], "df": ss_w["df"]},
            "Hm0": ss["Hm0"], "Hm0_error_vs_target": ss["Hm0"] / hm0_t - 1.0,
            "Hm0_error_vs_components": ss["Hm0"] / comp.hm0 - 1.0,
            "Hm0_theory_record": ss_th["Hm0"],
            "Tp": ss["Tp"], "fp": ss["fp"], "fp_error_bins": (ss["fp"] - fp) / ss["df"],
            "Tp_theory_record": ss_th["Tp"], "Tm01": ss["Tm01"], "Tm02": ss["Tm02"],
            "df": ss["df"],
            "band_edges_hz": edges.tolist(),
            "ratio_vs_target": np.asarray(ratio_target["ratio"]).tolist(),
            "ratio_vs_theory_record": np.asarray(ratio_theory["ratio"]).tolist(),
            "R_theory": pearson_r(e, theory), "rmse_theory_m": rmse(e, theory),
            "waves": {k: float(v) for k, v in stats.items()},
            "rayleigh": {k: float(v) for k, v in ray.items()},
            "spectrum": {"f": fw.tolist(), "S": sw.tolist(), "estimator": "Welch 20 s"},
        })
    # Reflection over the Mansard & Funke array, on the common window of its gauges.
    idx = [int(np.argmin(np.abs(xs - xg))) for xg in MF_GAUGES]
    t0 = max(window_start(scene, comp, float(xs[i])) for i in idx)
    w = t >= t0
    refl = spectral.mansard_funke(eta[w][:, idx], dt, xs[idx], cfg.geometry.depth,
                                  float(scene["wave.f_min"]), float(scene["wave.f_max"]),
                                  g=scene["physics.g"])
    in_band = (refl.f >= 0.7 * fp) & (refl.f <= 1.5 * fp) & refl.valid
    reflection = {"gauges_x": xs[idx].tolist(), "window_s": [t0, float(t[-1])],
                  "bulk_Kr": float(refl.Kr_bulk) if hasattr(refl, "Kr_bulk") else
                  float(math.sqrt(refl.m0_reflected / refl.m0_incident)),
                  "m0_incident": float(refl.m0_incident), "m0_reflected": float(refl.m0_reflected),
                  "Kr_mean_0.7_1.5fp": float(np.nanmean(refl.Kr[in_band])),
                  "f": refl.f.tolist(), "Kr": np.where(refl.valid, refl.Kr, np.nan).tolist()}
    at = {g["x"]: g for g in gauges}
    bench = [at[x] for x in (2.0, 3.0, 4.0)]
    acceptance = {
        "Hm0_within_5pct_every_gauge": all(abs(g["Hm0_error_vs_target"]) <= 0.05 for g in bench),
        "Tp_within_one_bin_every_gauge": all(abs(g["fp_error_bins"]) <= 1.0 for g in bench),
        "R_at_2m_ge_0.95": at[2.0]["R_theory"] >= 0.95,
        "ratio_vs_target_within_10pct_every_band_at_2_3_4m": all(
            np.all(np.abs(np.asarray(g["ratio_vs_target"]) - 1.0) <= 0.10) for g in bench),
        "ratio_vs_theory_record_within_10pct_every_band_at_2_3_4m": all(
            np.all(np.abs(np.asarray(g["ratio_vs_theory_record"]) - 1.0) <= 0.10)
            for g in bench),
    }
    data = {"part": "jonswap", "target": {"Hm0": hm0_t, "Tp": tp_t, "gamma": scene["wave.gamma"],
                                           "components_Hm0": comp.hm0, "n_components": comp.n,
                                           "band_hz": [scene["wave.f_min"], scene["wave.f_max"]],
                                           "repeat_period_s": comp.repeat_period},
            "generation": f"order {scene['wave.order']}", "scheme": "seed (the default)",
            "simulation": {k: rec[k] for k in ("h5", "wall_time_s", "n_particles", "n_steps",
                                               "reused")},
            "segment_s": SEGMENT_S, "gauges": gauges, "reflection": reflection,
            "acceptance": acceptance}
    if calibration is not None:
        data["calibration"] = {**calibration, "method": "one ratio-iteration step"}
    write_result(EXPERIMENT, args.name, data, scene=scene)
    _plot_jonswap(args.name, t, eta, xs, comp, gauges, f_fine, s_fine, reflection, scene)


def _plot_jonswap(name, t, eta, xs, comp, gauges, f_fine, s_fine, reflection, scene) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(2, 2, figsize=(12, 8))
    fp = 1.0 / scene["wave.tp"]
    for g in gauges:
        if g["x"] in (2.0, 3.0, 4.0):
            ax[0, 0].plot(g["spectrum"]["f"], g["spectrum"]["S"], label=f"x = {g['x']:g} m")
    ax[0, 0].plot(f_fine, s_fine, "k--", label="target")
    ax[0, 0].set_xlim(0, 3 * fp)
    ax[0, 0].set_xlabel("f (Hz)")
    ax[0, 0].set_ylabel("S (m$^2$/Hz)")
    ax[0, 0].legend()
    ax[0, 0].set_title("Welch spectra (20 s segments); the scores use the periodogram")
    j = int(np.argmin(np.abs(xs - 2.0)))
    g2 = [g for g in gauges if g["x"] == 2.0][0]
    w = (t >= g2["window_s"][0]) & (t <= g2["window_s"][0] + 20.0)
    ax[0, 1].plot(t[w], eta[w, j], label="jaxmps")
    ax[0, 1].plot(t[w], irregular.linear_elevation(comp, 2.0, t[w]), "k--", label="linear theory")
    ax[0, 1].set_xlabel("t (s)")
    ax[0, 1].set_ylabel("eta (m)")
    ax[0, 1].set_title(f"x = 2 m: R = {g2['R_theory']:.3f}")
    ax[0, 1].legend()
    centres = 0.5 * (np.asarray(g2["band_edges_hz"][1:]) + np.asarray(g2["band_edges_hz"][:-1]))
    for g in gauges:
        if g["x"] in (2.0, 3.0, 4.0):
            ax[1, 0].plot(centres / fp, g["ratio_vs_target"], "o-", label=f"{g['x']:g} m, target")
            ax[1, 0].plot(centres / fp, g["ratio_vs_theory_record"], "x:",
                          label=f"{g['x']:g} m, theory record")
    ax[1, 0].axhspan(0.9, 1.1, color="0.9")
    ax[1, 0].set_xlabel("f / fp")
    ax[1, 0].set_ylabel("measured / target variance per band")
    ax[1, 0].legend(fontsize=7)
    ax[1, 1].plot(np.asarray(reflection["f"]) / fp, reflection["Kr"], ".-")
    ax[1, 1].set_xlabel("f / fp")
    ax[1, 1].set_ylabel("K_r (Mansard & Funke, 3.0/3.45/4.0 m)")
    ax[1, 1].set_ylim(0, 1)
    fig.tight_layout()
    save_figure(EXPERIMENT, name, fig)


def _focus(t, eta, xs) -> dict:
    """Where and when the crest is highest: the gauge and sample of the largest elevation,
    refined by parabolas in x (over the neighbouring gauges' maxima) and in t."""
    peak_per_gauge = eta.max(axis=0)
    j = int(np.argmax(peak_per_gauge))
    i = int(np.argmax(eta[:, j]))

    def vertex(y, k, h):
        if 0 < k < len(y) - 1:
            den = y[k - 1] - 2 * y[k] + y[k + 1]
            if den < 0:
                d = 0.5 * (y[k - 1] - y[k + 1]) / den
                return d * h, y[k] - 0.25 * (y[k - 1] - y[k + 1]) * d
        return 0.0, y[k]

    dx_ = float(np.median(np.diff(xs)))
    dxs, crest_x = vertex(peak_per_gauge, j, dx_)
    dts, crest_t = vertex(eta[:, j], i, float(t[1] - t[0]))
    return {"x": float(xs[j] + dxs), "t": float(t[i] + dts), "crest": float(max(crest_x, crest_t)),
            "gauge_x": float(xs[j])}


def focused(args, overrides) -> None:
    steps = []
    over = dict(overrides)
    scene = load_scene("focused", over)
    target = {"x_f": scene["wave.focus_x"], "t_f": scene["wave.focus_t"],
              "A": scene["wave.focus_amplitude"]}
    for it in range(2 if args.correct else 1):
        scene = load_scene("focused", over)
        comp = scene.compile().wave.components
        rec = run_or_reuse(scene, ROOT / "runs" / f"{args.name}_{it}.h5")
        t, eta, xs = rec["t"], rec["eta"], rec["x"]
        w = (t > 0.5 * target["t_f"])
        meas = _focus(t[w], eta[w], xs)
        theory_at = float(irregular.linear_elevation(comp, meas["x"], np.array([meas["t"]]))[0])
        steps.append({"iteration": it, "focus_x": scene["wave.focus_x"],
                      "focus_t": scene["wave.focus_t"],
                      "focus_amplitude": scene["wave.focus_amplitude"], "measured": meas,
                      "x_error_m": meas["x"] - target["x_f"],
                      "t_error_s": meas["t"] - target["t_f"],
                      "crest_ratio": meas["crest"] / target["A"],
                      "linear_theory_at_measured_focus": theory_at,
                      "simulation": {k: rec[k] for k in ("h5", "wall_time_s", "n_particles",
                                                         "n_steps", "reused")}})
        # One correction step: shift the focus by the measured error, scale the amplitude.
        over = {**over, "wave.focus_x": scene["wave.focus_x"] - steps[-1]["x_error_m"],
                "wave.focus_t": scene["wave.focus_t"] - steps[-1]["t_error_s"],
                "wave.focus_amplitude": scene["wave.focus_amplitude"] / steps[-1]["crest_ratio"]}
    first = steps[0]
    data = {"part": "focused", "target": target, "generation": f"order {scene['wave.order']}",
            "scheme": "seed (the default)", "steps": steps,
            "acceptance": {"x_within_0.25m": abs(first["x_error_m"]) <= 0.25,
                           "t_within_0.1s": abs(first["t_error_s"]) <= 0.1}}
    write_result(EXPERIMENT, args.name, data, scene=scene)
    _plot_focused(args.name, steps, target)


def _plot_focused(name, steps, target) -> None:
    import h5py
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, len(steps), figsize=(6 * len(steps), 4), squeeze=False)
    for a, st in zip(ax[0], steps, strict=True):
        with h5py.File(ROOT / st["simulation"]["h5"], "r") as f:
            t, eta, xs = f["gauges/t"][:], f["gauges/eta"][:], f["gauges/x"][:]
            sc = from_toml(str(f.attrs["scene"]))
        comp = sc.compile().wave.components
        j = int(np.argmin(np.abs(xs - target["x_f"])))
        w = np.abs(t - target["t_f"]) < 8.0
        a.plot(t[w], eta[w, j], label=f"jaxmps, x = {xs[j]:g} m")
        a.plot(t[w], irregular.linear_elevation(comp, float(xs[j]), t[w]), "k--",
               label="linear theory (this signal)")
        a.axvline(target["t_f"], color="0.6")
        a.axhline(target["A"], color="0.6")
        a.set_title(f"iteration {st['iteration']}: crest {st['measured']['crest']:.4f} m at "
                    f"x = {st['measured']['x']:.2f} m, t = {st['measured']['t']:.2f} s")
        a.set_xlabel("t (s)")
        a.set_ylabel("eta (m)")
        a.legend(fontsize=8)
    fig.tight_layout()
    save_figure(EXPERIMENT, name, fig)


BICHROMATIC = {"flume.length": 20.0, "wave.spectrum": "components",
               "wave.components_f": [0.45, 0.6], "wave.components_a": [0.04, 0.04],
               "wave.components_phase": [0.0, 0.0], "wave.ramp_periods": 1.0,
               "particles.spacing": 0.0256, "time.dt": 0.0035, "time.duration": 16.0,
               "gauges.x": [1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0], "output.frame_interval": 4.0}


def _fit_frequencies(t, e, omegas):
    """Least-squares fit in time of a constant and cos/sin at ``omegas``: the complex
    amplitudes C (eta = Re[C exp(i omega t)] = |C| cos(omega t + arg C))."""
    cols = [np.ones_like(t)]
    for w in omegas:
        cols += [np.cos(w * t), -np.sin(w * t)]
    a = np.stack(cols, axis=1)
    coef, *_ = np.linalg.lstsq(a, e, rcond=None)
    return coef[1::2] + 1j * coef[2::2]


def bichromatic(args, overrides) -> None:
    """The bound long wave of a bichromatic pair with first-order generation and with the
    subharmonic correction: per gauge the difference-frequency amplitude (a time least-squares
    fit of the primaries, their sum and double frequencies, the difference frequency and a
    mean, over the window from the ramp plus the slower primary's group travel to the return
    of the long waves released at the absorber), and over the array the split of that
    amplitude into the bound wave (wavenumber k1 - k2) and the free incident long wave (k of
    the difference frequency) by least squares."""
    base = {**BICHROMATIC, **overrides}
    runs = {}
    scenes = {}
    for order in (1, 2):
        scene = load_scene("jonswap", {**base, "wave.order": order,
                                       "wave.second_order": "subharmonic"})
        scenes[f"order{order}"] = scene
        rec = run_or_reuse(scene, ROOT / "runs" / f"{args.name}_order{order}.h5")
        runs[f"order{order}"] = _long_wave_split(scene, rec)
    _bichromatic_tail(args, runs, scenes)


def _long_wave_split(scene, rec) -> dict:
    """One bichromatic run's difference-frequency analysis (see :func:`bichromatic`)."""
    from jaxmps import second_order

    cfg = scene.compile()
    comp = cfg.wave.components
    t, eta, xs = rec["t"], rec["eta"], rec["x"]
    w1, w2 = comp.omega
    k1, k2 = comp.k
    dw, dk = abs(w1 - w2), abs(k1 - k2)
    h = comp.depth
    k_free = second_order.wavenumbers(np.array([dw]), h, comp.g)[0]
    bound = second_order.bound_terms(comp.omega, comp.amp, comp.phase, h, comp.g, "sub")
    a_b, ph_b = float(bound.amplitude[0]), float(bound.phase[0])
    kh = comp.k * h
    cg = 0.5 * comp.omega / comp.k * (1 + 2 * kh / np.sinh(2 * kh))
    x_abs = scene["flume.length"] - scene["absorber.length"]
    c_free = dw / k_free
    t_front = x_abs / float(np.mean(cg))
    per_gauge, cs = [], []
    for j, x in enumerate(xs):
        t0 = scene["wave.ramp_periods"] * (1.0 / comp.f[np.argmax(comp.amp)]) \
            + float(x) / float(cg.min())
        t1 = min(t_front + (x_abs - float(x)) / c_free, float(t[-1]))
        w = (t >= t0) & (t <= t1)
        omegas = [w1, w2, 2 * w1, 2 * w2, w1 + w2, dw]
        fit = _fit_frequencies(t[w], eta[w, j], omegas)
        c = fit[-1]
        cs.append(c)
        # The bound wave of the primaries as measured here (damped on the way): the
        # theory's coefficient times the local amplitudes.
        a_local = a_b * abs(fit[0]) * abs(fit[1]) / (comp.amp[0] * comp.amp[1])
        # theory at x: a_b cos(dw t - dk x + ph_b) = Re[a_b e^{i(ph_b - dk x)} e^{i dw t}]
        per_gauge.append({"x": float(x), "window_s": [float(t0), float(t1)],
                          "long_wave_amplitude": float(abs(c)),
                          "bound_theory_amplitude": a_b,
                          "ratio_to_bound": float(abs(c)) / a_b,
                          "primary_amplitudes": [float(abs(fit[0])), float(abs(fit[1]))],
                          "bound_theory_local_amplitude": float(a_local),
                          "ratio_to_bound_local": float(abs(c)) / float(a_local),
                          "phase_minus_theory_rad": float(np.angle(
                              c / np.exp(1j * (ph_b - dk * float(x)))))})
    cs = np.asarray(cs)
    xa = np.asarray(xs, float)
    # dk is the bound wave's (the sign follows w1 - w2 > 0 with k1 > k2)
    sgn = 1.0 if (w1 - w2) * (k1 - k2) > 0 else -1.0
    # Two waves: the windows end before the long waves released at the absorber are back, so
    # no reflected long wave is fitted (a third, reflected term makes the fit ill-conditioned
    # over this array: condition number 38 against 8).
    a = np.stack([np.exp(-1j * sgn * dk * xa), np.exp(-1j * k_free * xa)], axis=1)
    (b_fit, f_in), *_ = np.linalg.lstsq(a, cs, rcond=None)
    # The free wave left after the bound wave of theory (of the locally measured primaries):
    # one unknown, well conditioned; what the acceptance compares between the two runs.
    b_th = np.array([g["bound_theory_local_amplitude"] for g in per_gauge]) * np.exp(
        1j * (ph_b - sgn * dk * xa))
    (f_resid,), *_ = np.linalg.lstsq(np.exp(-1j * k_free * xa)[:, None], cs - b_th, rcond=None)
    a3 = np.concatenate([a, np.exp(1j * k_free * xa)[:, None]], axis=1)
    (_, _, f_re), *_ = np.linalg.lstsq(a3, cs, rcond=None)
    free_theory = second_order.spurious_free_wave(comp.omega, comp.amp, comp.phase, h,
                                                  comp.g, which="sub",
                                                  paddle="first")
    return {
        "per_gauge": per_gauge,
        "array_fit": {"bound_amplitude": float(abs(b_fit)),
                      "bound_ratio_to_theory": float(abs(b_fit)) / a_b,
                      "free_incident_amplitude": float(abs(f_in)),
                      "condition_number": float(np.linalg.cond(a)),
                      "free_after_bound_theory_amplitude": float(abs(f_resid)),
                      "three_wave_fit_reflected_amplitude": float(abs(f_re)),
                      "three_wave_condition_number": float(np.linalg.cond(a3))},
        "first_order_free_wave_theory_amplitude": float(np.abs(free_theory.amplitude[0])),
        "k_bound": float(dk), "k_free": float(k_free), "omega_difference": float(dw),
        "bound_theory_amplitude": a_b,
        "simulation": {k: rec[k] for k in ("h5", "wall_time_s", "n_particles", "n_steps",
                                           "reused")}}


def _bichromatic_tail(args, runs, scenes) -> None:
    o1, o2 = runs["order1"], runs["order2"]
    at = {g["x"]: g for g in o2["per_gauge"]}
    data = {"part": "bichromatic", "scheme": "seed (the default)", "runs": runs,
            "acceptance": {
                "corrected_long_wave_within_15pct_of_bound_at_2_3_4m": all(
                    abs(at[x]["ratio_to_bound"] - 1.0) <= 0.15 for x in (2.0, 3.0, 4.0)),
                "corrected_long_wave_within_15pct_of_local_bound_at_2_3_4m": all(
                    abs(at[x]["ratio_to_bound_local"] - 1.0) <= 0.15 for x in (2.0, 3.0, 4.0)),
                "free_long_wave_halved": o2["array_fit"]["free_after_bound_theory_amplitude"]
                <= 0.5 * o1["array_fit"]["free_after_bound_theory_amplitude"]}}
    write_result(EXPERIMENT, args.name, data, scene=scenes)


CALIBRATION = {"particles.spacing": 0.04, "time.dt": 0.005, "time.duration": 48.84,
               "wave.repeat_period": 40.0, "gauges.x": [3.0], "output.frame_interval": 0.0}


def calibrate(args, overrides) -> None:
    """Per-band paddle gains at x = 3 m by the ratio iteration and by Gauss-Newton through the
    rollout (forward-mode Jacobian), each from flat unit gains, on the coarse jonswap flume
    (l0 = 0.04 m, 48.84 s: the bands' record is one repeat period, 40 s, from the end of the
    ramp plus the slowest component's travel, and its periodogram, where each component has
    its own bin); the fitted gains confirmed on another seed (wave.seed + 1) against its own
    linear record."""
    import jax.numpy as jnp

    from jaxmps.rollout import make_rollout, size_capacity
    from jaxmps.spectral_calibration import (
        band_edges,
        calibrate_spectrum,
        calibration_scene,
        periodogram_band_energies,
    )
    from jaxmps.step import default_params

    scene = load_scene("jonswap", {**CALIBRATION, **overrides})
    methods = args.methods.split(",")
    results = {}
    for method in methods:
        t0 = time.perf_counter()
        res = calibrate_spectrum(scene, 3.0, method=method, tol=0.05, max_runs=args.max_runs,
                                 truncate=args.truncate, jacobian=args.jacobian,
                                 progress=lambda row, m=method: print(
                                     m, row["run"], f"{row['max_error']:.3f}",
                                     f"{row['wall_s']:.0f} s", flush=True))
        results[method] = {**res.to_dict(), "wall_s": time.perf_counter() - t0}
    data = {"part": "calibrate", "scheme": "seed (the default)", "gauge_x": 3.0,
            "tolerance": 0.05, "methods": results,
            "acceptance": {m: results[m]["converged"] for m in methods}}
    if args.no_confirm:
        write_result(EXPERIMENT, args.name, data, scene=scene)
        return
    # Confirmation: the first converged method's gains (else the first's) on another seed.
    best = next((m for m in methods if results[m]["converged"]), methods[0])
    gains = np.asarray(results[best]["gains"])
    other = scene.replace(wave__seed=scene["wave.seed"] + 1)
    edges = band_edges(other["wave.tp"])
    cal = calibration_scene(other, edges)
    cfg = cal.compile()
    comp = cfg.wave.components
    from jaxmps.analysis import window

    dt_s = cfg.time.sample_interval
    t = np.arange(1, cfg.time.n_samples + 1) * dt_s
    i0 = int(np.searchsorted(t, window(cal, 3.0, float(t[-1]))[0]))
    i1 = i0 + int(round(comp.repeat_period / dt_s))
    p0 = default_params(cfg, jnp.float32)
    t_run = time.perf_counter()
    eta = make_rollout(cal, size_capacity(cal))(p0.replace(
        stroke_gain=jnp.asarray(gains, jnp.float32)))
    e = np.asarray(periodogram_band_energies(eta[i0:i1, 0], dt_s, edges))
    th = np.asarray(periodogram_band_energies(jnp.asarray(irregular.linear_elevation(
        comp, 3.0, t[i0:i1])), dt_s, edges))
    confirm = {"seed": other["wave.seed"], "method_gains": best, "gains": gains.tolist(),
               "ratio": (e / th).tolist(), "max_error": float(np.max(np.abs(e / th - 1.0))),
               "wall_s": time.perf_counter() - t_run}
    data["confirmation"] = confirm
    data["acceptance"]["confirmed_within_5pct"] = confirm["max_error"] <= 0.05
    write_result(EXPERIMENT, args.name, data, scene={"calibration": scene, "confirmation": other})


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--part", required=True,
                   choices=("jonswap", "focused", "bichromatic", "calibrate"))
    p.add_argument("--methods", default="ratio,gauss-newton",
                   help="calibrate: the methods, comma-separated")
    p.add_argument("--max-runs", type=int, default=6, help="calibrate: runs per method")
    p.add_argument("--no-confirm", action="store_true",
                   help="calibrate: skip the confirmation run on another seed")
    p.add_argument("--jacobian", default="diagonal", choices=("full", "diagonal"),
                   help="calibrate: Gauss-Newton's forward-mode Jacobian")
    p.add_argument("--truncate", type=int, default=None,
                   help="calibrate: Gauss-Newton's truncated forward mode (samples)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    p.add_argument("--name", default=None)
    p.add_argument("--correct", action="store_true", help="focused: one correction step")
    p.add_argument("--gains-from", default=None, metavar="NAME",
                   help="jonswap: per-band paddle gains by one ratio step from the stamped "
                        "result NAME's band ratios at --gains-at")
    p.add_argument("--gains-at", default="3.0", metavar="X[,X...]",
                   help="jonswap: the gauges (m) whose band ratios --gains-from averages")
    args = p.parse_args()
    args.name = args.name or args.part
    overrides = dict(parse_override(s) for s in args.set)
    t0 = time.perf_counter()
    {"jonswap": jonswap, "focused": focused, "bichromatic": bichromatic,
     "calibrate": calibrate}[args.part](args, overrides)
    print(f"{args.part}: {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
