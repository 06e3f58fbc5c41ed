"""Command line: the HDF5 layout of a run, the progress bar and summary (and --quiet), the scene
list, the generated key table in the README. Bad input: tests/test_malformed.py; plots:
tests/test_plot.py; the XDMF sidecar: tests/test_xdmf.py; --resume: tests/test_resume.py."""

import json
import re
from pathlib import Path

import h5py
import numpy as np
import pytest

from jaxmps.cli import main

TINY = ["--set", "time.duration=0.04", "--set", "particles.spacing=0.05",
        "--set", "output.frame_interval=0.02", "--quiet"]


def test_run_writes_the_layout(tmp_path):
    out = tmp_path / "h.h5"
    assert main(["run", "hydrostatic", *TINY, "--out", str(out)]) == 0
    with h5py.File(out) as f:
        n = f.attrs["n_particles"]
        assert f["particles/kind"].shape == (n,) and f["particles/kind"].dtype == np.int8
        kinds = json.loads(f.attrs["kinds"])
        assert kinds["fluid"] == 0 and set(kinds) >= {"fluid", "wall", "dummy", "moving_wall"}
        nf = f["frames/t"].shape[0]
        assert nf == 3  # t = 0, 0.02, 0.04
        assert f["frames/position"].shape == (nf, n, 2)
        assert f["frames/velocity"].shape == (nf, n, 2)
        assert f["frames/pressure"].shape == (nf, n)
        for key in ("scene", "jaxmps_version", "jax_version", "backend", "n_particles",
                    "n_steps", "wall_time_s"):
            assert key in f.attrs
        assert f.attrs["n_steps"] == 40
        assert "[tank]" in f.attrs["scene"]
        assert bool(f.attrs["complete"]) is True
        # The checkpoint of the last chunk is the final state, in the state's dtype.
        slot = int(f["checkpoint/current"][()])
        ck = f[f"checkpoint/slot{slot}"]
        assert int(ck["step"][()]) == 40 and ck["position"].dtype == np.float32
        assert np.array_equal(ck["position"][()], f["frames/position"][-1])
        assert int(ck["lengths/frames"][()]) == nf
        assert int(ck["lengths/diagnostics"][()]) == 40
        assert f["diagnostics/cg_iterations"].shape == (40,)
        assert f["probes/t"].shape[0] == f["probes/pressure"].shape[0] == 3  # every 0.02 s
        fluid = f["particles/kind"][:] == 0
        # z = 0 at the bed, x = 0 at the left wall's inner face: fluid starts half a spacing in.
        assert f["frames/position"][0, fluid, 0].min() == pytest.approx(0.025, abs=1e-6)
        assert f["frames/position"][0, fluid, 1].min() == pytest.approx(0.025, abs=1e-6)


def test_scenes_lists_builtins(capsys):
    assert main(["scenes"]) == 0
    out = capsys.readouterr().out
    for name in ("hydrostatic", "dam_break", "stokes2", "linear", "default"):
        assert name in out


def test_progress_bar_summary_and_quiet(tmp_path, capsys):
    loud = [a for a in TINY if a != "--quiet"]
    assert main(["run", "hydrostatic", *loud, "--out", str(tmp_path / "a.h5")]) == 0
    cap = capsys.readouterr()
    bar = cap.err.replace("\r", "\n")
    assert re.search(r"hydrostatic: 100%\|.*\| 40/40 steps \[.*steps/s\]", bar), bar
    assert "t = 0.040/0.040 s" in bar and "CG " in bar
    summary = cap.out.strip().splitlines()
    assert len(summary) == 1
    assert re.match(r"hydrostatic: \d+ particles, 40 steps, [0-9.]+ s wall \([0-9,]+ "
                    r"particle-steps/s\), CG [0-9.]+ iterations/step, output .*a\.h5", summary[0])
    assert main(["run", "hydrostatic", *TINY, "--out", str(tmp_path / "b.h5")]) == 0
    cap = capsys.readouterr()
    assert cap.out == "" and cap.err == ""


def test_summary_scores_gauges_once_their_window_has_begun(capsys):
    """The summary's scores: theory against itself scores R = 1; a gauge whose window has not
    begun says so instead of failing."""
    from jaxmps import load_scene
    from jaxmps.analysis import theory_elevation, window
    from jaxmps.cli import _print_scores

    scene = load_scene("stokes2", {"gauges.x": [2.0, 8.0]})
    t = np.arange(0.0, 12.0, 0.02)
    eta = np.stack([theory_elevation(scene, x, t) for x in scene["gauges.x"]], axis=1)
    assert window(scene, 8.0, t[-1])[0] > t[-1] - scene["wave.period"]
    _print_scores(scene, t, eta)
    lines = capsys.readouterr().out.rstrip("\n").splitlines()
    assert len(lines) == 2
    assert re.match(r"  gauge x = 2 m: H = 0\.1[45]\d\d m \([+-]\d\.\d %\), R = 1\.0000, "
                    r"RMSE = 0\.0000 m", lines[0]), lines[0]
    assert lines[1].startswith("  gauge x = 8 m: not scored")


def test_show_prints_the_resolved_scene_with_units(capsys):
    assert main(["show", "stokes2", "--set", "wave.height=0.1"]) == 0
    out = capsys.readouterr().out
    assert "height = 0.1  # [m] target wave height H" in out
    assert "length = 4.471  # [m] absorber length" in out  # derived: one wavelength


def test_readme_key_table_is_the_generated_one(capsys):
    """The README's scene-key table is `jaxmps show --keys` verbatim (SCHEMA is the source)."""
    from jaxmps.scene import SCHEMA

    assert main(["show", "--keys"]) == 0
    table = capsys.readouterr().out
    for name in SCHEMA:
        assert f"| `{name}` |" in table
    readme = (Path(__file__).resolve().parent.parent / "README.md").read_text()
    start, end = "<!-- scene-keys: start -->\n", "<!-- scene-keys: end -->"
    assert start in readme and end in readme
    body = readme.split(start, 1)[1].split(end, 1)[0]
    assert body.strip() == table.strip(), "regenerate the README table with `jaxmps show --keys`"
