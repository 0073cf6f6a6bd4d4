#!/usr/bin/python3
"""make_report RESULTS_DIR: one self-contained HTML report of a merge-bench results folder.

Writes RESULTS_DIR/report.html (or --out): a single file with every script, style, figure and
datum inline (no server, no network, no CDN), that opens from the file system in Chromium and
Firefox and keeps working when the folder is moved or mailed. It opens with the verdict and ends
with the replay:

  - the leaderboard: per planner variant pooled over all scenarios (summary_overall.csv), then by
    tier and by regime (summary_by_tier.csv, summary_by_regime.csv) where the folder has them:
    success, ego failure, at fault, excused, not merged, merge time and min TTC with their 95 %
    intervals, the best value per group in bold;
  - the verdict across traffic protocols from verdict.csv (compare_protocols writes it into the
    headline protocol's folder), when the folder has one;
  - the realism of the traffic from realism.csv, when the folder has one;
  - the failure taxonomy from failures.csv: per planner each kind of failure, its count and share,
    and its example run as a link that opens the replay at that moment;
  - the summary table by scenario, tier (where runs.csv has a `tier` column) and planner,
    sortable (click a header) and filterable (text box), from summary.csv;
  - the paired comparison table from compare.csv, the rows pooled over all scenarios first;
  - the figures of RESULTS_DIR/figures/*.png (plot_results), inline, each once;
  - a replay: pick scenario, planner and run and see the road (the map's lane boundaries), every
    vehicle as its rectangle, the ego and the recorded human, with a time slider, play/pause at 1x
    and 4x, the ego's speed, acceleration and steering (dtheta) with a cursor at the slider's
    time, the planner's predicted trajectory at each call where the planner gives one
    (traces/*_predicted.csv), and the events (lane change, merge, collision, min TTC) on the
    timeline; a second planner side by side on the same run index (paired seeds). Links
    #replay=SCENARIO,PLANNER,BESIDE,RUN,T open it at a moment.

A section whose file a folder lacks is left out (older folders have no summary_overall.csv), a
column it lacks shows "–" (older runs have no excused_collision and ego_failure).

Reads only what run_experiment, make_tables, plot_results and compare_protocols write (runs.csv,
summary*.csv, failures.csv, compare.csv, realism.csv, verdict.csv, labels.csv, traces/, figures/);
Python 3 standard library only. Traces are packed
per run into JSON blocks that the page parses only when that run is opened, so a report of
several hundred scenarios stays quick to open, and at the resolution the replay draws them: ego
at 10 Hz, others at 5 Hz, coordinates to 1 cm, as differenced integers (packed()); each other
vehicle's size once, not per sample; predicted trajectories only as far as they can reach the
replay's view; a run identical to an earlier one (the human reference replays the log) once.
Opening report.html#selftest runs the page's own checks (tests/experiments/report_test.cc drives
it in headless Chromium).
"""

import argparse
import base64
import hashlib
import html
import json
import math
import os
import sys
from bisect import bisect_right
from collections import OrderedDict
from urllib.parse import quote

from results_common import ResultsFolder, read_csv, read_optional_csv, trace_stem

EGO_HZ = 10.0     # ego samples kept per second
OTHERS_HZ = 5.0   # other vehicles' samples kept per second
FIGURE_BUDGET_BYTES = 6_000_000  # inline PNGs beyond this are left out (listed as such)
# How far from the ego a point can still be on the replay's road canvas: the page's viewFor shows
# 120 m across 620 x 250 px centred on the ego, a half-diagonal of 64.7 m; 5 m more for the line
# width. Predicted trajectories are cut beyond it (they reach 100-200 m ahead).
VIEW_REACH_M = 70.0
ALL_SCENARIOS = "(all scenarios)"  # compare.csv's scenario of the rows pooled over all scenarios

# The summary table's metric columns: (summary.csv prefix, header, kind, digits); the page shows
# them in this order, after scenario, tier, planner and runs.
SUMMARY_COLUMNS = [
    ("success", "success [%]", "rate", 0),
    ("ego_failure", "ego failure [%]", "rate", 0),
    ("collision", "collision [%]", "rate", 0),
    ("at_fault_collision", "at fault [%]", "rate", 0),
    ("excused_collision", "excused [%]", "rate", 0),
    ("off_road", "off road [%]", "rate", 0),
    ("outcome_not_merged", "not merged", "count", 0),
    ("merge_time_s", "merge time [s]", "mean", 2),
    ("min_ttc_s", "min TTC [s]", "mean", 2),
    ("max_abs_jerk_mps3", "max jerk [m/s³]", "mean", 2),
    ("comfortable", "comfortable [%]", "rate", 0),
    ("plan_ms_p95", "plan p95 [ms]", "mean", 1),
]

