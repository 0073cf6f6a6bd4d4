#!/usr/bin/env python3
"""The anytime curves of a budget sweep (configs/realtime.yaml): success, merge time and min TTC
of every planner against its planning budget, and whether each planner kept its budgets.

Reads <results>/runs.csv (variants named <planner>[budget_ms=B]) and, where the experiment wrote
traces, every call's wall time from <results>/traces/*/<variant>_runNNN_plan.csv. Writes into
<results>/realtime/:
  curves.csv        one row per planner and budget: runs, success, merged, at-fault collisions,
                    median merge time, mean min TTC, and over the calls p50 / p99 / max plan time,
                    the share of calls over budget, over budget + 2 ms and over budget x 1.1
  smallest_budget.md   per planner its success at the largest budget and the smallest budget at
                    which it reaches 95 % of that success (issue 17's table)
  budgets.md        the whole curves table in Markdown
  <planner>.png     per planner: success rate, median merge time and mean min TTC against the
                    budget (log axis), with the per-call p99 plan time against the budget line
Figures need python3-matplotlib (Debian); without it only the tables are written.

Usage: scripts/realtime_curves.py results/realtime [--reference-ms 1000]
Exits non-zero if runs.csv has no budget variant.
"""
import argparse
import csv
import glob
import math
import os
import re
import statistics
import sys

VARIANT = re.compile(r"^(?P<planner>[^\[]+)\[budget_ms=(?P<budget>[0-9.e+-]+)\]$")


def trace_stem(variant: str) -> str:
    # experiments/runner.cc TraceStem: characters outside [A-Za-z0-9._=+-] become '_'.
    return "".join(c if (c.isalnum() and c.isascii()) or c in "._=+-" else "_" for c in variant)


def quantile(values, q):
    if not values:
        return math.nan
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(q * len(ordered)))]


