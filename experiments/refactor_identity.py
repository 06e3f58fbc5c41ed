"""Behaviour kept through a refactor: the default flume's output at a base commit against the
working tree's, dataset by dataset.

Runs ``jaxmps run SCENE --out ...`` twice: once with the package of the base commit (a
``git worktree`` of REV put first on PYTHONPATH, the same interpreter and dependencies) and once
with the working tree's, then compares ``/gauges/eta``, ``/gauges/t``, ``/frames/*`` and every
``/diagnostics/*`` present in both, bit for bit, and reports the largest difference of any that
differ; the working tree's gauges are also scored against theory (the main job's figures).
Writes experiments/results/refactor_identity/NAME.json.

    python experiments/refactor_identity.py [--base c107456] [--scene default] [--name NAME]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import h5py
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import ROOT, write_result  # noqa: E402

from jaxmps import load_scene  # noqa: E402


def run(package_root: Path, scene: str, out: Path) -> float:
    """``jaxmps run`` with the package found first in ``package_root``; wall time (s)."""
    env = {**os.environ, "PYTHONPATH": str(package_root)}
    where = subprocess.run([sys.executable, "-c", "import jaxmps; print(jaxmps.__file__)"],
                           env=env, capture_output=True, text=True, check=True,
                           cwd=out.parent).stdout.strip()
    if not Path(where).resolve().is_relative_to(package_root.resolve()):
        raise SystemExit(f"jaxmps imports from {where}, not from {package_root}")
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-c", "import sys; from jaxmps.cli import main; "
                    "sys.exit(main(sys.argv[1:]))", "run", scene, "--out", str(out),
                    "--quiet", "--force"], check=True, env=env, cwd=out.parent)
    return time.perf_counter() - t0


def compare(a_path: Path, b_path: Path) -> dict:
    out = {}
    with h5py.File(a_path, "r") as a, h5py.File(b_path, "r") as b:
        names = ["gauges/t", "gauges/eta", "frames/t", "frames/position", "frames/velocity",
                 "frames/pressure"]
        names += [f"diagnostics/{k}" for k in a["diagnostics"] if f"diagnostics/{k}" in b]
        for name in names:
            if name not in a or name not in b:
                continue
            x, y = a[name][()], b[name][()]
            same = x.shape == y.shape and x.dtype == y.dtype and np.array_equal(x, y)
            row = {"identical": bool(same), "shape": list(x.shape)}
            if not same and x.shape == y.shape:
                row["max_abs_difference"] = float(np.max(np.abs(x.astype(np.float64)
                                                                - y.astype(np.float64))))
            out[name] = row
        only = sorted(set(b["diagnostics"]) - set(a["diagnostics"]))
    return {"datasets": out, "new_diagnostics": only}


def scores(scene_name: str, path: Path) -> list[dict]:
    """The working tree's run scored per gauge against theory (flume scenes)."""
    from jaxmps.analysis import score_gauges

    scene = load_scene(scene_name)
    if scene.type != "flume":
        return []
    with h5py.File(path, "r") as f:
        return score_gauges(scene, f["gauges/t"][()], f["gauges/eta"][()])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--base", default="c107456", help="the commit before the refactor")
    ap.add_argument("--scene", default="default")
    ap.add_argument("--name", default="default_vs_c107456")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        tree = tmp / "base"
        subprocess.run(["git", "worktree", "add", "--detach", str(tree), args.base], cwd=ROOT,
                       check=True, capture_output=True)
        try:
            wall_base = run(tree, args.scene, tmp / "base.h5")
            wall_now = run(ROOT, args.scene, tmp / "now.h5")
            result = compare(tmp / "base.h5", tmp / "now.h5")
            result["scores_now"] = scores(args.scene, tmp / "now.h5")
        finally:
            subprocess.run(["git", "worktree", "remove", "--force", str(tree)], cwd=ROOT,
                           check=False, capture_output=True)
    changed = [k for k, v in result["datasets"].items() if not v["identical"]]
    result.update({"base": args.base, "scene_name": args.scene, "wall_s_base": wall_base,
                   "wall_s_now": wall_now, "differing": changed})
    for k, v in result["datasets"].items():
        print(f"{k}: {'identical' if v['identical'] else v}")
    write_result("refactor_identity", args.name, result, scene=load_scene(args.scene))


if __name__ == "__main__":
    main()
