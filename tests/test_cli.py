"""Command line: the HDF5 layout of a run, the scene list, and bad input (exit 2, one line,
no file created)."""

import json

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
        fluid = f["particles/kind"][:] == 0
        # z = 0 at the bed, x = 0 at the left wall's inner face: fluid starts half a spacing in.
        assert f["frames/position"][0, fluid, 0].min() == pytest.approx(0.025, abs=1e-6)
        assert f["frames/position"][0, fluid, 1].min() == pytest.approx(0.025, abs=1e-6)


def test_scenes_lists_builtins(capsys):
    assert main(["scenes"]) == 0
    out = capsys.readouterr().out
    for name in ("hydrostatic", "dam_break", "stokes2", "linear", "default"):
        assert name in out


@pytest.mark.parametrize("args, needle", [
    (["--set", "tank.lenght=1.0"], "tank.length"),
    (["--set", "time.dt=-1"], "time.dt"),
    (["--set", "time.dt=abc def"], "time.dt"),
    (["--set", "tank.depth=5.0"], "tank.depth"),
    (["--set", "wave.height=0.1"], "wave.height"),
    (["--set", "particles.spacing=\"a\""], "particles.spacing"),
    (["--set", "nokey"], "nokey"),
])
def test_bad_input_exits_2_with_one_line_and_no_file(tmp_path, capsys, args, needle):
    out = tmp_path / "x.h5"
    with pytest.raises(SystemExit) as exc:
        code = main(["run", "hydrostatic", *args, "--out", str(out)])
        raise SystemExit(code)
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and needle in err[0] and "Traceback" not in err[0]
    assert not out.exists()


def test_existing_output_is_not_overwritten(tmp_path, capsys):
    out = tmp_path / "keep.h5"
    out.write_bytes(b"precious")
    assert main(["run", "hydrostatic", *TINY, "--out", str(out)]) == 2
    assert out.read_bytes() == b"precious"
    assert "--force" in capsys.readouterr().err


def test_plot_writes_png_for_tank_and_flume(tmp_path):
    tank = tmp_path / "t.h5"
    assert main(["run", "hydrostatic", *TINY, "--out", str(tank)]) == 0
    assert main(["plot", str(tank)]) == 0
    assert (tmp_path / "t.png").stat().st_size > 1000
    flume = tmp_path / "f.h5"
    assert main(["run", "stokes2", "--set", "flume.length=4.0", "--set", "absorber.length=1.5",
                 "--set", "gauges.x=[1.0, 2.0]", "--set", "particles.spacing=0.04",
                 "--set", "time.dt=0.002", "--set", "time.duration=0.1",
                 "--set", "output.frame_interval=0.1", "--quiet", "--out", str(flume)]) == 0
    png = tmp_path / "f_plot.png"
    assert main(["plot", str(flume), "--out", str(png)]) == 0
    assert png.stat().st_size > 1000


def test_plot_of_a_missing_file_is_one_line(tmp_path, capsys):
    assert main(["plot", str(tmp_path / "none.h5")]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1


def test_xdmf_sidecar_names_existing_datasets(tmp_path):
    import xml.etree.ElementTree as ET

    out = tmp_path / "x.h5"
    assert main(["run", "hydrostatic", *TINY, "--out", str(out)]) == 0
    root = ET.parse(tmp_path / "x.xmf").getroot()
    grids = root.findall(".//Grid[@GridType='Uniform']")
    with h5py.File(out) as f:
        assert len(grids) == f["frames/t"].shape[0]
        for item in root.iter("DataItem"):
            if item.get("Format") != "HDF":
                continue
            name, ds = item.text.strip().split(":")
            assert name == "x.h5"
            dims = tuple(int(v) for v in item.get("Dimensions").split())
            assert f[ds].shape == dims, (ds, f[ds].shape, dims)
        times = [float(g.find("Time").get("Value")) for g in grids]
        assert np.allclose(times, f["frames/t"][:])