def load_calls(results: str, variant: str):
    times = []
    for path in glob.glob(os.path.join(results, "traces", "*", trace_stem(variant) + "_run*_plan.csv")):
        with open(path, newline="") as f:
            for row in csv.DictReader(f):
                times.append(float(row["plan_ms"]))
    return times


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("results", help="results folder of a budget sweep")
    parser.add_argument("--reference-ms", type=float, default=1000.0,
                        help="the budget whose success the 95 %% criterion refers to (default 1000)")
    args = parser.parse_args()

    with open(os.path.join(args.results, "runs.csv"), newline="") as f:
        rows = list(csv.DictReader(f))
    groups = {}
    for row in rows:
        match = VARIANT.match(row["variant"])
        if not match:
            continue
        key = (match["planner"], float(match["budget"]))
        groups.setdefault(key, {"variant": row["variant"], "rows": []})["rows"].append(row)
    if not groups:
        print(f"{args.results}/runs.csv: no variant named <planner>[budget_ms=B]", file=sys.stderr)
        return 1

    curves = []
    for (planner, budget), group in sorted(groups.items()):
        runs = group["rows"]
        n = len(runs)
        merge_times = [float(r["merge_time_s"]) for r in runs if r["merge_time_s"] not in ("", "nan")]
        ttcs = [float(r["min_ttc_s"]) for r in runs if r["min_ttc_s"] not in ("", "nan", "inf")]
        calls = load_calls(args.results, group["variant"])
        curves.append({
            "planner": planner,
            "budget_ms": budget,
            "runs": n,
            "success": sum(r["success"] == "1" for r in runs) / n,
            "merged": sum(r["merged"] == "1" for r in runs) / n,
            "at_fault": sum(r["at_fault_collision"] == "1" for r in runs) / n,
            "merge_time_median_s": statistics.median(merge_times) if merge_times else math.nan,
            "min_ttc_mean_s": statistics.mean(ttcs) if ttcs else math.nan,
            "calls": len(calls),
            "plan_ms_p50": quantile(calls, 0.5),
            "plan_ms_p99": quantile(calls, 0.99),
            "plan_ms_max": max(calls) if calls else math.nan,
            "over_budget": sum(t > budget for t in calls) / len(calls) if calls else math.nan,
            "over_2ms": sum(t > budget + 2.0 for t in calls) / len(calls) if calls else math.nan,
            "over_10pct": sum(t > 1.1 * budget for t in calls) / len(calls) if calls else math.nan,
        })

    out = os.path.join(args.results, "realtime")
    os.makedirs(out, exist_ok=True)
    fields = list(curves[0].keys())
    with open(os.path.join(out, "curves.csv"), "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=fields)
        writer.writeheader()
        for c in curves:
            writer.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in c.items()})

    def pct(x):
        return "–" if math.isnan(x) else f"{100 * x:.0f}%"

    def num(x, digits=1):
        return "–" if math.isnan(x) else f"{x:.{digits}f}"

    with open(os.path.join(out, "budgets.md"), "w") as f:
        f.write("| planner | budget [ms] | runs | success | merged | at fault | merge time [s] | "
                "min TTC [s] | plan p50 [ms] | plan p99 [ms] | plan max [ms] | calls > budget | "
                "> budget + 2 ms | > budget x 1.1 |\n")
        f.write("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n")
        for c in curves:
            f.write(f"| {c['planner']} | {c['budget_ms']:g} | {c['runs']} | {pct(c['success'])} | "
                    f"{pct(c['merged'])} | {pct(c['at_fault'])} | {num(c['merge_time_median_s'], 2)} | "
                    f"{num(c['min_ttc_mean_s'], 2)} | {num(c['plan_ms_p50'])} | {num(c['plan_ms_p99'])} | "
                    f"{num(c['plan_ms_max'])} | {pct(c['over_budget'])} | {pct(c['over_2ms'])} | "
                    f"{pct(c['over_10pct'])} |\n")

    planners = sorted({c["planner"] for c in curves})
    with open(os.path.join(out, "smallest_budget.md"), "w") as f:
        f.write(f"| planner | success at {args.reference_ms:g} ms | smallest budget with >= 95 % of it "
                "| success there | worst p99 - budget [ms] | worst max / budget |\n|---|---|---|---|---|---|\n")
        for planner in planners:
            mine = [c for c in curves if c["planner"] == planner]
            reference = [c for c in mine if c["budget_ms"] == args.reference_ms]
            if not reference:
                f.write(f"| {planner} | no {args.reference_ms:g} ms variant | | | | |\n")
                continue
            target = 0.95 * reference[0]["success"]
            reached = [c for c in mine if c["success"] >= target - 1e-12]
            smallest = min(reached, key=lambda c: c["budget_ms"])
            timed = [c for c in mine if c["calls"] > 0]
            worst_p99 = max((c["plan_ms_p99"] - c["budget_ms"] for c in timed), default=math.nan)
            worst_ratio = max((c["plan_ms_max"] / c["budget_ms"] for c in timed), default=math.nan)
            f.write(f"| {planner} | {pct(reference[0]['success'])} | {smallest['budget_ms']:g} ms | "
                    f"{pct(smallest['success'])} | {num(worst_p99, 2)} | {num(worst_ratio, 2)} |\n")

    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("python3-matplotlib missing: tables only", file=sys.stderr)
        plt = None
    if plt is not None:
        for planner in planners:
            mine = sorted((c for c in curves if c["planner"] == planner), key=lambda c: c["budget_ms"])
            budgets = [c["budget_ms"] for c in mine]
            fig, axes = plt.subplots(1, 4, figsize=(15, 3.4))
            panels = [
                ("success", "success rate", lambda c: 100 * c["success"], "%"),
                ("merge", "median merge time", lambda c: c["merge_time_median_s"], "s"),
                ("ttc", "mean min TTC", lambda c: c["min_ttc_mean_s"], "s"),
            ]
            for ax, (_, title, value, unit) in zip(axes, panels):
                ax.plot(budgets, [value(c) for c in mine], "o-")
                ax.set_xscale("log")
                ax.set_xlabel("budget [ms]")
                ax.set_ylabel(unit)
                ax.set_title(title)
                ax.grid(True, which="both", alpha=0.3)
            ax = axes[3]
            ax.plot(budgets, [c["plan_ms_p99"] for c in mine], "o-", label="p99 call")
            ax.plot(budgets, [c["plan_ms_max"] for c in mine], "s--", label="slowest call")
            ax.plot(budgets, budgets, "k:", label="budget")
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.set_xlabel("budget [ms]")
            ax.set_ylabel("ms")
            ax.set_title("wall time per call")
            ax.legend(fontsize=7)
            ax.grid(True, which="both", alpha=0.3)
            fig.suptitle(f"{planner}: anytime curve ({mine[0]['runs']} runs per budget)")
            fig.tight_layout()
            fig.savefig(os.path.join(out, f"{planner}.png"), dpi=110)
            plt.close(fig)
    print(f"wrote {out}/curves.csv, budgets.md, smallest_budget.md" +
          ("" if plt is None else ", <planner>.png"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
