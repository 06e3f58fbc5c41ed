"""Absorber study: reflection and the long-time wave height for each far-end absorber setting.

The long run (long_run.py) found the height at x = 4 m stepping down by about 6 % after the
first 5 steady periods; the suspected cause is the wave reflected by the absorber (and
re-reflected by the paddle, which has no active absorption) settling along the flume. This
script runs the seed case (coarse by default, so that each variant takes a few minutes) once
per absorber variant and reports, per variant:

- the reflection coefficient Kr by the three-gauge method (x = 6.0, 6.7, 7.5 m) over each block
  of 5 periods from the common steady start, and over the whole window;
- the mean zero-down-crossing height per block of 5 periods at every gauge (the long run's
  measure) and the x = 4 m change from the first steady block to the last;
- wall time, particles, steps.

Variants are given as ``NAME:key=value,key=value`` (``--variant`` repeated); the default list
sweeps ``absorber.strength`` and ``absorber.length`` of the damping zone and tries the
relaxation zone. Writes experiments/results/absorber_study/NAME.json and NAME.png (Kr and x = 4 m
height per block, per variant).

    python experiments/absorber_study.py [--set key=value ...] [--duration 40]
        [--variant NAME:key=value,...] [--name absorber_study]
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import save_figure, scene_parser, write_result  # noqa: E402
from long_run import BLOCK_PERIODS, REFLECTION_GAUGES, block_heights, block_reflection  # noqa: E402,E501
from stokes2_seed import reflection  # noqa: E402

from jaxmps import load_scene, simulate  # noqa: E402
from jaxmps.analysis import wave_case, window  # noqa: E402
from jaxmps.scene import parse_override  # noqa: E402

# The seed case with the settings these tests/results were recorded with (c = 100 m/s).
SEED = "stokes2_seed_literal"

BASE = {"particles.spacing": 0.04, "time.dt": 0.004, "physics.c": 50.0}
VARIANTS = [
    "damping_s10_1L:absorber.kind=damping,absorber.strength=10.0",
    "damping_s5_1L:absorber.kind=damping,absorber.strength=5.0",
    "damping_s20_1L:absorber.kind=damping,absorber.strength=20.0",
    "damping_s10_1.5L:absorber.kind=damping,absorber.strength=10.0,absorber.length=LEN1.5",
    "damping_s5_1.5L:absorber.kind=damping,absorber.strength=5.0,absorber.length=LEN1.5",
    "relaxation_1L:absorber.kind=relaxation,absorber.strength=10.0",
]


def parse_variant(text: str, wavelength: float) -> tuple[str, dict]:
    """``NAME:key=value,...`` -> (NAME, overrides); a value ``LENf`` means f wavelengths (m)."""
    if ":" not in text:
        raise SystemExit(f"--variant {text!r}: expected NAME:key=value,key=value")
    name, body = text.split(":", 1)
    over = {}
    for item in filter(None, body.split(",")):
        if item.split("=", 1)[-1].startswith("LEN"):
            key, val = item.split("=", 1)
            over[key] = round(float(val[3:]) * wavelength, 4)
        else:
            key, val = parse_override(item)
            over[key] = val
    return name, over


def run_variant(name: str, over: dict) -> dict:
    scene = load_scene(SEED, over)
    case = wave_case(scene)
    res = simulate(scene)
    t, eta = res.gauge_t, res.gauge_eta
    whole = reflection(scene, t, eta, REFLECTION_GAUGES)
    if whole is None:
        raise SystemExit(f"--duration: {scene['time.duration']!r} s leaves under 2 periods of "
                         "steady window at the reflection gauges; run longer")
    t0 = whole["window"][0]
    heights = []
    for g, x in enumerate(scene["gauges.x"]):
        tg, _ = window(scene, x, float(t[-1]))
        heights.append({"x": x, "blocks": block_heights(t, eta[:, g], tg, case.period)})
    row = {"name": name, "overrides": over, "absorber": {
               "kind": scene["absorber.kind"], "length_m": scene["absorber.length"],
               "strength": scene["absorber.strength"]},
           "particles": res.n_particles, "steps": res.n_steps, "wall_time_s": res.wall_time_s,
           "Kr": float(whole["Kr"]), "Kr_window": [float(t0), float(t[-1])],
           "Kr_blocks": block_reflection(scene, t, eta, t0), "heights": heights}
    b4 = heights[list(scene["gauges.x"]).index(4.0)]["blocks"]
    if len(b4) >= 2:
        row["x4_change"] = (b4[-1]["height"] - b4[0]["height"]) / b4[0]["height"]
    print(f"{name}: Kr = {row['Kr']:.4f}, blocks "
          + ", ".join(f"{b['Kr']:.3f}" for b in row["Kr_blocks"])
          + "; x = 4 m heights " + ", ".join(f"{b['height']:.4f}" for b in b4)
          + f" ({100 * row.get('x4_change', float('nan')):+.1f} %), {res.wall_time_s:.0f} s",
          flush=True)
    return row


def plot(rows: list[dict], name: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for r in rows:
        kb = r["Kr_blocks"]
        a1.plot([0.5 * (b["t0"] + b["t1"]) for b in kb], [b["Kr"] for b in kb], "o-",
                label=r["name"])
        hb = [b for b in r["heights"][[h["x"] for h in r["heights"]].index(4.0)]["blocks"]
              if not b.get("last")]
        a2.plot([0.5 * (b["t0"] + b["t1"]) for b in hb], [b["height"] for b in hb], "o-")
    a1.set_ylabel("Kr (6.0, 6.7, 7.5 m)")
    a1.legend(fontsize=7)
    a2.set_ylabel(f"H at x = 4 m per {BLOCK_PERIODS} periods (m)")
    a2.set_xlabel("block centre (s)")
    fig.tight_layout()
    save_figure("absorber_study", name, fig)


def main() -> None:
    ap = scene_parser(__doc__.splitlines()[0], "absorber_study", SEED)
    ap.add_argument("--duration", type=float, default=40.0, help="simulated time, s")
    ap.add_argument("--variant", dest="variants", action="append", default=[])
    args = ap.parse_args()
    if args.scene != SEED:
        raise SystemExit(f"--scene: the absorber study runs {SEED!r} only (c = 100 m/s)")
    base = {**BASE, **dict(parse_override(s) for s in args.sets),
            "time.duration": args.duration}
    wavelength = wave_case(load_scene(SEED, base)).L
    variants = [parse_variant(v, wavelength) for v in (args.variants or VARIANTS)]
    rows = [run_variant(n, {**base, **o}) for n, o in variants]
    write_result("absorber_study", args.name, {
        "base_overrides": base, "wavelength_m": wavelength, "block_periods": BLOCK_PERIODS,
        "reflection_gauges": list(REFLECTION_GAUGES), "variants": rows},
        scene={n: load_scene(SEED, {**base, **o}) for n, o in variants})
    plot(rows, args.name)


if __name__ == "__main__":
    main()
