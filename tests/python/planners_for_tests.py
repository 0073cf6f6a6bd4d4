"""Python planners for the tests: a deterministic policy on the observation arrays (the same
function drives merge_bench.Env in the tests), and planners that misbehave."""

import numpy as np

import merge_bench

EGO = {name: i for i, name in enumerate(merge_bench.EGO_FEATURES)}
VEH = {name: i for i, name in enumerate(merge_bench.VEHICLE_FEATURES)}


def steer_policy(observation, a_max=2.0, dtheta_max=np.radians(5.0)):
    """Speed towards 24 m/s, slower when the nearest vehicle ahead in the target lane is close;
    heading towards the target lane's centre. Reads every array, so a difference in the
    observation shows in the trace."""
    ego, vehicles, lanes = observation["ego"], observation["vehicles"], observation["lanes"]
    a = 0.4 * (24.0 - ego[EGO["v"]])
    ahead = vehicles[(vehicles[:, VEH["present"]] > 0.5) & (vehicles[:, VEH["dp"]] > 0) &
                     (vehicles[:, VEH["lane"]] == ego[EGO["target_lane"]])]
    if len(ahead):
        a -= 3.0 / max(1.0, ahead[:, VEH["dp"]].min() / 10.0)
    a += 0.01 * lanes[0, -1, 5]  # the lane width ahead: reads the lane arrays
    dtheta = -0.03 * ego[EGO["target_offset"]]
    return float(np.clip(a, -4.0, a_max)), float(np.clip(dtheta, -dtheta_max, dtheta_max))


class SteerPlanner(merge_bench.Planner):
    def plan(self, observation, budget):
        assert budget.time_ms > 0 and budget.remaining_ms() <= budget.time_ms
        return steer_policy(observation, self.context.a_max, self.context.dtheta_max)


class SeededPlanner(merge_bench.Planner):
    """Small random accelerations from the planner's seed (the runner's planner stream)."""

    def reset(self, seed, context):
        super().reset(seed, context)
        self.rng = np.random.default_rng(seed)

    def plan(self, observation, budget):
        return float(self.rng.uniform(-0.5, 0.5)), 0.0, {"draw": 1.0}


class RaisingPlanner(merge_bench.Planner):
    def plan(self, observation, budget):
        if observation["time"] >= 2.0:
            raise RuntimeError("the planner gave up at t = 2")
        return 0.0, 0.0


class WrongShapePlanner(merge_bench.Planner):
    def plan(self, observation, budget):
        return np.zeros(3)


class NanPlanner(merge_bench.Planner):
    def plan(self, observation, budget):
        return float("nan"), 0.0


class StrictParamsPlanner(merge_bench.Planner):
    def __init__(self, params=None):
        super().__init__(params)
        if "gain" not in self.params:
            raise ValueError("StrictParamsPlanner needs params.gain")

    def plan(self, observation, budget):
        return self.params["gain"], 0.0


class RaisingResetPlanner(merge_bench.Planner):
    def reset(self, seed, context):
        raise KeyError("no map for this scenario")

    def plan(self, observation, budget):
        return 0.0, 0.0
