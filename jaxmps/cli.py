"""Command line: ``jaxmps run``, ``jaxmps scenes``, ``jaxmps show``, ``jaxmps plot``,
``jaxmps calibrate``.

Owns argument parsing, error reporting at the edge (one line on stderr, exit status 2, before
any file is created or changed), warnings as one ``jaxmps: warning: ...`` line on stderr, the
progress bar and the end-of-run summary; must not do the work itself: runs are
:mod:`jaxmps.simulate`'s, calibrations :mod:`jaxmps.calibrate`'s. Exit status: 0 success, 1 a
simulation that failed (blew up) or a calibration that did not converge, 2 bad input or misuse,
130 interrupted (Ctrl-C; the file keeps a checkpoint to ``--resume`` from).

Each subcommand is an ``_add_<name>(subparsers)`` function that declares its arguments and sets
``func``, the function that runs it; adding a subcommand is one more such function in
:data:`SUBCOMMANDS`.
"""

from __future__ import annotations

import argparse
import contextlib
import sys
import warnings
from pathlib import Path
from typing import Any

__all__ = ["main"]


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, status 2, no usage dump
        print(f"jaxmps: error: {message}", file=sys.stderr)
        raise SystemExit(2)


def _fail(message: str) -> int:
    """Print one error line (newlines folded) and return exit status 2."""
    print(f"jaxmps: error: {' '.join(str(message).split())}", file=sys.stderr)
    return 2


def _add_run(sub) -> None:
    r = sub.add_parser("run", help="run a scene (or --resume a stopped run)")
    r.add_argument("scene", nargs="?", default=None,
                   help="built-in scene name or TOML file (default: 'default', a coarse stokes2 "
                        "flume; with --resume: the file's scene)")
    r.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scene key; the value is a TOML value")
    r.add_argument("--out", default=None, help="HDF5 output file (default: NAME.h5)")
    r.add_argument("--force", action="store_true", help="overwrite an existing output file")
    r.add_argument("--resume", action="store_true",
                   help="continue the stopped run in --out (or NAME.h5) from its last checkpoint")
    r.add_argument("--quiet", action="store_true",
                   help="no progress bar and no summary (warnings and errors still on stderr)")
    r.set_defaults(func=_run)


def _add_scenes(sub) -> None:
    s = sub.add_parser("scenes", help="list the built-in scenes")
    s.set_defaults(func=_scenes)


def _add_show(sub) -> None:
    s = sub.add_parser("show", help="print the fully resolved scene as TOML with units, or "
                                    "--keys: every scene key as a Markdown table")
    s.add_argument("scene", nargs="?", default="default")
    s.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE")
    s.add_argument("--keys", action="store_true",
                   help="print the table of all scene keys (unit, default, allowed, meaning)")
    s.set_defaults(func=_show)


def _add_calibrate(sub) -> None:
    c = sub.add_parser("calibrate", help="fit the paddle stroke to a target wave height")
    c.add_argument("scene", nargs="?", default="small_flume",
                   help="built-in scene name or TOML file (default: small_flume)")
    c.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scene key; the value is a TOML value")
    c.add_argument("--gauge", type=float, default=None,
                   help="gauge x (m) whose wave height is fitted (default: the first gauge)")
    c.add_argument("--target-height", type=float, default=None,
                   help="target wave height (m; default: the scene's wave.height)")
    c.add_argument("--start-gain", type=float, default=1.0, help="initial stroke_gain")
    c.add_argument("--iterations", type=int, default=10, help="at most this many updates")
    c.add_argument("--tol", type=float, default=0.005,
                   help="stop when |H / target - 1| <= tol")
    c.add_argument("--members", type=int, default=1,
                   help="fit the mean height of this many vmapped runs at gains spread by "
                        "--spread about the fitted one (one run's height is a draw)")
    c.add_argument("--spread", type=float, default=0.05,
                   help="relative gain spread of the members, in log (default 0.05)")
    c.add_argument("--out", default=None, help="JSON file for the history")
    c.add_argument("--force", action="store_true", help="overwrite an existing --out file")
    c.add_argument("--quiet", action="store_true", help="print only the result")
    c.set_defaults(func=_calibrate)


