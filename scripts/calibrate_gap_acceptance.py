#!/usr/bin/env python3
"""The numbers behind planners/common/gap_acceptance.h: the gaps the suite's human mergers
accepted on the dev split, by urgency.

Reads the suite's index.csv (written by generate_suite / the suite configs into cache/suite) and
prints, per urgency band (u = 1 - lane left at the lane change / parallel length), the 5th, 10th,
25th and 50th percentiles of the front time gap (bumper gap / ego speed), the rear time gap
(bumper gap / follower speed) and the bumper gaps in metres. Dev split only: the test split is
for reporting.

Usage: scripts/calibrate_gap_acceptance.py [cache/suite/scenarios/index.csv]
"""
import csv
import math
import sys


def quantile(values, q):
    values = sorted(values)
    if not values:
        return math.nan
    return values[int(q * (len(values) - 1))]


def number(text):
    try:
        value = float(text)
    except ValueError:
        return None
    return value if math.isfinite(value) else None


def main():
    path = sys.argv[1] if len(sys.argv) > 1 else "cache/suite/scenarios/index.csv"
    rows = [r for r in csv.DictReader(open(path, newline="")) if r["split"] == "dev"]
    print(f"{len(rows)} human merges on the dev split ({path})")
    print("urgency band | merges | front gap [s] q05 q10 q25 q50 | rear gap [s] q05 q10 q25 q50 "
          "| front q05 [m] | rear q05 [m]")
    for lo, hi in [(0.0, 0.3), (0.3, 0.6), (0.6, 0.9), (0.9, 1.01)]:
        band = []
        for r in rows:
            parallel = number(r["accel_lane_parallel_m"]) or 0.0
            left = number(r["accel_left_at_merge_m"])
            if left is None or parallel <= 1.0:
                continue
            if lo <= 1.0 - left / parallel < hi:
                band.append(r)
        columns = [[number(r[key]) for r in band] for key in
                   ("front_gap_s", "rear_gap_s", "front_gap_m", "rear_gap_m")]
        columns = [[v for v in column if v is not None] for column in columns]
        qs = (0.05, 0.10, 0.25, 0.50)
        front = " ".join(f"{quantile(columns[0], q):.2f}" for q in qs)
        rear = " ".join(f"{quantile(columns[1], q):.2f}" for q in qs)
        print(f"[{lo:.1f}, {min(hi, 1.0):.1f}) | {len(band)} | {front} | {rear} | "
              f"{quantile(columns[2], 0.05):.1f} | {quantile(columns[3], 0.05):.1f}")


if __name__ == "__main__":
    main()
