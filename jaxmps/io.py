"""HDF5 output, written incrementally chunk by chunk (h5py), with a checkpoint to resume from.

Owns the file layout, its crash safety and the reading back of a run's file; must not run
physics (numpy and h5py only). Layout (later versions add to it, never rename):

- ``/particles/kind`` (N,) int8; root attribute ``kinds`` = JSON map name -> code;
  ``/particles/position0`` (N, 2) m float64: the model's particle positions at t = 0 (the
  fluid where ``particles.settle`` put it), from which a resumed run rebuilds its model
  instead of settling again (files written before it was added have none)
- ``/frames/t`` (F,) s, ``/frames/position`` (F, N, 2) m, ``/frames/velocity`` (F, N, 2) m/s,
  ``/frames/pressure`` (F, N) Pa
- ``/gauges/x`` (G,) m, ``/gauges/t`` (T,) s, ``/gauges/eta`` (T, G) m (offset removed),
  ``/gauges/raw0`` (G,) m: the raw readings at t = 0 that are subtracted (in the state's dtype)
- ``/probes/points`` (P, 2) m, ``/probes/t`` (T,) s, ``/probes/pressure`` (T, P) Pa,
  ``/probes/names`` (P,) strings (``p0``, ... for ``probes.points``, ``BODY.e{j}.{i}`` for a
  body's face probes; files written before it was added have no names)
- ``/observables/<name>/t`` (T,) s, ``/observables/<name>/value`` (T, ...): each of
  ``output.observables`` (:mod:`jaxmps.observables`), from t = 0
- ``/diagnostics/<name>`` (S,) per step: cg_iterations, cg_residual, n_surface, max_speed,
  min_distance, rebuilt, and paddle_offset (m, the active absorption's correction X_c) in a
  scene that has one
- ``/checkpoint``: the full model state at the end of the last completed chunk, double
  buffered so that a kill while it is being written leaves the previous one intact:
  ``/checkpoint/current`` () int8, the slot (0 or 1) holding the latest complete checkpoint, -1
  before the first chunk ends; ``/checkpoint/slot0`` and ``/checkpoint/slot1``, each with the
  :class:`~jaxmps.state.State` leaves by pytree path: ``position`` (N, 2) m, ``velocity``
  (N, 2) m/s, ``pressure`` (N,) Pa, ``pressure_prev`` (N,) Pa, ``n_prev`` (N,), ``time`` () s,
  ``step`` () int32, and a component's own (``paddle/x_c``, ``paddle/u_c``, ``paddle/eta_in``,
  ``paddle/x_hist`` with active absorption; files written before the state was nested hold
  one flat ``paddle`` (P,)), stored in the state's own dtype (bit-exact); the jax-md
  neighbour list ``neighbors_idx`` (N, K') int32 (the first ``neighbors_capacity`` () = K
  columns are valid), ``neighbors_reference`` (N, 2) m (shifted positions of its last
  build), ``cell_capacity`` () (-1: no cell list), so that a resumed run rebuilds the list on
  the same steps as an uninterrupted one; ``wall_time_s`` () s spent up to this state;
  ``lengths/frames``, ``lengths/gauges``, ``lengths/probes``, ``lengths/diagnostics`` () the
  dataset lengths that belong to this state. ``/checkpoint/params/delta`` and
  ``/checkpoint/params/stroke_gain`` () hold the run's traced :class:`~jaxmps.state.Params`.
- root attributes ``scene`` (resolved scene, TOML), ``jaxmps_version``, ``jax_version``,
  ``backend``, ``n_particles``, ``n_steps`` and ``wall_time_s`` (updated at every chunk),
  ``complete`` (bool, true once the run has ended); on a beach (``beach.slope`` > 0)
  ``shoreline_x`` (m) and, for a solitary wave, ``benchmark_t0`` (s), ``benchmark_T`` (s) and
  ``benchmark_crest_x`` (m): :func:`jaxmps.scene.beach_attributes`

Coordinates: x = 0 at the inner face of the left wall (paddle mean face), z = 0 at the bed.

Crash safety. The file is written with ``libver="latest"`` in HDF5's single-writer /
multiple-reader (SWMR) mode from its creation on, so its metadata on disk is consistent at every
moment. After each chunk the driver appends the chunk's data, then :meth:`Writer.checkpoint`
flushes, fills the other checkpoint slot, flushes, and only then points ``current`` at it. A
run killed at any point (even SIGKILL) leaves a file whose current checkpoint and the data up to
its lengths are complete; rows past them (a chunk being appended) are discarded on resume.
HDF5 marks such a file as still open for writing: it opens read-only with
``h5py.File(path, "r", swmr=True)`` (what :func:`open_read` does), also while the run is going
on, and ``jaxmps run --resume`` rewrites it as a clean file before continuing. While a writer is
alive it holds a POSIX lock on the file, so a second writer (``--resume``, ``--force``) refuses.

An XDMF sidecar (FILE.xmf, rewritten at each flush) lets ParaView open the frames as a time
series of point clouds with velocity, pressure and kind.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import h5py
import numpy as np

try:  # POSIX only; elsewhere a second writer is not detected
    import fcntl
except ImportError:  # pragma: no cover
    fcntl = None  # type: ignore[assignment]

__all__ = [
    "STATE_FIELDS",
    "Checkpoint",
    "OutputError",
    "RunFile",
    "Writer",
    "inspect",
    "open_read",
    "read_checkpoint",
    "valid_lengths",
    "writer_alive",
]

STATE_FIELDS = ("position", "velocity", "pressure", "pressure_prev", "n_prev", "time", "step")
"""The :class:`~jaxmps.state.State` leaves every scene has; a scene's components add theirs
(e.g. ``paddle/x_c``): a checkpoint slot stores whatever leaves the driver hands it, by their
pytree path (:func:`jaxmps.state.flatten_state`)."""

_SLOT_RESERVED = ("neighbors_idx", "neighbors_reference", "neighbors_capacity",
                  "cell_capacity", "wall_time_s", "lengths")

_SERIES = {  # length key -> datasets that share it
    "frames": ("frames/t", "frames/position", "frames/velocity", "frames/pressure"),
    "gauges": ("gauges/t", "gauges/eta"),
    "probes": ("probes/t", "probes/pressure"),
}


def _series(f: h5py.File) -> dict[str, tuple[str, ...]]:
    """The file's series: the fixed ones and each ``/observables/<name>`` (t and value)."""
    out = dict(_SERIES)
    for name in f.get("observables", {}):
        out[f"observables/{name}"] = (f"observables/{name}/t", f"observables/{name}/value")
    return out


