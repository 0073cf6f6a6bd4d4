#!/usr/bin/python3
"""make_report RESULTS_DIR: one self-contained HTML report of a merge-bench results folder.

Writes RESULTS_DIR/report.html (or --out): a single file with every script, style, figure and
datum inline (no server, no network, no CDN), that opens from the file system in Chromium and
Firefox and keeps working when the folder is moved or mailed. It holds

  - the summary table by scenario, tier (where runs.csv has a `tier` column) and planner,
    sortable (click a header) and filterable (text box), from summary.csv;
  - the realism of the traffic from realism.csv, when the folder has one;
  - the paired comparison table from compare.csv;
  - the figures of RESULTS_DIR/figures/*.png (plot_results), inline;
  - a replay: pick scenario, planner and run and see the road (the map's lane boundaries), every
    vehicle as its rectangle, the ego and the recorded human, with a time slider, play/pause at 1x
    and 4x, the ego's speed, acceleration and steering (dtheta) with a cursor at the slider's
    time, the planner's predicted trajectory at each call where the planner gives one
    (traces/*_predicted.csv), and the events (lane change, merge, collision, min TTC) on the
    timeline; a second planner side by side on the same run index (paired seeds).

Reads only what run_experiment writes (runs.csv, summary.csv, compare.csv, labels.csv, traces/);
Python 3 standard library only. Traces are packed per run (ego at 10 Hz, others at 5 Hz,
coordinates to 1 cm) into JSON blocks that the page parses only when that run is opened, so a
report of several hundred scenarios stays quick to open. Opening report.html#selftest runs the
page's own checks (tests/experiments/report_test.cc drives it in headless Chromium).
"""

import argparse
import base64
import html
import json
import math
import os
import sys
from collections import OrderedDict

from results_common import ResultsFolder, read_csv, trace_stem

EGO_HZ = 10.0     # ego samples kept per second
OTHERS_HZ = 5.0   # other vehicles' samples kept per second
FIGURE_BUDGET_BYTES = 6_000_000  # inline PNGs beyond this are left out (listed as such)

# The summary table's metric columns: (summary.csv prefix, header, kind, digits); the page shows
# them in this order, after scenario, tier, planner and runs.
SUMMARY_COLUMNS = [
    ("success", "success [%]", "rate", 0),
    ("collision", "collision [%]", "rate", 0),
    ("at_fault_collision", "at fault [%]", "rate", 0),
    ("off_road", "off road [%]", "rate", 0),
    ("outcome_not_merged", "not merged", "count", 0),
    ("merge_time_s", "merge time [s]", "mean", 2),
    ("min_ttc_s", "min TTC [s]", "mean", 2),
    ("max_abs_jerk_mps3", "max jerk [m/s³]", "mean", 2),
    ("comfortable", "comfortable [%]", "rate", 0),
    ("plan_ms_p95", "plan p95 [ms]", "mean", 1),
]


def number(text):
    try:
        value = float(text)
    except (TypeError, ValueError):
        return None
    return value if math.isfinite(value) else None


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


