"""--resume: a run killed with SIGKILL mid-way leaves a file that opens and holds every chunk
finished before the kill; resuming it gives the uninterrupted run's gauges (required: 1e-5
relative in float32; since the neighbour list is restored with the state, it is bit for bit).
The same after an exception (Python API) and after Ctrl-C (command line); the checkpoint
round-trips float32 and float64 state exactly."""

from __future__ import annotations

import signal
import subprocess
import sys
import threading
import time

import h5py
import numpy as np
import pytest

from jaxmps.cli import main
from jaxmps.io import STATE_FIELDS, Writer, open_read, read_checkpoint

# The seed case with the settings these tests/results were recorded with (c = 100 m/s).
SEED = "stokes2_seed_literal"

SETS = ["--set", "flume.length=3.0", "--set", "flume.depth=0.3",
        "--set", "particles.spacing=0.05", "--set", "time.dt=0.002",
        "--set", "wave.height=0.05", "--set", "wave.period=1.0",
        "--set", "absorber.length=1.0", "--set", "gauges.x=[1.0, 1.5]",
        "--set", "output.frame_interval=0.1", "--set", "time.duration=1.0"]
CHUNK = 50  # steps per chunk: output.frame_interval / time.dt
TOTAL = 500
SERIES = ["gauges/t", "gauges/eta", "frames/t", "frames/position", "frames/velocity",
          "frames/pressure", "diagnostics/cg_iterations", "diagnostics/cg_residual",
          "diagnostics/rebuilt", "diagnostics/max_speed"]


def checkpoint_step(path) -> int:
    """Step of the latest checkpoint of a (possibly running) run's file; -1 if none yet."""
    try:
        with h5py.File(path, "r", swmr=True) as f:
            slot = int(f["checkpoint/current"][()])
            return int(f[f"checkpoint/slot{slot}/step"][()]) if slot >= 0 else -1
    except (OSError, KeyError):  # not created yet, or not yet in SWMR mode
        return -1


@pytest.mark.slow
def test_sigkill_mid_run_then_resume_matches_the_uninterrupted_run(tmp_path):
    killed = tmp_path / "killed.h5"
    ref = tmp_path / "ref.h5"
    proc = subprocess.Popen([sys.executable, "-m", "jaxmps", "run", SEED, *SETS, "--out",
                             str(killed), "--quiet"], cwd=tmp_path, stderr=subprocess.PIPE,
                            text=True)
    seen: list[int] = []

    def kill_after_two_chunks():  # polls the file while this process runs the reference
        deadline = time.monotonic() + 300
        while proc.poll() is None and time.monotonic() < deadline:
            step = checkpoint_step(killed)
            if step >= 2 * CHUNK:
                seen.append(step)
                proc.send_signal(signal.SIGKILL)
                return
            time.sleep(0.02)
        proc.kill()

    watcher = threading.Thread(target=kill_after_two_chunks)
    watcher.start()
    assert main(["run", SEED, *SETS, "--out", str(ref), "--quiet"]) == 0
    watcher.join()
    proc.wait(timeout=60)
    assert seen and proc.returncode == -signal.SIGKILL, (proc.returncode, proc.stderr.read())

    # The killed file opens (HDF5 marks it still open for writing: an SWMR reader opens it).
    with open_read(killed) as f, h5py.File(ref) as r:
        assert not f.attrs["complete"]
        ck = read_checkpoint(f)
        assert ck.step % CHUNK == 0 and seen[0] <= ck.step < TOTAL
        k = ck.step // CHUNK
        assert ck.lengths == {"frames": k + 1, "gauges": 1 + ck.step // 10, "probes": 0,
                              "diagnostics": ck.step}
        # Every chunk finished before the kill is there, equal to the uninterrupted run's.
        for ds in SERIES:
            n = ck.lengths[ds.split("/")[0]]
            assert f[ds].shape[0] >= n
            assert np.array_equal(f[ds][:n], r[ds][:n]), ds
        assert np.array_equal(ck.state["position"], r["frames/position"][k])
        assert np.array_equal(ck.state["pressure"], r["frames/pressure"][k])
        assert ck.state["position"].dtype == np.float32 and ck.state["step"].dtype == np.int32
    png = tmp_path / "killed.png"
    assert main(["plot", str(killed), "--out", str(png)]) == 0  # a killed run plots too

    assert main(["run", "--resume", "--out", str(killed), "--quiet"]) == 0
    with h5py.File(killed) as f, h5py.File(ref) as r:  # a clean file again
        assert f.attrs["complete"] and f.attrs["n_steps"] == TOTAL
        for ds in SERIES:
            assert f[ds].shape == r[ds].shape, ds
        eta, eta_ref = f["gauges/eta"][:], r["gauges/eta"][:]
        assert np.abs(eta - eta_ref).max() <= 1e-5 * np.abs(eta_ref).max()
        for ds in SERIES:  # stronger than required: the same computation, bit for bit
            assert np.array_equal(f[ds][:], r[ds][:]), ds
        assert f.attrs["wall_time_s"] > 0


