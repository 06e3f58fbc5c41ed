"""PPE solver study: CG iterations and solve time per preconditioner, and the cost of the
matvec's layout (neighbour list width, particle order), on pressure systems captured from a
running flume. Writes experiments/results/ppe_solvers/NAME.json.

The flume (``--scene``, ``--set``) runs ``--time`` seconds; the next ``--systems`` steps are then
run eagerly with the solver intercepted, so each captured system (operator at r*, right-hand
side, warm start) is exactly what the step solved. Each system is then re-solved to the scene's
CG tolerance with every preconditioner, warm-started as in the step, and timed (jit, best of
``--repeat``). Preconditioners: Jacobi (the solver's default) and the two-level additive one,
M^-1 = D^-1 + Z E^-1 Z^T, with Z the indicator of square blocks of ``B`` l0 over the active
particles and E = Z^T A Z (``solver.preconditioner = "two_level"``).

    python experiments/ppe_solvers.py [--scene default] [--time 6] [--blocks 4 8 16]
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections.abc import Callable
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
from jax import Array, lax

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import write_result  # noqa: E402

import jaxmps.step as step_mod  # noqa: E402
from jaxmps import load_scene  # noqa: E402
from jaxmps.operators import gather  # noqa: E402
from jaxmps.pressure import PPEOperator, cg_solve  # noqa: E402
from jaxmps.scene import parse_override  # noqa: E402
from jaxmps.step import default_params, make_model  # noqa: E402
from jaxmps.trajectory import trajectory  # noqa: E402


def two_level(op: PPEOperator, position: Array, block: tuple[float, float], reach: float,
              bounds: tuple[float, float, float, float]) -> Callable[[Array], Array]:
    """Two-level additive preconditioner r -> D^-1 r + Z E^-1 Z^T r for ``op``.

    Z (N, m) is the indicator of the blocks of ``block`` = (bx, bz) (m) tiling ``bounds`` =
    (x_min, z_min, x_max, z_max) (m; particles outside go to the nearest edge block),
    restricted to the active rows; E = Z^T A Z (m, m) is the Galerkin coarse operator,
    factorised once (Cholesky) per call. ``reach`` (m): the operator's largest pair distance,
    so a row couples blocks at most ceil(reach / b) apart and E is assembled from a stencil of
    block offsets. Empty blocks get an identity row. D^-1 and Z E^-1 Z^T are symmetric positive
    (semi-)definite and their sum is definite: a valid CG preconditioner. ``position`` (N, 2) m:
    the positions the operator was built at (r*). No gradient flows through it (the
    preconditioner changes the iterates, not the solution).
    """
    x_min, z_min, x_max, z_max = bounds
    bx, bz = block
    nx = max(1, math.ceil((x_max - x_min) / bx))
    nz = max(1, math.ceil((z_max - z_min) / bz))
    m = nx * nz
    rx, rz = math.ceil(reach / bx), math.ceil(reach / bz)
    pos = lax.stop_gradient(position)
    ix = jnp.clip(jnp.floor((pos[:, 0] - x_min) / bx).astype(jnp.int32), 0, nx - 1)
    iz = jnp.clip(jnp.floor((pos[:, 1] - z_min) / bz).astype(jnp.int32), 0, nz - 1)
    agg = jnp.where(op.active, ix * nz + iz, m)
    diag = lax.stop_gradient(op.diag)
    w_off = lax.stop_gradient(op.w_off)
    # Row sums of A per neighbouring block offset: s (N, O), O = (2 rx + 1)(2 rz + 1).
    dix = jnp.clip(gather(ix, op.idx) - ix[:, None], -rx, rx) + rx
    diz = jnp.clip(gather(iz, op.idx) - iz[:, None], -rz, rz) + rz
    code = dix * (2 * rz + 1) + diz
    n_off = (2 * rx + 1) * (2 * rz + 1)
    s = -jnp.einsum("nk,nko->no", w_off, jax.nn.one_hot(code, n_off, dtype=w_off.dtype))
    centre = rx * (2 * rz + 1) + rz
    s = s.at[:, centre].add(jnp.where(op.active, diag, 0.0))
    s_blk = jax.ops.segment_sum(s, agg, num_segments=m + 1)[:m]  # (m, O)
    a = jnp.arange(m)
    ax, az = a // nz, a % nz
    offs = [(ox, oz) for ox in range(-rx, rx + 1) for oz in range(-rz, rz + 1)]
    bxs = jnp.stack([ax + ox for ox, _ in offs], axis=1)
    bzs = jnp.stack([az + oz for _, oz in offs], axis=1)
    ok = (bxs >= 0) & (bxs < nx) & (bzs >= 0) & (bzs < nz)
    flat = jnp.where(ok, a[:, None] * m + bxs * nz + bzs, m * m)
    e = jnp.zeros(m * m + 1, diag.dtype).at[flat.ravel()].add(
        jnp.where(ok, s_blk, 0.0).ravel())[:-1].reshape(m, m)
    e = 0.5 * (e + e.T)
    d = jnp.diagonal(e)
    e = e + jnp.diag(jnp.where(d > 0, 0.0, 1.0))
    chol = jnp.linalg.cholesky(e)
    inv_diag = 1.0 / diag

    def apply(r: Array) -> Array:
        rc = jax.ops.segment_sum(r, agg, num_segments=m + 1)[:m]
        y = jax.scipy.linalg.cho_solve((chol, True), rc)
        y = jnp.concatenate([y, jnp.zeros((1,), y.dtype)])
        return inv_diag * r + y[agg]

    return apply


def capture_systems(scene, seconds: float, count: int):
    """Run ``seconds`` of the scene compiled, then ``count`` steps eagerly, recording each
    step's (operator, rhs, warm start, positions at r*)."""
    model = make_model(scene)
    params = default_params(scene)
    step = model.make_step()
    state = model.initial_state(params)
    nbrs = model.plan.allocate(state.position)
    steps = int(round(seconds / model.dt))

    t0 = time.perf_counter()
    (state, nbrs), (_, d) = jax.jit(trajectory(step, lambda s: (), steps, 1))((state, nbrs),
                                                                              params)
    its = d.cg_iterations
    jax.block_until_ready(state)
    print(f"ran {steps} steps in {time.perf_counter() - t0:.0f} s, "
          f"mean CG {float(np.mean(np.asarray(its))):.1f}; overflow "
          f"{bool(nbrs.did_buffer_overflow)}")
    systems = []
    real, real_geom = step_mod.cg_solve, step_mod.ops.pair_geometry
    last = {}

    def spy_geom(position, idx):
        last["position"] = position  # the step's last call before the PPE is at r*
        return real_geom(position, idx)

    def spy(op, rhs, guess, **kw):
        systems.append((op, rhs, guess, last["position"]))
        return real(op, rhs, guess, **kw)

    step_mod.cg_solve, step_mod.ops.pair_geometry = spy, spy_geom
    try:
        for _ in range(count):
            state, nbrs, _ = step(state, params, nbrs)  # looks the spies up at call time
    finally:
        step_mod.cg_solve, step_mod.ops.pair_geometry = real, real_geom
    return model, state, systems


