"""merge-bench from Python (issue 21).

- ``Env``: one scenario's closed-loop simulation with the Gymnasium API by shape
  (``reset`` / ``step`` / ``observation_space`` / ``action_space``); the same seeds give the
  same episode as ``run_experiment``.
- ``DiscreteActions``: the paper's 35 actions (5 accelerations x 7 heading offsets) over an Env.
- ``Planner``: the base class of a planner written in Python; ``run_experiment`` runs it as the
  planner type ``python`` (``params: {module: "pkg.mod:Class", params: {...}}``).

From the build tree: ``export PYTHONPATH=$PWD/build/python``.
"""

from . import _core
from .env import DiscreteActions, Env
from .planner import Budget, Context, Planner
from .spaces import Box, Dict, Discrete

EGO_FEATURES = _core.EGO_FEATURES
VEHICLE_FEATURES = _core.VEHICLE_FEATURES
LANE_FEATURES = _core.LANE_FEATURES

__all__ = [
    "Env", "DiscreteActions", "Planner", "Context", "Budget", "Box", "Dict", "Discrete",
    "EGO_FEATURES", "VEHICLE_FEATURES", "LANE_FEATURES",
]
