"""Malformed input: bad scene files, bad --set values and command-line misuse each exit with
status 2 and exactly one line on stderr naming the problem, with no traceback, and create or
change no file (the whole working directory is compared byte for byte before and after)."""

from __future__ import annotations

import hashlib
import subprocess
import sys
import textwrap
from pathlib import Path

import h5py
import numpy as np
import pytest

from jaxmps.cli import main
from jaxmps.scene import SCHEMA

TINY = ["--set", "time.duration=0.04", "--set", "particles.spacing=0.05",
        "--set", "output.frame_interval=0.02"]

FILES = {
    "syntax.toml": 'type = "tank"\n[time\ndt = 0.001\n',
    "table.toml": 'type = "tank"\ntime = 5\n',
    "aot.toml": 'type = "tank"\n[[time]]\ndt = 0.001\n',
    "unknown.toml": 'type = "tank"\n[time]\ndtt = 0.001\n',
    "wrongtype.toml": 'type = "tank"\n[time]\ndt = "fast"\n',
    "valuetable.toml": 'type = "tank"\n[time.dt]\nvalue = 0.001\n',
    "badtype.toml": 'type = "pool"\n',
    "range.toml": 'type = "tank"\n[particles]\nspacing = -0.02\n',
    "gauge_out.toml": textwrap.dedent("""\
        type = "flume"
        [flume]
        length = 5.0
        [absorber]
        length = 2.0
        [gauges]
        x = [2.0, 6.0]
        """),
    "absorber.toml": 'type = "flume"\n[flume]\nlength = 5.0\n',  # derived: one wavelength
    "layers.toml": 'type = "tank"\n[particles]\nwall_layers = 1\ndummy_layers = 1\n',
    "miche.toml": textwrap.dedent("""\
        type = "flume"
        [flume]
        height = 2.0
        [wave]
        height = 0.45
        period = 1.0
        """),
}


def _snapshot(root: Path) -> dict[str, tuple[str, int]]:
    out = {}
    for p in sorted(root.rglob("*")):
        if p.is_file():
            out[str(p.relative_to(root))] = (hashlib.sha256(p.read_bytes()).hexdigest(),
                                             p.stat().st_mtime_ns)
        else:
            out[str(p.relative_to(root))] = ("dir", 0)
    return out


@pytest.fixture(scope="module")
def base(tmp_path_factory):
    """A directory with bad scene files and run files: complete, stopped (with a checkpoint),
    without a checkpoint, a foreign HDF5 file and a text file named .h5."""
    from jaxmps import load_scene
    from jaxmps.geometry import KINDS_JSON
    from jaxmps.io import Writer
    from jaxmps.simulate import simulate

    d = tmp_path_factory.mktemp("malformed")
    for name, text in FILES.items():
        (d / name).write_text(text)
    (d / "binary.toml").write_bytes(b'type = "tank"\n\xff\xfe\x00[time]\n')
    (d / "adir").mkdir()
    assert main(["run", "hydrostatic", *TINY, "--quiet", "--out", str(d / "complete.h5")]) == 0
    scene = load_scene("hydrostatic", {"time.duration": 0.04, "particles.spacing": 0.05,
                                       "output.frame_interval": 0.02})

    class Stop(Exception):
        pass

    def stop(info):
        raise Stop

    with pytest.raises(Stop):
        simulate(scene, out=d / "stopped.h5", progress=stop)  # one chunk, then stopped
    w = Writer(d / "nockpt.h5", np.zeros(4, np.int8), KINDS_JSON, scene.to_toml(), {})
    w.close()  # created, never reached the end of a chunk
    with h5py.File(d / "foreign.h5", "w") as f:
        f["data"] = np.arange(3)
    (d / "text.h5").write_text("not an HDF5 file\n")
    (d / "locker.py").write_text(textwrap.dedent("""\
        import fcntl, os, sys, time
        fd = os.open(sys.argv[1], os.O_RDWR)
        fcntl.lockf(fd, fcntl.LOCK_EX)
        print("locked", flush=True)
        time.sleep(60)
        """))
    return d


