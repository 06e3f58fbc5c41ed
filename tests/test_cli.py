"""Command line: the HDF5 layout of a run, the progress bar and summary (and --quiet), the scene
list, the generated key table in docs/scene_keys.md. Bad input: tests/test_malformed.py; plots:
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


def test_nonconverged_cg_solves_warn_in_one_line_and_can_be_an_error(tmp_path, capsys):
    """solver.cg_maxiter = 1 stops every pressure solve early: the driver's SolverWarning
    reaches stderr as one `jaxmps: warning:` line and the summary counts the solves; with
    solver.nonconverged = "error" the run fails (status 1) with one error line."""
    loud = [a for a in TINY if a != "--quiet"] + ["--set", "solver.cg_maxiter=1"]
    assert main(["run", "hydrostatic", *loud, "--out", str(tmp_path / "a.h5")]) == 0
    cap = capsys.readouterr()
    lines = [ln.strip() for ln in re.split(r"[\r\n]", cap.err) if "jaxmps:" in ln]
    warned = [ln[ln.index("jaxmps:"):] for ln in lines]
    assert len(warned) == 1, cap.err
    assert warned[0].startswith("jaxmps: warning: step 1 ") and "solver.cg_maxiter = 1" in warned[0]
    assert re.search(r", 40 CG solve\(s\) not converged \(solver\.cg_maxiter = 1\)$",
                     cap.out.strip()), cap.out
    assert main(["run", "hydrostatic", *TINY, "--set", "solver.cg_maxiter=1",
                 "--set", 'solver.nonconverged="error"', "--out", str(tmp_path / "b.h5")]) == 1
    cap = capsys.readouterr()
    err = cap.err.strip().splitlines()
    assert cap.out == "" and len(err) == 1, cap.err
    assert err[0].startswith("jaxmps: simulation failed: step 1 ")
    assert "solver.nonconverged = 'error'" in err[0] and "Traceback" not in cap.err


def test_summary_scores_gauges_once_their_window_has_begun(capsys):
    """The summary's scores: theory against itself scores R = 1 and RMSE = 0 exactly and its
    zero-crossing height is H; a gauge whose window has not begun says so instead of
    failing."""
    from jaxmps import load_scene
    from jaxmps.analysis import theory_elevation, window
    from jaxmps.cli import _print_scores

    scene = load_scene("stokes2", {"gauges.x": [2.0, 8.0]})
    t = np.arange(0.0, 12.0, 0.02)
    eta = np.stack([theory_elevation(scene, x, t) for x in scene["gauges.x"]], axis=1)
    assert window(scene, 8.0, t[-1])[0] > t[-1] - scene["wave.period"]
    _print_scores(scene, t, eta)
    _print_scores(scene, t, 1.1 * eta)
    lines = capsys.readouterr().out.rstrip("\n").splitlines()
    assert len(lines) == 4
    # The zero-crossing height of the sampled theory is 0.15 m to 1e-7 (parabolic peaks).
    assert re.match(r"  gauge x = 2 m: H = 0\.1500 m \([+-]0\.0 %\), R = 1\.0000, "
                    r"RMSE = 0\.0000 m", lines[0]), lines[0]
    assert lines[1].startswith("  gauge x = 8 m: not scored")
    # 1.1 x theory: 10 % high, perfectly correlated, RMSE 0.1 rms(theory) = 0.0053 m.
    assert re.match(r"  gauge x = 2 m: H = 0\.1650 m \(\+10\.0 %\), R = 1\.0000, "
                    r"RMSE = 0\.0053 m", lines[2]), lines[2]


def _whole_period_record(scene, x, periods):
    """Times (s) at 0.02 s whose scoring window at x starts on a sample and holds exactly
    ``periods`` whole periods (100 samples each): sampled sines are then orthogonal over it."""
    from jaxmps.analysis import window

    dt, period = 0.02, scene["wave.period"]
    t0 = window(scene, x, 0.0)[0]  # the start does not depend on the record's end
    n_before = int(t0 / dt)
    n = n_before + round(periods * period / dt)
    t = t0 + dt * (np.arange(n) - n_before)
    mask = t >= t0 - 1e-12
    assert mask.sum() == round(periods * period / dt) and window(scene, x, t[-1])[0] == t0
    return t, mask


def test_scores_of_known_series_are_the_known_values():
    """score_gauges on series whose scores are known in closed form (a1, a2: the Stokes
    amplitudes; over whole periods mean(ref) = 0 and mean(ref^2) = (a1^2 + a2^2)/2):
    theory itself (R = 1, RMSE = 0 to round-off, height H), s x theory + c (R = 1,
    RMSE^2 = (s - 1)^2 (a1^2 + a2^2)/2 + c^2, height error s - 1) and theory delayed by d
    (R = (a1^2 cos w d + a2^2 cos 2 w d)/(a1^2 + a2^2), RMSE^2 = a1^2 (1 - cos w d)
    + a2^2 (1 - cos 2 w d), phase lag d, phase-fitted R = 1)."""
    from jaxmps import load_scene
    from jaxmps.analysis import score_gauges, theory_elevation, wave_case

    scene = load_scene("stokes2", {"gauges.x": [2.0]})
    case = wave_case(scene)
    a1, a2, w = case.a1, case.a2, case.omega
    t, mask = _whole_period_record(scene, 2.0, 3)
    ref = theory_elevation(scene, 2.0, t)
    assert abs(ref[mask].mean()) < 1e-15 and mask[-1]

    def score(series):
        return score_gauges(scene, t, np.asarray(series)[:, None])[0]

    s = score(ref)
    assert abs(s["R"] - 1.0) < 1e-12 and s["RMSE"] < 1e-15
    assert abs(s["height_error"]) < 1e-6 and s["height"] == pytest.approx(0.15, abs=1e-7)
    assert s["phase_lag_s"] == 0.0

    scale, offset = 1.1, 0.004
    s = score(scale * ref + offset)
    assert abs(s["R"] - 1.0) < 1e-12
    rms = np.sqrt((scale - 1) ** 2 * (a1 * a1 + a2 * a2) / 2 + offset**2)
    assert s["RMSE"] == pytest.approx(rms, rel=1e-10)
    assert s["height_error"] == pytest.approx(scale - 1, abs=1e-6)  # the mean is removed

    d = 0.1  # a tenth of the 2 s period, on the phase fit's 0.01 s grid of shifts
    s = score(theory_elevation(scene, 2.0, t - d))
    r = (a1**2 * np.cos(w * d) + a2**2 * np.cos(2 * w * d)) / (a1**2 + a2**2)
    assert s["R"] == pytest.approx(r, abs=1e-12)
    rms = np.sqrt(a1**2 * (1 - np.cos(w * d)) + a2**2 * (1 - np.cos(2 * w * d)))
    assert s["RMSE"] == pytest.approx(rms, rel=1e-10)
    assert abs(s["height_error"]) < 1e-6
    assert s["phase_lag_s"] == pytest.approx(d, abs=1e-12)
    assert abs(s["R_phase_fitted"] - 1.0) < 1e-12 and s["RMSE_phase_fitted"] < 1e-12


def test_show_prints_the_resolved_scene_with_units(capsys):
    assert main(["show", "stokes2", "--set", "wave.height=0.1"]) == 0
    out = capsys.readouterr().out
    assert "height = 0.1  # [m] target wave height H" in out
    assert "length = 4.471  # [m] absorber length" in out  # derived: one wavelength


def test_key_table_doc_is_the_generated_one(capsys):
    """docs/scene_keys.md's scene-key table is `jaxmps show --keys` verbatim (SCHEMA is the
    source)."""
    from jaxmps.scene import SCHEMA

    assert main(["show", "--keys"]) == 0
    table = capsys.readouterr().out
    for name in SCHEMA:
        assert f"| `{name}` |" in table
    doc = (Path(__file__).resolve().parent.parent / "docs" / "scene_keys.md").read_text()
    start, end = "<!-- scene-keys: start -->\n", "<!-- scene-keys: end -->"
    assert start in doc and end in doc
    body = doc.split(start, 1)[1].split(end, 1)[0]
    assert body.strip() == table.strip(), (
        "regenerate the table in docs/scene_keys.md with `jaxmps show --keys`")
