"""XDMF sidecar: it parses, every dataset it names exists in the HDF5 file with the shape,
number type and precision it declares, every hyperslab selects inside its dataset, and its
time series is the file's frames, for a finished run and for a stopped one before and after
--resume."""

import xml.etree.ElementTree as ET

import h5py
import numpy as np
import pytest

from jaxmps.cli import main
from jaxmps.io import open_read, valid_lengths

TINY = ["--set", "time.duration=0.06", "--set", "particles.spacing=0.05",
        "--set", "output.frame_interval=0.02", "--quiet"]


def check_sidecar(h5_path) -> int:
    """Assert the sidecar of ``h5_path`` matches the file; returns its number of frames."""
    xmf = h5_path.with_suffix(".xmf")
    root = ET.parse(xmf).getroot()
    assert root.tag == "Xdmf" and root.get("Version") == "3.0"
    collection = root.find("Domain/Grid")
    assert collection.get("GridType") == "Collection"
    assert collection.get("CollectionType") == "Temporal"
    grids = collection.findall("Grid")
    with open_read(h5_path) as f:
        n = f["particles/kind"].shape[0]
        nf = f["frames/t"].shape[0]
        assert len(grids) == nf
        times = [float(g.find("Time").get("Value")) for g in grids]
        assert np.array_equal(times, f["frames/t"][:])
        for g in grids:
            topo = g.find("Topology")
            assert topo.get("TopologyType") == "Polyvertex"
            assert int(topo.get("NumberOfElements")) == n
            assert g.find("Geometry").get("GeometryType") == "XY"
            assert {a.get("Name") for a in g.findall("Attribute")} == {"velocity", "pressure",
                                                                         "kind"}
        n_items = 0
        for item in root.iter("DataItem"):
            if item.get("Format") != "HDF":
                continue
            n_items += 1
            name, ds = item.text.strip().split(":")
            assert name == h5_path.name
            assert ds in f, ds
            dims = tuple(int(v) for v in item.get("Dimensions").split())
            assert f[ds].shape == dims, (ds, f[ds].shape, dims)
            kind = f[ds].dtype.kind
            expected_type = {"f": "Float", "i": "Char" if f[ds].dtype.itemsize == 1 else "Int"}
            assert item.get("NumberType") == expected_type[kind], (ds, item.get("NumberType"))
            assert int(item.get("Precision")) == f[ds].dtype.itemsize, ds
        assert n_items == 4 * nf  # position, velocity, pressure, kind per frame
        for slab in root.iter("DataItem"):
            if slab.get("ItemType") != "HyperSlab":
                continue
            sel_item, data_item = slab.findall("DataItem")
            dims = [int(v) for v in data_item.get("Dimensions").split()]
            sel = np.array(sel_item.text.split(), int).reshape(3, len(dims))
            start, stride, count = sel
            assert (start >= 0).all() and (stride >= 1).all()
            assert (start + (count - 1) * stride < dims).all(), (start, count, dims)
            out_dims = [int(v) for v in slab.get("Dimensions").split()]
            assert [c for c in count if c != 1] == [d for d in out_dims if d != 1]
    return nf


def test_sidecar_of_a_finished_run(tmp_path):
    out = tmp_path / "x.h5"
    assert main(["run", "hydrostatic", *TINY, "--out", str(out)]) == 0
    assert check_sidecar(out) == 4  # t = 0, 0.02, 0.04, 0.06


def test_sidecar_of_a_stopped_run_and_after_resume(tmp_path):
    from jaxmps import load_scene
    from jaxmps.simulate import simulate

    scene = load_scene("hydrostatic", {"time.duration": 0.06, "particles.spacing": 0.05,
                                       "output.frame_interval": 0.02})
    out = tmp_path / "s.h5"
    calls = []

    class Stop(Exception):
        pass

    def stop_after_two(info):
        calls.append(info["steps"])
        if len(calls) == 2:
            raise Stop

    with pytest.raises(Stop):
        simulate(scene, out=out, progress=stop_after_two)
    assert check_sidecar(out) == 3  # t = 0 and two chunks
    with h5py.File(out) as f:
        assert valid_lengths(f)["frames"] == 3 and not f.attrs["complete"]
    assert main(["run", "--resume", "--out", str(out), "--quiet"]) == 0
    assert check_sidecar(out) == 4
