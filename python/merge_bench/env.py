"""merge_bench.Env: one scenario's closed-loop simulation, one control period per step.

The ego is driven by the actions; the other vehicles replay their recorded tracks or follow the
reactive / hybrid traffic model, exactly as in run_experiment. Episode ``run`` of experiment seed
``seed`` uses the runner's streams for run ``run`` of the scenario (observation noise, traffic
drivers), so a policy gives the same trace here and as a ``python`` planner in run_experiment.

Observation (a dict of float64 arrays; column names in merge_bench.EGO_FEATURES, ...):
  ego (16,), vehicles (K, 11) -- the K nearest measured vehicles, nearest first, zero rows where
  there are fewer --, lanes (2, M, 7) -- M points of the ego's lane and of the target lane ahead.
Action: (a [m/s^2], dtheta [rad]) held for the control period; outside the vehicle limits it is
clamped (as in the runner). Reward: the paper's r^k with pomdp_abt's reward weights (Table 1
unless ``reward`` overrides them, keys as in pomdp_abt's ``reward`` section). ``terminated``: a
collision, off the road, or the ego left the map; ``truncated``: the scenario's duration ended.
At the end ``info["metrics"]`` holds the run's metrics as runs.csv has them.
"""

import numpy as np

from . import _core
from .spaces import Box, Dict, Discrete

_FLAG_COLUMNS = {
    "ego": ("in_target_lane",),
    "vehicles": ("present",),
    "lanes": ("valid",),
}


def _bounds(names, flags, shape):
    low = np.full(shape, -np.inf)
    high = np.full(shape, np.inf)
    for flag in flags:
        column = names.index(flag)
        low[..., column] = 0.0
        high[..., column] = 1.0
    return low, high


class Env:
    """Gymnasium-shaped environment over one scenario file (see the module docstring).

    Args:
      scenario: a scenario YAML file (configs/scenarios/*.yaml or a suite's / miner's).
      seed: the experiment seed (run_experiment's ``seed``).
      traffic: "replay", "reactive" or "hybrid" (a scenario's own ``traffic`` mapping applies).
      control_period_s: seconds per step (rounded to whole frames of the recording).
      reward: dict of reward weights overriding Table 1's (pomdp_abt's ``reward`` keys).
      nearest_vehicles, lane_samples, lane_sample_spacing_m: the observation's K, M and spacing.
    """

    metadata = {"render_modes": []}

    def __init__(self, scenario, seed=1, traffic="replay", control_period_s=1.0, reward=None,
                 nearest_vehicles=8, lane_samples=10, lane_sample_spacing_m=10.0, _core_env=None):
        if _core_env is None:
            _core_env = _core.EnvCore(str(scenario), int(seed), str(traffic),
                                      float(control_period_s), reward, int(nearest_vehicles),
                                      int(lane_samples), float(lane_sample_spacing_m))
        self._env = _core_env
        self._next_run = 0
        self._seed = self._env.experiment_seed
        k, m = self._env.nearest_vehicles, self._env.lane_samples
        ego_low, ego_high = _bounds(_core.EGO_FEATURES, _FLAG_COLUMNS["ego"], (len(_core.EGO_FEATURES),))
        veh_low, veh_high = _bounds(_core.VEHICLE_FEATURES, _FLAG_COLUMNS["vehicles"],
                                    (k, len(_core.VEHICLE_FEATURES)))
        lane_low, lane_high = _bounds(_core.LANE_FEATURES, _FLAG_COLUMNS["lanes"],
                                      (2, m, len(_core.LANE_FEATURES)))
        self.observation_space = Dict({
            "ego": Box(ego_low, ego_high),
            "vehicles": Box(veh_low, veh_high),
            "lanes": Box(lane_low, lane_high),
        })
        a_min, a_max, dtheta_max = self._env.limits
        self.action_space = Box(np.array([a_min, -dtheta_max]), np.array([a_max, dtheta_max]))

    @classmethod
    def from_experiment(cls, config, scenario=None, planner=None, reward=None, nearest_vehicles=8,
                        lane_samples=10, lane_sample_spacing_m=10.0):
        """The settings of one planner variant of an experiment config (noise, limits, traffic,
        control period, lane-end guard, seed) on one of its scenarios (default: the first of
        each)."""
        core = _core.EnvCore.from_experiment(str(config), scenario or "", planner or "", reward,
                                             int(nearest_vehicles), int(lane_samples),
                                             float(lane_sample_spacing_m))
        return cls(None, _core_env=core)

    # ---- the Gymnasium API
    def reset(self, seed=None, options=None):
        """Starts the next episode: run 0 after ``seed`` is given (the experiment seed), else
        the run after the previous one; ``options={"run": k}`` picks run k."""
        if seed is not None:
            self._seed = int(seed)
            self._next_run = 0
        if options and "run" in options:
            self._next_run = int(options["run"])
        run = self._next_run
        self._next_run = run + 1
        observation = self._env.reset(self._seed, run)
        return observation, self._info()

    def step(self, action):
        """Holds ``action`` = (a, dtheta) for one control period."""
        observation, reward, terminated, truncated = self._env.step(action)
        info = self._info()
        if terminated or truncated:
            info["metrics"] = self._env.metrics()
            info["outcome"] = info["metrics"]["outcome"]
            info["termination"] = self._env.termination()
        return observation, reward, terminated, truncated, info

    def close(self):
        pass

    # ---- beyond Gymnasium
    def _info(self):
        return {
            "seed": self._env.seed,
            "run": self._env.run,
            "observation_seed": self._env.observation_seed,
            "traffic_seed": self._env.traffic_seed,
            "steps": self._env.steps,
        }

    def metrics(self):
        """The episode's metrics so far (as runs.csv has them)."""
        return self._env.metrics()

    def ego_trace(self):
        """The ego at every frame so far: columns merge_bench._core.EGO_TRACE_COLUMNS, the
        runner's <variant>_run<k>.csv trace."""
        return self._env.ego_trace()

    @property
    def scenario_name(self):
        return self._env.scenario_name

    @property
    def control_period_s(self):
        return self._env.control_period_s

    @property
    def traffic(self):
        return self._env.traffic

    @property
    def unwrapped(self):
        return self


class DiscreteActions:
    """The paper's discrete action set over an Env: action i is
    (a_mps2[i // len(dtheta_deg)], dtheta_deg[i % len(dtheta_deg)] in radians); Table 1's
    5 x 7 = 35 actions by default."""

    def __init__(self, env, a_mps2=(-1.0, -0.5, 0.0, 0.5, 1.0),
                 dtheta_deg=(-2.0, -1.0, -0.5, 0.0, 0.5, 1.0, 2.0)):
        self.env = env
        self.actions = np.array([(a, np.radians(d)) for a in a_mps2 for d in dtheta_deg])
        self.action_space = Discrete(len(self.actions))
        self.observation_space = env.observation_space

    def reset(self, seed=None, options=None):
        return self.env.reset(seed=seed, options=options)

    def step(self, action):
        if not self.action_space.contains(action):
            raise ValueError(f"action must be an integer in [0, {self.action_space.n}), got {action!r}")
        return self.env.step(self.actions[int(action)])

    def close(self):
        self.env.close()

    @property
    def unwrapped(self):
        return self.env