class OutputError(ValueError):
    """A run file that cannot be used as asked: the message is one line naming the file."""


@dataclass(frozen=True)
class Checkpoint:
    """A checkpoint slot read back (numpy): ``state`` maps each state leaf's path (``position``,
    ``paddle/x_c``, ...; a file written before the state was nested has one flat ``paddle``)
    to its array in the stored dtype; ``neighbors_idx`` (N, K) int32,
    ``neighbors_reference`` (N, 2) m, ``cell_capacity`` (None: no cell list); ``wall_time_s``
    s; ``lengths`` of the datasets (frames, gauges, probes, diagnostics); ``params`` (delta,
    stroke_gain) as 0-d arrays; ``gauge_raw0`` (G,) m or None."""

    state: dict[str, np.ndarray]
    neighbors_idx: np.ndarray
    neighbors_reference: np.ndarray
    cell_capacity: int | None
    wall_time_s: float
    lengths: dict[str, int]
    params: dict[str, np.ndarray]
    gauge_raw0: np.ndarray | None

    @property
    def step(self) -> int:
        return int(self.state["step"])

    @property
    def time(self) -> float:
        return float(self.state["time"])


@dataclass(frozen=True)
class RunFile:
    """What a run's file says about itself: its scene (TOML), whether the run ended, and the
    step and time (s) of its latest checkpoint (None: no chunk completed)."""

    path: Path
    scene_toml: str
    complete: bool
    n_steps: int
    checkpoint_step: int | None
    checkpoint_time: float | None


def open_read(path: str | Path) -> h5py.File:
    """Open a run's file read-only: a closed file normally, a killed or running one as an SWMR
    reader. Raises the first ``OSError`` when neither works."""
    try:
        return h5py.File(path, "r")
    except OSError as err:
        try:
            return h5py.File(path, "r", swmr=True)
        except OSError:
            raise err from None