# The leaderboard's columns: (summary prefix, header, kind, digits, better). `better` as in the
# paper tables (paper_tables.cc); excused collisions are the log's doing, so not ranked.
LEADERBOARD_COLUMNS = [
    ("success", "success [%]", "rate", 1, "higher"),
    ("ego_failure", "ego failure [%]", "rate", 1, "lower"),
    ("at_fault_collision", "at fault [%]", "rate", 1, "lower"),
    ("excused_collision", "excused [%]", "rate", 1, None),
    ("not_merged", "not merged [%]", "rate", 1, "lower"),
    ("merge_time_s", "merge time [s]", "mean", 2, "lower"),
    ("min_ttc_s", "min TTC [s]", "mean", 2, "higher"),
]
# The leaderboard's groups: (file, its group column, heading of a group).
LEADERBOARD_FILES = [
    ("summary_overall.csv", "scope", "All scenarios"),
    ("summary_by_tier.csv", "tier", "Tier {}"),
    ("summary_by_regime.csv", "regime", "Regime {}"),
]


def number(text):
    try:
        value = float(text)
    except (TypeError, ValueError):
        return None
    return value if math.isfinite(value) else None


def integer(text):
    """A count column as int (0 when empty or missing)."""
    return int(number(text) or 0)


def rounded(values, digits):
    out = []
    for v in values:
        out.append(None if v is None else round(v, digits))
    return out


def decimate(rows, hz):
    """Rows (with a 't' column) at about `hz`: the first of each 1/hz slot."""
    out, next_t = [], -1e9
    for r in rows:
        t = number(r["t"])
        if t is None:
            continue
        if t >= next_t - 1e-6:
            out.append(r)
            next_t = t + 1.0 / hz
    return out


def packed(values, digits, order, stride=1):
    """`values` to `digits` decimals as integers differenced `order` times (per interleaved
    component with `stride` 2): smooth traces become short integers, a third of the JSON of their
    decimals. The page's unpack() sums them back and divides by 10^digits, which gives exactly the
    doubles that parsing the rounded decimals gave. Values with a gap (None) stay a plain list."""
    if any(v is None for v in values):
        return rounded(values, digits)
    # Rounded as round(v, digits) does (to the nearest decimal, not the nearest binary product):
    # the same numbers as the decimals that the report held before it packed them.
    ints = [round(round(v, digits) * 10 ** digits) for v in values]
    for _ in range(order):
        ints = ints[:stride] + [ints[k] - ints[k - stride] for k in range(stride, len(ints))]
    return {"packed": [digits, order, stride], "n": ints}


def packed_xy(points, digits=2):
    """[(x, y), ...] as one packed array x0, y0, x1, y1, ... (second differences: positions of a
    smooth path change by nearly the same step from sample to sample)."""
    return packed([v for p in points for v in p], digits, 2, stride=2)


