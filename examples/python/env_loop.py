"""An env loop (issue 21's example): a simple steering policy drives merge_bench.Env through
each scenario of the paper for a few seeded episodes and prints the summary of each episode.

    export PYTHONPATH=$PWD/build/python
    python3 examples/python/env_loop.py [--episodes 3]
"""

import argparse
import pathlib

import numpy as np

import merge_bench

ROOT = pathlib.Path(__file__).resolve().parents[2]
SCENARIOS = ["scenario1.yaml", "scenario2.yaml", "scenario3.yaml"]
EGO = {name: i for i, name in enumerate(merge_bench.EGO_FEATURES)}


def policy(observation, limits):
    """Hold the speed, steer towards the target lane's centre (a proportional controller)."""
    ego = observation["ego"]
    a = np.clip(0.5 * (25.0 - ego[EGO["v"]]), limits.low[0], limits.high[0])
    dtheta = np.clip(-0.02 * ego[EGO["target_offset"]], limits.low[1], limits.high[1])
    return np.array([a, dtheta])


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=3)
    args = parser.parse_args()
    print(f"{'scenario':24} {'run':>3} {'steps':>5} {'return':>12} {'outcome':14} "
          f"{'merge time [s]':>14} {'min TTC [s]':>11}")
    for name in SCENARIOS:
        env = merge_bench.Env(ROOT / "configs" / "scenarios" / name, seed=1)
        for episode in range(args.episodes):
            observation, info = env.reset(seed=1 if episode == 0 else None)
            total, done = 0.0, False
            while not done:
                observation, reward, terminated, truncated, info = env.step(
                    policy(observation, env.action_space))
                total += reward
                done = terminated or truncated
            m = info["metrics"]
            print(f"{env.scenario_name:24} {info['run']:3d} {info['steps']:5d} {total:12.4g} "
                  f"{m['outcome']:14} {m['merge_time_s']:14.2f} {m['min_ttc_s']:11.2f}")


if __name__ == "__main__":
    main()
