"""The python planner type in run_experiment, and the Env against the C++ runner (issue 21)."""

import csv

import numpy as np
import pytest

import merge_bench
from conftest import SCENARIOS, python_planner, run_experiment, write_config
from planners_for_tests import steer_policy


def rows(out):
    with open(out / "runs.csv") as f:
        return list(csv.DictReader(f))


def read_trace(path):
    return np.loadtxt(path, delimiter=",", skiprows=1)


@pytest.mark.parametrize("traffic", ["replay", "reactive"])
def test_env_episode_matches_the_runners_trace(tmp_path, traffic):
    """The same policy, as a python planner in run_experiment and driving the Env, gives the same
    trace for the same seeds (observation noise and, reactive, the traffic drivers)."""
    scenarios = ("scenario1.yaml", "scenario3.yaml")
    config = write_config(tmp_path, python_planner("steer", "SteerPlanner"), scenarios=scenarios,
                          traffic=traffic)
    out = tmp_path / "out"
    run_experiment(config, out, "-j", "2")
    table = rows(out)
    assert len(table) == 4 and {r["type"] for r in table} == {"python"}
    for row in table:
        env = merge_bench.Env.from_experiment(config, scenario=row["scenario"], planner="steer")
        assert env.traffic == traffic
        observation, info = env.reset(options={"run": int(row["run"])})
        assert info["observation_seed"] == int(row["observation_seed"])
        assert info["traffic_seed"] == int(row["traffic_seed"])
        done = False
        while not done:
            observation, _, terminated, truncated, info = env.step(steer_policy(observation))
            done = terminated or truncated
        assert info["outcome"] == row["outcome"]
        assert info["metrics"]["merge_time_s"] == pytest.approx(float(row["merge_time_s"]), nan_ok=True)
        runner = read_trace(out / "traces" / row["scenario"] / f"steer_run{int(row['run']):03d}.csv")
        ours = env.ego_trace()
        assert ours.shape == runner.shape
        # The runner's CSV rounds to 4 decimals (t to 3).
        np.testing.assert_allclose(ours, runner, atol=1.1e-4, rtol=0)


def test_python_planner_rows_in_runs_and_summary(tmp_path):
    planners = ("  - {name: human, type: human}\n" +
                python_planner("seeded", "SeededPlanner") +
                "  - {name: idm_mobil, type: idm_mobil, control_period_s: 0.1}\n")
    config = write_config(tmp_path, planners, scenarios=("scenario1.yaml", "scenario2.yaml"))
    out = tmp_path / "out"
    run_experiment(config, out, "-j", "2")
    table = [r for r in rows(out) if r["planner"] == "seeded"]
    assert len(table) == 4
    assert all(r["outcome"] not in {"planner_error", "planner_crash"} for r in table)
    assert len({r["planner_seed"] for r in table}) == 4
    assert all(float(r["plan_ms_p95"]) > 0 for r in table)
    with open(out / "summary.csv") as f:
        summary = [r for r in csv.DictReader(f) if r["planner"] == "seeded"]
    assert len(summary) == 2
    plan = (out / "traces" / "scenario1_early_merge" / "seeded_run000_plan.csv").read_text()
    header = plan.splitlines()[0].split(",")
    assert "draw" in header and "gil_wait_ms" in header
    # The same seeds give the same numbers; --isolate (a process per run) too.
    again = tmp_path / "again"
    run_experiment(config, again, "-j", "2", "--isolate", "--planners", "seeded")
    for a, b in zip(table, rows(again)):
        assert (a["scenario"], a["run"], a["merge_time_s"], a["min_ttc_s"]) == \
               (b["scenario"], b["run"], b["merge_time_s"], b["min_ttc_s"])


@pytest.mark.parametrize("cls, message", [
    ("RaisingPlanner", "the planner gave up at t = 2"),
    ("WrongShapePlanner", "shape (3,)"),
    ("NanPlanner", "two finite numbers"),
    ("RaisingResetPlanner", "no map for this scenario"),
])
@pytest.mark.parametrize("isolate", [False, True])
def test_misbehaving_python_planner_is_a_planner_error_row(tmp_path, cls, message, isolate):
    config = write_config(tmp_path, python_planner("bad", cls), runs=1)
    out = tmp_path / "out"
    run_experiment(config, out, *(["--isolate"] if isolate else []))
    (row,) = rows(out)
    assert row["outcome"] == "planner_error"
    with open(out / "traces" / "scenario1_early_merge" / "bad_run000_plan.csv") as f:
        calls = list(csv.DictReader(f))
    assert calls[-1]["status"] == "error"
    assert message in calls[-1]["message"]
    failures = (out / "failures.md").read_text()
    assert "planner_error" in failures


def test_bad_python_planner_entries_are_config_errors(tmp_path):
    cases = [
        (python_planner("p", "NoSuchClass"), "planners[0].params.module"),
        (python_planner("p", "SteerPlanner", module="no_such_module"), "no_such_module"),
        (python_planner("p", "StrictParamsPlanner"), "needs params.gain"),
        ("  - {name: p, type: python, params: {modul: x:Y}}\n", "modul"),
        ("  - {name: p, type: python, params: {module: no_colon}}\n", "package.module:ClassName"),
    ]
    for planners, message in cases:
        config = write_config(tmp_path, planners)
        result = run_experiment(config, tmp_path / "out", check=False)
        assert result.returncode != 0, planners
        assert message in result.stderr, result.stderr
        assert str(config) in result.stderr


def test_python_planner_params_are_passed_through(tmp_path):
    config = write_config(tmp_path, python_planner("strict", "StrictParamsPlanner", "{gain: 0.5}"),
                          runs=1)
    run_experiment(config, tmp_path / "out")
    (row,) = rows(tmp_path / "out")
    plan = tmp_path / "out" / "traces" / "scenario1_early_merge" / "strict_run000_plan.csv"
    with open(plan) as f:
        calls = list(csv.DictReader(f))
    assert row["outcome"] != "planner_error" and len(calls) > 5
    assert all(float(c["requested_a"]) == 0.5 for c in calls)


def test_example_random_shooting_runs(tmp_path):
    from conftest import ROOT
    config = ROOT / "configs" / "python_planner.yaml"
    out = tmp_path / "out"
    run_experiment(config, out, "--runs", "1", "--planners", "random_shooting", "-j", "2")
    table = rows(out)
    assert len(table) == 3 and all(r["outcome"] != "planner_error" for r in table)
