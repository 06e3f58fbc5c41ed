"""Plots of a run's HDF5 file (matplotlib, Agg): gauges against theory where the scene has
waves, and a particle snapshot of the last frame coloured by pressure.

Owns figure layout only; reads files written by :mod:`jaxmps.io`.
"""

from __future__ import annotations

from pathlib import Path

import h5py

from jaxmps.scene import from_toml

__all__ = ["plot_file"]


def plot_file(path: str | Path, out: str | Path | None = None) -> Path:
    """Write a PNG next to ``path`` (or at ``out``) and return its path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path = Path(path)
    out = Path(out) if out is not None else path.with_suffix(".png")
    with h5py.File(path, "r") as f:
        scene = from_toml(f.attrs["scene"])
        kind = f["particles/kind"][:]
        has_frames = f["frames/t"].shape[0] > 0
        if has_frames:
            t_frame = float(f["frames/t"][-1])
            pos = f["frames/position"][-1]
            pr = f["frames/pressure"][-1]
        gauges = None
        if "gauges" in f and f["gauges/t"].shape[0] > 1:
            gauges = (f["gauges/x"][:], f["gauges/t"][:], f["gauges/eta"][:])
    rows = (1 if has_frames else 0) + (1 if gauges is not None else 0)
    if rows == 0:
        raise ValueError(f"{path}: no frames and no gauges to plot")
    fig, axes = plt.subplots(rows, 1, figsize=(10, 3.2 * rows), squeeze=False)
    ax_i = 0
    if gauges is not None:
        ax = axes[ax_i, 0]
        ax_i += 1
        xg, tg, eta = gauges
        for g, x in enumerate(xg):
            line, = ax.plot(tg, eta[:, g], lw=1, label=f"x = {x:g} m")
            if scene.type == "flume":
                from jaxmps.analysis import theory_elevation

                ax.plot(tg, theory_elevation(scene, float(x), tg), "--", lw=0.8,
                        color=line.get_color())
        ax.set_xlabel("t (s)")
        ax.set_ylabel("eta (m)")
        title = "gauges (dashed: Stokes theory)" if scene.type == "flume" else "gauges"
        ax.set_title(f"{scene.name}: {title}")
        ax.legend(fontsize=7, ncol=4)
    if has_frames:
        ax = axes[ax_i, 0]
        fluid = kind == 0
        ax.scatter(pos[~fluid, 0], pos[~fluid, 1], s=1, c="0.6")
        sc = ax.scatter(pos[fluid, 0], pos[fluid, 1], s=2, c=pr[fluid], cmap="viridis")
        fig.colorbar(sc, ax=ax, label="pressure (Pa)")
        ax.set_aspect("equal" if scene.inner_length < 4 * scene.wall_height else "auto")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("z (m)")
        ax.set_title(f"{scene.name}: particles at t = {t_frame:.3f} s")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out
