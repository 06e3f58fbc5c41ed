"""How smooth are the gauge series in the parameters, against the horizon? The limit of every
gradient through a particle simulation (chaotic growth, discrete events) measured here.

For the ``small_flume`` scene, float32 (CG tolerance 1e-5, the default) and float64 (1e-12),
horizons 1, 2 and 4 s: the relative change of the gauge series (RMS misfit over RMS signal)
when delta changes by a relative 1e-6, 1e-4 and 1e-2. Linear response means the misfit over
the perturbation (``ratio``) is the same for every perturbation; a ratio that grows as the
perturbation shrinks is a noise floor (float32 and CG tolerance), one that depends on the
perturbation at larger ones is non-linear (discrete events: free-surface flags, collisions,
clamps). Writes experiments/results/horizon_smoothness/horizon_smoothness.json.

    python experiments/horizon_smoothness.py [--horizons 1 2 4] [--set key=value ...]
        [--name horizon_smoothness]

``--set`` changes the scheme (e.g. a configuration of experiments/quality.py), ``--name`` the
JSON's stem.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import jax

jax.config.update("jax_enable_x64", True)

import jax.numpy as jnp  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import write_result  # noqa: E402

from jaxmps import load_scene  # noqa: E402
from jaxmps.rollout import make_rollout  # noqa: E402
from jaxmps.scene import parse_override  # noqa: E402
from jaxmps.simulate import Runner  # noqa: E402
from jaxmps.step import default_params  # noqa: E402

SOLVER = {"float32": {"solver.cg_tol": 1e-5}, "float64": {"solver.cg_tol": 1e-12,
                                                        "solver.cg_maxiter": 3000}}


SETS: dict = {}


def study_scene(horizon: float, dtype: str):
    return load_scene("small_flume", {**SETS, "time.duration": horizon, "solver.dtype": dtype,
                                      **SOLVER[dtype]})


def study(horizon: float, dtype: str, perts: list[float]) -> dict:
    scene = study_scene(horizon, dtype)
    p0 = default_params(scene, jnp.float64 if dtype == "float64" else jnp.float32)
    cap = int(Runner(scene).run(p0).capacity * 1.25) + 2
    run = jax.jit(make_rollout(scene, cap))
    ref = run(p0)
    norm = float(jnp.sqrt(jnp.sum(ref ** 2)))
    rows = []
    for f in perts:
        e = run(p0.replace(delta=p0.delta * (1 + f)))
        mis = float(jnp.sqrt(jnp.sum((e - ref) ** 2))) / norm
        rows.append({"relative_perturbation": f, "relative_misfit": mis, "ratio": mis / f})
        print(horizon, dtype, rows[-1], flush=True)
    return {"horizon_s": horizon, "dtype": dtype, "cg_tol": scene["solver.cg_tol"],
            "rows": rows}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--horizons", type=float, nargs="+", default=[1.0, 2.0, 4.0])
    ap.add_argument("--perturbations", type=float, nargs="+", default=[1e-6, 1e-4, 1e-2])
    ap.add_argument("--set", dest="sets", action="append", default=[])
    ap.add_argument("--name", default="horizon_smoothness")
    args = ap.parse_args()
    SETS.update(dict(parse_override(a) for a in args.sets))
    out = [study(h, d, args.perturbations) for h in args.horizons
           for d in ("float32", "float64")]
    write_result("horizon_smoothness", args.name, {
        "scene_name": "small_flume", "parameter": "delta", "sets": args.sets, "studies": out},
        scene={f"{d}_{h:g}s": study_scene(h, d) for h in args.horizons
               for d in ("float32", "float64")})


if __name__ == "__main__":
    main()
