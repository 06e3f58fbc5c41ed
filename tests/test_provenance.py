"""Provenance of the experiments' results (fast: reads files, runs no simulation).

- Every ``experiments/results/...`` path that README.md or docs/*.md quotes exists.
- Every result JSON that README.md or docs/*.md quote carries the stamp of
  ``experiments/_common.py``'s ``write_result`` (commit, date, command, jax and jaxlib versions,
  machine, resolved scene); no exception: a legacy (unstamped) or superseded-and-unstamped
  result is not quoted there, only listed in experiments/README.md. A quote is any mention of a
  result JSON: its path (``experiments/results/<script>/<name>.json``, a link), its short form
  (``<script>/<name>.json``), its bare file name, or a glob of names (``linear_decay_*.json``).
- experiments/README.md lists every JSON under experiments/results/ (and nothing else), each
  with a status that starts with current, legacy or superseded; "current" means stamped, and a
  stamped result is not listed as legacy.
- The stamp itself: ``write_result`` and ``save_figure`` into a temporary results root.
"""

from __future__ import annotations

import fnmatch
import importlib.util
import json
import os
import re
import shlex
import subprocess
import sys
import tomllib
from datetime import UTC, datetime, timedelta
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "experiments" / "results"
INDEX = ROOT / "experiments" / "README.md"
STAMP = ("commit", "date", "command", "jax_version", "jaxlib_version", "machine", "scene")

QUOTE = re.compile(r"experiments/results/[\w.\-/]+?\.json")
FIGURE = re.compile(r"experiments/results/[\w.\-/]+?\.png")
NAMED = re.compile(r"[\w.\-/*]+\.json")
INDEX_LINK = re.compile(r"\]\((results/[\w.\-/]+?\.(?:json|png))\)")


def _paragraphs(path: Path) -> list[str]:
    return re.split(r"\n\s*\n", path.read_text())


def _quotes(paths: list[Path], pattern: re.Pattern = QUOTE) -> list[tuple[str, str, str]]:
    """(quoted path, paragraph, file) for every quote in ``paths``."""
    out = []
    for p in paths:
        for par in _paragraphs(p):
            for q in pattern.findall(par):
                out.append((q, par, p.relative_to(ROOT).as_posix()))
    return out


def _docs() -> list[Path]:
    return sorted((ROOT / "docs").glob("*.md"))


def _stamped(path: str) -> bool:
    doc = json.loads((ROOT / path).read_text())
    return all(doc.get(k) not in (None, "", {}, []) for k in STAMP)


def _index() -> dict[str, str]:
    """JSON path (from the repository root) -> status, from experiments/README.md's tables."""
    out = {}
    for line in INDEX.read_text().splitlines():
        if not line.startswith("|"):
            continue
        links = [m for m in INDEX_LINK.findall(line.split("|")[1]) if m.endswith(".json")]
        if not links:
            continue
        cells = [c.strip() for c in re.split(r"(?<!\\)\|", line.strip().strip("|"))]
        assert len(links) == 1, f"experiments/README.md: one JSON per row: {line[:120]}"
        out[f"experiments/{links[0]}"] = cells[-1]
    return out


README_QUOTES = _quotes([ROOT / "README.md"])
DOCS_QUOTES = _quotes(_docs())


def test_the_documents_quote_results_at_all():
    assert README_QUOTES and DOCS_QUOTES and _docs()


@pytest.mark.parametrize("path", sorted({q for q, _, _ in README_QUOTES + DOCS_QUOTES}
                                        | {q for q, _, _ in _quotes([ROOT / "README.md",
                                                                     *_docs()], FIGURE)}))
def test_every_quoted_result_exists(path):
    assert (ROOT / path).is_file(), f"{path} is quoted but does not exist (moved or renamed?)"


