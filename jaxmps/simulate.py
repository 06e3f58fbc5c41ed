"""Driver: chunks of jitted ``lax.scan`` with neighbour-list overflow handling, error checks,
progress and incremental output.

Owns everything between chunks (I/O, progress, re-allocation, error reporting); the physics is
the step of :mod:`jaxmps.step`, unchanged. A chunk is a nested scan: the outer scan over gauge
samples, the inner one over the ``sample_every`` steps between samples. When frames are saved,
one chunk spans one frame interval (rounded to whole gauge samples).

After each chunk the driver checks the neighbour list's overflow flag (neighbour capacity or
cell capacity); on overflow it re-allocates from the end-of-chunk positions, with more room on
each retry, and re-runs the chunk from its start, so an overflow never changes the result.
Non-finite values or particles leaving the domain raise :class:`SimulationError` naming the
step, the time and the number of particles affected.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from jaxmps.scene import Scene
from jaxmps.state import Params, State
from jaxmps.step import Model, default_params, make_model

__all__ = ["SimulationError", "RunResult", "Runner", "simulate"]


class SimulationError(RuntimeError):
    """A run that went wrong (non-finite values, escaped particles, repeated overflow)."""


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


def _chunk(step, sample, state: State, params: Params, nbrs, n_samples: int, inner_steps: int):
    def inner(carry, _):
        s, nb = carry
        s, nb, d = step(s, params, nb)
        return (s, nb), d

    def outer(carry, _):
        carry, diags = jax.lax.scan(inner, carry, None, length=inner_steps)
        return carry, (sample(carry[0]), diags)

    (state, nbrs), (samples, diags) = jax.lax.scan(outer, (state, nbrs), None, length=n_samples)
    return state, nbrs, samples, diags


class Runner:
    """A compiled scene: reuse it for several runs of the same scene (tests, batches)."""

    def __init__(self, scene: Scene | Model):
        self.model = scene if isinstance(scene, Model) else make_model(scene)
        self.scene = self.model.scene
        m = self.model
        self._chunk = jax.jit(partial(_chunk, m.make_step(), m.make_sample()),
                              static_argnames=("n_samples", "inner_steps"))
        self._sample = jax.jit(m.make_sample())

    def _run_chunk(self, state, params, nbrs, n_samples, inner_steps):
        return self._chunk(state, params, nbrs, n_samples=n_samples, inner_steps=inner_steps)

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
    ) -> RunResult:
        """Run the scene from rest (or from ``state``) for ``duration`` s (default the scene's)."""
        m, sc = self.model, self.scene
        params = params if params is not None else default_params(sc, m.dtype)
        state = state if state is not None else m.initial_state(params)
        nbrs = m.plan.allocate(state.position)
        if initial_capacity is not None:
            # Deliberately too small (tests): the first update rebuilds and flags overflow.
            k = int(initial_capacity)
            nbrs = nbrs.set(idx=nbrs.idx[:, :k], max_occupancy=k,
                            reference_position=nbrs.reference_position + 1e6)
        dt = m.dt
        se = m.sample_every
        duration = sc["time.duration"] if duration is None else duration
        t_start = float(state.time)
        total_steps = max(1, int(round((duration - t_start) / dt)))
        # Whole gauge samples in chunks, then the remaining steps as one short sample.
        n_samples_total, remainder = divmod(total_steps, se)
        fi = sc["output.frame_interval"]
        frames_on = fi > 0 and (writer is not None or keep_frames)
        if frames_on:
            chunk_samples = max(1, int(round(fi / (se * dt))))
        else:
            chunk_samples = max(1, int(math.ceil(sc["solver.chunk_steps"] / se)))
        raw0 = self._sample(state)
        raw0 = {k: np.asarray(v) for k, v in raw0.items()}
        g_t, g_eta, p_t, p_p = [np.array([t_start])], [], [np.array([t_start])], []
        if "gauges" in raw0:
            g_eta.append(np.zeros((1, raw0["gauges"].shape[0])))
        if "probes" in raw0:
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

        if frames_on:
            save_frame(state)
        if writer is not None:
            if "gauges" in raw0:
                writer.gauges(g_t[0], g_eta[0])
            if "probes" in raw0:
                writer.probes(p_t[0], p_p[0])
            writer.flush()

        t0 = time.perf_counter()
        done = 0
        reallocations = 0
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
                end = m.plan.allocate(new_state.position, extra_capacity=2 * attempt)
                fresh = m.plan.allocate(start_state.position, extra_capacity=2 * attempt)
                extra = max(0, end.max_occupancy - fresh.max_occupancy) + 2 * (attempt + 1)
                start_nbrs = m.plan.allocate(start_state.position,
                                             extra_capacity=extra)
            state, nbrs = new_state, new_nbrs
            d = {k: np.asarray(v).reshape(-1) for k, v in vars(d).items()}
            bad = d.pop("n_bad")
            if bad.any():
                k = int(np.argmax(bad > 0))
                step_no = int(start_state.step) + k + 1
                raise SimulationError(
                    f"step {step_no} (t = {step_no * dt:.4f} s): {int(bad[k])} particle(s) "
                    "non-finite or outside the domain")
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
            if frames_on:
                save_frame(state)
            done += ns
            wall = time.perf_counter() - t0
            if writer is not None:
                writer.diagnostics(d)
                writer.flush(n_steps=int(state.step), wall_time_s=wall)
            if progress is not None:
                progress({"time": float(state.time), "duration": duration,
                          "steps": int(state.step), "wall": wall,
                          "fraction": min(1.0, done * se / total_steps),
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
            frames=frames)


def simulate(scene: Scene, params: Params | None = None, out: str | Path | None = None,
             progress: Callable[[dict[str, Any]], None] | None = None,
             keep_frames: bool = False) -> RunResult:
    """Run ``scene`` once; write the HDF5 layout of :mod:`jaxmps.io` to ``out`` if given."""
    from jaxmps import __version__
    from jaxmps.geometry import KINDS_JSON
    from jaxmps.io import Writer

    runner = Runner(scene)
    m = runner.model
    writer = None
    if out is not None:
        attrs = {"jaxmps_version": __version__, "jax_version": jax.__version__,
                 "backend": jax.default_backend(), "n_particles": m.n, "n_steps": 0,
                 "wall_time_s": 0.0, "dt": m.dt, "length_effective": m.particles.length}
        writer = Writer(out, m.kind, KINDS_JSON, scene.to_toml(), attrs,
                        gauge_x=np.asarray(scene["gauges.x"]) if scene.has_gauges else None,
                        probe_points=np.asarray(scene["probes.points"])
                        if scene.has_probes else None,
                        dtype=np.float64 if m.dtype == jnp.float64 else np.float32)
    try:
        result = runner.run(params, writer=writer, progress=progress, keep_frames=keep_frames)
    except BaseException:
        if writer is not None:
            writer.close()  # everything written so far stays readable
        raise
    if writer is not None:
        writer.close(n_steps=result.n_steps, wall_time_s=result.wall_time_s, complete=True)
    return result