def _calibrate(args) -> int:
    """``jaxmps calibrate``: every check before any work, each a one-line error (status 2);
    status 1 when the fit did not converge."""

    scene, status = _load(args.scene, args.sets)
    if scene is None:
        return status
    cfg = scene.compile()
    if cfg.type != "flume" or cfg.wavemaker is None:
        return _fail(f"scene: {scene.name!r} has no wavemaker; calibrate needs a flume scene")
    if cfg.gauges is None:
        return _fail(f"gauges.x: scene {scene.name!r} has no gauges; calibrate needs one")
    xs = list(cfg.gauges.x)
    gauge = xs[0] if args.gauge is None else args.gauge
    if not any(abs(gauge - x) < 1e-9 for x in xs):
        return _fail(f"--gauge: {gauge!r} is not a gauge of the scene; allowed: one of "
                     f"gauges.x = {xs!r} (m)")
    for name, v, ok, allowed in (
            ("--start-gain", args.start_gain, args.start_gain > 0, "> 0"),
            ("--iterations", args.iterations, args.iterations >= 1, ">= 1"),
            ("--tol", args.tol, 0 < args.tol < 1, "in (0, 1)"),
            ("--members", args.members, args.members >= 1, "an integer >= 1"),
            ("--spread", args.spread, 0 <= args.spread <= 0.1, "in [0, 0.1]"),
            ("--target-height", args.target_height,
             args.target_height is None or args.target_height > 0, "> 0 m")):
        if not ok:
            return _fail(f"{name}: {v!r}; allowed: {allowed}")
    out, problem = _json_out(args)
    if problem:
        return _fail(problem)
    import jax  # only once the input is known good

    from jaxmps.calibrate import calibrate_stroke
    from jaxmps.estimators import height_window

    try:
        height_window(cfg, gauge)
    except ValueError as err:
        return _fail(err)
    _warn(scene)
    if cfg.solver.dtype == "float64":
        jax.config.update("jax_enable_x64", True)
    target = cfg.wave.height if args.target_height is None else args.target_height

    def show(row: dict) -> None:
        if args.quiet:
            return
        a = row["aux"]
        note = "" if row.get("accepted", True) else "  rejected: loss rose, step halved"
        se = f" +- {100 * a['height_se']:.2f}" if args.members > 1 else ""
        print(f"iteration {row['iteration']:2d}: stroke_gain = "
              f"{row['params']['stroke_gain']:.5f}  H = {a['height']:.5f} m "
              f"({100 * a['height_error']:+.2f}{se} %)  loss = {row['loss']:.3e}  "
              f"|grad| = {row['grad_norm']:.3e}  ({row['wall_s']:.1f} s){note}", flush=True)

    with _warnings_as_lines():
        res = calibrate_stroke(scene, gauge, target, start_gain=args.start_gain,
                               iterations=args.iterations, tol=args.tol, progress=show,
                               members=args.members, spread=args.spread)
    last = [r for r in res.history if r.get("accepted", True)][-1]  # the fitted point
    n_it = res.history[-1]["iteration"]
    status = (f"converged in {n_it} iterations" if res.converged
              else f"not converged after {n_it} iterations")
    print(f"{scene.name}: stroke_gain = {float(res.params.stroke_gain):.5f} gives "
          f"H = {last['aux']['height']:.5f} m at x = {gauge:g} m (target {target:g} m, "
          f"{100 * last['aux']['height_error']:+.2f} %): {status}")
    if out is not None:
        doc = {"scene": scene.name, "gauge_x": gauge, "target_height": target,
               "tol": args.tol, "start_gain": args.start_gain, "members": args.members,
               "spread": args.spread, **res.to_dict()}
        _write_json(out, doc)
    return 0 if res.converged else 1


