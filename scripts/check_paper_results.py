#!/usr/bin/env python3
"""Checks a paper experiment's runs.csv against the paper's results for the POMDP-ABT planner.

The criteria (issue 5, "Reproduce the paper"; Kollarcik & Hanzalek, Results section): in every
scenario the planner succeeds in every run without collision; the median merge time is at most
4.5 s in scenario 1 and at most 9 s in scenarios 2 and 3; in scenario 3 the ego's mean
acceleration before the merge (runs.csv mean_accel_before_merge_mps2, averaged over the runs like
the median merge time is taken over them) is within +-0.25 m/s^2, and in every run it merges
behind the faster vehicle that passes it (merged_behind_passing_vehicle). How many single runs
are outside +-0.25 m/s^2 is printed too.

Where runs.csv has the `human` row (the recorded merging vehicle), each scenario's line also gives
the human's median merge time and whether the planner took the human's gap (the same
merge_leader_track_id / merge_follower_track_id in most runs). The paper says its planner merges
close to the human in scenario 2 ("within approximately 8 s"); this is reported, not a criterion.

Usage: scripts/check_paper_results.py [results/paper/runs.csv] [--planner pomdp_abt]
Prints one line per scenario and exits non-zero if any criterion fails.
"""
import argparse
import csv
import math
import statistics
import sys

MEDIAN_MERGE_TIME_LIMIT_S = {
    "scenario1_early_merge": 4.5,
    "scenario2_dense_merge": 9.0,
    "scenario3_let_pass": 9.0,
}
LET_PASS_SCENARIO = "scenario3_let_pass"
MEAN_ACCEL_LIMIT_MPS2 = 0.25


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs_csv", nargs="?", default="results/paper/runs.csv")
    parser.add_argument("--planner", default="pomdp_abt", help="variant to check")
    args = parser.parse_args()

    try:
        with open(args.runs_csv, newline="") as f:
            all_rows = list(csv.DictReader(f))
            rows = [r for r in all_rows if r["variant"] == args.planner]
            human_rows = [r for r in all_rows if r["variant"] == "human"]
    except OSError as e:
        print(f"check_paper_results: cannot read {args.runs_csv}: {e.strerror}", file=sys.stderr)
        return 2
    except KeyError:
        print(f"check_paper_results: {args.runs_csv}: no 'variant' column", file=sys.stderr)
        return 2

    failures = []
    for scenario, limit in MEDIAN_MERGE_TIME_LIMIT_S.items():
        runs = [r for r in rows if r["scenario"] == scenario]
        if not runs:
            failures.append(f"{scenario}: no runs of {args.planner}")
            continue
        successes = sum(r["success"] == "1" for r in runs)
        collisions = sum(r["collision"] == "1" for r in runs)
        merge_times = [float(r["merge_time_s"]) for r in runs]
        merged_times = [t for t in merge_times if not math.isnan(t)]
        median = statistics.median(merged_times) if len(merged_times) == len(runs) else math.inf
        line = (f"{scenario}: {successes}/{len(runs)} success, {collisions} collisions, "
                f"median merge time {median:.2f} s (<= {limit})")
        if successes != len(runs):
            failures.append(f"{scenario}: {len(runs) - successes} runs without success")
        if collisions:
            failures.append(f"{scenario}: {collisions} runs with a collision")
        if not median <= limit:
            failures.append(f"{scenario}: median merge time {median:.2f} s > {limit} s")
        human = [r for r in human_rows if r["scenario"] == scenario]
        human_times = [float(r["merge_time_s"]) for r in human]
        human_times = [t for t in human_times if not math.isnan(t)]
        if human_times:
            def usual_gap(rs):
                gaps = [(r["merge_leader_track_id"], r["merge_follower_track_id"]) for r in rs]
                return max(set(gaps), key=gaps.count)
            same = sum((r["merge_leader_track_id"], r["merge_follower_track_id"]) ==
                       usual_gap(human) for r in runs)
            line += (f"; human {statistics.median(human_times):.2f} s, planner "
                     f"{median - statistics.median(human_times):+.2f} s; the human's gap "
                     f"(leader {usual_gap(human)[0]}, follower {usual_gap(human)[1]}) in "
                     f"{same}/{len(runs)} runs")
        if scenario == LET_PASS_SCENARIO:
            accels = [float(r["mean_accel_before_merge_mps2"]) for r in runs]
            outside = sum(not abs(a) <= MEAN_ACCEL_LIMIT_MPS2 for a in accels)
            behind = sum(r["merged_behind_passing_vehicle"] == "1" for r in runs)
            line += (f"; mean accel before merge {statistics.fmean(accels):+.3f} m/s^2 "
                     f"(range {min(accels):+.3f} .. {max(accels):+.3f}), {outside} runs outside "
                     f"+-{MEAN_ACCEL_LIMIT_MPS2}; merged behind the passing vehicle {behind}/"
                     f"{len(runs)}")
            if not abs(statistics.fmean(accels)) <= MEAN_ACCEL_LIMIT_MPS2:
                failures.append(f"{scenario}: mean acceleration before the merge "
                                f"{statistics.fmean(accels):+.3f} m/s^2 outside "
                                f"+-{MEAN_ACCEL_LIMIT_MPS2}")
            if behind != len(runs):
                failures.append(f"{scenario}: {len(runs) - behind} runs not behind the passing "
                                "vehicle")
        print(line)

    for failure in failures:
        print(f"FAIL {failure}")
    print("paper criteria: " + ("met" if not failures else f"{len(failures)} failed"))
    return 0 if not failures else 1


if __name__ == "__main__":
    sys.exit(main())