CASES = [
    # scene files
    (["run", "syntax.toml"], "invalid TOML"),
    (["run", "missing.toml"], "missing.toml"),
    (["run", "adir"], "is a directory"),
    (["run", "table.toml"], "time: 5 is not a table"),
    (["run", "aot.toml"], "time: an array of tables is not a table"),
    (["run", "unknown.toml"], "did you mean 'time.dt'"),
    (["run", "wrongtype.toml"], "time.dt: 'fast' is not a number"),
    (["run", "valuetable.toml"], "time.dt: a table is not a number"),
    (["run", "binary.toml"], "not UTF-8"),
    (["run", "badtype.toml"], "type: 'pool' is not one of"),
    (["run", "range.toml"], "particles.spacing: -0.02"),
    (["run", "gauge_out.toml"], "gauges.x: 6.0 m is outside the water"),
    (["run", "absorber.toml"], "absorber.length: 0 (derived: one wavelength"),
    (["run", "layers.toml"], "fewer than the 4 required"),
    (["run", "miche.toml"], "Miche"),
    # --set values
    (["run", "hydrostatic", "--set", "tank.lenght=1.0"], "did you mean 'tank.length'"),
    (["run", "hydrostatic", "--set", "time.dt=-1"], "time.dt: -1.0 is outside"),
    (["run", "hydrostatic", "--set", "time.dt=abc def"], "time.dt: 'abc def'"),
    (["run", "hydrostatic", "--set", "time.dt=nan"], "time.dt: nan is not finite"),
    (["run", "hydrostatic", "--set", "time.dt=0.02"], "above the stability limit"),
    (["run", "hydrostatic", "--set", "tank.depth=5.0"], "tank.depth: 5.0 m is above"),
    (["run", "hydrostatic", "--set", "wave.height=0.1"], "wave.height: not a key of a 'tank'"),
    (["run", "hydrostatic", "--set", 'particles.spacing="a"'], "particles.spacing: 'a'"),
    (["run", "hydrostatic", "--set", "nokey"], "'nokey': expected key=value"),
    (["run", "hydrostatic", "--set", "=1"], "empty key"),
    (["run", "hydrostatic", "--set", 'gauges.x=[0.5, "a"]'], "gauges.x: 'a'"),
    (["run", "hydrostatic", "--set", "probes.points=[[0.5]]"], "probes.points: [0.5]"),
    (["run", "hydrostatic", "--set", "physics.nu=0.5"], "physics.nu: 0.5"),
    (["run", "hydrostatic", "--set", "solver.dtype=float16"], "solver.dtype: 'float16'"),
    (["run", "hydrostatic", "--set", 'name="a/b"'], "name: 'a/b'"),
    (["run", "hydrostatic", "--set", "time=5"], "time: 5 is not a table"),
    (["run", "hydrostatic", "--set", "time.duration=0.0001"], "time.duration: 0.0001 s"),
    (["run", "stokes2", "--set", "wave.height=0.6"], "McCowan"),
    (["run", "stokes2", "--set", "gauges.x=[0.05]"], "gauges.x: 0.05 m is within the paddle"),
    (["run", "stokes2", "--set", "physics.g=0"], "physics.g: 0.0"),
    (["show", "hydrostatic", "--set", "tank.lenght=1"], "tank.lenght"),
    # output and command-line misuse
    (["run", "hydrostatic", "--out", "nodir/x.h5"], "'nodir' does not exist"),
    (["run", "hydrostatic", "--out", "complete.h5"], "use --force to overwrite"),
    (["run", "hydrostatic", "--out", "adir"], "'adir' is a directory"),
    (["run", "hydrostatic", "--out", "x.xmf"], "XDMF sidecar"),
    (["run", "hydrostatic", "--frobnicate"], "unrecognized arguments: --frobnicate"),
    (["fly"], "invalid choice: 'fly'"),
    (["run", "--resume", "--out", "missing.h5"], "'missing.h5' does not exist"),
    (["run", "--resume", "--out", "complete.h5"], "holds a complete run"),
    (["run", "--resume", "--out", "nockpt.h5"], "has no checkpoint"),
    (["run", "--resume", "--out", "text.h5"], "is not an HDF5 file"),
    (["run", "--resume", "--out", "foreign.h5"], "not a jaxmps run file"),
    (["run", "--resume", "--out", "adir"], "is a directory"),
    (["run", "--resume", "--force", "--out", "stopped.h5"], "--force"),
    (["run", "--resume"], "--resume needs the run's file"),
    (["run", "--resume", "--out", "stopped.h5", "--set", "time.dt=0.0005"],
     "time.dt = 0.0005 differs from the scene stored"),
    (["run", "--resume", "--out", "stopped.h5", "--set", "time.duration=1.0"],
     "time.duration = 1.0 differs"),
    (["run", "--resume", "--out", "stopped.h5", "--set", "nokey=1"], "nokey: unknown key"),
    (["run", "stokes2", "--resume", "--out", "stopped.h5"], "type = 'flume' differs"),
    (["run", "hydrostatic", "--resume"], "'hydrostatic.h5' does not exist"),
    (["plot", "missing.h5"], "missing.h5"),
    (["plot", "text.h5"], "text.h5"),
    (["plot", "foreign.h5"], "not a jaxmps run file"),
]


