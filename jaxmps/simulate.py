"""Driver: chunks of jitted ``lax.scan`` with neighbour-list overflow handling, error checks,
progress, incremental output with a checkpoint after every chunk, and resuming from it.

Owns everything between chunks (I/O, progress, re-allocation, error reporting, checkpoints); the
physics is the step of :mod:`jaxmps.step`, unchanged. A chunk is a nested scan: the outer scan
over gauge samples, the inner one over the ``sample_every`` steps between samples. When frames
are saved, one chunk spans one frame interval (rounded to whole gauge samples). Chunks are laid
out from step 0, so a run resumed from a chunk's end continues on the same chunk boundaries.

After each chunk the driver checks the neighbour list's overflow flag (neighbour capacity or
cell capacity); on overflow it re-allocates from the end-of-chunk positions, with more room on
each retry, and re-runs the chunk from its start, so an overflow never changes the result.
Non-finite values or particles leaving the domain raise :class:`SimulationError` naming the
step, the time and the number of particles affected.

With an output file, the end of every chunk is a checkpoint (:mod:`jaxmps.io`): the state, the
neighbour list and the traced parameters. :func:`resume` continues a killed or interrupted run
from it; since the neighbour list is restored as it was (not re-allocated), the continued run
computes exactly what the uninterrupted one would have.
"""

from __future__ import annotations

import time
import warnings
from collections import OrderedDict
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from jaxmps.io import Checkpoint
from jaxmps.neighbors import partition  # jax_md.partition, loaded without jax_md/__init__
from jaxmps.pressure import SolverWarning
from jaxmps.scene import Scene, beach_attributes, from_toml
from jaxmps.state import Params, State, flatten_state, unflatten_state
from jaxmps.step import Model, cached, default_params, model_for, static_key
from jaxmps.trajectory import trajectory

__all__ = ["SimulationError", "SolverWarning", "RunResult", "Runner", "resume", "runner_for",
           "simulate"]


class SimulationError(RuntimeError):
    """A run that went wrong (non-finite values, escaped particles, repeated overflow, a CG
    solve that did not converge with ``solver.nonconverged = 'error'``)."""


@dataclass
class RunResult:
    """What a run returns. Gauge elevations (T, G) m with the still-water offset removed."""

    gauge_t: np.ndarray
    gauge_eta: np.ndarray
    gauge_raw0: np.ndarray
    probe_t: np.ndarray
    probe_pressure: np.ndarray
    diagnostics: dict[str, np.ndarray]
    state: State
    n_steps: int
    wall_time_s: float
    n_particles: int
    reallocations: int
    capacity: int
    frames: list[tuple[float, np.ndarray, np.ndarray, np.ndarray]] = field(default_factory=list)
    cg_nonconverged: int = 0  # steps whose CG solve stopped at cg_maxiter above cg_tol
    # output.observables by name: (t (T,) s, value (T, ...)), from t = 0 (the continuation only
    # for a resumed Runner.run; the whole run from resume()).
    observables: dict[str, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)


def _chunk(step, sample, state: State, params: Params, nbrs, n_samples: int, inner_steps: int):
    (state, nbrs), (samples, diags) = trajectory(step, sample, n_samples, inner_steps)(
        (state, nbrs), params)
    return state, nbrs, samples, diags