def _json_out(args) -> tuple[Path | None, str | None]:
    """The ``--out`` JSON path of a calibration (None: none asked for) and the one-line problem
    with it, if any: it exists without ``--force``, or its directory does not exist."""
    out = Path(args.out) if args.out else None
    if out is not None and out.exists() and not args.force:
        return out, f"--out: {str(out)!r} exists (use --force to overwrite)"
    if out is not None and not out.parent.exists():
        return out, f"--out: directory {str(out.parent)!r} does not exist"
    return out, None


def _write_json(out: Path, doc: dict) -> None:
    """Write ``doc`` to ``out`` through a temporary file: never a half-written file."""
    import json

    tmp = out.with_name(out.name + ".tmp")
    tmp.write_text(json.dumps(doc, indent=2) + "\n")
    tmp.replace(out)


def _add_calibrate_spectrum(sub) -> None:
    c = sub.add_parser("calibrate-spectrum",
                       help="fit per-band paddle gains so a gauge's spectrum meets its target")
    c.add_argument("scene", nargs="?", default="jonswap",
                   help="built-in scene name or TOML file with wavemaker.signal = 'irregular' "
                        "(default: jonswap)")
    c.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scene key; the value is a TOML value")
    c.add_argument("--gauge", type=float, default=None,
                   help="gauge x (m) whose spectrum is fitted (default: the first gauge)")
    c.add_argument("--method", default="ratio", choices=("ratio", "gauss-newton"),
                   help="ratio: the laboratory's iteration, one run each (default); "
                        "gauss-newton: forward-mode Jacobian through the rollout")
    c.add_argument("--runs", type=int, default=6, help="at most this many runs")
    c.add_argument("--tol", type=float, default=0.05,
                   help="stop when every band's variance is within tol of its target")
    c.add_argument("--out", default=None, help="JSON file for the history")
    c.add_argument("--force", action="store_true", help="overwrite an existing --out file")
    c.add_argument("--quiet", action="store_true", help="print only the result")
    c.set_defaults(func=_calibrate_spectrum)


def _calibrate_spectrum(args) -> int:
    """``jaxmps calibrate-spectrum``: every check before any work (status 2); prints the
    fitted gains as the --set overrides that apply them; status 1 when not converged."""

    scene, status = _load(args.scene, args.sets)
    if scene is None:
        return status
    cfg = scene.compile()
    signal = cfg.wavemaker.signal if cfg.wavemaker is not None else None
    if signal != "irregular":
        return _fail(f"wavemaker.signal: {signal!r} in scene {scene.name!r}; "
                     "calibrate-spectrum needs 'irregular'")
    xs = list(cfg.gauges.x) if cfg.gauges is not None else []
    if not xs:
        return _fail(f"gauges.x: scene {scene.name!r} has no gauges; calibrate-spectrum needs one")
    gauge = xs[0] if args.gauge is None else args.gauge
    if not any(abs(gauge - x) < 1e-9 for x in xs):
        return _fail(f"--gauge: {gauge!r} is not a gauge of the scene; allowed: one of "
                     f"gauges.x = {xs!r} (m)")
    for name, v, ok, allowed in (("--runs", args.runs, args.runs >= 1, ">= 1"),
                                 ("--tol", args.tol, 0 < args.tol < 1, "in (0, 1)")):
        if not ok:
            return _fail(f"{name}: {v!r}; allowed: {allowed}")
    out, problem = _json_out(args)
    if problem:
        return _fail(problem)
    from jaxmps.spectral_calibration import calibrate_spectrum, record_window

    try:
        record_window(scene, gauge)
    except ValueError as err:
        return _fail(err)

    def show(row: dict) -> None:
        if not args.quiet:
            ratios = " ".join(f"{r:.3f}" for r in row["ratio"])
            print(f"run {row['run']}: max |E/E_target - 1| = {row['max_error']:.3f}, "
                  f"band ratios {ratios} ({row['wall_s']:.0f} s)", flush=True)

    try:
        with _warnings_as_lines():
            _warn(scene)
            res = calibrate_spectrum(scene, gauge, method=args.method, tol=args.tol,
                                     max_runs=args.runs, progress=show)
    except ValueError as err:
        return _fail(err)
    nodes = "[" + ", ".join(f"{x:.6g}" for x in res.nodes) + "]"
    gains = "[" + ", ".join(f"{g:.5f}" for g in res.gains) + "]"
    state = "converged" if res.converged else "not converged"
    print(f"{scene.name}: {state} in {len(res.history)} runs at x = {gauge:g} m "
          f"(max error {res.history[-1]['max_error']:.3f}, tol {args.tol:g}); apply with "
          f"--set 'wave.gain_f={nodes}' --set 'wave.gain={gains}'")
    if out is not None:
        doc = {"scene": scene.name, "gauge_x": gauge, "tol": args.tol, **res.to_dict()}
        _write_json(out, doc)
    return 0 if res.converged else 1


