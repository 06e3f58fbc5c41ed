"""The typed configuration: derived values computed once and right, and the layering it makes
possible (no module below the scene layer reads scene keys by string; the traced drivers do not
import the chunked one; the components take typed values)."""

from __future__ import annotations

import ast
import dataclasses
from pathlib import Path

import pytest

from jaxmps import load_scene, wavetheory
from jaxmps.config import Config

PKG = Path(__file__).resolve().parent.parent / "jaxmps"


def test_derived_values():
    # 0.63 m at l0 = 0.04 m is 15.75 rows: the simulated depth is 16 rows, 0.64 m, and the one
    # WaveCase is the theory at that depth (the nominal one would differ).
    s = load_scene("default", {"flume.depth": 0.63})
    cfg = s.compile()
    assert isinstance(cfg, Config) and s.compile() is cfg  # computed once, cached
    assert cfg.geometry.depth == pytest.approx(0.64) and cfg.geometry.nominal_depth == 0.63
    assert cfg.wave.case.depth == pytest.approx(0.64)
    assert cfg.wave.case.k == pytest.approx(wavetheory.wavenumber(2.0, 0.64, g=9.807))
    assert cfg.wave.case.k != pytest.approx(wavetheory.wavenumber(2.0, 0.63, g=9.807))
    # Radii and the skin in metres; the skin derived from dt (solver.skin = 0 in the scene).
    assert cfg.physics.re_n == pytest.approx(2.1 * 0.04)
    assert cfg.physics.re_lap == pytest.approx(3.1 * 0.04)
    assert cfg.solver.skin == pytest.approx(s["solver.skin"] * 0.04) and s["solver.skin"] > 0.3
    # The sampling schedule: 0.02 s gauges at dt = 4 ms are 5 steps; 18 s are 900 samples;
    # frames every 0.5 s make chunks of 25 samples.
    t = cfg.time
    assert (t.sample_every, t.n_samples, t.frames_chunk_samples) == (5, 900, 25)
    assert t.n_steps == 4500 and t.sample_interval == pytest.approx(0.02)
    # Components a scene lacks are None.
    tank = load_scene("hydrostatic").compile()
    assert tank.wave is None and tank.wavemaker is None and tank.absorber is None
    assert tank.gauges is None and tank.probes is not None
    assert load_scene("default", {"absorber.kind": "none"}).compile().absorber is None
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.time.dt = 1.0  # type: ignore[misc]


def _imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    out: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module:
            out.add(node.module)
    return out


def test_no_string_keys_below_the_scene_layer():
    for path in sorted(PKG.glob("*.py")):
        if path.name in ("scene.py", "config.py"):
            continue
        assert 'scene["' not in path.read_text(), f"{path.name} reads a scene key by string"


@pytest.mark.parametrize("module", ["rollout", "batch", "calibrate", "optimize", "estimators"])
def test_traced_drivers_do_not_import_the_chunked_driver(module):
    assert "jaxmps.simulate" not in _imports(PKG / f"{module}.py")


@pytest.mark.parametrize("module", ["wavemaker", "absorber", "gauges", "geometry", "operators",
                                    "pressure", "surface", "models", "observables"])
def test_components_take_typed_values(module):
    assert "jaxmps.scene" not in _imports(PKG / f"{module}.py")
