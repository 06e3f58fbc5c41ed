"""What shifting does to the still lattice over time (issue #20, round 10).

The still tank of the quality harness (the ``hydrostatic`` scene: 1.0 m x 0.5 m, l0 = 0.02 m,
dt = 1 ms, c = 100 m/s), started from its regular lattice (no settling) and stepped for
``--duration`` seconds with one scheme configuration (``--set``s). Every ``--every`` seconds,
on the fluid:

- the rms fluid speed (all fluid; interior, 3 l0 or more from the walls and the surface;
  the rest, the edge);
- the interior concentration C = n / n0 (shifting's, at re_n): min, max and standard
  deviation. The weakly compressible pressure's source holds each particle's n at its own
  target, so a spread of C is a pressure noise;
- the rms of the interior's shift gradient grad C (jaxmps.stabilise.concentration_gradient,
  the MPS sum form): the anisotropy a constant-D shift drives to zero;
- the rms net displacement of a fluid particle over the interval (m).

A shift whose fixed point is not the pressure's moves the water at every step: the speed
stays up, and the two measures of the lattice (C spread against grad C) show which fixed point
each term drives to.

    python experiments/shift_lattice.py --name NAME [--set key=value ...] [--duration 4]
        [--every 0.5]

Writes results/shift_lattice/NAME.json.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import write_result  # noqa: E402

from jaxmps import load_scene  # noqa: E402
from jaxmps import operators as ops  # noqa: E402
from jaxmps.scene import parse_override  # noqa: E402
from jaxmps.stabilise import concentration_gradient  # noqa: E402
from jaxmps.step import default_params, make_model  # noqa: E402
from jaxmps.trajectory import trajectory  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--name", required=True)
    ap.add_argument("--set", dest="sets", action="append", default=[])
    ap.add_argument("--duration", type=float, default=4.0, help="simulated time, s")
    ap.add_argument("--every", type=float, default=0.5, help="sampling interval, s")
    args = ap.parse_args()
    sets = dict(parse_override(s) for s in args.sets)
    over = {"particles.settle": 0.0, "time.duration": args.duration, **sets}
    scene = load_scene("hydrostatic", over)
    model = make_model(scene)
    params = default_params(scene)
    state = model.initial_state(params)
    nbrs = model.plan.allocate(state.position)
    step = model.make_step()
    dt = model.dt
    inner_steps = max(1, round(args.every / dt))
    n_samples = max(1, round(args.duration / (inner_steps * dt)))

    # One sample of inner_steps steps per call; the host reads the lattice between calls.
    advance = jax.jit(trajectory(step, lambda s: (), 1, inner_steps))

    fluid = model.fluid_np
    fluid_j_of = jnp.asarray(fluid)
    l0 = model.particles.l0
    length = model.particles.length
    samples = []
    failed = None
    t0 = time.perf_counter()
    for k in range(n_samples):
        r0 = np.asarray(state.position, np.float64)
        (state, nbrs), (_, diag) = advance((state, nbrs), params)
        overflow, bad = bool(nbrs.did_buffer_overflow), int(np.max(np.asarray(diag.n_bad)))
        if overflow or bad > 0:
            failed = f"t = {(k + 1) * inner_steps * dt:.2f} s: " + (
                "neighbour list overflow" if overflow else f"{bad} bad particles")
            break
        r1 = np.asarray(state.position, np.float64)
        idx = nbrs.idx
        _, _, c, grad_c = concentration_gradient(
            state.position, idx, ops.gather(fluid_j_of, idx, fill=False), model.re_n,
            model.n0_n)
        c = np.asarray(c, np.float64)[fluid]
        grad_c = np.asarray(grad_c, np.float64)[fluid]
        speed = np.linalg.norm(np.asarray(state.velocity, np.float64)[fluid], axis=1)
        x, z = r1[fluid, 0], r1[fluid, 1]
        inner = ((x > 3 * l0) & (x < length - 3 * l0) & (z > 3 * l0)
                 & (z < z.max() - 3 * l0))
        disp = np.linalg.norm((r1 - r0)[fluid], axis=1)
        row = {
            "t_s": (k + 1) * inner_steps * dt,
            "rms_speed": float(np.sqrt(np.mean(speed**2))),
            "rms_speed_interior": float(np.sqrt(np.mean(speed[inner] ** 2))),
            "rms_speed_edge": float(np.sqrt(np.mean(speed[~inner] ** 2))),
            "C_interior_min": float(c[inner].min()),
            "C_interior_max": float(c[inner].max()),
            "C_interior_std": float(c[inner].std()),
            "grad_c_rms_interior_per_m": float(np.sqrt(np.mean(np.sum(grad_c[inner] ** 2, 1)))),
            "displacement_rms_m": float(np.sqrt(np.mean(disp**2))),
        }
        samples.append(row)
        print(f"t = {row['t_s']:.2f} s: rms {1e3 * row['rms_speed']:.2f} mm/s (interior "
              f"{1e3 * row['rms_speed_interior']:.2f}), C {row['C_interior_min']:.4f}-"
              f"{row['C_interior_max']:.4f} (std {row['C_interior_std']:.4f}), grad C rms "
              f"{row['grad_c_rms_interior_per_m']:.2f} 1/m", flush=True)
    out = {"config_sets": args.sets, "duration_s": args.duration, "every_s": inner_steps * dt,
           "l0": l0, "dt": dt, "fluid": int(fluid.sum()), "failed": failed,
           "wall_time_s": time.perf_counter() - t0, "samples": samples}
    write_result("shift_lattice", args.name, out, scene=scene)


if __name__ == "__main__":
    main()
