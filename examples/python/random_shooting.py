"""A random-shooting planner in Python (issue 21's example; run by run_experiment as the planner
type ``python``, see configs/python_planner.yaml).

At every call it draws ``samples`` action sequences (one (a, dtheta) per step over ``horizon``
steps, uniform within the vehicle limits), rolls each out against the measured vehicles moving at
constant speed along their lanes, and executes the first action of the cheapest: a collision
or running past the end of the lane costs 1e6, every metre off the target lane's centre 50 per
step, every m/s below ``v_des_mps`` 10 per step.
"""

import numpy as np

import merge_bench

EGO = {name: i for i, name in enumerate(merge_bench.EGO_FEATURES)}
VEH = {name: i for i, name in enumerate(merge_bench.VEHICLE_FEATURES)}


class RandomShootingPlanner(merge_bench.Planner):
    def __init__(self, params=None):
        super().__init__(params)
        self.samples = int(self.params.get("samples", 64))
        self.horizon = int(self.params.get("horizon", 5))
        self.v_des = float(self.params.get("v_des_mps", 27.8))
        if self.samples < 1 or self.horizon < 1:
            raise ValueError("samples and horizon must be >= 1")
        self.rng = np.random.default_rng(0)

    def reset(self, seed, context):
        super().reset(seed, context)
        self.rng = np.random.default_rng(seed)  # the runner's planner stream for this run

    def plan(self, observation, budget):
        c = self.context
        ego, vehicles = observation["ego"], observation["vehicles"]
        dt = c.control_period_s
        n, h = self.samples, self.horizon
        a = self.rng.uniform(c.a_min, c.a_max, (n, h))
        dtheta = self.rng.uniform(-c.dtheta_max, c.dtheta_max, (n, h))
        # The ego relative to the target lane: s along it, y its offset from the centreline.
        s = np.zeros(n)
        y = np.full(n, ego[EGO["target_offset"]])
        v = np.full(n, ego[EGO["v"]])
        merged = ego[EGO["in_target_lane"]] > 0.5
        room = ego[EGO["dist_to_lane_end"]]
        others = vehicles[(vehicles[:, VEH["present"]] > 0.5) &
                          (vehicles[:, VEH["lane"]] == ego[EGO["target_lane"]])]
        cost = np.zeros(n)
        for k in range(h):
            v = np.maximum(0.0, v + a[:, k] * dt)
            s = s + v * dt
            y = y + v * np.sin(dtheta[:, k]) * dt
            t = (k + 1) * dt
            in_lane = np.abs(y) < 0.5 * (3.5 + c.ego_width)
            for other in others:
                gap = np.abs(s - (other[VEH["dp"]] + other[VEH["v"]] * t))
                cost += 1e6 * (in_lane & (gap < 0.5 * (c.ego_length + other[VEH["length"]]) + 2.0))
            if not merged:
                cost += 1e6 * ((s > room - 5.0) & (np.abs(y) > 1.0))
            cost += 50.0 * np.abs(y) + 10.0 * np.maximum(0.0, self.v_des - v)
        best = int(np.argmin(cost))
        return float(a[best, 0]), float(dtheta[best, 0]), {"best_cost": float(cost[best])}