class Runner:
    """A compiled scene: reuse it for several runs of the same scene (tests, batches)."""

    def __init__(self, scene: Scene | Model):
        self.model = scene if isinstance(scene, Model) else model_for(scene)
        # The model is shared by scenes that differ only in duration and name: those come
        # from this runner's own scene.
        self.scene = scene.scene if isinstance(scene, Model) else scene
        self.config = self.scene.compile()
        m = self.model
        self._chunk = jax.jit(partial(_chunk, m.make_step(), m.make_sample()),
                              static_argnames=("n_samples", "inner_steps"))
        self._sample = jax.jit(m.make_sample())
        self._cell_list_fn = None

    def _run_chunk(self, state, params, nbrs, n_samples, inner_steps):
        return self._chunk(state, params, nbrs, n_samples=n_samples, inner_steps=inner_steps)

    def allocate(self, position, extra_capacity: int = 0):
        """A neighbour list for ``position`` (N, 2) m (not jittable).

        jax-md makes new cell-list functions at every allocation, and they are static fields of
        the list: each allocation would be a new jit cache key and recompile the chunk. The
        functions depend only on the plan, so every allocation of this runner shares the first.
        """
        nbrs = self.model.plan.allocate(position, extra_capacity=extra_capacity)
        if self._cell_list_fn is None:
            self._cell_list_fn = nbrs.cell_list_fn
        return nbrs.set(cell_list_fn=self._cell_list_fn)

    def restore_neighbors(self, checkpoint: Checkpoint):
        """The neighbour list saved in ``checkpoint``, exactly as it was (pairs, their order,
        reference positions, capacities), so the next rebuilds fall on the same steps."""
        nbrs = self.allocate(jnp.asarray(checkpoint.state["position"]))
        return nbrs.set(idx=jnp.asarray(checkpoint.neighbors_idx, jnp.int32),
                        reference_position=jnp.asarray(checkpoint.neighbors_reference),
                        max_occupancy=int(checkpoint.neighbors_idx.shape[1]),
                        cell_list_capacity=checkpoint.cell_capacity,
                        error=partition.PartitionError(jnp.zeros((), jnp.uint8)))

    def diagnostic_dtypes(self) -> dict[str, np.dtype]:
        """Per-step diagnostic names and dtypes (from an abstract evaluation of one step)."""
        m = self.model
        params = default_params(self.scene, m.dtype)
        state = m.initial_state(params)
        out = jax.eval_shape(m.make_step(), state, params, self.allocate(state.position))[2]
        return {k: np.dtype(v.dtype) for k, v in vars(out).items()
                if k != "n_bad" and v is not None}

    def run(
        self,
        params: Params | None = None,
        *,
        duration: float | None = None,
        writer: Any | None = None,
        progress: Callable[[dict[str, Any]], None] | None = None,
        keep_frames: bool = False,
        initial_capacity: int | None = None,
        state: State | None = None,
        max_retries: int = 8,
        resume: Checkpoint | None = None,
        wall_offset: float = 0.0,
    ) -> RunResult:
        """Run the scene from rest (or from ``state``) until ``duration`` s (default the
        scene's), or continue from a ``resume`` checkpoint.

        ``duration`` is the end time: a run from ``state`` at time t covers duration - t. With
        ``resume`` the state, neighbour list, parameters (unless ``params`` is given) and gauge
        offsets come from the checkpoint, nothing is written for its time (the file holds it),
        and the result holds only the continuation. ``writer`` (:class:`jaxmps.io.Writer`)
        receives every chunk and a checkpoint after it; ``wall_offset`` s is the wall time
        recorded before (checkpoints store the total). ``progress`` is called after every chunk
        with time, duration (s), steps, start_step, end_step, wall (s, this call),
        fraction and cg_iterations (the chunk's mean).
        """
        m = self.model
        cfg = self.config
        if resume is not None:
            pos = np.asarray(resume.state["position"])
            if pos.shape != (m.n, 2) or pos.dtype != m.dtype:
                raise ValueError(f"checkpoint: position {pos.shape} {pos.dtype} does not fit "
                                 f"the scene's ({m.n}, 2) {jnp.dtype(m.dtype)}")
            template = m.state_template(default_params(cfg, m.dtype))
            state = unflatten_state(template, {k: jnp.asarray(v)
                                               for k, v in resume.state.items()})
            if params is None:
                params = Params(**{k: jnp.asarray(v, m.dtype) for k, v in resume.params.items()})
        params = params if params is not None else default_params(cfg, m.dtype)
        state = state if state is not None else m.initial_state(params)
        if resume is not None:
            nbrs = self.restore_neighbors(resume)
        else:
            nbrs = self.allocate(state.position)
        if initial_capacity is not None:
            # Deliberately too small (tests): the first update rebuilds and flags overflow.
            k = int(initial_capacity)
            nbrs = nbrs.set(idx=nbrs.idx[:, :k], max_occupancy=k,
                            reference_position=nbrs.reference_position + 1e6)
        dt = m.dt
        se = m.sample_every
        duration = cfg.time.duration if duration is None else duration
        start_step = int(state.step)
        t_start = float(state.time)
        total_steps = max(1, int(round(duration / dt)) - start_step)
        # Whole gauge samples in chunks, then the remaining steps as one short sample.
        n_samples_total, remainder = divmod(total_steps, se)
        frames_on = cfg.output.frame_interval > 0 and (writer is not None or keep_frames)
        chunk_samples = (cfg.time.frames_chunk_samples if frames_on
                         else cfg.time.chunk_samples)
        if resume is not None and start_step % (chunk_samples * se):
            raise ValueError(f"checkpoint at step {start_step} is not on the scene's chunk grid "
                             f"({chunk_samples * se} steps)")
        if resume is not None:
            raw0: dict[str, np.ndarray] = {}
            if resume.gauge_raw0 is not None:
                raw0["gauges"] = np.asarray(resume.gauge_raw0)
        else:
            raw0 = {k: np.asarray(v) for k, v in self._sample(state).items()}
        g_t: list[np.ndarray] = []
        g_eta: list[np.ndarray] = []
        p_t: list[np.ndarray] = []
        p_p: list[np.ndarray] = []
        obs: dict[str, tuple[list[np.ndarray], list[np.ndarray]]] = {
            k: ([], []) for k in cfg.output.observables}
        if resume is None:
            for k, (ts, vs) in obs.items():
                ts.append(np.array([t_start]))
                vs.append(raw0[k][None])
            if "gauges" in raw0:
                g_t.append(np.array([t_start]))
                g_eta.append(np.zeros((1, raw0["gauges"].shape[0])))
            if "probes" in raw0:
                p_t.append(np.array([t_start]))
                p_p.append(raw0["probes"][None])
        diags: dict[str, list[np.ndarray]] = {}
        frames: list = []

        def save_frame(s: State):
            t = float(s.time)
            pos, vel, pr = (np.asarray(s.position), np.asarray(s.velocity),
                            np.asarray(s.pressure))
            if keep_frames:
                frames.append((t, pos, vel, pr))
            if writer is not None:
                writer.frame(t, pos, vel, pr)

        if resume is None:
            if frames_on:
                save_frame(state)
            if writer is not None:
                if "gauges" in raw0:
                    writer.gauge_raw0(raw0["gauges"])
                    writer.gauges(g_t[0], g_eta[0])
                if "probes" in raw0:
                    writer.probes(p_t[0], p_p[0])
                for k, (ts, vs) in obs.items():
                    writer.observable(k, ts[0], vs[0])
                writer.flush()

        t0 = time.perf_counter()
        done = 0
        reallocations = 0
        nonconverged = 0
        while done < n_samples_total or remainder:
            if done < n_samples_total:
                ns, inner = min(chunk_samples, n_samples_total - done), se
            else:
                ns, inner, remainder = 1, remainder, 0
            start_state, start_nbrs = state, nbrs
            for attempt in range(max_retries + 1):
                new_state, new_nbrs, samples, d = self._run_chunk(start_state, params,
                                                                  start_nbrs, ns, inner)
                if not bool(new_nbrs.did_buffer_overflow):
                    break
                if attempt == max_retries:
                    raise SimulationError(
                        f"neighbour list still overflows after {max_retries} re-allocations at "
                        f"t = {float(start_state.time):.4f} s")
                reallocations += 1
                end = self.allocate(new_state.position, extra_capacity=2 * attempt)
                fresh = self.allocate(start_state.position, extra_capacity=2 * attempt)
                extra = max(0, end.max_occupancy - fresh.max_occupancy) + 2 * (attempt + 1)
                start_nbrs = self.allocate(start_state.position, extra_capacity=extra)
            state, nbrs = new_state, new_nbrs
            d = {k: np.asarray(v).reshape(-1) for k, v in vars(d).items() if v is not None}
            bad = d.pop("n_bad")
            if bad.any():
                k = int(np.argmax(bad > 0))
                step_no = int(start_state.step) + k + 1
                raise SimulationError(
                    f"step {step_no} (t = {step_no * dt:.4f} s): {int(bad[k])} particle(s) "
                    "non-finite or outside the domain")
            bad_cg = ~d["cg_converged"].astype(bool)
            if bad_cg.any():
                k = int(np.argmax(bad_cg))
                step_no = int(start_state.step) + k + 1
                what = (f"step {step_no} (t = {step_no * dt:.4f} s): the pressure solve stopped "
                        f"at solver.cg_maxiter = {cfg.solver.cg_maxiter} with relative residual "
                        f"{float(d['cg_residual'][k]):.3g} > solver.cg_tol = "
                        f"{cfg.solver.cg_tol:g}")
                if cfg.solver.nonconverged == "error":
                    raise SimulationError(f"{what} (solver.nonconverged = 'error')")
                if nonconverged == 0:
                    warnings.warn(f"{what}; later ones are counted (raise solver.cg_maxiter, "
                                  "or set solver.nonconverged = 'error' to stop)",
                                  SolverWarning, stacklevel=2)
                nonconverged += int(bad_cg.sum())
            for k, v in d.items():
                diags.setdefault(k, []).append(v)
            t_s = (int(start_state.step) + inner * np.arange(1, ns + 1)) * dt
            if "gauges" in samples:
                eta = np.asarray(samples["gauges"]) - raw0["gauges"][None]
                g_t.append(t_s)
                g_eta.append(eta)
                if writer is not None:
                    writer.gauges(t_s, eta)
            if "probes" in samples:
                p_t.append(t_s)
                p_p.append(np.asarray(samples["probes"]))
                if writer is not None:
                    writer.probes(t_s, np.asarray(samples["probes"]))
            for k, (ts, vs) in obs.items():
                ts.append(t_s)
                vs.append(np.asarray(samples[k]))
                if writer is not None:
                    writer.observable(k, t_s, vs[-1])
            if frames_on:
                save_frame(state)
            done += ns
            wall = time.perf_counter() - t0
            if writer is not None:
                writer.diagnostics(d)
                writer.checkpoint({k: np.asarray(v) for k, v in flatten_state(state).items()},
                                  np.asarray(nbrs.idx), np.asarray(nbrs.reference_position),
                                  nbrs.cell_list_capacity, wall_offset + wall)
            if progress is not None:
                steps = int(state.step)
                progress({"time": float(state.time), "duration": duration,
                          "steps": steps, "start_step": start_step,
                          "end_step": start_step + total_steps, "wall": wall,
                          "fraction": min(1.0, (steps - start_step) / total_steps),
                          "cg_iterations": float(d["cg_iterations"].mean())})
        wall = time.perf_counter() - t0
        diag = {k: np.concatenate(v) if v else np.zeros(0) for k, v in diags.items()}
        return RunResult(
            gauge_t=np.concatenate(g_t) if g_eta else np.zeros(0),
            gauge_eta=np.concatenate(g_eta) if g_eta else np.zeros((0, 0)),
            gauge_raw0=raw0.get("gauges", np.zeros(0)),
            probe_t=np.concatenate(p_t) if p_p else np.zeros(0),
            probe_pressure=np.concatenate(p_p) if p_p else np.zeros((0, 0)),
            diagnostics=diag, state=state, n_steps=int(state.step), wall_time_s=wall,
            n_particles=m.n, reallocations=reallocations, capacity=int(nbrs.max_occupancy),
            frames=frames, cg_nonconverged=nonconverged,
            observables={k: (np.concatenate(ts), np.concatenate(vs))
                         for k, (ts, vs) in obs.items() if ts})