def _expect_one_line(capsys, argv: list[str]) -> str:
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse's own errors
        code = exc.code
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert code == 2, (code, captured.err)
    assert len(lines) == 1, captured.err
    assert "Traceback" not in captured.err
    return lines[0]


@pytest.mark.parametrize("argv, needle", CASES, ids=[" ".join(a) for a, _ in CASES])
def test_malformed_input_exits_2_with_one_line_and_no_file(base, capsys, monkeypatch, argv,
                                                           needle):
    monkeypatch.chdir(base)
    before = _snapshot(base)
    line = _expect_one_line(capsys, argv)
    assert needle in line, line
    assert line.startswith("jaxmps: error: ")
    assert _snapshot(base) == before  # nothing created, nothing changed


def _scene_of(key) -> str:
    return {"tank": "hydrostatic", "dam_break": "dam_break", "flume": "stokes2"}[key.types[0]]


@pytest.mark.parametrize("name", list(SCHEMA))
def test_every_key_rejects_a_wrong_type_in_one_line(base, capsys, monkeypatch, name):
    """A nested array is the wrong type for every key: the error names the key."""
    monkeypatch.chdir(base)
    before = _snapshot(base)
    line = _expect_one_line(capsys, ["run", _scene_of(SCHEMA[name]), "--set", f"{name}=[[1]]"])
    assert line.startswith(f"jaxmps: error: {name}: "), line
    assert _snapshot(base) == before


def test_a_file_being_written_is_neither_resumed_nor_overwritten(base, capsys, monkeypatch):
    """Another process holding the writer's lock (a run going on): --resume and --force refuse."""
    monkeypatch.chdir(base)
    locker = subprocess.Popen([sys.executable, "locker.py", "stopped.h5"],
                              stdout=subprocess.PIPE, text=True)
    try:
        assert locker.stdout.readline().strip() == "locked"
        before = _snapshot(base)
        line = _expect_one_line(capsys, ["run", "--resume", "--out", "stopped.h5"])
        assert "being written by another process" in line
        line = _expect_one_line(capsys, ["run", "hydrostatic", *TINY, "--force",
                                         "--out", "stopped.h5"])
        assert "being written by another process" in line
        assert _snapshot(base) == before
    finally:
        locker.kill()
        locker.wait()


@pytest.mark.slow
def test_no_traceback_reaches_the_terminal(base):
    """Two bad invocations as real processes (the installed script and python -m)."""
    script = Path(sys.executable).with_name("jaxmps")
    first = [str(script)] if script.exists() else [sys.executable, "-m", "jaxmps"]
    runs = [
        (first + ["run", "syntax.toml", "--out", "new.h5"], "invalid TOML"),
        ([sys.executable, "-m", "jaxmps", "run", "--resume", "--out", "complete.h5"],
         "holds a complete run"),
    ]
    before = _snapshot(base)
    procs = [subprocess.Popen(cmd, cwd=base, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                              text=True) for cmd, _ in runs]
    for proc, (_, needle) in zip(procs, runs, strict=True):
        out, err = proc.communicate(timeout=300)
        assert proc.returncode == 2, err
        assert len(err.strip().splitlines()) == 1, err
        assert needle in err and "Traceback" not in err and out == ""
    assert not (base / "new.h5").exists()
    assert _snapshot(base) == before