def _add_plot(sub) -> None:
    p = sub.add_parser("plot", help="PNG of a run: gauges against theory, particle snapshot")
    p.add_argument("file", help="HDF5 file written by jaxmps run")
    p.add_argument("--out", default=None, help="PNG path (default: FILE.png)")
    p.set_defaults(func=_plot)


SUBCOMMANDS = [_add_run, _add_scenes, _add_show, _add_plot, _add_calibrate,
               _add_calibrate_spectrum]
"""Subcommand declarations, in help order."""


def _parser() -> argparse.ArgumentParser:
    p = _Parser(prog="jaxmps", description="Differentiable MPS numerical wave flume.")
    sub = p.add_subparsers(dest="command")
    for add in SUBCOMMANDS:
        add(sub)
    return p


def _load(scene_arg: str, sets: list[str]):
    """(scene, None) or (None, exit status) after a one-line error; warnings are the caller's
    to print, once every check has passed."""
    from jaxmps.scene import SceneError, load_scene, parse_override

    try:
        overrides: dict[str, Any] = {}
        for text in sets:
            key, value = parse_override(text)
            overrides[key] = value
        return load_scene(scene_arg, overrides), None
    except SceneError as err:
        return None, _fail(err)


def _warn_line(message) -> None:
    """One ``jaxmps: warning: ...`` line on stderr (newlines folded), above a progress bar."""
    from tqdm import tqdm

    tqdm.write(f"jaxmps: warning: {' '.join(str(message).split())}", file=sys.stderr)


def _warn(scene) -> None:
    for w in scene.warnings:
        _warn_line(w)


@contextlib.contextmanager
def _warnings_as_lines():
    """Within: every :class:`~jaxmps.pressure.SolverWarning` (a pressure solve that stopped at
    ``solver.cg_maxiter``) reaches stderr as one ``jaxmps: warning: ...`` line, however often
    it is raised; other warnings are shown as usual."""
    from jaxmps.pressure import SolverWarning

    with warnings.catch_warnings():
        shown = warnings.showwarning

        def show(message, category, filename, lineno, file=None, line=None):
            if issubclass(category, SolverWarning):
                _warn_line(message)
            else:
                shown(message, category, filename, lineno, file, line)

        warnings.simplefilter("always", SolverWarning)
        warnings.showwarning = show
        yield


class _Progress:
    """tqdm bar on stderr: steps, simulated time, steps/s, ETA and the CG iterations."""

    def __init__(self, name: str, duration: float, total: int, start: int = 0):
        from tqdm import tqdm

        self.duration = duration
        self.bar = tqdm(total=total, initial=start, desc=name, unit=" steps", file=sys.stderr,
                        dynamic_ncols=True, mininterval=0.0,
                        bar_format="{desc}: {percentage:3.0f}%|{bar}| {n_fmt}/{total_fmt} steps"
                                   " [{elapsed}<{remaining}, {rate_fmt}]{postfix}")
        self.bar.set_postfix_str("compiling")

    def __call__(self, info: dict[str, Any]) -> None:
        self.bar.total = info["end_step"]
        self.bar.set_postfix_str(f"t = {info['time']:.3f}/{info['duration']:.3f} s, "
                                 f"CG {info['cg_iterations']:.1f}", refresh=False)
        self.bar.update(info["steps"] - self.bar.n)

    def close(self) -> None:
        self.bar.close()