class Report(ResultsFolder):
    def __init__(self, directory):
        super().__init__(directory, "make_report")
        self.tiers = {}
        if "tier" in self.runs[0]:
            for r in self.runs:
                self.tiers[r["scenario"]] = r["tier"]

    # ---- tables -----------------------------------------------------------------------------
    def summary(self):
        path = os.path.join(self.dir, "summary.csv")
        if not os.path.exists(path):
            return []
        out = []
        for r in read_csv(path):
            row = {"scenario": r["scenario"], "scenario_label": self.label("scenario", r["scenario"]),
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

    def compare(self):
        path = os.path.join(self.dir, "compare.csv")
        if not os.path.exists(path):
            return []
        out = []
        for r in read_csv(path):
            out.append({"scenario": self.label("scenario", r["scenario"]),
                        "planner": self.label("variant", r["variant"]),
                        "reference": self.label("variant", r["reference"]), "metric": r["metric"],
                        "n": int(float(r["n"])),
                        "reference_mean": rounded([number(r["reference_mean"])], 3)[0],
                        "variant_mean": rounded([number(r["variant_mean"])], 3)[0],
                        "difference": rounded([number(r["mean_difference"])], 3)[0],
                        "ci": rounded([number(r["ci_low"]), number(r["ci_high"])], 3),
                        "p": rounded([number(r["p_value"])], 4)[0]})
        return out

    def figures(self):
        folder = os.path.join(self.dir, "figures")
        if not os.path.isdir(folder):
            return [], []
        names = sorted(f for f in os.listdir(folder) if f.endswith(".png"))
        # Summary figures first, then the per-run ones, while the budget lasts.
        names.sort(key=lambda n: (0 if n.startswith(("box_", "cdf_")) else 1, n))
        kept, skipped, used = [], [], 0
        for name in names:
            size = os.path.getsize(os.path.join(folder, name))
            if used + size > FIGURE_BUDGET_BYTES:
                skipped.append(name)
                continue
            with open(os.path.join(folder, name), "rb") as f:
                kept.append({"name": name, "data": base64.b64encode(f.read()).decode("ascii")})
            used += size
        return kept, skipped

    # ---- replay data ------------------------------------------------------------------------
    def scenario_data(self, scenario):
        tdir = os.path.join(self.dir, "traces", scenario)
        data = {"name": scenario, "label": self.label("scenario", scenario), "lanes": [],
                "others": [], "human": None}
        lanes_path = os.path.join(tdir, "lanes.csv")
        if os.path.exists(lanes_path):
            lines = OrderedDict()
            for r in read_csv(lanes_path):
                lines.setdefault((r["lane"], r["boundary"]), []).append((float(r["x"]), float(r["y"])))
            for points in lines.values():
                kept, last = [], None
                for p in points:
                    if last is None or math.hypot(p[0] - last[0], p[1] - last[1]) >= 2.0:
                        kept.append(p)
                        last = p
                if points and kept[-1] != points[-1]:
                    kept.append(points[-1])
                data["lanes"].append([v for p in kept for v in (round(p[0], 2), round(p[1], 2))])
        others_path = os.path.join(tdir, "others.csv")
        if os.path.exists(others_path):
            data["others"] = pack_others(read_csv(others_path))
        human_path = os.path.join(tdir, "recorded_ego.csv")
        if os.path.exists(human_path):
            rows = decimate(read_csv(human_path), EGO_HZ)
            if rows:
                data["human"] = {
                    "t": rounded([number(r["t"]) for r in rows], 2),
                    "x": rounded([number(r["x"]) for r in rows], 2),
                    "y": rounded([number(r["y"]) for r in rows], 2),
                    "h": rounded([number(r["heading"]) for r in rows], 3),
                    "length": number(rows[0]["length"]), "width": number(rows[0]["width"])}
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
        lanes = [int(float(r["lane"])) for r in rows]
        lane_changes = [number(rows[i]["t"]) for i in range(1, len(rows)) if lanes[i] != lanes[i - 1]]
        events = [{"kind": "lane change", "t": t} for t in lane_changes]
        for kind, column in (("merge", "merge_time_s"), ("collision", "collision_t_s"),
                             ("min TTC", "min_ttc_t_s")):
            t = number(run_row.get(column))
            if t is not None:
                label = kind
                if kind == "min TTC" and number(run_row.get("min_ttc_s")) is not None:
                    label = f"min TTC {number(run_row['min_ttc_s']):.2f} s"
                events.append({"kind": kind, "t": round(t, 2), "label": label})
        out = {"t": rounded([number(r["t"]) for r in rows], 2),
               "x": rounded([number(r["x"]) for r in rows], 2),
               "y": rounded([number(r["y"]) for r in rows], 2),
               "h": rounded([number(r["heading"]) for r in rows], 3),
               "v": rounded([number(r["v"]) for r in rows], 2),
               "a": rounded([number(r["a"]) for r in rows], 2),
               "dth": rounded([math.degrees(number(r["dtheta"]) or 0.0) for r in rows], 2),
               "length": number(rows[0]["length"]), "width": number(rows[0]["width"]),
               "outcome": run_row.get("outcome", ""), "events": events, "predicted": []}
        predicted_path = os.path.join(tdir, stem + "_predicted.csv")
        if os.path.exists(predicted_path):
            calls = OrderedDict()
            for r in read_csv(predicted_path):
                calls.setdefault(r["call_t"], []).append((float(r["x"]), float(r["y"])))
            for call_t, points in calls.items():
                out["predicted"].append({"t": round(float(call_t), 2),
                                         "xy": [round(v, 2) for p in points for v in p]})
        others_path = os.path.join(tdir, stem + "_others.csv")
        if os.path.exists(others_path):  # reactive / hybrid traffic: this run's own others
            out["others"] = pack_others(read_csv(others_path))
        return out


def pack_others(rows):
    """Other vehicles at OTHERS_HZ: per time slot, flat [x, y, heading, length, width, ...]."""
    slots = OrderedDict()
    for r in rows:
        t = number(r["t"])
        if t is None:
            continue
        slot = round(t * OTHERS_HZ)
        if abs(t * OTHERS_HZ - slot) > 1e-3:
            continue
        slots.setdefault(slot, []).extend([round(float(r["x"]), 2), round(float(r["y"]), 2),
                                           round(float(r["heading"]), 3), round(float(r["length"]), 2),
                                           round(float(r["width"]), 2)])
    if not slots:
        return {"hz": OTHERS_HZ, "first": 0, "slots": []}
    first = min(slots)
    last = max(slots)
    return {"hz": OTHERS_HZ, "first": first, "slots": [slots.get(k, []) for k in range(first, last + 1)]}


def script_json(value):
    """JSON safe inside a <script> element."""
    return json.dumps(value, separators=(",", ":")).replace("</", "<\\/")


def build(report):
    summary = report.summary()
    compare = report.compare()
    figures, skipped = report.figures()
    colors = report.colors
    index = {"scenarios": [], "variants": [{"id": v, "label": report.label("variant", v),
                                            "color": colors[v]} for v in report.variants],
             "runs": {}, "summary": summary, "compare": compare,
             "summary_columns": [[prefix, header, digits] for prefix, header, _, digits in SUMMARY_COLUMNS],
             "figures_skipped": skipped, "title": os.path.basename(os.path.abspath(report.dir))}
    blocks = []
    for si, scenario in enumerate(report.scenarios):
        index["scenarios"].append({"id": scenario, "label": report.label("scenario", scenario),
                                   "tier": report.tiers.get(scenario, "")})
        blocks.append((f"scenario-{si}", report.scenario_data(scenario)))
    for r in report.runs:
        data = report.run_data(r)
        if data is None:
            continue
        si = report.scenarios.index(r["scenario"])
        vi = report.variants.index(r[report.variant_key])
        run = int(r["run"])
        index["runs"].setdefault(f"{si}/{vi}", []).append(run)
        blocks.append((f"run-{si}-{vi}-{run}", data))
    for key in index["runs"]:
        index["runs"][key].sort()
    with open(os.path.join(os.path.dirname(os.path.abspath(__file__)), "report_page.html")) as f:
        page = f.read()
    data_html = "\n".join(
        f'<script type="application/json" id="{html.escape(name)}">{script_json(value)}</script>'
        for name, value in blocks)
    figures_html = "\n".join(
        f'<figure><img alt="{html.escape(fig["name"])}" src="data:image/png;base64,{fig["data"]}">'
        f'<figcaption>{html.escape(fig["name"])}</figcaption></figure>' for fig in figures)
    if skipped:
        figures_html += (f"<p class='note'>{len(skipped)} more figure(s) left out to keep the report "
                         f"small: {html.escape(', '.join(skipped))}</p>")
    if not figures:
        figures_html = "<p class='note'>No figures (run plot_results first).</p>"
    page = page.replace("@TITLE@", html.escape(index["title"]))
    page = page.replace("@INDEX@", script_json(index))
    page = page.replace("@DATA@", data_html)
    page = page.replace("@FIGURES@", figures_html)
    page = page.replace("@REALISM@", realism_html(report.dir))
    return page


def realism_html(directory):
    """The realism table (realism.csv, written by run_experiment with `realism: true` or by
    score_realism) as a section of the page; empty without the file."""
    path = os.path.join(directory, "realism.csv")
    if not os.path.exists(path):
        return ""
    columns = ["variant", "traffic", "rollouts", "vehicles", "kinematic", "interactive", "map",
               "meta"]
    rows = read_csv(path)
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