def writer_alive(path: str | Path) -> bool:
    """True when another process holds the writer's lock on ``path`` (a run still going on)."""
    if fcntl is None:
        return False
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return False
    try:
        fcntl.lockf(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
    except OSError:
        return True
    finally:
        os.close(fd)  # also releases the probe's own lock
    return False


def _slot_state(g: h5py.Group) -> dict[str, np.ndarray]:
    """Every state leaf of a checkpoint slot, by its path below the slot."""
    out: dict[str, np.ndarray] = {}

    def visit(name: str, obj) -> None:
        if isinstance(obj, h5py.Dataset) and name.split("/")[0] not in _SLOT_RESERVED:
            out[name] = obj[()]

    g.visititems(visit)
    missing = [n for n in STATE_FIELDS if n not in out]
    if missing:
        raise OutputError(f"{g.file.filename!r}: checkpoint {g.name} has no {missing[0]!r}")
    return out


def _lengths(g: h5py.Group) -> dict[str, int]:
    out: dict[str, int] = {}
    g.visititems(lambda name, obj: out.__setitem__(name, int(obj[()]))
                 if isinstance(obj, h5py.Dataset) else None)
    return out


def read_checkpoint(f: h5py.File) -> Checkpoint | None:
    """The latest complete checkpoint of an open run file, or None before the first chunk."""
    if "checkpoint/current" not in f:
        return None
    slot = int(f["checkpoint/current"][()])
    if slot < 0:
        return None
    g = f[f"checkpoint/slot{slot}"]
    k = int(g["neighbors_capacity"][()])
    cell = int(g["cell_capacity"][()])
    params = f["checkpoint/params"]
    return Checkpoint(
        state=_slot_state(g),
        neighbors_idx=g["neighbors_idx"][:, :k],
        neighbors_reference=g["neighbors_reference"][()],
        cell_capacity=None if cell < 0 else cell,
        wall_time_s=float(g["wall_time_s"][()]),
        lengths=_lengths(g["lengths"]),
        params={name: params[name][()] for name in params},
        gauge_raw0=f["gauges/raw0"][()] if "gauges/raw0" in f else None,
    )


def valid_lengths(f: h5py.File) -> dict[str, int]:
    """Rows of each series (frames, gauges, probes, diagnostics) that hold finished chunks: all
    of them in a complete file, those of the latest checkpoint in a killed one."""
    ck = None if bool(f.attrs.get("complete", True)) else read_checkpoint(f)
    if ck is not None:
        return dict(ck.lengths)
    out = {name: f[ds[0]].shape[0] for name, ds in _series(f).items() if ds[0] in f}
    diag = [f["diagnostics"][k].shape[0] for k in f.get("diagnostics", {})]
    out["diagnostics"] = min(diag) if diag else 0
    return out


def inspect(path: str | Path) -> RunFile:
    """Read a run's file header; :class:`OutputError` (one line) if it is missing, not HDF5,
    not written by jaxmps, or being written by another process."""
    path = Path(path)
    if not path.exists():
        raise OutputError(f"{str(path)!r} does not exist")
    if path.is_dir():
        raise OutputError(f"{str(path)!r} is a directory, not a run file")
    if not h5py.is_hdf5(path):
        raise OutputError(f"{str(path)!r} is not an HDF5 file")
    if writer_alive(path):
        raise OutputError(f"{str(path)!r} is being written by another process (a run still "
                          "going on)")
    try:
        with open_read(path) as f:
            if "scene" not in f.attrs or "particles/kind" not in f:
                raise OutputError(f"{str(path)!r} is not a jaxmps run file (no scene attribute)")
            ck = read_checkpoint(f)
            return RunFile(path=path, scene_toml=str(f.attrs["scene"]),
                           complete=bool(f.attrs.get("complete", False)),
                           n_steps=int(f.attrs.get("n_steps", 0)),
                           checkpoint_step=None if ck is None else ck.step,
                           checkpoint_time=None if ck is None else ck.time)
    except OSError as err:
        raise OutputError(f"{str(path)!r} cannot be opened: {' '.join(str(err).split())}"
                          ) from None
    except KeyError as err:
        raise OutputError(f"{str(path)!r} has a damaged checkpoint ({err})") from None


def _lock(path: Path) -> int | None:
    """Take the writer's lock on ``path`` (POSIX record lock, released when the process ends)."""
    if fcntl is None:
        return None
    fd = os.open(path, os.O_RDWR)
    try:
        fcntl.lockf(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        os.close(fd)
        raise OutputError(f"{str(path)!r} is being written by another process") from None
    return fd


class Writer:
    """Incremental, crash-safe writer of the layout above.

    ``dtype`` is the state's dtype (float32 or float64): frames, the checkpoint and
    ``/gauges/raw0`` are stored in it. ``diagnostics`` maps every per-step diagnostic name to
    its dtype and ``params`` the traced parameters to 0-d values: all datasets exist before the
    file enters SWMR mode, which allows appending and overwriting but not creating.
    """

    def __init__(self, path: str | Path, kind: np.ndarray, kinds_json: str, scene_toml: str,
                 attrs: dict[str, Any], gauge_x: np.ndarray | None = None,
                 probe_points: np.ndarray | None = None, dtype=np.float32,
                 probe_names: Sequence[str] | None = None,
                 diagnostics: Mapping[str, Any] | None = None,
                 params: Mapping[str, Any] | None = None,
                 state_shapes: Mapping[str, tuple[tuple[int, ...], Any]] | None = None,
                 observables: Mapping[str, tuple[tuple[int, ...], Any]] | None = None,
                 wavemaker: Mapping[str, np.ndarray] | None = None,
                 position0: np.ndarray | None = None):
        self.path = Path(path)
        if position0 is not None:  # checked before the file is touched
            position0 = np.asarray(position0, np.float64)
            if position0.shape != (len(kind), 2):
                raise ValueError(f"position0: shape {position0.shape}, not ({len(kind)}, 2)")
        if self.path.exists() and writer_alive(self.path):
            raise OutputError(f"{str(self.path)!r} is being written by another process")
        self.f = h5py.File(self.path, "w", libver="latest")
        n = len(kind)
        f = self.f
        f.create_dataset("particles/kind", data=np.asarray(kind, np.int8))
        if position0 is not None:
            f.create_dataset("particles/position0", data=position0)
        f.attrs["kinds"] = kinds_json
        f.attrs["scene"] = scene_toml
        f.attrs["complete"] = False
        f.attrs["n_steps"] = 0
        f.attrs["wall_time_s"] = 0.0
        for k, v in attrs.items():
            f.attrs[k] = v
        fr = f.create_group("frames")
        fr.create_dataset("t", shape=(0,), maxshape=(None,), dtype=np.float64)
        fr.create_dataset("position", shape=(0, n, 2), maxshape=(None, n, 2), dtype=dtype,
                          chunks=(1, n, 2))
        fr.create_dataset("velocity", shape=(0, n, 2), maxshape=(None, n, 2), dtype=dtype,
                          chunks=(1, n, 2))
        fr.create_dataset("pressure", shape=(0, n), maxshape=(None, n), dtype=dtype,
                          chunks=(1, n))
        if gauge_x is not None:
            g = f.create_group("gauges")
            g.create_dataset("x", data=np.asarray(gauge_x, np.float64))
            g.create_dataset("raw0", shape=(len(gauge_x),), dtype=dtype)
            g.create_dataset("t", shape=(0,), maxshape=(None,), dtype=np.float64)
            g.create_dataset("eta", shape=(0, len(gauge_x)), maxshape=(None, len(gauge_x)),
                             dtype=np.float64)
        if probe_points is not None:
            p = f.create_group("probes")
            p.create_dataset("points", data=np.asarray(probe_points, np.float64))
            if probe_names is not None:
                p.create_dataset("names", data=list(probe_names), dtype=h5py.string_dtype())
            p.create_dataset("t", shape=(0,), maxshape=(None,), dtype=np.float64)
            p.create_dataset("pressure", shape=(0, len(probe_points)),
                             maxshape=(None, len(probe_points)), dtype=np.float64)
        for name, (shape, _dtype) in (observables or {}).items():
            o = f.create_group(f"observables/{name}")
            o.create_dataset("t", shape=(0,), maxshape=(None,), dtype=np.float64)
            o.create_dataset("value", shape=(0, *shape), maxshape=(None, *shape),
                             dtype=np.float64)
        for name, value in (wavemaker or {}).items():
            f.create_dataset(f"wavemaker/{name}", data=np.asarray(value))
        d = f.create_group("diagnostics")
        for name, dt in (diagnostics or {}).items():
            d.create_dataset(name, shape=(0,), maxshape=(None,), dtype=np.dtype(dt))
        ck = f.create_group("checkpoint")
        ck.create_dataset("current", data=np.int8(-1))
        pg = ck.create_group("params")
        for name, v in (params or {}).items():
            pg.create_dataset(name, data=np.asarray(v))
        if state_shapes is None:  # the leaves every scene has
            state_shapes = {"position": ((n, 2), dtype), "velocity": ((n, 2), dtype),
                            "pressure": ((n,), dtype), "pressure_prev": ((n,), dtype),
                            "n_prev": ((n,), dtype), "time": ((), dtype),
                            "step": ((), np.int32)}
        for s in (0, 1):
            sg = ck.create_group(f"slot{s}")
            for name, (shape, dt) in state_shapes.items():
                sg.create_dataset(name, shape=tuple(shape), dtype=np.dtype(dt))
            sg.create_dataset("neighbors_idx", shape=(n, 0), maxshape=(n, None), dtype=np.int32,
                              chunks=(n, 1))
            sg.create_dataset("neighbors_reference", shape=(n, 2), dtype=dtype)
            sg.create_dataset("neighbors_capacity", data=np.int64(0))
            sg.create_dataset("cell_capacity", data=np.int64(-1))
            sg.create_dataset("wall_time_s", data=np.float64(0.0))
            for name in (*_series(f), "diagnostics"):
                sg.create_dataset(f"lengths/{name}", data=np.int64(0))
        self._start()

    @classmethod
    def resume(cls, path: str | Path) -> tuple[Writer, Checkpoint]:
        """Reopen a killed or interrupted run's file for appending, from its latest checkpoint.

        The file is first rewritten as a clean copy (read as an SWMR reader, datasets cut back
        to the checkpoint's lengths) that atomically replaces it; the original stays untouched
        until then. Raises :class:`OutputError` if it is complete, has no checkpoint or is being
        written by another process.
        """
        path = Path(path)
        info = inspect(path)
        if info.complete:
            raise OutputError(f"{str(path)!r} holds a complete run; nothing to resume")
        tmp = path.with_name(path.name + ".resume-tmp")
        with open_read(path) as src:
            ck = read_checkpoint(src)
            if ck is None:
                raise OutputError(f"{str(path)!r} has no checkpoint (stopped before its first "
                                  "chunk ended); start it again with --force")
            try:
                with h5py.File(tmp, "w", libver="latest") as dst:
                    for name in src:
                        src.copy(src[name], dst, name=name)
                    for k, v in src.attrs.items():
                        dst.attrs[k] = v
                    for key, names in _series(dst).items():
                        for ds in names:
                            if ds in dst:
                                dst[ds].resize(ck.lengths[key], axis=0)
                    for ds in dst["diagnostics"].values():
                        ds.resize(ck.lengths["diagnostics"], axis=0)
                    dst.attrs["n_steps"] = ck.step
                    dst.attrs["wall_time_s"] = ck.wall_time_s
                os.replace(tmp, path)
            finally:
                if tmp.exists():
                    tmp.unlink()
        self = cls.__new__(cls)
        self.path = path
        self.f = h5py.File(path, "r+", libver="latest")
        self._start()
        self.write_xdmf()
        return self, ck

    def _start(self) -> None:
        self.f.flush()
        self.f.swmr_mode = True
        try:
            self._lock_fd = _lock(self.path)
        except OutputError:
            self.f.close()
            raise

    @staticmethod
    def _append(ds, data: np.ndarray) -> None:
        data = np.asarray(data)
        k = ds.shape[0]
        ds.resize(k + data.shape[0], axis=0)
        ds[k:] = data

    def frame(self, t: float, position, velocity, pressure) -> None:
        """Append one frame: t s, position (N, 2) m, velocity (N, 2) m/s, pressure (N,) Pa."""
        fr = self.f["frames"]
        self._append(fr["t"], np.array([t]))
        self._append(fr["position"], np.asarray(position)[None])
        self._append(fr["velocity"], np.asarray(velocity)[None])
        self._append(fr["pressure"], np.asarray(pressure)[None])

    def gauge_raw0(self, raw0: np.ndarray) -> None:
        """Store the raw gauge readings (G,) m at t = 0 that ``eta`` is relative to."""
        self.f["gauges/raw0"][...] = np.asarray(raw0)

    def gauges(self, t: np.ndarray, eta: np.ndarray) -> None:
        """Append gauge samples: t (T,) s, eta (T, G) m."""
        self._append(self.f["gauges/t"], t)
        self._append(self.f["gauges/eta"], eta)

    def observable(self, name: str, t: np.ndarray, value: np.ndarray) -> None:
        """Append samples of the observable ``name``: t (T,) s, value (T, ...)."""
        self._append(self.f[f"observables/{name}/t"], t)
        self._append(self.f[f"observables/{name}/value"], value)

    def probes(self, t: np.ndarray, pressure: np.ndarray) -> None:
        """Append probe samples: t (T,) s, pressure (T, P) Pa."""
        self._append(self.f["probes/t"], t)
        self._append(self.f["probes/pressure"], pressure)

    def diagnostics(self, values: dict[str, np.ndarray]) -> None:
        """Append per-step diagnostics (S,) each; every name was declared at creation."""
        d = self.f["diagnostics"]
        for k, v in values.items():
            if k not in d:
                raise KeyError(f"diagnostic {k!r} was not declared when the file was created")
            self._append(d[k], np.asarray(v).reshape(-1))

    def checkpoint(self, state: Mapping[str, np.ndarray], neighbors_idx: np.ndarray,
                   neighbors_reference: np.ndarray, cell_capacity: int | None,
                   wall_time_s: float) -> None:
        """Record the state at the end of a chunk, after that chunk's data were appended.

        ``state`` maps each state leaf's path to its array (stored in the dtype the file
        declared for it, which must be its own: nothing is rounded). Writes the slot not
        pointed at, flushes, then flips ``/checkpoint/current`` and flushes again (see the
        module docstring).
        """
        ck = self.f["checkpoint"]
        slot = 1 - int(ck["current"][()]) if int(ck["current"][()]) >= 0 else 0
        g = ck[f"slot{slot}"]
        unknown = [k for k in state if k not in g]
        if unknown:
            raise KeyError(f"checkpoint: state leaf {unknown[0]!r} was not declared when the "
                           "file was created")
        for name, a in state.items():
            a = np.asarray(a)
            if a.dtype != g[name].dtype:
                raise TypeError(f"checkpoint {name}: {a.dtype} is not the file's {g[name].dtype}")
            g[name][...] = a
        idx = np.asarray(neighbors_idx, np.int32)
        k = idx.shape[1]
        if k > g["neighbors_idx"].shape[1]:
            g["neighbors_idx"].resize(k, axis=1)
        g["neighbors_idx"][:, :k] = idx
        g["neighbors_capacity"][()] = k
        g["neighbors_reference"][...] = np.asarray(neighbors_reference)
        g["cell_capacity"][()] = -1 if cell_capacity is None else int(cell_capacity)
        g["wall_time_s"][()] = float(wall_time_s)
        for name, names in _series(self.f).items():
            g[f"lengths/{name}"][()] = self.f[names[0]].shape[0] if names[0] in self.f else 0
        diag = [ds.shape[0] for ds in self.f["diagnostics"].values()]
        g["lengths/diagnostics"][()] = min(diag) if diag else 0
        self.f.flush()
        ck["current"][()] = slot
        self.flush(n_steps=int(np.asarray(state["step"])), wall_time_s=float(wall_time_s))

    def flush(self, **attrs: Any) -> None:
        """Update existing root attributes in place (SWMR allows no new ones), flush to disk
        and rewrite the XDMF sidecar."""
        for k, v in attrs.items():
            self.f.attrs.modify(k, v)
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
                f'<DataItem Dimensions="{n}" NumberType="Char" Precision="1" Format="HDF">'
                f'{h5}:/particles/kind</DataItem></Attribute></Grid>')
        text = ('<?xml version="1.0" ?>\n<Xdmf Version="3.0"><Domain>'
                '<Grid Name="particles" GridType="Collection" CollectionType="Temporal">'
                + "\n".join(grids) + "</Grid></Domain></Xdmf>\n")
        tmp = self.xdmf_path.with_suffix(".xmf.tmp")
        tmp.write_text(text)
        tmp.replace(self.xdmf_path)

    def close(self, **attrs: Any) -> None:
        """Final flush (with ``attrs``, e.g. ``complete=True``) and close; releases the lock."""
        if not self.f:  # already closed
            return
        try:
            self.flush(**attrs)
        finally:
            self.f.close()
            if getattr(self, "_lock_fd", None) is not None:
                os.close(self._lock_fd)
                self._lock_fd = None
