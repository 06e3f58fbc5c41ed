"""Shifting at rest on the settled still tank: what the shift gradient sees (issue #20, round 9).

The still tank of the quality harness (the `hydrostatic` scene: 1.0 m x 0.5 m, l0 = 0.02 m,
dt = 1 ms), settled for ``--settle``
seconds by the scene's own step (``particles.settle``), then, on its fluid at rest:

- the concentration C = n / n0 by depth band, which the weakly compressible pressure raises
  with depth;
- shifting's gradient grad C (``jaxmps.stabilise.concentration_gradient``, the MPS form whose
  shift is -D grad C), its mean (the systematic part) and rms (the particle-scale part) per band;
- the corrected, linear-exact gradient of the same C field (the smooth part): where the shift
  gradient's mean differs from it, a constant-D shift has a fixed point other than the
  pressure's (a uniform C), so it moves the water at rest at every step.

    python experiments/shift_bias.py [--settle 3] [--set key=value ...] [--name shift_bias]

Writes results/shift_bias/NAME.json.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import jax.numpy as jnp
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import write_result  # noqa: E402

from jaxmps import load_scene  # noqa: E402
from jaxmps import operators as ops  # noqa: E402
from jaxmps.scene import parse_override  # noqa: E402
from jaxmps.stabilise import concentration_gradient  # noqa: E402
from jaxmps.step import default_params, make_model  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--settle", type=float, default=3.0)
    ap.add_argument("--set", dest="sets", action="append", default=[])
    ap.add_argument("--bands", type=int, default=5)
    ap.add_argument("--name", default="shift_bias")
    args = ap.parse_args()
    over = {"particles.settle": args.settle, **dict(parse_override(s) for s in args.sets)}
    scene = load_scene("hydrostatic", over)
    model = make_model(scene)
    state = model.initial_state(default_params(scene))
    nbrs = model.plan.allocate(state.position)
    idx = nbrs.idx
    fluid = jnp.asarray(model.fluid_np)
    fluid_j = ops.gather(fluid, idx, fill=False)
    geom, w, c, grad_c = concentration_gradient(state.position, idx, fluid_j, model.re_n,
                                                model.n0_n)
    # The smooth part: the corrected (linear-exact) gradient of the C field, walls at C = 1 as
    # the shift has them (ops.velocity_gradient of the field (C, 0), its first row).
    c_field = jnp.stack([jnp.where(fluid, c, 1.0), jnp.zeros_like(c)], axis=1)
    smooth = ops.velocity_gradient(c_field, idx, geom, w, model.n0_n,
                                   scene["physics.det_min"])[:, 0, :]
    l0 = model.particles.l0
    pos = np.asarray(state.position, np.float64)
    c, grad_c, smooth = (np.asarray(a, np.float64) for a in (c, grad_c, smooth))
    x, z = pos[:, 0], pos[:, 1]
    depth = scene["tank.depth"]
    length = model.particles.length
    # Off the walls and the surface by more than the shift's reach (3 l0), so that the bands
    # hold the interior only.
    inner = model.fluid_np & (x > 3 * l0) & (x < length - 3 * l0) & (z > 3 * l0)
    top = z[model.fluid_np].max() - 3 * l0
    inner &= z < top
    edges = np.linspace(3 * l0, top, args.bands + 1)
    bands = []
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        sel = inner & (z >= lo) & (z < hi)
        bands.append({
            "z_m": [float(lo), float(hi)], "particles": int(sel.sum()),
            "C_mean": float(c[sel].mean()),
            "grad_c_mean_per_m": grad_c[sel].mean(0).tolist(),
            "grad_c_rms_per_m": np.sqrt((grad_c[sel] ** 2).mean(0)).tolist(),
            "smooth_mean_per_m": smooth[sel].mean(0).tolist(),
        })
    sel = inner
    fit = np.polyfit(z[sel], c[sel], 1)
    out = {
        "settle_s": args.settle, "l0": l0, "depth_m": depth, "interior_particles": int(sel.sum()),
        "C_interior_range": [float(c[sel].min()), float(c[sel].max())],
        "dC_dz_fit_per_m": float(fit[0]),
        "grad_c_mean_per_m": grad_c[sel].mean(0).tolist(),
        "grad_c_rms_per_m": np.sqrt((grad_c[sel] ** 2).mean(0)).tolist(),
        "smooth_mean_per_m": smooth[sel].mean(0).tolist(),
        "smooth_rms_per_m": np.sqrt((smooth[sel] ** 2).mean(0)).tolist(),
        "bands": bands,
    }
    write_result("shift_bias", args.name, out, scene=scene)
    for k in ("C_interior_range", "dC_dz_fit_per_m", "grad_c_mean_per_m", "grad_c_rms_per_m",
              "smooth_mean_per_m"):
        print(k, out[k])


if __name__ == "__main__":
    main()
