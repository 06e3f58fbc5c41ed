"""jaxmps: a differentiable numerical wave flume (higher-order MPS in JAX).

Public API: :func:`load_scene`, :func:`default_params`, :func:`simulate`, :func:`rollout`,
:func:`make_rollout`, :func:`batch_rollout`, :func:`batch_params`, :func:`calibrate_stroke`,
:func:`calibrate_delta`, :func:`calibrate`, :class:`Runner`,
:class:`Scene`, :class:`Params`, :class:`State`. Coordinates: x from the left wall's inner face
(the paddle's mean face in a flume), z = 0 at the bed; SI units.
"""

__version__ = "0.1.0"

from jaxmps.batch import batch_params, batch_rollout  # noqa: E402
from jaxmps.calibrate import calibrate, calibrate_delta, calibrate_stroke  # noqa: E402
from jaxmps.optimize import Calibration  # noqa: E402
from jaxmps.rollout import RolloutOverflowError, make_rollout, rollout  # noqa: E402
from jaxmps.scene import Scene, SceneError, load_scene  # noqa: E402
from jaxmps.simulate import Runner, RunResult, SimulationError, simulate  # noqa: E402
from jaxmps.state import Params, State  # noqa: E402
from jaxmps.step import default_params, make_model  # noqa: E402

__all__ = [
    "Calibration",
    "Params",
    "RolloutOverflowError",
    "RunResult",
    "Runner",
    "Scene",
    "SceneError",
    "SimulationError",
    "State",
    "batch_params",
    "batch_rollout",
    "calibrate",
    "calibrate_delta",
    "calibrate_stroke",
    "default_params",
    "load_scene",
    "make_model",
    "make_rollout",
    "rollout",
    "simulate",
]