def _named(text: str) -> set[str]:
    """Every result JSON (path from the repository root) that ``text`` names: by path or link,
    by ``<script>/<name>.json``, by bare file name or by a glob of names."""
    on_disk = sorted(RESULTS.rglob("*.json"))
    out = set()
    for token in NAMED.findall(text):
        rel = token.split("experiments/results/", 1)[-1]
        hits = [p for p in on_disk if fnmatch.fnmatch(p.relative_to(RESULTS).as_posix(), rel)]
        if not hits:  # a bare name, or a path this matching does not anchor: the file name
            hits = [p for p in on_disk if fnmatch.fnmatch(p.name, rel.rsplit("/", 1)[-1])]
        out |= {p.relative_to(ROOT).as_posix() for p in hits}
    return out


QUOTED = sorted({(q, p.relative_to(ROOT).as_posix())
                 for p in [ROOT / "README.md", *_docs()] if p.name != "scene_keys.md"
                 for q in _named(p.read_text())})


def test_the_quote_detection_sees_every_form():
    some = "experiments/results/stokes2_seed/stokes2_recommended.json"
    assert _named(f"see `{some}`") == {some}
    assert _named("[x](../experiments/results/stokes2_seed/stokes2_recommended.json)") == {some}
    assert _named("`stokes2_seed/stokes2_recommended.json`") == {some}
    assert _named("the run (stokes2_recommended.json)") == {some}
    assert len(_named("`stokes2_seed/stokes2_*.json`")) >= 3
    assert _named("pyproject.json and results.json") == set()


@pytest.mark.parametrize("path,where", QUOTED)
def test_quoted_results_carry_provenance(path, where):
    doc = json.loads((ROOT / path).read_text())
    missing = [k for k in STAMP if doc.get(k) in (None, "", {}, [])]
    status = _index().get(path, "not listed").split(";")[0]
    assert not missing, (
        f"{where} quotes {path} ({status}), which lacks {missing}: quote a stamped result, or "
        "drop the figure and point to its row in experiments/README.md without naming the file")


SHORT = re.compile(r"`([a-z0-9_]+)/([\w.\-]+\.(?:json|png))`")


def test_short_references_to_results_exist():
    """`<script>/<file>.json` (a result named by its folder) in README.md and docs/ exists."""
    folders = {p.name for p in RESULTS.iterdir() if p.is_dir()}
    for p in [ROOT / "README.md", *_docs()]:
        for folder, name in SHORT.findall(p.read_text()):
            if folder in folders:
                assert (RESULTS / folder / name).is_file(), f"{p.name}: {folder}/{name} missing"


def test_the_index_lists_every_result():
    on_disk = {p.relative_to(ROOT).as_posix() for p in RESULTS.rglob("*.json")}
    listed = set(_index())
    assert not on_disk - listed, f"experiments/README.md does not list {sorted(on_disk - listed)}"
    assert not listed - on_disk, f"experiments/README.md lists missing {sorted(listed - on_disk)}"


def test_the_index_links_resolve():
    for link in INDEX_LINK.findall(INDEX.read_text()):
        assert (INDEX.parent / link).is_file(), f"experiments/README.md links {link}: missing"


def test_the_index_status_matches_the_files():
    for path, status in _index().items():
        assert status.startswith(("current", "legacy", "superseded")), (path, status)
        if status.startswith("current"):
            assert _stamped(path), f"{path} is listed as current but lacks the provenance stamp"
        if _stamped(path):
            assert not status.startswith("legacy"), (
                f"{path} now carries the provenance stamp: list it as current")


def test_results_are_one_folder_per_experiment():
    scripts = {p.stem for p in (ROOT / "experiments").glob("*.py")}
    for p in RESULTS.iterdir():
        if p.name.startswith("."):
            continue
        assert p.is_dir() and p.name in scripts, (
            f"experiments/results/{p.name}: results go in results/<script>/")


# --- the stamp itself ------------------------------------------------------------------------