_RUNNERS: OrderedDict[str, Runner] = OrderedDict()
_RUNNERS_KEPT = 4


def runner_for(scene: Scene, settled: np.ndarray | None = None) -> Runner:
    """A compiled :class:`Runner` for ``scene``, shared with earlier calls for the same scene.

    Scenes that differ only in ``time.duration`` or ``name`` share one (neither is part of the
    compiled model; pass ``duration`` to :meth:`Runner.run`). The last few are kept.
    ``settled`` (N, 2) m: the initial particle positions of a model of this scene (see
    :func:`jaxmps.step.make_model`); a cached runner is used only if its model has them.
    """
    key = static_key(scene)
    runner = cached(_RUNNERS, key, lambda: Runner(model_for(scene, settled)), _RUNNERS_KEPT)
    model = model_for(scene, settled) if settled is not None else runner.model
    if model is not runner.model:
        runner = _RUNNERS[key] = Runner(model)
    return runner


def wavemaker_datasets(cfg) -> dict[str, np.ndarray]:
    """What an output file stores under ``/wavemaker`` so any tool can rebuild the paddle's
    motion and the target record: for an irregular or focused signal the components
    (``components/f`` Hz, ``amplitude`` m (elevation), ``phase`` rad, ``k`` rad/m at the
    simulated depth, ``gain`` -, ``paddle_amplitude`` m at stroke gain 1 with the gain; the
    convention of :mod:`jaxmps.irregular`); for a file signal its ``series/t`` s and
    ``series/x`` m. Empty for a regular wave (the scene's keys describe it)."""
    wave = cfg.wave
    if wave is None:
        return {}
    if wave.components is not None:
        c = wave.components
        return {"components/f": c.f, "components/amplitude": c.amp,
                "components/phase": c.phase, "components/k": c.k,
                "components/gain": wave.gains,
                "components/paddle_amplitude": c.paddle_amplitudes(cfg.wavemaker.kind)
                * wave.gains}
    if wave.series is not None:
        return {"series/t": wave.series[0], "series/x": wave.series[1]}
    return {}


