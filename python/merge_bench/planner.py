"""The base class of planners written in Python (the planner type ``python``).

run_experiment builds one instance per run, ``Class(params)`` with the entry's ``params.params``
as a dict, then calls ``reset(seed, context)`` once and ``plan(observation, budget)`` at every
planning call. ``observation`` is the dict of arrays that ``merge_bench.Env`` returns
(``ego``, ``vehicles``, ``lanes``; column names in ``merge_bench.EGO_FEATURES`` etc.) plus
``time``. ``plan`` returns ``(a, dtheta)`` -- acceleration [m/s^2], heading offset from the lane
[rad] -- or ``(a, dtheta, stats)`` with a dict of numbers that goes into the plan trace. An
exception, or anything else returned, makes the call a planner error: the run's row has outcome
planner_error and the message.
"""

import time
from dataclasses import dataclass


@dataclass(frozen=True)
class Context:
    """What a planner knows about a run before its first call (SI units, radians)."""

    scenario_name: str
    target_lane: int
    control_period_s: float
    a_min: float
    a_max: float
    dtheta_max: float
    ego_length: float
    ego_width: float
    budget_ms: float
    nearest_vehicles: int
    lane_samples: int
    lane_sample_spacing_m: float


@dataclass(frozen=True)
class Budget:
    """One call's wall-clock budget: ``time_ms``, ending at ``deadline`` (time.monotonic())."""

    time_ms: float
    deadline: float

    def remaining_ms(self):
        return (self.deadline - time.monotonic()) * 1000.0


class Planner:
    """Subclass and implement ``plan``; ``reset`` keeps the seed and the context by default."""

    def __init__(self, params=None):
        self.params = dict(params or {})
        self.seed = 0
        self.context = None

    def reset(self, seed, context):
        self.seed = seed
        self.context = context

    def plan(self, observation, budget):
        raise NotImplementedError("a merge_bench.Planner subclass implements plan()")