def segment_distance(p, a, b):
    """Distance from point p to the segment a-b."""
    dx, dy = b[0] - a[0], b[1] - a[1]
    length2 = dx * dx + dy * dy
    along = 0.0 if length2 == 0 else ((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / length2
    s = max(0.0, min(1.0, along))
    return math.hypot(a[0] + s * dx - p[0], a[1] + s * dy - p[1])


def visible_part(points, reach):
    """The leading points of a polyline up to the last segment within `reach` of points[0]: the
    rest can never be on the canvas, so cutting it changes no pixel."""
    last = 0
    for k in range(1, len(points)):
        if segment_distance(points[0], points[k - 1], points[k]) <= reach:
            last = k
    return points[:last + 1]


class Report(ResultsFolder):
    def __init__(self, directory):
        super().__init__(directory, "make_report")
        self.tiers = {}
        if "tier" in self.runs[0]:
            for r in self.runs:
                self.tiers[r["scenario"]] = r["tier"]

    # ---- tables -----------------------------------------------------------------------------
    def summary(self):
        out = []
        for r in read_optional_csv(self.dir, "summary.csv") or []:
            row = {"scenario": r["scenario"],
                   "scenario_label": self.label("scenario", r["scenario"]),
                   "tier": self.tiers.get(r["scenario"], ""), "variant": r["variant"],
                   "planner": self.label("variant", r["variant"]), "runs": int(float(r["runs"]))}
            for prefix, _, kind, digits in SUMMARY_COLUMNS:
                if kind == "rate":
                    v = number(r.get(prefix + "_rate"))
                    row[prefix] = None if v is None else round(100.0 * v, digits)
                elif kind == "count":
                    row[prefix] = int(float(r.get(prefix) or 0))
                else:
                    v = number(r.get(prefix + "_mean"))
                    row[prefix] = None if v is None else round(v, digits)
            out.append(row)
        return out

    def leaderboard(self):
        """Groups [{title, rows: [{variant, planner, color, scenarios, runs, cells}]}]: overall,
        then each tier and regime; empty without summary_overall/_by_tier/_by_regime.csv."""
        groups = []
        for name, column, title in LEADERBOARD_FILES:
            by_group = OrderedDict()
            for r in read_optional_csv(self.dir, name) or []:
                by_group.setdefault(r.get(column, ""), []).append(r)
            for group, rows in by_group.items():
                groups.append({"title": title.format(group or "–"), "kind": column,
                               "rows": [self.leaderboard_row(r) for r in rows]})
        for group in groups:
            mark_best(group["rows"])
        return groups

    def leaderboard_row(self, r):
        variant = r["variant"]
        cells = {prefix: leaderboard_cell(r, prefix, kind, digits)
                 for prefix, _, kind, digits, _ in LEADERBOARD_COLUMNS}
        return {"variant": variant, "planner": self.label("variant", variant),
                "color": self.colors.get(variant, "#555"), "scenarios": integer(r.get("scenarios")),
                "runs": integer(r.get("runs")), "cells": cells}

    def failures(self):
        """failures.csv's rows with their example as a replay link; None without the file."""
        rows = read_optional_csv(self.dir, "failures.csv")
        if rows is None:
            return None
        out = []
        for r in rows:
            share = number(r.get("share"))
            out.append({"variant": r["variant"], "planner": self.label("variant", r["variant"]),
                        "failure": r["failure"], "count": integer(r.get("count")),
                        "runs": integer(r.get("runs")),
                        "share": None if share is None else round(100.0 * share, 1),
                        "example": self.example_link(r)})
        return out

    def example_link(self, r):
        """{text, href} of a failure's example run, href "#replay=..." (relative to the page, so
        that it still works when report.html is renamed); None when the row has none."""
        scenario, run = r.get("example_scenario"), number(r.get("example_run"))
        if not scenario or run is None:
            return None
        run, t = int(run), number(r.get("example_t_s")) or 0.0
        parts = [scenario, r["variant"], "", str(run), f"{t:.2f}"]
        return {"text": f"{self.label('scenario', scenario)}, run {run}, t = {t:.1f} s",
                "href": "#replay=" + ",".join(quote(p, safe="") for p in parts)}

    def compare(self):
        out = []
        for r in read_optional_csv(self.dir, "compare.csv") or []:
            pooled = r["scenario"] == ALL_SCENARIOS
            scenario = "all scenarios (pooled)" if pooled else self.label("scenario", r["scenario"])
            out.append({"scenario": scenario, "pooled": pooled,
                        "planner": self.label("variant", r["variant"]),
                        "reference": self.label("variant", r["reference"]), "metric": r["metric"],
                        "n": int(float(r["n"])),
                        "reference_mean": rounded([number(r["reference_mean"])], 3)[0],
                        "variant_mean": rounded([number(r["variant_mean"])], 3)[0],
                        "difference": rounded([number(r["mean_difference"])], 3)[0],
                        "ci": rounded([number(r["ci_low"]), number(r["ci_high"])], 3),
                        "p": rounded([number(r["p_value"])], 4)[0]})
        # Pooled rows first, whatever order the file has (the stable sort keeps the rest's).
        out.sort(key=lambda row: not row["pooled"])
        return out

    def figures(self):
        folder = os.path.join(self.dir, "figures")
        if not os.path.isdir(folder):
            return [], []
        # PNG only: the PDFs beside them are the same figures, for papers.
        names = sorted(f for f in os.listdir(folder) if f.endswith(".png"))
        # Summary figures first, then the per-run ones, while the budget lasts.
        names.sort(key=lambda n: (0 if n.startswith(("box_", "cdf_")) else 1, n))
        kept, skipped, used, seen = [], [], 0, set()
        for name in names:
            with open(os.path.join(folder, name), "rb") as f:
                data = f.read()
            digest = hashlib.sha1(data).hexdigest()
            if digest in seen:  # the same image under two names: once is enough
                continue
            if used + len(data) > FIGURE_BUDGET_BYTES:
                skipped.append(name)
                continue
            seen.add(digest)
            kept.append({"name": name, "data": base64.b64encode(data).decode("ascii")})
            used += len(data)
        return kept, skipped

    # ---- replay data ------------------------------------------------------------------------
    def scenario_data(self, scenario):
        tdir = os.path.join(self.dir, "traces", scenario)
        data = {"name": scenario, "label": self.label("scenario", scenario), "lanes": [],
                "others": None, "human": None}
        lanes = read_optional_csv(tdir, "lanes.csv")
        if lanes:
            data["lanes"] = pack_lanes(lanes)
        others = read_optional_csv(tdir, "others.csv")
        if others is not None:
            data["others"] = pack_others(others)
        human = read_optional_csv(tdir, "recorded_ego.csv")
        if human:
            rows = decimate(human, EGO_HZ)
            if rows:
                data["human"] = dict(pose_series(rows), length=number(rows[0]["length"]),
                                     width=number(rows[0]["width"]))
        return data

    def run_data(self, run_row):
        scenario, variant = run_row["scenario"], run_row[self.variant_key]
        tdir = os.path.join(self.dir, "traces", scenario)
        stem = f"{trace_stem(variant)}_run{int(run_row['run']):03d}"
        path = os.path.join(tdir, stem + ".csv")
        if not os.path.exists(path):
            return None
        rows = decimate(read_csv(path), EGO_HZ)
        if not rows:
            return None
        out = dict(pose_series(rows))
        out.update({"v": packed([number(r["v"]) for r in rows], 2, 2),
                    "a": packed([number(r["a"]) for r in rows], 2, 1),
                    "dth": packed([math.degrees(number(r["dtheta"]) or 0.0) for r in rows], 2, 1),
                    "length": number(rows[0]["length"]), "width": number(rows[0]["width"]),
                    "outcome": run_row.get("outcome", ""), "events": run_events(run_row, rows),
                    "predicted": None})
        predicted = read_optional_csv(tdir, stem + "_predicted.csv")
        if predicted:
            out["predicted"] = pack_predicted(predicted, rows)
        others = read_optional_csv(tdir, stem + "_others.csv")
        if others is not None:  # reactive / hybrid traffic: this run's own others
            out["others"] = pack_others(others)
        return out


def leaderboard_cell(r, prefix, kind, digits):
    """{v, ci} of one leaderboard column (rates in %); v None when the file lacks the column."""
    if kind == "rate":
        value, low, high = (number(r.get(prefix + s)) for s in ("_rate", "_ci_low", "_ci_high"))
        if value is None and prefix == "not_merged":  # tables before not_merged_rate: the count
            runs, count = number(r.get("runs")), number(r.get("outcome_not_merged"))
            value = count / runs if runs and count is not None else None
        scale = 100.0
    else:
        value, low, high = (number(r.get(prefix + s)) for s in ("_mean", "_ci_low", "_ci_high"))
        scale = 1.0
    ci = None
    if low is not None and high is not None:
        ci = [round(scale * low, digits), round(scale * high, digits)]
    return {"v": None if value is None else round(scale * value, digits), "ci": ci}


def mark_best(rows):
    """Bold the best shown value per column, ties included, as the paper tables do: not when
    fewer than two rows have a value or all of them tie."""
    for prefix, _, _, _, better in LEADERBOARD_COLUMNS:
        values = [r["cells"][prefix]["v"] for r in rows if r["cells"][prefix]["v"] is not None]
        if better is None or len(values) < 2 or len(set(values)) == 1:
            continue
        best = max(values) if better == "higher" else min(values)
        for r in rows:
            r["cells"][prefix]["best"] = r["cells"][prefix]["v"] == best


def pose_series(rows):
    """t, x, y and heading of decimated trace rows, packed."""
    return {"t": packed([number(r["t"]) for r in rows], 2, 2),
            "x": packed([number(r["x"]) for r in rows], 2, 2),
            "y": packed([number(r["y"]) for r in rows], 2, 2),
            "h": packed([number(r["heading"]) for r in rows], 3, 1)}


def run_events(run_row, rows):
    """Lane changes (from the trace's lane) and the merge, collision and min TTC of runs.csv."""
    lanes = [int(float(r["lane"])) for r in rows]
    events = [{"kind": "lane change", "t": number(rows[i]["t"])}
              for i in range(1, len(rows)) if lanes[i] != lanes[i - 1]]
    for kind, column in (("merge", "merge_time_s"), ("collision", "collision_t_s"),
                         ("min TTC", "min_ttc_t_s")):
        t = number(run_row.get(column))
        if t is not None:
            label = kind
            if kind == "min TTC" and number(run_row.get("min_ttc_s")) is not None:
                label = f"min TTC {number(run_row['min_ttc_s']):.2f} s"
            events.append({"kind": kind, "t": round(t, 2), "label": label})
    return events


def pack_lanes(rows):
    """Lane boundaries as packed polylines, points 2 m apart (the replay draws 5 px per m)."""
    lines = OrderedDict()
    for r in rows:
        lines.setdefault((r["lane"], r["boundary"]), []).append((float(r["x"]), float(r["y"])))
    out = []
    for points in lines.values():
        kept, last = [], None
        for p in points:
            if last is None or math.hypot(p[0] - last[0], p[1] - last[1]) >= 2.0:
                kept.append(p)
                last = p
        if points and kept[-1] != points[-1]:
            kept.append(points[-1])
        out.append(packed_xy(kept))
    return out


def pack_predicted(rows, ego_rows):
    """The planner's predicted trajectory at each call: call times `t`, points per call `n` and
    all calls' points in one packed array `xy`. A call is drawn from its time until the next
    call's, in a view centred on the ego, so each is cut where it can no longer reach the view."""
    calls = OrderedDict()
    for r in rows:
        calls.setdefault(r["call_t"], []).append((float(r["x"]), float(r["y"])))
    times = [float(t) for t in calls]
    ego = [(number(r["t"]), number(r["x"]), number(r["y"])) for r in ego_rows]
    ego = [e for e in ego if None not in e]
    ego_times = [e[0] for e in ego]
    counts, points = [], []
    for k, call in enumerate(calls.values()):
        until = times[k + 1] if k + 1 < len(times) else math.inf
        # The view's centres while the call is shown: the ego samples at or before its time
        # until the next call's (the page's indexAt).
        centres = ego[max(0, bisect_right(ego_times, times[k] + 1e-6) - 1):
                      bisect_right(ego_times, until + 1e-6)]
        travel = max((math.hypot(x - call[0][0], y - call[0][1]) for _, x, y in centres),
                     default=0.0)
        kept = visible_part(call, VIEW_REACH_M + travel)
        counts.append(len(kept))
        points.extend(kept)
    return {"t": packed(times, 2, 1), "n": packed(counts, 0, 1), "xy": packed_xy(points)}


def pack_others(rows):
    """Other vehicles at OTHERS_HZ: slots first..first+count-1 and one entry per vehicle and
    stretch of consecutive slots: its size once, its first slot and packed x, y, heading."""
    tracks = OrderedDict()  # (track id, first slot) -> {"l", "w", "f", samples}
    current = {}            # track id -> the key of its open stretch
    slots = set()
    for r in rows:
        t = number(r["t"])
        if t is None or abs(t * OTHERS_HZ - round(t * OTHERS_HZ)) > 1e-3:
            continue
        slot, track = round(t * OTHERS_HZ), r.get("track_id", "")
        size = (round(float(r["length"]), 2), round(float(r["width"]), 2))
        key = current.get(track)
        open_stretch = tracks.get(key)
        if (open_stretch is None or open_stretch["f"] + len(open_stretch["s"]) != slot
                or open_stretch["size"] != size):
            key = (track, slot)
            tracks[key] = {"size": size, "f": slot, "s": []}
            current[track] = key
        tracks[key]["s"].append((float(r["x"]), float(r["y"]), float(r["heading"])))
        slots.add(slot)
    if not slots:
        return {"hz": OTHERS_HZ, "first": 0, "count": 0, "tracks": []}
    return {"hz": OTHERS_HZ, "first": min(slots), "count": max(slots) - min(slots) + 1,
            "tracks": [pack_track(tr) for _, tr in sorted(tracks.items(), key=track_order)]}


def track_order(item):
    """Vehicles drawn in track id order, as the rows of a time step come."""
    (track, slot), _ = item
    ident = number(track)
    return (0, ident, slot) if ident is not None else (1, track, slot)


def pack_track(track):
    s = track["s"]
    return {"l": track["size"][0], "w": track["size"][1], "f": track["f"],
            "xy": packed_xy([(x, y) for x, y, _ in s]), "h": packed([h for _, _, h in s], 3, 1)}


def script_json(value):
    """JSON safe inside a <script> element."""
    return json.dumps(value, separators=(",", ":")).replace("</", "<\\/")


def data_blocks(report, index):
    """The replay's JSON blocks (name, text); fills index["scenarios"], ["runs"] and ["same"] (a
    run whose block would repeat an earlier one's text: that block's name)."""
    blocks, names_by_text = [], {}
    for si, scenario in enumerate(report.scenarios):
        index["scenarios"].append({"id": scenario, "label": report.label("scenario", scenario),
                                   "tier": report.tiers.get(scenario, "")})
        blocks.append((f"scenario-{si}", script_json(report.scenario_data(scenario))))
    for r in report.runs:
        data = report.run_data(r)
        if data is None:
            continue
        si = report.scenarios.index(r["scenario"])
        vi = report.variants.index(r[report.variant_key])
        run = int(r["run"])
        index["runs"].setdefault(f"{si}/{vi}", []).append(run)
        name, text = f"run-{si}-{vi}-{run}", script_json(data)
        if text in names_by_text:
            index["same"][name] = names_by_text[text]
            continue
        names_by_text[text] = name
        blocks.append((name, text))
    for key in index["runs"]:
        index["runs"][key].sort()
    return blocks


def figures_html(figures, skipped):
    if not figures:
        return "<p class='note'>No figures (run plot_results first).</p>"
    out = "\n".join(
        f'<figure><img alt="{html.escape(fig["name"])}" src="data:image/png;base64,{fig["data"]}">'
        f'<figcaption>{html.escape(fig["name"])}</figcaption></figure>' for fig in figures)
    if skipped:
        out += (f"<p class='note'>{len(skipped)} more figure(s) left out to keep the report "
                f"small: {html.escape(', '.join(skipped))}</p>")
    return out


def build(report):
    figures, skipped = report.figures()
    colors = report.colors
    index = {"scenarios": [], "variants": [{"id": v, "label": report.label("variant", v),
                                            "color": colors[v]} for v in report.variants],
             "runs": {}, "same": {}, "summary": report.summary(), "compare": report.compare(),
             "leaderboard": report.leaderboard(), "failures": report.failures(),
             "summary_columns": [[prefix, header, digits]
                                 for prefix, header, _, digits in SUMMARY_COLUMNS],
             "leaderboard_columns": [[prefix, header, digits, better is not None]
                                     for prefix, header, _, digits, better in LEADERBOARD_COLUMNS],
             "figures_skipped": skipped, "title": os.path.basename(os.path.abspath(report.dir))}
    blocks = data_blocks(report, index)
    with open(os.path.join(os.path.dirname(os.path.abspath(__file__)), "report_page.html")) as f:
        page = f.read()
    data_html = "\n".join(
        f'<script type="application/json" id="{html.escape(name)}">{text}</script>'
        for name, text in blocks)
    page = page.replace("@TITLE@", html.escape(index["title"]))
    page = page.replace("@INDEX@", script_json(index))
    page = page.replace("@DATA@", data_html)
    page = page.replace("@FIGURES@", figures_html(figures, skipped))
    page = page.replace("@VERDICT@", verdict_html(report))
    page = page.replace("@REALISM@", realism_html(report.dir))
    return page


def percent_with_interval(row, prefix):
    """verdict.csv's <prefix>_rate in % with its interval where the file gives one."""
    value, low, high = (number(row.get(prefix + s)) for s in ("_rate", "_ci_low", "_ci_high"))
    if value is None:
        return "–"
    if low is None or high is None:
        return f"{100 * value:.1f}"
    return f'{100 * value:.1f} <span class="ci">[{100 * low:.1f}, {100 * high:.1f}]</span>'


def signed(text):
    value = number(text)
    return "–" if value is None else f"{value:+.2f}"


def html_table(header, rows, text_columns):
    """A plain table of HTML cells; the columns in `text_columns` (indices) left-aligned."""
    def row(tag, cells):
        left = ' class="text"'
        return "<tr>" + "".join(f'<{tag}{left if k in text_columns else ""}>{c}</{tag}>'
                                for k, c in enumerate(cells)) + "</tr>"
    body = "".join(row("td", r) for r in rows)
    return f'  <div class="scroll"><table>{row("th", header)}{body}</table></div>\n'


def verdict_html(report):
    """The verdict across traffic protocols (verdict.csv, which compare_protocols writes into the
    headline protocol's folder) as a section right after the leaderboard; empty without it."""
    rows = read_optional_csv(report.dir, "verdict.csv")
    if rows is None:
        return ""
    standings = [r for r in rows if r.get("kind") == "standing"]
    headline = next((r["protocol"] for r in standings if r.get("headline") == "1"), "")
    ranks = [[html.escape(r["protocol"]) + (" (headline)" if r["protocol"] == headline else ""),
              html.escape(r["rank"]), html.escape(report.label("variant", r["variant"])),
              html.escape(r["scenarios"]), html.escape(r["runs"]),
              percent_with_interval(r, "ego_failure"), percent_with_interval(r, "success"),
              percent_with_interval(r, "excused")] for r in standings]
    taus = [[f"{html.escape(r['protocol'])} – {html.escape(r['other'])}",
             f'{signed(r.get("tau_b"))} <span class="ci">[{signed(r.get("tau_b_ci_low"))}, '
             f'{signed(r.get("tau_b_ci_high"))}]</span>',
             f'{signed(r.get("tau_b_success"))} <span class="ci">'
             f'[{signed(r.get("tau_b_success_ci_low"))}, '
             f'{signed(r.get("tau_b_success_ci_high"))}]</span>']
            for r in rows if r.get("kind") == "agreement"]
    lead = f"Headline protocol: <b>{html.escape(headline)}</b>. " if headline else ""
    return ('<section id="verdict-section">\n  <h2>Verdict across traffic protocols</h2>\n'
            f'  <p class="note">{lead}The same planners on the same scenarios under each protocol '
            "(compare_protocols), ranked by ego failure; rates in % with Wilson 95 % intervals; "
            "the recorded human is not ranked. Rank agreement: Kendall's tau-b of two protocols' "
            "ego-failure rates (and of their success rates, which count replay's excused "
            "collisions as failures) with its 95 % bootstrap interval over scenarios.</p>\n"
            + html_table(["protocol", "rank", "planner", "scenarios", "runs", "ego failure [%]",
                          "success [%]", "excused [%]"], ranks, {0, 2})
            + (html_table(["protocols", "tau-b, ego failure", "tau-b, success"], taus, {0})
               if taus else "") + "</section>")


def realism_html(directory):
    """The realism table (realism.csv, written by run_experiment with `realism: true` or by
    score_realism) as a section of the page; empty without the file."""
    rows = read_optional_csv(directory, "realism.csv")
    if rows is None:
        return ""
    columns = ["variant", "traffic", "rollouts", "vehicles", "kinematic", "interactive", "map",
               "meta"]
    head = "".join(f"<th>{html.escape(c)}</th>" for c in columns)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(r.get(c, ''))}</td>" for c in columns) +
                   "</tr>" for r in rows)
    return ("<section id=\"realism-section\">\n  <h2>Realism of the traffic</h2>\n"
            "  <p class=\"note\">WOSAC-style: the likelihood of the record under the rollouts "
            "(kinematic 0.20, interactive 0.45, map 0.35 of the meta score); the recorded log "
            "scored against itself is the reference (metrics/realism.h).</p>\n"
            f"  <div class=\"scroll\"><table><tr>{head}</tr>{body}</table></div>\n</section>")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("results_dir")
    parser.add_argument("--out", help="the HTML file (default RESULTS_DIR/report.html)")
    args = parser.parse_args(argv)
    page = build(Report(args.results_dir))
    out = args.out or os.path.join(args.results_dir, "report.html")
    temporary = out + ".tmp"
    with open(temporary, "w") as f:
        f.write(page)
    os.replace(temporary, out)
    print(f"{out} ({os.path.getsize(out) / 1e6:.1f} MB)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