def simulate(scene: Scene, params: Params | None = None, out: str | Path | None = None,
             progress: Callable[[dict[str, Any]], None] | None = None,
             keep_frames: bool = False) -> RunResult:
    """Run ``scene`` once; write the HDF5 layout of :mod:`jaxmps.io` to ``out`` if given (an
    existing file is replaced). If the run stops early (an error, Ctrl-C) the file keeps every
    finished chunk and a checkpoint: :func:`resume` continues it."""
    from jaxmps import __version__
    from jaxmps.geometry import KINDS_JSON
    from jaxmps.io import Writer

    runner = runner_for(scene)
    m = runner.model
    cfg = scene.compile()
    params = params if params is not None else default_params(cfg, m.dtype)
    writer = None
    if out is not None:
        attrs = {"jaxmps_version": __version__, "jax_version": jax.__version__,
                 "backend": jax.default_backend(), "n_particles": m.n, "n_steps": 0,
                 "wall_time_s": 0.0, "dt": m.dt, "length_effective": m.particles.length,
                 "cg_nonconverged": 0, **beach_attributes(scene.values)}
        template = m.state_template(params)
        shapes = {k: (v.shape, v.dtype) for k, v in flatten_state(template).items()}
        sampled = jax.eval_shape(runner.model.make_sample(), template)
        observables = {k: (sampled[k].shape, sampled[k].dtype) for k in cfg.output.observables}
        writer = Writer(out, m.kind, KINDS_JSON, scene.to_toml(), attrs,
                        gauge_x=np.asarray(cfg.gauges.x) if cfg.gauges is not None else None,
                        probe_points=np.asarray(cfg.probes.points)
                        if cfg.probes is not None else None,
                        probe_names=cfg.probes.names if cfg.probes is not None else None,
                        dtype=np.dtype(m.dtype), diagnostics=runner.diagnostic_dtypes(),
                        params={"delta": np.asarray(params.delta),
                                "stroke_gain": np.asarray(params.stroke_gain)},
                        state_shapes=shapes, observables=observables,
                        wavemaker=wavemaker_datasets(cfg),
                        position0=np.asarray(m.particles.position, np.float64))
    try:
        result = runner.run(params, duration=cfg.time.duration, writer=writer,
                            progress=progress, keep_frames=keep_frames)
    except BaseException:
        if writer is not None:
            writer.close()  # everything written so far stays readable, with its checkpoint
        raise
    if writer is not None:
        writer.close(n_steps=result.n_steps, wall_time_s=result.wall_time_s, complete=True,
                     cg_nonconverged=result.cg_nonconverged)
    return result


