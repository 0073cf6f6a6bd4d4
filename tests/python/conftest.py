"""Shared set-up of the merge_bench tests (run by ctest: tests/CMakeLists.txt sets PYTHONPATH to
the build's package folder and MERGE_BUILD_DIR to the build folder)."""

import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
BUILD = pathlib.Path(os.environ.get("MERGE_BUILD_DIR", ROOT / "build"))
SCENARIOS = ROOT / "configs" / "scenarios"
HERE = pathlib.Path(__file__).resolve().parent


def write_config(folder, planners, scenarios=("scenario1.yaml",), runs=2, traffic="replay",
                 extra=""):
    """An experiment config in `folder` with the paper's settings; `planners` is YAML text of
    the planner list's entries."""
    lines = [
        "name: pytest",
        "seed: 7",
        f"runs: {runs}",
        "control_period_s: 1.0",
        "sensing_range_m: 200",
        "v_des_mps: 27.8",
        "observation_noise: {position_variance: 0.01, velocity_variance: 0.01, heading_variance: 0.0}",
        "vehicle_limits: {a_min_mps2: -4.0, a_max_mps2: 2.0, dtheta_max_deg: 5.0}",
        "write_traces: true",
        f"traffic: {{mode: {traffic}}}",
        extra,
        "scenarios:",
    ]
    lines += [f"  - {SCENARIOS / s}" for s in scenarios]
    lines += ["planners:", planners]
    path = pathlib.Path(folder) / "config.yaml"
    path.write_text("\n".join(lines) + "\n")
    return path


def python_planner(name, cls, params="{}", module="planners_for_tests"):
    return (f"  - name: {name}\n    type: python\n    params:\n"
            f"      module: {module}:{cls}\n      python_path: [{HERE}]\n"
            f"      params: {params}\n")


def run_experiment(config, out, *args, check=True):
    result = subprocess.run([str(BUILD / "experiments" / "run_experiment"), str(config), "--out",
                             str(out), "--quiet", *args], capture_output=True, text=True)
    if check and result.returncode != 0:
        raise AssertionError(f"run_experiment failed ({result.returncode}):\n{result.stderr}")
    return result


@pytest.fixture
def scenario1():
    return SCENARIOS / "scenario1.yaml"
