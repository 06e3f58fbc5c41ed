"""Standing-wave damping against the lattice's settling time and over long records: collects
``experiments/standing_wave.py`` runs (the quality harness's coarse tank: l0 = 0.032 m,
dt = 2 ms, mode 1 in a 2.24 m tank, 0.64 m deep; jittered lattices 1e-4 l0) and writes one
table, ``experiments/results/decay_shape/summary.json``.

Groups, each over jittered lattices (``particles.seed``): the scheme (seed or DS), the wave
height H (0.06 / 0.12 m: 1.9 / 3.75 particles per height) and the still-water settling before
the wave is set (``--settle``, s). For each, the 12 s log-linear gamma (1/s) as mean +- std; for
36 s records also gamma over three 12 s windows of the envelope (does the decay slow, keep its
rate, or stop at a level?).

The member runs (each its own stamped JSON; 3 s settling: the harness's ``standing_coarse_ens``
members in ``results/quality``):

    python experiments/standing_wave.py --duration 12 --settle 15 --height 0.06 \\
        --set particles.spacing=0.032 --set time.dt=0.002 --set particles.jitter=0.0001 \\
        --set particles.seed=1 --folder decay_shape --name seed.H0.06_seed1_settle15
    (seeds 1-3; H 0.06 and 0.12; --set physics.stabiliser=ds for 'ds.*'; --duration 36
    --settle 3 for '*_36s')

then

    python experiments/decay_shape.py
"""

from __future__ import annotations

import json
import math
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import write_result  # noqa: E402

RESULTS = Path(__file__).resolve().parent / "results"
# The harness's 3 s-settled members (quality.py --part standing_coarse_ens, configs seed, ds).
HARNESS = {"seed": "seed.standing_coarse_H{h}_seed{s}.json",
           "ds": "ds.standing_coarse_H{h}_seed{s}.json"}


def window_gamma(t: np.ndarray, a: np.ndarray, lo: float, hi: float) -> float | None:
    """Log-linear decay rate (1/s) of the envelope points with lo <= t < hi (None: < 3)."""
    m = (t >= lo) & (t < hi)
    if m.sum() < 3:
        return None
    return float(-np.polyfit(t[m], np.log(a[m]), 1)[0])


def member(path: Path) -> dict:
    d = json.loads(path.read_text())
    t = np.asarray(d["envelope"]["t"])
    a = np.asarray(d["envelope"]["amplitude"])
    ov = d["overrides"]
    row = {"file": str(path.relative_to(RESULTS.parent.parent)),
           "scheme": ov.get("physics.stabiliser", "none").replace("none", "seed"),
           "height": d["height"], "settle_s": d["settle_s"], "seed": ov["particles.seed"],
           "duration_s": ov["time.duration"], "gamma": d["gamma"], "scene": d["scene"]}
    if ov["time.duration"] >= 30:
        row["gamma_windows"] = {f"{lo}-{lo + 12} s": window_gamma(t, a, lo, lo + 12)
                                for lo in (0, 12, 24)}
        row["envelope_end"] = float(a[-1])
    return row


def main() -> None:
    paths = sorted((RESULTS / "decay_shape").glob("*_settle*.json"))
    paths += sorted((RESULTS / "decay_shape").glob("*_36s.json"))
    for pattern in HARNESS.values():
        for h in ("0.06", "0.12"):
            for s in (1, 2, 3):
                p = RESULTS / "quality" / pattern.format(h=h, s=s)
                if p.exists():
                    paths.append(p)
    rows = [member(p) for p in paths]
    groups = defaultdict(list)
    for r in rows:
        groups[(r["scheme"], r["height"], r["settle_s"], r["duration_s"])].append(r)
    table = []
    for (scheme, h, settle, dur), rs in sorted(groups.items()):
        g = np.asarray([r["gamma"] for r in rs])
        table.append({"scheme": scheme, "height": h, "particles_per_height": h / 0.032,
                      "settle_s": settle, "duration_s": dur, "members": len(rs),
                      "seeds": [r["seed"] for r in rs], "gamma": g.tolist(),
                      "gamma_mean": float(g.mean()),
                      "gamma_std": float(g.std(ddof=1)) if len(g) > 1 else math.nan,
                      "gamma_windows": [r.get("gamma_windows") for r in rs]
                      if dur >= 30 else None})
        print(f"{scheme:5s} H {h:.2f} settle {settle:4.0f} s {dur:3.0f} s: gamma "
              f"{g.mean():.4f} +- {table[-1]['gamma_std']:.4f} ({len(rs)}: "
              f"{', '.join(f'{x:.4f}' for x in g)})")
    scenes = {Path(r["file"]).stem: r.pop("scene") for r in rows}
    write_result("decay_shape", "summary", {"l0": 0.032, "groups": table, "members": rows},
                 scene=scenes)


if __name__ == "__main__":
    main()
