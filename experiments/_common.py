"""Shared helpers of the experiments: the machine description, the provenance stamp, and where
results and figures go.

Every result is written by :func:`write_result` into
``experiments/results/<experiment>/<name>.json`` (one folder per experiment script, named after
it) and stamped with its provenance: ``commit`` (``git describe --always --dirty`` of this
repository), ``date`` (UTC, ISO 8601), ``command`` (what reproduces it, pasted from the
repository root), ``jax_version``, ``jaxlib_version``, ``machine`` and ``scene`` (the full
resolved scene as TOML text, or a dict name -> TOML for an experiment that runs several).
:func:`save_figure` writes the PNG beside the JSON. experiments/README.md indexes the results.

Nothing here touches the simulation: this module owns output paths and the stamp only.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shlex
import subprocess
import sys
import tomllib
from collections.abc import Mapping
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import jax

ROOT = Path(__file__).resolve().parent.parent  # the repository
RESULTS = Path(__file__).resolve().parent / "results"

# The keys write_result adds; a script's own data must not use them.
PROVENANCE_KEYS = ("commit", "commit_at_write", "date", "command", "jax_version",
                   "jaxlib_version", "machine", "scene")


def machine() -> str:
    """A one-line description of the machine and backend the figures come from."""
    return (f"{platform.machine()} {os.cpu_count()} cores, {platform.processor() or 'cpu'}, "
            f"jax {jax.__version__} {jax.default_backend()}, python {sys.version.split()[0]}")


def machine_info() -> dict[str, Any]:
    """The stamp's ``machine``: :func:`machine`'s line, the platform, uname (without the host
    name) and the CPU count."""
    u = platform.uname()
    return {"description": machine(), "platform": platform.platform(),
            "uname": {"system": u.system, "release": u.release, "version": u.version,
                      "machine": u.machine, "processor": u.processor},
            "cpu_count": os.cpu_count(), "backend": jax.default_backend(),
            "devices": [str(d) for d in jax.devices()]}


def git_commit(root: Path = ROOT) -> str:
    """``git describe --always --dirty`` in ``root``; "unknown" where git or the repository is
    missing (a copy of the tree without .git)."""
    try:
        out = subprocess.run(["git", "describe", "--always", "--dirty"], cwd=root,
                             capture_output=True, text=True, timeout=60)
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return out.stdout.strip() if out.returncode == 0 and out.stdout.strip() else "unknown"


def _repo_relative(path: str | os.PathLike) -> str | None:
    p = Path(os.path.abspath(path))
    for candidate in (p, p.resolve()):
        try:
            return candidate.relative_to(ROOT).as_posix()
        except ValueError:
            continue
    return None


def reproducing_command(argv: list[str] | None = None) -> str:
    """The command that reproduces this run, to paste from the repository root: the
    interpreter (relative to the repository when it lives there, e.g. ``.venv/bin/python``,
    else ``python``), the script relative to the repository, then the arguments verbatim."""
    argv = list(sys.argv if argv is None else argv)
    python = _repo_relative(sys.executable) or "python"
    script = (_repo_relative(argv[0]) or argv[0]) if argv else ""
    return shlex.join([python, script, *argv[1:]])


def scene_toml(scene: Any) -> str | dict[str, str]:
    """The stamp's ``scene``: a scene (anything with ``to_toml()``, e.g. :class:`jaxmps.Scene`)
    as its TOML text, TOML text as it is, or a mapping name -> either as a dict name -> TOML."""
    if isinstance(scene, Mapping):
        if not scene:
            raise ValueError("scene: an empty mapping; give name -> scene for every scene run")
        out = {}
        for k, v in scene.items():
            if isinstance(v, Mapping):
                raise TypeError(f"scene[{k!r}]: a scene or its TOML text, not a mapping")
            out[str(k)] = scene_toml(v)
        return out
    if hasattr(scene, "to_toml"):
        return scene.to_toml()
    if isinstance(scene, str):
        try:
            parsed = tomllib.loads(scene)
        except tomllib.TOMLDecodeError as err:
            raise ValueError(f"scene: not TOML text ({err}); pass the resolved scene") from None
        if "type" not in parsed:
            raise ValueError("scene: TOML text without a 'type' key is not a resolved scene "
                             "(a scene name is not enough: pass load_scene(...)'s result)")
        return scene
    raise TypeError(f"scene: expected a Scene, its TOML text or a mapping of them, "
                    f"got {type(scene).__name__}")


_COMMIT_AT_START: str | None = None


def commit_at_start() -> str:
    """The commit when this process first asked (at import of this module): the code that
    ran, where the tree changes while a long run goes on."""
    global _COMMIT_AT_START
    if _COMMIT_AT_START is None:
        _COMMIT_AT_START = git_commit()
    return _COMMIT_AT_START


def provenance(scene: Any, argv: list[str] | None = None) -> dict[str, Any]:
    """The stamp that :func:`write_result` puts on every result (see the module docstring).
    ``commit`` is the commit when the run started; ``commit_at_write`` is added when the tree
    changed before the result was written."""
    import jaxlib

    out = {"commit": commit_at_start(),
           "date": datetime.now(UTC).isoformat(timespec="seconds"),
           "command": reproducing_command(argv), "jax_version": jax.__version__,
           "jaxlib_version": jaxlib.__version__, "machine": machine_info(),
           "scene": scene_toml(scene)}
    now = git_commit()
    if now != out["commit"]:
        out["commit_at_write"] = now
    return out


commit_at_start()


def _check_part(what: str, value: str) -> str:
    if not value or value.startswith(".") or "/" in value or "\\" in value:
        raise ValueError(f"{what}: {value!r} must be a plain file or folder name")
    return value


def result_path(experiment: str, name: str, suffix: str = ".json",
                root: Path | None = None) -> Path:
    """``results/<experiment>/<name><suffix>`` (the folder is created)."""
    base = RESULTS if root is None else Path(root)
    folder = base / _check_part("experiment", experiment)
    folder.mkdir(parents=True, exist_ok=True)
    return folder / f"{_check_part('name', name)}{suffix}"


def write_result(experiment: str, name: str, data: Mapping[str, Any], *, scene: Any,
                 root: Path | None = None) -> Path:
    """Write ``data`` with its provenance stamp to ``results/<experiment>/<name>.json``.

    ``experiment`` is the script's name (``"stokes2_seed"``), ``name`` the result's stem
    (``--name``; a trailing ``.json`` is dropped), ``scene`` the scene that ran (a
    :class:`jaxmps.Scene`) or, for several, a dict name -> scene. ``root`` replaces
    experiments/results (e.g. a device's output folder). ``data`` must not hold the stamp's
    keys (:data:`PROVENANCE_KEYS`): a script's own ``scene`` name goes under ``scene_name``.
    """
    clash = [k for k in PROVENANCE_KEYS if k in data]
    if clash:
        raise ValueError(f"data: {clash} are provenance keys that write_result stamps itself; "
                         "drop them (a scene's name goes under 'scene_name')")
    name = name.removesuffix(".json")
    doc = {**provenance(scene), **data}
    path = result_path(experiment, name, ".json", root)
    path.write_text(json.dumps(doc, indent=2, default=_default) + "\n")
    print(f"wrote {path}")
    return path


def write_refit(path: Path, data: dict[str, Any]) -> Path:
    """Write a refitted result back to ``path``: its own stamp (or its lack of one, for a
    legacy result) is kept, since the run is the same; ``refit`` records the refit's commit,
    date, command and versions."""
    import jaxlib

    data = dict(data)
    data["refit"] = {"commit": git_commit(), "date": datetime.now(UTC).isoformat(
        timespec="seconds"), "command": reproducing_command(), "jax_version": jax.__version__,
        "jaxlib_version": jaxlib.__version__}
    path = Path(path)
    path.write_text(json.dumps(data, indent=2, default=_default) + "\n")
    print(f"wrote {path}")
    return path


def save_figure(experiment: str, name: str, fig, root: Path | None = None) -> Path:
    """Save a matplotlib figure as results/<experiment>/<name>.png (120 dpi), beside the JSON."""
    path = result_path(experiment, name, ".png", root)
    fig.savefig(path, dpi=120)
    print(f"wrote {path}")
    return path


def scene_parser(description: str, name: str, scene: str = "stokes2") -> argparse.ArgumentParser:
    """Arguments shared by the flume experiments: --scene (built-in name or TOML, default
    ``scene``), repeated --set key=value overrides, and --name (the stem of the JSON and PNG in
    results/)."""
    ap = argparse.ArgumentParser(description=description)
    ap.add_argument("--scene", default=scene)
    ap.add_argument("--set", dest="sets", action="append", default=[])
    ap.add_argument("--name", default=name)
    return ap


def _default(obj):
    import numpy as np

    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.floating | np.ndarray):
        return obj.tolist()
    if hasattr(obj, "__array__"):  # a jax array
        return np.asarray(obj).tolist()
    raise TypeError(f"not JSON serialisable: {type(obj)}")