def resume(path: str | Path,
           progress: Callable[[dict[str, Any]], None] | None = None) -> RunResult:
    """Continue the run in ``path`` from its latest checkpoint to the end of its scene.

    The scene and parameters are the file's own. Raises :class:`jaxmps.io.OutputError` if the
    file is missing, complete, has no checkpoint or is being written; the file is not touched
    before these checks pass. Returns the whole run as read back from the file (gauges,
    probes, diagnostics from t = 0), with the final state, the total step count and the total
    wall time (s); ``reallocations`` and ``capacity`` are those of the continuation.
    """
    from jaxmps.io import OutputError, Writer, inspect, open_read, valid_lengths

    info = inspect(path)
    if info.complete:
        raise OutputError(f"{str(path)!r} holds a complete run; nothing to resume")
    if info.checkpoint_step is None:
        raise OutputError(f"{str(path)!r} has no checkpoint (stopped before its first chunk "
                          "ended); start it again with --force")
    scene = from_toml(info.scene_toml)
    cfg = scene.compile()
    settled = None
    if cfg.geometry.settle > 0.0:  # the file's settled water, not settled again
        with open_read(path) as f:
            if "particles/position0" in f:  # (files written before it settle again)
                settled = f["particles/position0"][:]
    runner = runner_for(scene, settled)
    writer, ck = Writer.resume(path)
    try:
        part = runner.run(duration=cfg.time.duration, writer=writer,
                          progress=progress,
                          resume=ck, wall_offset=ck.wall_time_s)
    except BaseException:
        writer.close()
        raise
    wall = ck.wall_time_s + part.wall_time_s
    f = writer.f
    conv = f["diagnostics"].get("cg_converged")
    n_bad_cg = 0 if conv is None else int(np.sum(~conv[: valid_lengths(f)["diagnostics"]]
                                                  .astype(bool)))
    writer.close(n_steps=part.n_steps, wall_time_s=wall, complete=True,
                 cg_nonconverged=n_bad_cg)
    with open_read(path) as f:
        n = valid_lengths(f)

        def series(name: str, cols: int) -> tuple[np.ndarray, np.ndarray]:
            if name not in f:
                return np.zeros(0), np.zeros((0, cols))
            data = "eta" if name == "gauges" else "pressure"
            return f[f"{name}/t"][: n[name]], f[f"{name}/{data}"][: n[name]]

        g_t, g_eta = series("gauges", 0)
        p_t, p_p = series("probes", 0)
        observables = {k: (f[f"observables/{k}/t"][: n[f"observables/{k}"]],
                           f[f"observables/{k}/value"][: n[f"observables/{k}"]])
                       for k in f.get("observables", {})}
        diag = {k: v[: n["diagnostics"]] for k, v in f["diagnostics"].items()}
    return RunResult(gauge_t=g_t, gauge_eta=g_eta, gauge_raw0=part.gauge_raw0, probe_t=p_t,
                     probe_pressure=p_p, diagnostics=diag, state=part.state,
                     n_steps=part.n_steps, wall_time_s=wall, n_particles=part.n_particles,
                     reallocations=part.reallocations, capacity=part.capacity,
                     cg_nonconverged=n_bad_cg, observables=observables)
