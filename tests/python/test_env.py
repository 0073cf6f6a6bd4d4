"""merge_bench.Env: the Gymnasium API by shape, seeds, errors, reward (issue 21)."""

import numpy as np
import pytest

import merge_bench
from planners_for_tests import steer_policy


def run_episode(env, policy, **reset):
    observation, info = env.reset(**reset)
    total, steps = 0.0, 0
    while True:
        observation, reward, terminated, truncated, info = env.step(policy(observation))
        total += reward
        steps += 1
        if terminated or truncated:
            return total, steps, info


def test_spaces_and_first_observation(scenario1):
    env = merge_bench.Env(scenario1, seed=1, nearest_vehicles=5, lane_samples=4)
    observation, info = env.reset()
    assert set(observation) == {"ego", "vehicles", "lanes"}
    assert observation["ego"].shape == (len(merge_bench.EGO_FEATURES),)
    assert observation["vehicles"].shape == (5, len(merge_bench.VEHICLE_FEATURES))
    assert observation["lanes"].shape == (2, 4, len(merge_bench.LANE_FEATURES))
    assert env.observation_space.contains(observation)
    assert env.action_space.shape == (2,)
    np.testing.assert_allclose(env.action_space.low, [-4.0, -np.radians(5.0)])
    np.testing.assert_allclose(env.action_space.high, [2.0, np.radians(5.0)])
    ego = dict(zip(merge_bench.EGO_FEATURES, observation["ego"]))
    assert ego["time"] == 0.0 and ego["in_target_lane"] == 0.0
    assert ego["lane"] != ego["target_lane"]
    assert 0 < ego["dist_to_lane_end"] < merge_bench._core.FEATURE_DISTANCE_CAP
    assert abs(ego["target_offset"]) > 2.0  # one lane to the right of the target lane's centre
    # Vehicles nearest first; the ego lane's first point is at the ego.
    present = observation["vehicles"][:, 0] > 0.5
    assert present.all()
    distance = np.hypot(observation["vehicles"][:, 5], observation["vehicles"][:, 6])
    assert observation["lanes"][0, 0, 0] == 1.0 and abs(observation["lanes"][0, 0, 2]) < 0.5
    assert info["run"] == 0 and info["seed"] == 1
    assert distance[0] <= distance[-1] + 5.0


def test_same_seed_same_episode_and_runs_differ(scenario1):
    env = merge_bench.Env(scenario1, seed=3)
    first = run_episode(env, steer_policy)
    trace_first = env.ego_trace()
    again = run_episode(env, steer_policy, seed=3)
    np.testing.assert_array_equal(trace_first, env.ego_trace())
    assert first[0] == again[0]
    observation_run0, _ = env.reset(seed=3)
    observation_run1, info = env.reset()  # the next run: other observation noise
    assert info["run"] == 1
    assert not np.array_equal(observation_run0["vehicles"], observation_run1["vehicles"])
    observation_again, info = env.reset(options={"run": 0})
    assert info["run"] == 0
    np.testing.assert_array_equal(observation_run0["vehicles"], observation_again["vehicles"])


def test_episode_ends_with_metrics(scenario1):
    env = merge_bench.Env(scenario1, seed=1)
    total, steps, info = run_episode(env, steer_policy)
    metrics = info["metrics"]
    assert info["outcome"] == metrics["outcome"]
    assert metrics["outcome"] in {"merged", "collision", "off_road", "not_merged"}
    assert steps == info["steps"] and steps > 3
    assert np.isfinite(total)
    with pytest.raises(RuntimeError, match="ended"):
        env.step((0.0, 0.0))


@pytest.mark.parametrize("action, message", [
    ((1.0,), "shape"),
    ((1.0, 2.0, 3.0), "shape"),
    ([[0.0, 0.0]], "shape"),
    ((np.nan, 0.0), "finite"),
    ((0.0, np.inf), "finite"),
    ("fast", "two finite numbers"),
    (None, "two finite numbers"),
])
def test_bad_actions_raise(scenario1, action, message):
    env = merge_bench.Env(scenario1)
    env.reset()
    with pytest.raises(ValueError, match=message):
        env.step(action)
    env.step((0.0, 0.0))  # the episode is unharmed


def test_errors_before_reset_and_in_arguments(scenario1, tmp_path):
    env = merge_bench.Env(scenario1)
    with pytest.raises(RuntimeError, match="reset"):
        env.step((0.0, 0.0))
    with pytest.raises(ValueError, match="traffic"):
        merge_bench.Env(scenario1, traffic="dense")
    with pytest.raises(ValueError, match="R_acc"):
        merge_bench.Env(scenario1, reward={"R_acc": "much"})
    with pytest.raises(ValueError, match="R_nonsense"):
        merge_bench.Env(scenario1, reward={"R_nonsense": 1.0})
    with pytest.raises(ValueError, match="missing.yaml"):
        merge_bench.Env(tmp_path / "missing.yaml")


def test_reward_is_the_papers(scenario1):
    """r = r_vel + r_input + r_change - R_center d^2 on the state at the step's start; with
    every weight but R_acc at zero it is -R_acc a^2."""
    zero = {k: 0.0 for k in ["R_crash", "R_steer_per_deg2", "R_vel", "R_center", "R_cst",
                             "R_end", "R_dist"]}
    env = merge_bench.Env(scenario1, reward=dict(zero, R_acc=2.0))
    env.reset()
    _, reward, *_ = env.step((1.5, 0.0))
    assert reward == pytest.approx(-2.0 * 1.5 ** 2)
    env = merge_bench.Env(scenario1, reward=dict(zero, R_vel=1.0, v_des_mps=30.0))
    observation, _ = env.reset()
    v = observation["ego"][merge_bench.EGO_FEATURES.index("v")]
    _, reward, *_ = env.step((0.0, 0.0))
    assert reward == pytest.approx(-(30.0 - v))
    # Table 1's weights: before the merge r_change dominates.
    env = merge_bench.Env(scenario1)
    env.reset()
    _, reward, *_ = env.step((0.0, 0.0))
    assert reward < -1000.0


def test_discrete_actions_are_the_papers_35(scenario1):
    env = merge_bench.DiscreteActions(merge_bench.Env(scenario1))
    assert env.action_space.n == 35
    np.testing.assert_allclose(env.actions[0], [-1.0, np.radians(-2.0)])
    np.testing.assert_allclose(env.actions[34], [1.0, np.radians(2.0)])
    np.testing.assert_allclose(env.actions[3], [-1.0, 0.0])
    env.reset(seed=1)
    env.step(17)
    for bad in (35, -1, 2.5, "a"):
        with pytest.raises(ValueError):
            env.step(bad)


def test_reactive_traffic_reacts(scenario1):
    replay = merge_bench.Env(scenario1, traffic="replay")
    reactive = merge_bench.Env(scenario1, traffic="reactive")
    assert reactive.traffic == "reactive"
    a = run_episode(replay, steer_policy)
    b = run_episode(reactive, steer_policy)
    assert replay.ego_trace().shape[1] == len(merge_bench._core.EGO_TRACE_COLUMNS)
    assert a[2]["traffic_seed"] == b[2]["traffic_seed"]
    assert not np.array_equal(replay.ego_trace(), reactive.ego_trace())