def _output_problem(out: Path, force: bool) -> str | None:
    """Why ``out`` cannot be written (one line), or None."""
    from jaxmps.io import writer_alive

    if out.suffix == ".xmf":
        return f"--out: {str(out)!r} is the name of its own XDMF sidecar; use a .h5 name"
    if out.is_dir():
        return f"--out: {str(out)!r} is a directory"
    if not out.parent.exists():
        return f"--out: directory {str(out.parent)!r} does not exist"
    if out.exists() and not force:
        return f"--out: {str(out)!r} exists (use --force to overwrite, --resume to continue it)"
    if out.exists() and writer_alive(out):
        return f"--out: {str(out)!r} is being written by another process"
    return None


def _run(args) -> int:
    if args.resume:
        return _resume(args)
    scene, status = _load(args.scene or "default", args.sets)
    if scene is None:
        return status
    out = Path(args.out) if args.out else Path(f"{scene.name}.h5")
    problem = _output_problem(out, args.force)
    if problem:
        return _fail(problem)
    _warn(scene)
    return _execute(args, scene, out, resume=False)


def _resume(args) -> int:
    """``run --resume``: every check before the file is touched, each a one-line error."""
    from jaxmps.io import OutputError, inspect
    from jaxmps.scene import SceneError, from_toml

    if args.force:
        return _fail("--resume continues a file and --force starts it again: give one of them")
    if args.out:
        out = Path(args.out)
    elif args.scene:
        scene, status = _load(args.scene, [])
        if scene is None:
            return status
        out = Path(f"{scene.name}.h5")
    else:
        return _fail("--resume needs the run's file: --out FILE.h5 (or the SCENE it was run "
                     "from)")
    try:
        info = inspect(out)
    except OutputError as err:
        return _fail(f"--resume: {err}")
    if info.complete:
        return _fail(f"--resume: {str(out)!r} holds a complete run ({info.n_steps} steps); "
                     "nothing to resume")
    if info.checkpoint_step is None:
        return _fail(f"--resume: {str(out)!r} has no checkpoint (it stopped before its first "
                     "chunk ended); start it again with --force")
    try:
        stored = from_toml(info.scene_toml)
    except SceneError as err:
        return _fail(f"--resume: the scene stored in {str(out)!r} is not valid: {err}")
    if args.scene is not None or args.sets:
        given, status = _load(args.scene, args.sets) if args.scene else _with_sets(stored,
                                                                                 args.sets)
        if given is None:
            return status
        from jaxmps.scene import SCHEMA

        diff = [k for k in SCHEMA if given.values.get(k) != stored.values.get(k)]
        if diff:
            k = diff[0]
            return _fail(f"--resume: {k} = {given.values.get(k)!r} differs from the scene stored "
                         f"in {str(out)!r} ({k} = {stored.values.get(k)!r}); a resumed run keeps "
                         "its file's scene")
    _warn(stored)
    return _execute(args, stored, out, resume=True, start=info.checkpoint_step,
                    start_time=info.checkpoint_time)


def _with_sets(scene, sets: list[str]):
    """The stored scene with ``--set`` overrides applied, or (None, status)."""
    from jaxmps.scene import SceneError, parse_override, resolve

    try:
        values = dict(scene.values)
        for text in sets:
            key, value = parse_override(text)
            values[key] = value
        return resolve(values), None
    except SceneError as err:
        return None, _fail(err)


