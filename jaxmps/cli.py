"""Command line: ``jaxmps run``, ``jaxmps scenes``, ``jaxmps show``.

Owns argument parsing, error reporting at the edge (one line, exit status 2, before any file is
created) and the end-of-run summary; the work is done by :mod:`jaxmps.simulate`.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

__all__ = ["main"]


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, status 2, no usage dump
        print(f"jaxmps: error: {message}", file=sys.stderr)
        raise SystemExit(2)


def _parser() -> argparse.ArgumentParser:
    p = _Parser(prog="jaxmps", description="Differentiable MPS numerical wave flume.")
    sub = p.add_subparsers(dest="command")
    r = sub.add_parser("run", help="run a scene")
    r.add_argument("scene", nargs="?", default="default",
                   help="built-in scene name or TOML file (default: a coarse stokes2 flume)")
    r.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scene key; the value is a TOML value")
    r.add_argument("--out", default=None, help="HDF5 output file (default: SCENE.h5)")
    r.add_argument("--force", action="store_true", help="overwrite an existing output file")
    r.add_argument("--quiet", action="store_true", help="no progress, only errors")
    sub.add_parser("scenes", help="list the built-in scenes")
    pl = sub.add_parser("plot", help="PNG of a run: gauges against theory, particle snapshot")
    pl.add_argument("file", help="HDF5 file written by jaxmps run")
    pl.add_argument("--out", default=None, help="PNG path (default: FILE.png)")
    s = sub.add_parser("show", help="print the fully resolved scene as TOML with units")
    s.add_argument("scene", nargs="?", default="default")
    s.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE")
    return p


def _resolve(args):
    """The scene of ``args`` with its warnings printed, or None after a one-line error."""
    from jaxmps.scene import SceneError, load_scene, parse_override

    try:
        scene = load_scene(args.scene, dict(parse_override(s) for s in args.sets))
    except SceneError as err:
        print(f"jaxmps: error: {err}", file=sys.stderr)
        return None
    for w in scene.warnings:
        print(f"jaxmps: warning: {w}", file=sys.stderr)
    return scene


def _progress(info: dict) -> None:
    frac = info["fraction"]
    wall = info["wall"]
    eta = wall * (1 - frac) / frac if frac > 0 else float("nan")
    bar = "#" * int(30 * frac)
    sps = info["steps"] / wall if wall > 0 else 0.0
    print(f"\r[{bar:<30}] t = {info['time']:.3f}/{info['duration']:.3f} s  "
          f"{sps:,.0f} steps/s  CG {info['cg_iterations']:.1f}  ETA {eta:,.0f} s ",
          end="", file=sys.stderr, flush=True)


def _run(args) -> int:
    scene = _resolve(args)
    if scene is None:
        return 2
    out = Path(args.out) if args.out else Path(f"{scene.name}.h5")
    if out.exists() and not args.force:
        print(f"jaxmps: error: --out: {str(out)!r} exists (use --force to overwrite)",
              file=sys.stderr)
        return 2
    if out.parent and not out.parent.exists():
        print(f"jaxmps: error: --out: directory {str(out.parent)!r} does not exist",
              file=sys.stderr)
        return 2

    import jax
    import numpy as np

    from jaxmps.simulate import SimulationError, simulate

    if scene["solver.dtype"] == "float64":
        jax.config.update("jax_enable_x64", True)

    try:
        result = simulate(scene, out=out, progress=None if args.quiet else _progress)
    except SimulationError as err:
        if not args.quiet:
            print(file=sys.stderr)
        print(f"jaxmps: simulation failed: {err}", file=sys.stderr)
        return 1
    if args.quiet:
        return 0
    print(file=sys.stderr)
    d = result.diagnostics
    pps = result.n_particles * result.n_steps / max(result.wall_time_s, 1e-9)
    print(f"{scene.name}: {result.n_particles} particles, {result.n_steps} steps, "
          f"{result.wall_time_s:.1f} s wall ({pps:,.0f} particle-steps/s), "
          f"CG {np.mean(d['cg_iterations']):.1f} iterations/step, output {out}")
    if scene.type == "flume" and scene.has_gauges:
        from jaxmps.analysis import score_gauges

        for s in score_gauges(scene, result.gauge_t, result.gauge_eta):
            if s["R"] is None:
                print(f"  gauge x = {s['x']:g} m: {s['note']}")
                continue
            print(f"  gauge x = {s['x']:g} m: H = {s['height']:.4f} m "
                  f"({100 * s['height_error']:+.1f} %), R = {s['R']:.4f}, "
                  f"RMSE = {s['RMSE']:.4f} m vs theory over t = [{s['window'][0]:.1f}, "
                  f"{s['window'][1]:.1f}] s")
    return 0


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    if args.command == "scenes":
        from jaxmps.scene import builtin_scenes

        for name, desc in builtin_scenes().items():
            print(f"{name:12s} {desc}")
        return 0
    if args.command == "show":
        scene = _resolve(args)
        if scene is None:
            return 2
        print(scene.to_toml(units=True), end="")
        return 0
    if args.command == "run":
        return _run(args)
    if args.command == "plot":
        from jaxmps.plot import plot_file

        try:
            png = plot_file(args.file, args.out)
        except (OSError, KeyError, ValueError) as err:
            print(f"jaxmps: error: plot: {args.file!r}: {err}", file=sys.stderr)
            return 2
        print(png)
        return 0
    _parser().print_help()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

