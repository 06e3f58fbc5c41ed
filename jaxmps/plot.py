"""Plots of a run's HDF5 file (matplotlib, Agg), one panel per thing the run recorded:

- gauges: elevation (m) against time, with the wave theory dashed in a flume;
- probes: pressure (Pa) against time, with the hydrostatic pressure dashed in a still tank;
- dam break: the surge front Z = x_f / a against T = t sqrt(2 g / a) (a = dam.width, x_f the
  third-largest fluid x, so one detached particle does not count), with the Martin & Moyce
  (1952) data for an a x 2a column;
- the last frame's particles coloured by pressure (Pa).

Owns figure layout only; reads files written by :mod:`jaxmps.io`, complete or not (a killed or
running run shows the chunks up to its last checkpoint).
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

import numpy as np

from jaxmps.config import Config
from jaxmps.io import open_read, valid_lengths
from jaxmps.scene import from_toml

__all__ = ["martin_moyce_front", "plot_file", "surge_front"]


def martin_moyce_front() -> tuple[np.ndarray, np.ndarray]:
    """Martin & Moyce (1952) surge front of an a x 2a column: T (-) and Z = x_f / a (-)."""
    text = resources.files("jaxmps.data").joinpath("martin_moyce_1952.csv").read_text()
    rows = [ln.split(",") for ln in text.splitlines() if ln and not ln.startswith("#")]
    rows = [r for r in rows if r[0] in ("front_table", "front_figure")]
    T = np.array([float(r[2]) for r in rows])
    Z = np.array([float(r[3]) for r in rows])
    order = np.argsort(T)
    return T[order], Z[order]


def surge_front(position: np.ndarray, fluid: np.ndarray) -> np.ndarray:
    """Front position x_f (F,) m of frames ``position`` (F, N, 2): the third-largest fluid x."""
    x = np.sort(position[:, fluid, 0], axis=1)
    return x[:, -min(3, x.shape[1])]


def _is_martin_moyce(cfg: Config) -> bool:
    return abs(cfg.geometry.nominal_depth / cfg.geometry.dam_width - 2.0) < 0.02


def plot_file(path: str | Path, out: str | Path | None = None) -> Path:
    """Write a PNG next to ``path`` (or at ``out``) and return its path.

    Raises ``OSError`` for a file that cannot be read, ``ValueError`` for one with nothing to
    plot, ``KeyError`` for one that is not a jaxmps run file.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path = Path(path)
    out = Path(out) if out is not None else path.with_suffix(".png")
    with open_read(path) as f:
        if "scene" not in f.attrs:
            raise KeyError("not a jaxmps run file (no scene attribute)")
        scene = from_toml(f.attrs["scene"])
        cfg = scene.compile()
        n = valid_lengths(f)
        kind = f["particles/kind"][:]
        fluid = kind == 0
        nf = n.get("frames", 0)
        has_frames = nf > 0
        if has_frames:
            t_frames = f["frames/t"][:nf]
            pos = f["frames/position"][nf - 1]
            pr = f["frames/pressure"][nf - 1]
        front = None
        if scene.type == "dam_break" and nf > 1:
            front = (t_frames, surge_front(f["frames/position"][:nf], fluid))
        gauges = None
        if "gauges" in f and n["gauges"] > 1:
            gauges = (f["gauges/x"][:], f["gauges/t"][: n["gauges"]],
                      f["gauges/eta"][: n["gauges"]])
        probes = None
        if "probes" in f and n["probes"] > 1:
            names = ([b.decode() if isinstance(b, bytes) else str(b)
                      for b in f["probes/names"][:]] if "probes/names" in f else None)
            probes = (f["probes/points"][:], f["probes/t"][: n["probes"]],
                      f["probes/pressure"][: n["probes"]], names)
    from jaxmps.wavemaker import SEA_SIGNALS

    sea = cfg.wavemaker is not None and cfg.wavemaker.signal in SEA_SIGNALS
    solitary = cfg.wave is not None and cfg.wave.solitary is not None
    panels = [p for p, on in (("gauges", gauges is not None),
                              ("spectrum", gauges is not None and sea),
                              ("probes", probes is not None),
                              ("front", front is not None), ("frame", has_frames)) if on]
    if not panels:
        raise ValueError("no frames, gauges or probes to plot")
    fig, axes = plt.subplots(len(panels), 1, figsize=(10, 3.2 * len(panels)), squeeze=False)
    for ax, panel in zip(axes[:, 0], panels, strict=True):
        if panel == "gauges":
            xg, tg, eta = gauges
            for g, x in enumerate(xg):
                line, = ax.plot(tg, eta[:, g], lw=1, label=f"x = {x:g} m")
                if scene.type == "flume":
                    from jaxmps.analysis import theory_elevation, window

                    # The theory is the steady wave train: drawn once its front has arrived
                    # (a sea: once the ramp's transient has passed, analysis.window).
                    arrive = (window(scene, float(x), float(tg[-1]))[0] if sea else
                              -np.inf if solitary else
                              cfg.wave.ramp_time + float(x) / cfg.wave.case.cg)
                    ref = np.where(tg >= arrive, theory_elevation(scene, float(x), tg), np.nan)
                    ax.plot(tg, ref, "--", lw=0.8, color=line.get_color())
            ax.set_xlabel("t (s)")
            ax.set_ylabel("eta (m)")
            what = "gauges"
            if scene.type == "flume":
                what = ("gauges (dashed: linear theory of the components once the ramp's "
                        "transient has passed)" if sea else
                        "gauges (dashed: the first-order solitary wave)" if solitary else
                        "gauges (dashed: Stokes theory from t_ramp + x / c_g)")
            ax.set_title(f"{scene.name}: {what}")
            ax.legend(fontsize=7, ncol=4)
        elif panel == "spectrum":
            from jaxmps import spectral
            from jaxmps.analysis import SEA_SEGMENT_S, window

            xg, tg, eta = gauges
            dt = float(tg[1] - tg[0])
            f_hi = 0.0
            for g, x in enumerate(xg):
                t0, t1 = window(scene, float(x), float(tg[-1]))
                w = tg >= t0
                seg = min(SEA_SEGMENT_S, 0.5 * (t1 - t0))
                if seg <= 4 * dt or w.sum() * dt < 2 * seg:
                    continue
                f, sp = spectral.welch_spectrum(eta[w, g], dt, segment_s=seg)
                ax.plot(f, sp, lw=1, label=f"x = {x:g} m")
                f_hi = max(f_hi, float(f[np.argmax(sp)]) * 3.0)
            fn = cfg.wave.target_spectrum()
            if fn is not None:
                ff = np.linspace(0.01, max(f_hi, 3.0 / cfg.wave.tp), 2000)
                ax.plot(ff, fn(ff), "k--", lw=1.2, label="target")
            if f_hi > 0:
                ax.set_xlim(0, f_hi)
            ax.set_xlabel("f (Hz)")
            ax.set_ylabel("S (m$^2$/Hz)")
            ax.set_title(f"{scene.name}: gauge spectra (Welch) against the target")
            ax.legend(fontsize=7, ncol=4)
        elif panel == "probes":
            pts, tp, p, names = probes
            rho_g = cfg.physics.rho * cfg.physics.g
            for j, (x, z) in enumerate(pts):
                label = f"({x:g}, {z:g}) m"
                if names is not None and names[j] != f"p{j}":  # a body's face probe
                    label = f"{names[j]} {label}"
                line, = ax.plot(tp, p[:, j], lw=1, label=label)
                if scene.type == "tank":
                    ax.axhline(rho_g * max(cfg.geometry.depth - z, 0.0), ls="--", lw=0.8,
                               color=line.get_color())
            ax.set_xlabel("t (s)")
            ax.set_ylabel("pressure (Pa)")
            what = "probes (dashed: hydrostatic)" if scene.type == "tank" else "probes"
            ax.set_title(f"{scene.name}: {what}")
            ax.legend(fontsize=7, ncol=4)
        elif panel == "front":
            a = cfg.geometry.dam_width
            t, xf = front
            ax.plot(t * np.sqrt(2 * cfg.physics.g / a), xf / a, "b-", lw=1.2,
                    label="jaxmps (MPS)")
            if _is_martin_moyce(cfg):
                T, Z = martin_moyce_front()
                near = T <= 1.1 * t[-1] * np.sqrt(2 * cfg.physics.g / a) + 0.2
                ax.plot(T[near], Z[near], "ko", ms=3, label="Martin & Moyce (1952)")
            ax.set_xlabel("T = t sqrt(2 g / a)")
            ax.set_ylabel("Z = x_front / a")
            ax.set_title(f"{scene.name}: surge front (a = {a:g} m)")
            ax.legend(fontsize=8)
        else:
            ax.scatter(pos[~fluid, 0], pos[~fluid, 1], s=1, c="0.6")
            sc = ax.scatter(pos[fluid, 0], pos[fluid, 1], s=2, c=pr[fluid], cmap="viridis")
            fig.colorbar(sc, ax=ax, label="pressure (Pa)")
            ax.set_aspect("equal" if cfg.geometry.nominal_length < 4 * cfg.geometry.wall_height
                          else "auto")
            ax.set_xlabel("x (m)")
            ax.set_ylabel("z (m)")
            ax.set_title(f"{scene.name}: particles at t = {float(t_frames[-1]):.3f} s")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out
