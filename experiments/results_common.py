"""What plot_results.py and make_report.py share about a results folder: reading its CSV files,
trace file names, the planners' colours and the readable names of labels.csv."""

import csv
import os
import re
from collections import OrderedDict

# Okabe-Ito colours (distinguishable with colour-vision deficiencies), without the red and cyan
# that mark other vehicles and the recorded human; the human reference planner is black.
PLANNER_COLORS = ["#0072B2", "#E69F00", "#009E73", "#CC79A7", "#8C6D1F", "#56B4E9", "#F0E442",
                  "#D55E00"]
HUMAN_PLANNER_COLOR = "#000000"


def trace_stem(variant):
    """The variant's part of a trace file name (TraceStem in experiments/runner.h)."""
    return re.sub(r"[^A-Za-z0-9._=+-]", "_", variant)


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def read_optional_csv(directory, name):
    """The rows of directory/name, or None without the file: older results folders lack the
    newer tables, and their sections are then left out rather than shown empty."""
    path = os.path.join(directory, name)
    return read_csv(path) if os.path.exists(path) else None


def planner_colors(runs, variant_key, variants):
    """One colour per variant, by its position in runs.csv (the human reference black), so that a
    planner has the same colour in every figure and in the report."""
    human = {r[variant_key] for r in runs if r.get("type") == "human"}
    colors, k = {}, 0
    for v in variants:
        if v in human:
            colors[v] = HUMAN_PLANNER_COLOR
        else:
            colors[v] = PLANNER_COLORS[k % len(PLANNER_COLORS)]
            k += 1
    return colors


def read_labels(directory):
    """labels.csv of make_tables: {(kind, id): label}, empty without the file."""
    path = os.path.join(directory, "labels.csv")
    if not os.path.exists(path):
        return {}
    return {(r["kind"], r["id"]): r["label"] for r in read_csv(path)}


class ResultsFolder:
    """A results folder's runs.csv: its scenarios and planner variants in first-appearance order,
    their colours and labels. `tool` names the program in the error for an empty runs.csv."""

    def __init__(self, directory, tool):
        self.dir = directory
        self.runs = read_csv(os.path.join(directory, "runs.csv"))
        if not self.runs:
            raise SystemExit(f"{tool}: {directory}/runs.csv has no runs")
        self.variant_key = "variant" if "variant" in self.runs[0] else "planner"
        self.scenarios = list(OrderedDict.fromkeys(r["scenario"] for r in self.runs))
        self.variants = list(OrderedDict.fromkeys(r[self.variant_key] for r in self.runs))
        self.labels = read_labels(directory)
        self.colors = planner_colors(self.runs, self.variant_key, self.variants)

    def label(self, kind, ident):
        """The readable name of a scenario or variant id (labels.csv), else the id."""
        return self.labels.get((kind, ident), ident)