def _execute(args, scene, out: Path, resume: bool, start: int = 0,
             start_time: float | None = None) -> int:
    import jax
    import numpy as np

    from jaxmps.io import OutputError
    from jaxmps.scene import beach_attributes
    from jaxmps.simulate import SimulationError, simulate
    from jaxmps.simulate import resume as resume_run

    cfg = scene.compile()
    if cfg.solver.dtype == "float64":
        jax.config.update("jax_enable_x64", True)
    bar = None
    if not args.quiet:
        bar = _Progress(scene.name, cfg.time.duration, cfg.time.n_steps, start)
    try:
        with _warnings_as_lines():
            if resume:
                result = resume_run(out, progress=bar)
            else:
                result = simulate(scene, out=out, progress=bar)
    except OutputError as err:
        if bar is not None:
            bar.close()
        return _fail(err)
    except SimulationError as err:
        if bar is not None:
            bar.close()
        print(f"jaxmps: simulation failed: {' '.join(str(err).split())}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        if bar is not None:
            bar.close()
        print(f"jaxmps: interrupted; {out} keeps every finished chunk: continue with "
              f"`jaxmps run --resume --out {out}`", file=sys.stderr)
        return 130
    if bar is not None:
        bar.close()
    if args.quiet:
        return 0
    d = result.diagnostics
    pps = result.n_particles * result.n_steps / max(result.wall_time_s, 1e-9)
    cg = np.mean(d["cg_iterations"]) if len(d.get("cg_iterations", ())) else float("nan")
    again = f" (resumed at t = {start_time:.3f} s)" if resume else ""
    bad_cg = (f", {result.cg_nonconverged} CG solve(s) not converged (solver.cg_maxiter = "
              f"{cfg.solver.cg_maxiter})" if result.cg_nonconverged else "")
    print(f"{scene.name}: {result.n_particles} particles, {result.n_steps} steps{again}, "
          f"{result.wall_time_s:.1f} s wall ({pps:,.0f} particle-steps/s), "
          f"CG {cg:.1f} iterations/step, output {out}{bad_cg}")
    if scene.type == "flume" and scene.has_gauges and len(result.gauge_t):
        if "benchmark_t0" in beach_attributes(scene.values):  # a solitary wave on a beach
            print("  gauges on a beach: the constant-depth solitary theory does not apply "
                  "(the wave shoals); records in the output file")
        else:
            _print_scores(scene, result.gauge_t, result.gauge_eta)
    if "runup" in result.observables:
        _print_runup(scene, *result.observables["runup"])
    return 0


def _print_runup(scene, t, value) -> None:
    """The largest run-up of the run (and, on a beach, the benchmark's time base)."""
    import numpy as np

    from jaxmps.scene import beach_attributes

    i = int(np.argmax(value[:, 0]))
    d = scene.compile().geometry.depth
    a = beach_attributes(scene.values)
    when = f"t = {t[i]:.3f} s"
    if "benchmark_t0" in a:
        when += f" (t/T = {(t[i] - a['benchmark_t0']) / a['benchmark_T']:.1f} from benchmark_t0"
        when += f" = {a['benchmark_t0']:.3f} s, T = {a['benchmark_T']:.4f} s)"
    print(f"  run-up: largest R = {value[i, 0]:.4f} m above the still water (R/d = "
          f"{value[i, 0] / d:.3f}) at x = {value[i, 1]:.3f} m, {when}")
    if "shoreline_x" in a:
        print(f"  initial shoreline x = {a['shoreline_x']:.4f} m (attribute shoreline_x)")


def _print_scores(scene, t, eta) -> None:
    """Per gauge: wave height, R and RMSE against theory over its window, or why not."""
    from jaxmps.analysis import score_gauges, window
    from jaxmps.wavemaker import SEA_SIGNALS, SOLITARY

    cfg = scene.compile()
    if cfg.wavemaker.signal in SEA_SIGNALS:
        _print_sea(scene, t, eta)
        return
    if cfg.wavemaker.signal == SOLITARY:
        _print_solitary(cfg, t, eta)
        return
    period = cfg.wave.period
    t_end = float(t[-1])
    for g, x in enumerate(cfg.gauges.x if cfg.gauges is not None else ()):
        t0, _ = window(scene, x, t_end)
        if t_end - t0 < period:  # analysis.score_gauges needs one period in the window
            print(f"  gauge x = {x:g} m: not scored: the record ends at t = {t_end:.2f} s, the "
                  f"window (ramp, travel, 2 T) starts at t = {t0:.2f} s and needs one period")
            continue
        s = score_gauges(scene.replace(gauges__x=[x]), t, eta[:, [g]])[0]
        if s["R"] is None:
            print(f"  gauge x = {x:g} m: {s['note']}")
            continue
        print(f"  gauge x = {s['x']:g} m: H = {s['height']:.4f} m "
              f"({100 * s['height_error']:+.1f} %), R = {s['R']:.4f}, "
              f"RMSE = {s['RMSE']:.4f} m vs theory over t = [{s['window'][0]:.1f}, "
              f"{s['window'][1]:.1f}] s")


def _print_solitary(cfg, t, eta) -> None:
    """Per gauge of a solitary wave: the crest's arrival and height against the first-order
    theory (jaxmps.solitary), and the celerity fitted through the pulse centres
    (:func:`jaxmps.solitary.pulse`, the arrival of the whole pulse) and through the crests."""
    import numpy as np

    from jaxmps.solitary import crests

    wave = cfg.wave.solitary
    out = crests(wave, cfg.gauges.x, np.asarray(t), np.asarray(eta))
    for r in out["gauges"]:
        if r["t_crest"] is None:
            print(f"  gauge x = {r['x']:g} m: {r['note']}")
            continue
        print(f"  gauge x = {r['x']:g} m: crest {r['height']:.4f} m "
              f"({100 * r['height_error']:+.1f} % of H = {wave.height:g} m) at t = "
              f"{r['t_crest']:.3f} s (theory {r['t_theory']:.3f} s)"
              + (f", pulse centre {r['t_pulse']:.3f} s" if r["t_pulse"] is not None else ""))
    for key, what in (("fit_pulse", "pulse centres"), ("fit", "crests")):
        f = out[key]
        if f is not None:
            print(f"  celerity fitted through {f['gauges']} {what}: {f['celerity']:.4f} m/s "
                  f"({100 * f['celerity_error']:+.2f} % against sqrt(g (h + H)) = "
                  f"{wave.c:.4f} m/s)")


def _print_sea(scene, t, eta) -> None:
    """Per gauge of an irregular, focused or file signal: Hm0, Tp and R against the linear
    theory of its components, or why not."""
    from jaxmps.analysis import score_sea

    for s in score_sea(scene, t, eta):
        if s["Hm0"] is None:
            print(f"  gauge x = {s['x']:g} m: not scored: {s['note']}, the window starts at "
                  f"t = {s['window'][0]:.2f} s and the record ends at {s['window'][1]:.2f} s")
            continue
        err = (f" ({100 * s['Hm0_error']:+.1f} % against wave.hm0)" if "Hm0_error" in s
               else "")
        theory = (f", R = {s['R']:.4f}, RMSE = {s['RMSE']:.4f} m vs linear theory"
                  if "R" in s else "")
        print(f"  gauge x = {s['x']:g} m: Hm0 = {s['Hm0']:.4f} m{err}, Tp = {s['Tp']:.3f} s"
              f"{theory} over t = [{s['window'][0]:.1f}, {s['window'][1]:.1f}] s")


def _scenes(args) -> int:
    from jaxmps.scene import builtin_scenes

    for name, desc in builtin_scenes().items():
        print(f"{name:12s} {desc}")
    return 0


def _show(args) -> int:
    if args.keys:
        from jaxmps.scene import keys_markdown

        print(keys_markdown(), end="")
        return 0
    scene, status = _load(args.scene, args.sets)
    if scene is None:
        return status
    _warn(scene)
    print(scene.to_toml(units=True), end="")
    return 0


def _plot(args) -> int:
    from jaxmps.plot import plot_file

    try:
        png = plot_file(args.file, args.out)
    except (OSError, KeyError, ValueError) as err:
        return _fail(f"plot: {args.file!r}: {err}")
    print(png)
    return 0


def main(argv: list[str] | None = None) -> int:
    """Run the command line with ``argv`` (default ``sys.argv[1:]``); returns the exit status."""
    parser = _parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 0
    return args.func(args)


if __name__ == "__main__":
    raise SystemExit(main())