def timed(fn, *args, repeat: int):
    out = fn(*args)
    jax.block_until_ready(out)
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn(*args)
        jax.block_until_ready(out)
        best = min(best, time.perf_counter() - t0)
    return best, out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", default="default")
    ap.add_argument("--set", dest="sets", action="append", default=[])
    ap.add_argument("--time", type=float, default=6.0)
    ap.add_argument("--systems", type=int, default=3)
    ap.add_argument("--blocks", nargs="+", default=["4", "8", "16", "8x16", "16x1000"],
                    help="block sides in l0: B (square) or BXxBZ")
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--name", default="ppe_solvers")
    args = ap.parse_args()
    scene = load_scene(args.scene, dict(parse_override(s) for s in args.sets))
    model, state, systems = capture_systems(scene, args.time, args.systems)
    tol, maxiter = scene["solver.cg_tol"], scene["solver.cg_maxiter"]
    l0 = model.particles.l0
    x_min, z_min, x_max, z_max = model.particles.bounds
    rows = []
    for s, (op, rhs, guess, pos) in enumerate(systems):
        op = PPEOperator(*(jnp.asarray(a) for a in op))
        n, k = op.idx.shape
        row = {"system": s, "particles": n, "width": k, "active": int(op.active.sum())}
        # Jacobi (the solver as the step runs it).
        t, (x, info) = timed(jax.jit(lambda o, b, g: cg_solve(o, b, g, tol=tol, maxiter=maxiter)),
                             op, rhs, guess, repeat=args.repeat)
        row["jacobi"] = {"iterations": int(info.iterations), "residual": float(info.residual),
                         "solve_ms": 1e3 * t}
        ref = x
        reach = scene["physics.re_lap"] * l0
        for b in args.blocks:
            bx, _, bz = b.partition("x")
            blk = (float(bx) * l0, float(bz or bx) * l0)

            def solve(o, rhs, g, pos, blk=blk, reach=reach):
                pre = two_level(o, pos, blk, reach, (x_min, z_min, x_max, z_max))
                return cg_solve(o, rhs, g, tol=tol, maxiter=maxiter, preconditioner=pre)
            t, (x, info) = timed(jax.jit(solve), op, rhs, guess, pos, repeat=args.repeat)
            err = float(jnp.linalg.norm(x - ref) / jnp.linalg.norm(ref))
            row[f"two_level_{b}"] = {"iterations": int(info.iterations),
                                       "residual": float(info.residual), "solve_ms": 1e3 * t,
                                       "diff_from_jacobi": err}
        # Matvec layout: the list as built, only the non-zero slots, a random particle order.
        mv = jax.jit(lambda o, x: o.matvec(x))
        t_full, _ = timed(mv, op, ref, repeat=args.repeat * 4)
        nz = np.asarray(op.w_off != 0)
        kc = int(nz.sum(axis=1).max())
        order = np.argsort(~nz, axis=1, kind="stable")[:, :kc]
        idx_c = np.take_along_axis(np.asarray(op.idx), order, axis=1)
        w_c = np.take_along_axis(np.asarray(op.w_off), order, axis=1)
        op_c = PPEOperator(jnp.asarray(idx_c), jnp.asarray(w_c), op.diag, op.active)
        t_comp, y_c = timed(mv, op_c, ref, repeat=args.repeat * 4)
        rng = np.random.default_rng(0)
        perm = rng.permutation(n)
        inv = np.argsort(perm)
        idx_p = np.asarray(op.idx)[perm]
        idx_p = np.where(idx_p < n, inv[np.minimum(idx_p, n - 1)], n)
        op_p = PPEOperator(jnp.asarray(idx_p), op.w_off[perm], op.diag[perm], op.active[perm])
        t_perm, y_p = timed(mv, op_p, ref[perm], repeat=args.repeat * 4)
        y = mv(op, ref)
        row["matvec"] = {
            "full_ms": 1e3 * t_full, "compact_ms": 1e3 * t_comp, "compact_width": kc,
            "random_order_ms": 1e3 * t_perm,
            "compact_max_diff": float(jnp.max(jnp.abs(y_c - y)) / jnp.max(jnp.abs(y))),
            "random_max_diff": float(jnp.max(jnp.abs(y_p[inv] - y)) / jnp.max(jnp.abs(y))),
        }
        rows.append(row)
        print(row)
    write_result("ppe_solvers", args.name, {
        "scene_name": args.scene, "overrides": args.sets, "time_s": args.time, "tol": tol,
        "l0": l0, "systems": rows}, scene=scene)


if __name__ == "__main__":
    main()
