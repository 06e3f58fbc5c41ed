"""Shared helpers of the experiments: machine description and JSON output."""

from __future__ import annotations

import json
import os
import platform
import sys
from pathlib import Path

import jax

RESULTS = Path(__file__).resolve().parent / "results"


def machine() -> str:
    """A one-line description of the machine and backend the figures come from."""
    return (f"{platform.machine()} {os.cpu_count()} cores, {platform.processor() or 'cpu'}, "
            f"jax {jax.__version__} {jax.default_backend()}, python {sys.version.split()[0]}")


def write_json(name: str, data: dict) -> Path:
    RESULTS.mkdir(parents=True, exist_ok=True)
    path = RESULTS / name
    path.write_text(json.dumps(data, indent=2, default=_default) + "\n")
    print(f"wrote {path}")
    return path


def _default(obj):
    import numpy as np

    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.floating | np.ndarray):
        return obj.tolist()
    raise TypeError(f"not JSON serialisable: {type(obj)}")