@pytest.mark.slow
@pytest.mark.parametrize("absorption", [False, True])
def test_resume_after_an_exception_returns_the_whole_run(tmp_path, absorption):
    """Python API: a run stopped by an exception in its progress callback keeps its file;
    simulate.resume continues it and returns the series from t = 0. With active absorption
    the paddle's state (its correction and the last period's history) is part of the
    checkpoint and comes back bit for bit."""
    from jaxmps import load_scene
    from jaxmps.scene import parse_override
    from jaxmps.simulate import resume, simulate

    over = dict(parse_override(s) for s in SETS[1::2])
    if absorption:
        over["wavemaker.absorption"] = True
    scene = load_scene(SEED, over)
    full = simulate(scene)
    out = tmp_path / "stopped.h5"

    class Stop(Exception):
        pass

    def stop_at_third(info):
        if info["steps"] == 3 * CHUNK:
            raise Stop

    with pytest.raises(Stop):
        simulate(scene, out=out, progress=stop_at_third)
    with h5py.File(out) as f:  # closed cleanly: a plain reader opens it
        assert read_checkpoint(f).step == 3 * CHUNK and not f.attrs["complete"]
    seen = []
    res = resume(out, progress=lambda i: seen.append((i["start_step"], i["steps"])))
    assert seen[0] == (3 * CHUNK, 4 * CHUNK) and seen[-1] == (3 * CHUNK, TOTAL)
    assert res.n_steps == TOTAL and res.gauge_t[0] == 0.0
    assert np.array_equal(res.gauge_t, full.gauge_t)
    assert np.abs(res.gauge_eta - full.gauge_eta).max() <= 1e-5 * np.abs(full.gauge_eta).max()
    assert np.array_equal(res.gauge_eta, full.gauge_eta)
    assert np.array_equal(np.asarray(res.state.position), np.asarray(full.state.position))
    if absorption:
        for k in ("x_c", "u_c", "eta_in", "x_hist"):
            assert np.array_equal(np.asarray(getattr(res.state.paddle, k)),
                                  np.asarray(getattr(full.state.paddle, k))), k
        assert res.state.paddle.eta_in.size == 500  # T / dt = 500
        assert np.abs(np.asarray(full.state.paddle.eta_in)).max() > 0.0  # a history to restore
    else:
        assert res.state.paddle is None and full.state.paddle is None
    for k, v in full.diagnostics.items():
        assert np.array_equal(res.diagnostics[k], v), k


def test_ctrl_c_exits_130_and_the_run_resumes(tmp_path, capsys, monkeypatch):
    import jaxmps.cli as cli

    out = tmp_path / "c.h5"
    tiny = ["--set", "time.duration=0.06", "--set", "particles.spacing=0.05",
            "--set", "output.frame_interval=0.02"]
    real_call = cli._Progress.__call__

    def interrupt_at_step_40(self, info):
        real_call(self, info)
        if info["steps"] == 40:
            raise KeyboardInterrupt

    monkeypatch.setattr(cli._Progress, "__call__", interrupt_at_step_40)
    assert main(["run", "hydrostatic", *tiny, "--out", str(out)]) == 130
    err = capsys.readouterr().err
    assert f"jaxmps run --resume --out {out}" in err.splitlines()[-1]
    monkeypatch.setattr(cli._Progress, "__call__", real_call)
    assert main(["run", "--resume", "--out", str(out)]) == 0
    cap = capsys.readouterr()
    assert "60 steps (resumed at t = 0.040 s)" in cap.out
    assert "40/60 steps" in cap.err.replace("\r", "\n")  # the bar starts where the run stopped
    with h5py.File(out) as f:
        assert f.attrs["complete"] and f["frames/t"].shape == (4,)
        assert f["diagnostics/cg_iterations"].shape == (60,)


@pytest.mark.parametrize("dtype, bits", [(np.float32, np.uint32), (np.float64, np.uint64)])
def test_checkpoint_round_trips_exactly(tmp_path, dtype, bits):
    """Every bit pattern of a finite float (subnormals, -0, the extremes) comes back."""
    rng = np.random.default_rng(0)
    n = 64
    info = np.finfo(dtype)

    def floats(shape):
        a = rng.integers(0, np.iinfo(bits).max, size=shape, dtype=bits, endpoint=True).view(dtype)
        a = np.where(np.isfinite(a), a, dtype(1.5))
        if a.size >= 4:
            a.flat[:4] = [info.tiny / 3, -0.0, info.max, -info.max]  # subnormal, signed zero
        return a

    state = {k: floats((n, 2) if k in ("position", "velocity") else (n,))
             for k in STATE_FIELDS[:5]}
    state["time"] = np.asarray(floats(()), dtype)
    state["step"] = np.int32(123456)
    state["paddle/x_c"] = floats(())  # a component's nested leaves (the active absorption)
    state["paddle/eta_in"] = floats((7,))
    idx = rng.integers(0, n + 1, size=(n, 9)).astype(np.int32)
    path = tmp_path / "c.h5"
    shapes = {k: (np.shape(v), np.asarray(v).dtype) for k, v in state.items()}
    w = Writer(path, np.zeros(n, np.int8), "{}", 'type = "tank"\n', {}, gauge_x=np.array([0.5]),
               dtype=dtype, params={"delta": dtype(0.05), "stroke_gain": dtype(1.0)},
               state_shapes=shapes)
    w.gauge_raw0(np.asarray([0.4375], dtype))
    w.checkpoint(state, idx, state["position"], 17, 1.25)
    with pytest.raises(TypeError, match="position"):  # no silent rounding
        w.checkpoint({**state, "position": np.zeros((n, 2), np.float16)}, idx,
                     state["position"], 17, 1.25)
    w.close()
    with h5py.File(path) as f:
        ck = read_checkpoint(f)
    assert sorted(ck.state) == sorted(state)
    for k in state:
        assert ck.state[k].dtype == np.asarray(state[k]).dtype, k
        assert ck.state[k].tobytes() == np.asarray(state[k]).tobytes(), k  # bit for bit
    assert np.array_equal(ck.neighbors_idx, idx) and ck.cell_capacity == 17
    assert ck.neighbors_reference.tobytes() == state["position"].tobytes()
    assert ck.params["delta"].dtype == dtype and ck.gauge_raw0.dtype == dtype
    assert ck.wall_time_s == 1.25
