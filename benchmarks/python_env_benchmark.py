"""How much merge_bench.Env.step costs over the same step in C++ (issue 21: at most 50 us more).

Both loops do the same work per step on the same scenario -- hold the action for one control
period (the simulator's frames, collision checks, traffic), the paper's reward, the observation
arrays -- and reset when an episode ends: `Env.step` from Python (the action from a numpy array,
the arrays into numpy, the info dict), and `native_steps` in C++ without Python in between.

    export PYTHONPATH=$PWD/build/python
    python3 benchmarks/python_env_benchmark.py [--steps 3000] [--repeats 5]

Prints the median per-step times and the difference; exits 1 if the difference is over 50 us.
Build in Release (the README's command) for meaningful numbers.
"""

import argparse
import pathlib
import statistics
import sys
import time

import numpy as np

import merge_bench

ROOT = pathlib.Path(__file__).resolve().parents[1]
LIMIT_US = 50.0


def python_loop(env, steps, action):
    env.reset(seed=1)
    start = time.perf_counter()
    for _ in range(steps):
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset(options={"run": 0})
    return time.perf_counter() - start


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=3000)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    action = np.array([0.0, 0.0])
    worst = 0.0
    print(f"{'scenario':16} {'traffic':9} {'period [s]':>10} {'C++ [us/step]':>14} "
          f"{'Env.step [us/step]':>19} {'difference [us]':>16}")
    for scenario in ("scenario1.yaml", "scenario2.yaml"):
        for traffic in ("replay", "reactive"):
            for period in (1.0, 0.1):
                env = merge_bench.Env(ROOT / "configs" / "scenarios" / scenario, seed=1,
                                      traffic=traffic, control_period_s=period)
                native, wrapped = [], []
                for _ in range(args.repeats):
                    env.reset(seed=1)
                    seconds, _ = env._env.native_steps(args.steps, 0.0, 0.0)
                    native.append(seconds / args.steps * 1e6)
                    wrapped.append(python_loop(env, args.steps, action) / args.steps * 1e6)
                n, w = statistics.median(native), statistics.median(wrapped)
                worst = max(worst, w - n)
                print(f"{scenario[:-5]:16} {traffic:9} {period:10.1f} {n:14.1f} {w:19.1f} "
                      f"{w - n:16.1f}")
    print(f"largest difference: {worst:.1f} us (limit {LIMIT_US:.0f} us)")
    return 0 if worst <= LIMIT_US else 1


if __name__ == "__main__":
    sys.exit(main())
