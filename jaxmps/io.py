"""HDF5 output, written incrementally chunk by chunk (h5py).

Owns the file layout; must not run physics. Layout (later versions add to it, never rename):

- ``/particles/kind`` (N,) int8; root attribute ``kinds`` = JSON map name -> code
- ``/frames/t`` (F,) s, ``/frames/position`` (F, N, 2) m, ``/frames/velocity`` (F, N, 2) m/s,
  ``/frames/pressure`` (F, N) Pa
- ``/gauges/x`` (G,) m, ``/gauges/t`` (T,) s, ``/gauges/eta`` (T, G) m (offset removed)
- ``/probes/points`` (P, 2) m, ``/probes/t`` (T,) s, ``/probes/pressure`` (T, P) Pa
- ``/diagnostics/<name>`` (S,) per step: cg_iterations, cg_residual, n_surface, max_speed,
  min_distance, rebuilt
- root attributes ``scene`` (resolved scene, TOML), ``jaxmps_version``, ``jax_version``,
  ``backend``, ``n_particles``, ``n_steps``, ``wall_time_s``, ``complete`` (bool)

Coordinates: x = 0 at the inner face of the left wall (paddle mean face), z = 0 at the bed.
Every chunk is flushed, so a killed run leaves a readable file holding all chunks before it.
An XDMF sidecar (FILE.xmf, rewritten at each flush) lets ParaView open the frames as a time
series of point clouds with velocity, pressure and kind.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import h5py
import numpy as np

__all__ = ["Writer"]


class Writer:
    """Incremental writer of the layout above."""

    def __init__(self, path: str | Path, kind: np.ndarray, kinds_json: str, scene_toml: str,
                 attrs: dict[str, Any], gauge_x: np.ndarray | None = None,
                 probe_points: np.ndarray | None = None, dtype=np.float32):
        self.path = Path(path)
        self.f = h5py.File(self.path, "w")
        n = len(kind)
        self.f.create_dataset("particles/kind", data=np.asarray(kind, np.int8))
        self.f.attrs["kinds"] = kinds_json
        self.f.attrs["scene"] = scene_toml
        self.f.attrs["complete"] = False
        for k, v in attrs.items():
            self.f.attrs[k] = v
        fr = self.f.create_group("frames")
        fr.create_dataset("t", shape=(0,), maxshape=(None,), dtype=np.float64)
        fr.create_dataset("position", shape=(0, n, 2), maxshape=(None, n, 2), dtype=dtype,
                          chunks=(1, n, 2))
        fr.create_dataset("velocity", shape=(0, n, 2), maxshape=(None, n, 2), dtype=dtype,
                          chunks=(1, n, 2))
        fr.create_dataset("pressure", shape=(0, n), maxshape=(None, n), dtype=dtype,
                          chunks=(1, n))
        if gauge_x is not None:
            g = self.f.create_group("gauges")
            g.create_dataset("x", data=np.asarray(gauge_x, np.float64))
            g.create_dataset("t", shape=(0,), maxshape=(None,), dtype=np.float64)
            g.create_dataset("eta", shape=(0, len(gauge_x)), maxshape=(None, len(gauge_x)),
                             dtype=np.float64)
        if probe_points is not None:
            p = self.f.create_group("probes")
            p.create_dataset("points", data=np.asarray(probe_points, np.float64))
            p.create_dataset("t", shape=(0,), maxshape=(None,), dtype=np.float64)
            p.create_dataset("pressure", shape=(0, len(probe_points)),
                             maxshape=(None, len(probe_points)), dtype=np.float64)
        self.f.create_group("diagnostics")
        self.f.flush()

    @staticmethod
    def _append(ds, data: np.ndarray) -> None:
        data = np.asarray(data)
        k = ds.shape[0]
        ds.resize(k + data.shape[0], axis=0)
        ds[k:] = data

    def frame(self, t: float, position, velocity, pressure) -> None:
        fr = self.f["frames"]
        self._append(fr["t"], np.array([t]))
        self._append(fr["position"], np.asarray(position)[None])
        self._append(fr["velocity"], np.asarray(velocity)[None])
        self._append(fr["pressure"], np.asarray(pressure)[None])

    def gauges(self, t: np.ndarray, eta: np.ndarray) -> None:
        self._append(self.f["gauges/t"], t)
        self._append(self.f["gauges/eta"], eta)

    def probes(self, t: np.ndarray, pressure: np.ndarray) -> None:
        self._append(self.f["probes/t"], t)
        self._append(self.f["probes/pressure"], pressure)

    def diagnostics(self, values: dict[str, np.ndarray]) -> None:
        d = self.f["diagnostics"]
        for k, v in values.items():
            v = np.asarray(v).reshape(-1)
            if k not in d:
                d.create_dataset(k, shape=(0,), maxshape=(None,), dtype=v.dtype)
            self._append(d[k], v)

    def flush(self, **attrs: Any) -> None:
        for k, v in attrs.items():
            self.f.attrs[k] = v
        self.f.flush()
        self.write_xdmf()

    @property
    def xdmf_path(self) -> Path:
        return self.path.with_suffix(".xmf")

    def write_xdmf(self) -> None:
        """ParaView sidecar: the frames as a temporal collection of point clouds (XY geometry,
        point data velocity, pressure, kind), each a hyperslab of the HDF5 datasets."""
        fr = self.f["frames"]
        nf, n = fr["position"].shape[0], fr["position"].shape[1]
        prec = fr["position"].dtype.itemsize
        h5 = self.path.name
        times = fr["t"][:]

        def slab(ds: str, i: int, shape3: bool) -> str:
            if shape3:
                sel = f"{i} 0 0 1 1 1 1 {n} 2"
                return (f'<DataItem ItemType="HyperSlab" Dimensions="{n} 2">'
                        f'<DataItem Dimensions="3 3" Format="XML">{sel}</DataItem>'
                        f'<DataItem Dimensions="{nf} {n} 2" NumberType="Float" '
                        f'Precision="{prec}" Format="HDF">{h5}:{ds}</DataItem></DataItem>')
            sel = f"{i} 0 1 1 1 {n}"
            return (f'<DataItem ItemType="HyperSlab" Dimensions="{n}">'
                    f'<DataItem Dimensions="3 2" Format="XML">{sel}</DataItem>'
                    f'<DataItem Dimensions="{nf} {n}" NumberType="Float" '
                    f'Precision="{prec}" Format="HDF">{h5}:{ds}</DataItem></DataItem>')

        grids = []
        for i in range(nf):
            grids.append(
                f'<Grid Name="frame{i}" GridType="Uniform"><Time Value="{float(times[i])!r}"/>'
                f'<Topology TopologyType="Polyvertex" NumberOfElements="{n}" '
                f'NodesPerElement="1"/>'
                f'<Geometry GeometryType="XY">{slab("/frames/position", i, True)}</Geometry>'
                f'<Attribute Name="velocity" AttributeType="Vector" Center="Node">'
                f'{slab("/frames/velocity", i, True)}</Attribute>'
                f'<Attribute Name="pressure" AttributeType="Scalar" Center="Node">'
                f'{slab("/frames/pressure", i, False)}</Attribute>'
                f'<Attribute Name="kind" AttributeType="Scalar" Center="Node">'
                f'<DataItem Dimensions="{n}" NumberType="Char" Format="HDF">'
                f'{h5}:/particles/kind</DataItem></Attribute></Grid>')
        text = ('<?xml version="1.0" ?>\n<Xdmf Version="3.0"><Domain>'
                '<Grid Name="particles" GridType="Collection" CollectionType="Temporal">'
                + "\n".join(grids) + "</Grid></Domain></Xdmf>\n")
        tmp = self.xdmf_path.with_suffix(".xmf.tmp")
        tmp.write_text(text)
        tmp.replace(self.xdmf_path)

    def close(self, **attrs: Any) -> None:
        self.flush(**attrs)
        self.f.close()