@pytest.fixture()
def common(tmp_path, monkeypatch):
    spec = importlib.util.spec_from_file_location("experiments_common",
                                                  ROOT / "experiments" / "_common.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    monkeypatch.setattr(mod, "RESULTS", tmp_path / "results")
    return mod


ARGS = ["--set", 'solver.dtype="float64"', "--name", "a run"]


def test_write_result_stamps_the_provenance(common, tmp_path, monkeypatch):
    import jax
    import jaxlib

    from jaxmps import load_scene

    monkeypatch.setattr(sys, "argv", [str(ROOT / "experiments" / "some_study.py"), *ARGS])
    monkeypatch.setattr(sys, "executable", str(ROOT / ".venv" / "bin" / "python"))
    scene = load_scene("hydrostatic", {"time.duration": 0.5})
    data = {"height": np.float32(0.25), "series": np.arange(3), "ok": np.bool_(True)}
    path = common.write_result("some_study", "run1.json", data, scene=scene)

    assert path == tmp_path / "results" / "some_study" / "run1.json"
    doc = json.loads(path.read_text())
    assert doc["height"] == 0.25 and doc["series"] == [0, 1, 2] and doc["ok"] is True
    assert set(STAMP) | {"date"} <= set(doc)
    described = subprocess.run(["git", "describe", "--always", "--dirty"], cwd=ROOT,
                               capture_output=True, text=True).stdout.strip()
    assert doc["commit"] and doc["commit"].removesuffix("-dirty") == described.removesuffix(
        "-dirty")
    assert doc["jax_version"] == jax.__version__
    assert doc["jaxlib_version"] == jaxlib.__version__
    assert doc["machine"]["description"] == common.machine()
    assert doc["machine"]["cpu_count"] == os.cpu_count()
    assert doc["machine"]["platform"] and doc["machine"]["uname"]["system"]
    assert doc["scene"] == scene.to_toml()
    assert tomllib.loads(doc["scene"])["time"]["duration"] == 0.5
    # Pasted from the repository root, the command runs the same script with the same arguments.
    assert doc["command"] == shlex.join([".venv/bin/python", "experiments/some_study.py", *ARGS])
    assert shlex.split(doc["command"])[1:] == ["experiments/some_study.py", *ARGS]
    when = datetime.fromisoformat(doc["date"])
    assert when.utcoffset() == timedelta(0)
    assert abs(datetime.now(UTC) - when) < timedelta(minutes=5)

    fig_path = common.save_figure("some_study", "run1", _FakeFigure())
    assert fig_path == path.with_suffix(".png") and fig_path.read_bytes() == b"png 120"


def test_write_result_with_several_scenes_and_an_outside_interpreter(common, monkeypatch):
    from jaxmps import load_scene

    monkeypatch.setattr(sys, "argv", ["experiments/other.py"])
    monkeypatch.setattr(sys, "executable", "/usr/bin/python3")
    a, b = load_scene("hydrostatic"), load_scene("dam_break")
    path = common.write_result("other", "both", {"x": 1}, scene={"tank": a, "dam": b.to_toml()})
    doc = json.loads(path.read_text())
    assert doc["scene"] == {"tank": a.to_toml(), "dam": b.to_toml()}
    assert doc["command"] == "python experiments/other.py"


def test_write_result_refuses_what_it_cannot_stamp(common):
    from jaxmps import load_scene

    scene = load_scene("hydrostatic")
    with pytest.raises(ValueError, match="provenance keys"):
        common.write_result("x", "y", {"command": "python run.py"}, scene=scene)
    with pytest.raises(ValueError, match="scene"):
        common.write_result("x", "y", {}, scene="hydrostatic")  # a name, not the scene
    with pytest.raises(TypeError):
        common.write_result("x", "y", {})  # the scene is required
    with pytest.raises(ValueError, match="name"):
        common.write_result("x", "../y", {}, scene=scene)
    with pytest.raises(ValueError, match="experiment"):
        common.write_result("a/b", "y", {}, scene=scene)


def test_write_refit_keeps_the_runs_stamp(common, tmp_path):
    path = tmp_path / "r.json"
    common.write_refit(path, {"commit": "abc1234", "gamma": 0.1})
    doc = json.loads(path.read_text())
    assert doc["commit"] == "abc1234" and doc["gamma"] == 0.1
    assert {"commit", "date", "command", "jax_version", "jaxlib_version"} <= set(doc["refit"])


class _FakeFigure:
    def savefig(self, path, dpi):
        Path(path).write_bytes(f"png {dpi}".encode())
