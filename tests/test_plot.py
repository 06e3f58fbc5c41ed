"""jaxmps plot: a PNG for a flume run (gauges against theory, particles), a dam-break run
(surge front against Martin & Moyce, particles) and a still tank (probes against hydrostatic,
particles); the image has one 3.2-inch panel per recorded quantity at 110 dpi."""

import struct

import numpy as np
import pytest

from jaxmps.cli import main
from jaxmps.plot import martin_moyce_front, surge_front

# The seed case with the settings these tests/results were recorded with (c = 100 m/s).
SEED = "stokes2_seed_literal"

# The small flume of tests/test_resume.py (one compiled model for both files).
FLUME = ["--set", "flume.length=3.0", "--set", "flume.depth=0.3",
         "--set", "particles.spacing=0.05", "--set", "time.dt=0.002",
         "--set", "wave.height=0.05", "--set", "wave.period=1.0",
         "--set", "absorber.length=1.0", "--set", "gauges.x=[1.0, 1.5]",
         "--set", "output.frame_interval=0.1"]


def png_size(path) -> tuple[int, int]:
    """(width, height) px of a PNG; asserts its signature and IHDR chunk."""
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
    assert data[12:16] == b"IHDR"
    assert data[-8:-4] == b"IEND"
    return struct.unpack(">II", data[16:24])


@pytest.mark.slow
def test_plot_flume(tmp_path, capsys):
    run = tmp_path / "f.h5"
    assert main(["run", SEED, *FLUME, "--set", "time.duration=0.2", "--quiet",
                 "--out", str(run)]) == 0
    png = tmp_path / "f_plot.png"
    assert main(["plot", str(run), "--out", str(png)]) == 0
    assert capsys.readouterr().out.strip() == str(png)
    assert png_size(png) == (1100, 2 * 352)  # gauges, particles
    assert png.stat().st_size > 20_000


@pytest.mark.slow
def test_plot_dam_break(tmp_path):
    run = tmp_path / "d.h5"
    assert main(["run", "dam_break", "--set", "particles.spacing=0.02", "--set", "time.dt=0.001",
                 "--set", "time.duration=0.06", "--set", "output.frame_interval=0.02",
                 "--quiet", "--out", str(run)]) == 0
    assert main(["plot", str(run)]) == 0  # default: next to the run
    png = tmp_path / "d.png"
    assert png_size(png) == (1100, 2 * 352)  # surge front, particles
    assert png.stat().st_size > 20_000


def test_plot_tank_with_probes(tmp_path):
    run = tmp_path / "h.h5"
    assert main(["run", "hydrostatic", "--set", "time.duration=0.04",
                 "--set", "particles.spacing=0.05", "--set", "output.frame_interval=0.02",
                 "--quiet", "--out", str(run)]) == 0
    assert main(["plot", str(run)]) == 0
    png = tmp_path / "h.png"
    assert png_size(png) == (1100, 2 * 352)  # probes, particles
    assert png.stat().st_size > 20_000


def test_surge_front_and_reference_data():
    """The front is the third-largest fluid x (one or two detached particles do not count);
    the Martin & Moyce data start at Z about 1 and grow with T."""
    pos = np.zeros((2, 5, 2))
    pos[0, :, 0] = [0.1, 0.2, 0.3, 0.4, 0.5]
    pos[1, :, 0] = [0.1, 0.2, 0.3, 0.9, 2.0]
    fluid = np.array([True, True, True, True, True])
    assert np.allclose(surge_front(pos, fluid), [0.3, 0.3])
    T, Z = martin_moyce_front()
    assert len(T) > 10 and np.all(np.diff(T) >= 0)
    assert 1.0 <= Z[0] <= 1.2 and Z[-1] > 3.0
