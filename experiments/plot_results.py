#!/usr/bin/python3
"""plot_results RESULTS_DIR: the figures of a merge-bench results folder, as PNG and PDF.

Reads only the CSV files run_experiment writes (runs.csv and traces/, see experiments/runner.h);
needs Python 3 with matplotlib and numpy (Debian: python3-matplotlib, python3-numpy). Writes
into RESULTS_DIR/figures/ (or --out):

  timelapse_<scenario>_<variant>   the paper's time-lapse: every run's ego rectangle,
                                   semi-transparent, at 1 s intervals; the other vehicles in red;
                                   the recorded human merging vehicle in cyan; the lane
                                   boundaries of the map (traces/<scenario>/lanes.csv)
  inputs_<scenario>_<variant>      v, a and dtheta over time, one line per run: the more runs share
                                   a value, the more opaque it gets
  box_merge_time, box_min_ttc      box plots per planner variant (one panel per scenario); min TTC
                                   is censored at the TTC horizon (inf: no conflict within it)
  cdf_plan_time                    CDF of the planning time of every call per planner variant

Trace file names use the variant's stem: every character outside [A-Za-z0-9._=+-] replaced by
'_' (TraceStem in experiments/runner.h).

--width column|text draws every figure for a paper at its final size: 3.5 in (an IEEE column)
or 7.16 in (the text width of two columns) wide, 8 pt text, PDF pages of exactly that width with
TrueType (Type 42) fonts embedded, PNG at 300 dpi; time-lapse strips are cut into panels that
stay legible at that width. Without --width the figures are drawn larger, for the screen. Every
planner variant has one colour in every figure (its position in runs.csv; the human reference
black), and names are the labels of labels.csv (make_tables) where it has them.
"""

import argparse
import math
import os
import sys
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import PolyCollection  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402

from results_common import ResultsFolder, read_csv, trace_stem  # noqa: E402

TTC_CAP_S = 5.0  # the metrics' TTC horizon (metrics/run_metrics.h MetricsSettings)
EGO_COLOR = "tab:blue"
OTHER_COLOR = "red"
HUMAN_COLOR = "cyan"
WIDTHS_IN = {"column": 3.5, "text": 7.16}


class Style:
    """Figure sizes and fonts: a paper width (inches) or None for the screen sizes."""

    def __init__(self, width_name=None):
        self.width_name = width_name
        self.width = WIDTHS_IN.get(width_name) if width_name else None
        self.dpi = 300 if self.width else 150
        matplotlib.rcParams["pdf.fonttype"] = 42  # TrueType, never Type 3 (IEEE PDF eXpress)
        matplotlib.rcParams["ps.fonttype"] = 42
        if self.width:
            matplotlib.rcParams.update({
                "font.size": 8, "axes.titlesize": 8, "axes.labelsize": 8, "legend.fontsize": 7,
                "xtick.labelsize": 7, "ytick.labelsize": 7, "lines.linewidth": 1.0,
                "axes.linewidth": 0.6, "grid.linewidth": 0.4, "xtick.major.width": 0.6,
                "ytick.major.width": 0.6, "savefig.pad_inches": 0.0,
            })

    @property
    def paper(self):
        return self.width is not None

    def size(self, screen, aspect):
        """(width, height) in inches: the screen size, or the paper width at `aspect` h/w."""
        return screen if not self.paper else (self.width, self.width * aspect)


def number(text):
    try:
        return float(text)
    except (TypeError, ValueError):
        return math.nan


def columns(rows, *names):
    return [np.array([number(r[n]) for r in rows]) for n in names]


def box_corners(x, y, heading, length, width):
    """The four corners (4 x 2) of an oriented rectangle centred at (x, y)."""
    c, s = math.cos(heading), math.sin(heading)
    hl, hw = length / 2.0, width / 2.0
    local = [(hl, hw), (-hl, hw), (-hl, -hw), (hl, -hw)]
    return [(x + c * a - s * b, y + s * a + c * b) for a, b in local]


def at_times(t, times, tolerance):
    """Indices i of t nearest to each of `times` (-1 where none within tolerance)."""
    out = []
    for target in times:
        i = int(np.argmin(np.abs(t - target))) if len(t) else -1
        out.append(i if i >= 0 and abs(t[i] - target) <= tolerance else -1)
    return out


class Results(ResultsFolder):
    def __init__(self, directory):
        super().__init__(directory, "plot_results")

    def rows(self, scenario=None, variant=None):
        return [r for r in self.runs
                if (scenario is None or r["scenario"] == scenario)
                and (variant is None or r[self.variant_key] == variant)]

    def trace_dir(self, scenario):
        return os.path.join(self.dir, "traces", scenario)

    def ego_traces(self, scenario, variant):
        out = []
        for r in self.rows(scenario, variant):
            path = os.path.join(self.trace_dir(scenario), f"{trace_stem(variant)}_run{int(r['run']):03d}.csv")
            if os.path.exists(path):
                out.append(read_csv(path))
        return out

    def plan_traces(self, variant):
        out = []
        for r in self.rows(None, variant):
            path = os.path.join(self.trace_dir(r["scenario"]),
                                f"{trace_stem(variant)}_run{int(r['run']):03d}_plan.csv")
            if os.path.exists(path):
                out.append(read_csv(path))
        return out


def save(fig, out_dir, name, formats, style):
    paths = []
    for fmt in formats:
        path = os.path.join(out_dir, f"{name}.{fmt}")
        if style.paper:
            fig.savefig(path, dpi=style.dpi)  # the page is exactly the figure's size
        else:
            fig.savefig(path, dpi=style.dpi, bbox_inches="tight")
        paths.append(path)
    plt.close(fig)
    return paths


def plot_timelapse(results, scenario, variant, out_dir, formats, interval_s, style):
    traces = results.ego_traces(scenario, variant)
    tdir = results.trace_dir(scenario)
    lanes_path = os.path.join(tdir, "lanes.csv")
    if not traces or not os.path.exists(lanes_path):
        return []
    lanes = defaultdict(list)
    for r in read_csv(lanes_path):
        lanes[(r["lane"], r["boundary"])].append((number(r["x"]), number(r["y"])))
    others = read_csv(os.path.join(tdir, "others.csv")) if os.path.exists(os.path.join(tdir, "others.csv")) else []
    human = read_csv(os.path.join(tdir, "recorded_ego.csv")) if os.path.exists(os.path.join(tdir, "recorded_ego.csv")) else []

    duration = max(number(tr[-1]["t"]) for tr in traces if tr)
    times = np.arange(0.0, duration + 1e-9, interval_s)
    tolerance = 0.021  # half a 25 Hz step

    ego_boxes, ego_xy = [], []
    for tr in traces:
        t, x, y, h, ln, wd = columns(tr, "t", "x", "y", "heading", "length", "width")
        for i in at_times(t, times, tolerance):
            if i >= 0:
                ego_boxes.append(box_corners(x[i], y[i], h[i], ln[i], wd[i]))
                ego_xy.append((x[i], y[i]))
    if not ego_xy:
        return []
    ego_xy = np.array(ego_xy)
    # The view is rotated so that the ego's overall direction of travel is horizontal: the road
    # then fills a long, flat figure at equal scale in both directions.
    mean_path = []
    for tr in traces:
        t, x, y = columns(tr, "t", "x", "y")
        mean_path.append((x[0], y[0], x[-1], y[-1]))
    mean_path = np.mean(np.array(mean_path), axis=0)
    angle = math.atan2(mean_path[3] - mean_path[1], mean_path[2] - mean_path[0])
    origin = np.array(mean_path[:2])
    rotation = np.array([[math.cos(-angle), -math.sin(-angle)], [math.sin(-angle), math.cos(-angle)]])

    def view(points):
        return (np.asarray(points, dtype=float) - origin) @ rotation.T

    ego_view = view(ego_xy)
    margin = 25.0
    x_lo, x_hi = ego_view[:, 0].min() - margin, ego_view[:, 0].max() + margin

    def inside(x, y):
        vx = view([(x, y)])[0][0]
        return x_lo - 10 <= vx <= x_hi + 10

    # Reactive / hybrid traffic differs from run to run: each run's own others (drawn fainter).
    per_run = []
    for r in results.rows(scenario, variant):
        path = os.path.join(tdir, f"{trace_stem(variant)}_run{int(r['run']):03d}_others.csv")
        if os.path.exists(path):
            per_run.append(read_csv(path))
    other_sets = per_run if per_run else ([others] if others else [])
    other_alpha = 0.25 if len(other_sets) <= 1 else max(0.04, 0.5 / len(other_sets))
    other_boxes = []
    wanted = set(np.round(times, 3))
    for rows in other_sets:
        t, x, y, h, ln, wd = columns(rows, "t", "x", "y", "heading", "length", "width")
        for k in range(len(t)):
            if round(t[k], 3) in wanted and inside(x[k], y[k]):
                other_boxes.append(box_corners(x[k], y[k], h[k], ln[k], wd[k]))
    human_boxes = []
    if human:
        t, x, y, h, ln, wd = columns(human, "t", "x", "y", "heading", "length", "width")
        for i in at_times(t, times, tolerance):
            if i >= 0:
                human_boxes.append(box_corners(x[i], y[i], h[i], ln[i], wd[i]))
    ego_boxes = [view(b) for b in ego_boxes]
    other_boxes = [view(b) for b in other_boxes]
    human_boxes = [view(b) for b in human_boxes]
    lane_lines = []
    for pts in lanes.values():
        v = view(pts)
        keep = (v[:, 0] >= x_lo - 5) & (v[:, 0] <= x_hi + 5)
        if keep.any():
            lane_lines.append(v[keep])
    # The strip is cut into panels of at most ~200 m (at 7.16 in; proportionally shorter when
    # narrower) so that vehicles stay legible; each panel spans the lanes in its own stretch.
    n = len(traces)
    width_in = style.width if style.paper else 14.0
    panel_m = 200.0 * min(1.0, width_in / 7.16)
    panels = max(1, int(math.ceil((x_hi - x_lo) / panel_m)))
    edges = np.linspace(x_lo, x_hi, panels + 1)
    limits = []
    for k in range(panels):
        a, b = edges[k] - 5.0, edges[k + 1] + 5.0
        ys = [p[1] for p in ego_view if a <= p[0] <= b]
        for line in lane_lines:
            sel = line[(line[:, 0] >= a) & (line[:, 0] <= b)]
            if len(sel):
                ys += [sel[:, 1].min(), sel[:, 1].max()]
        if not ys:
            ys = [ego_view[:, 1].min(), ego_view[:, 1].max()]
        limits.append((a, b, min(ys) - 2.5, max(ys) + 2.5))
    min_panel = 0.35 if style.paper else 0.9
    heights = [max(min_panel, width_in * (d - c) / (b - a)) for a, b, c, d in limits]
    if style.paper:
        # Axis ticks and labels need about 0.3 in per panel, title and legend 0.5 in in all.
        figsize = (width_in, sum(heights) + 0.3 * panels + 0.5)
    else:
        figsize = (width_in, sum(heights) + 0.6 * panels + 0.8)
    legend_ax = None
    if style.paper:
        # A last, empty row holds the legend (constrained layout keeps it inside the page).
        fig, all_axes = plt.subplots(panels + 1, 1, figsize=figsize, squeeze=False,
                                     gridspec_kw={"height_ratios": heights + [0.16]},
                                     layout="constrained")
        axes, legend_ax = all_axes[:panels], all_axes[panels, 0]
        legend_ax.axis("off")
    else:
        fig, axes = plt.subplots(panels, 1, figsize=figsize, gridspec_kw={"height_ratios": heights},
                                 squeeze=False)
    ego_color = results.colors.get(variant, EGO_COLOR)
    variant_label = results.label("variant", variant)
    scenario_label = results.label("scenario", scenario)
    labels = []
    for j, target in enumerate(times):
        pts = []
        for tr in traces:
            t, x, y = columns(tr, "t", "x", "y")
            i = at_times(t, [target], tolerance)[0]
            if i >= 0:
                pts.append((x[i], y[i]))
        if pts:
            labels.append((target, view([np.mean(pts, axis=0)])[0]))
    for ax, (a, b, c, d) in zip(axes[:, 0], limits):
        for line in lane_lines:
            ax.plot(line[:, 0], line[:, 1], color="0.35", linewidth=0.8, zorder=1)
        ax.add_collection(PolyCollection(other_boxes, facecolors=OTHER_COLOR, edgecolors="darkred",
                                         linewidths=0.3, alpha=other_alpha, zorder=2))
        ax.add_collection(PolyCollection(human_boxes, facecolors=HUMAN_COLOR, edgecolors="teal",
                                         linewidths=0.4, alpha=0.7, zorder=3))
        ax.add_collection(PolyCollection(ego_boxes, facecolors=ego_color, edgecolors="none",
                                         alpha=max(0.04, min(0.6, 1.5 / n)), zorder=4))
        for target, (px, py) in labels:
            if a <= px <= b:
                ax.annotate(f"{target:.0f} s", (px, py), xytext=(0, -9 if style.paper else -11),
                            textcoords="offset points", ha="center",
                            fontsize=6 if style.paper else 7, color="navy", zorder=5)
        ax.set_xlim(a, b)
        ax.set_ylim(c, d)
        ax.set_aspect("equal")
        ax.set_ylabel("across [m]", fontsize=None if style.paper else 8)
        if not style.paper:
            ax.tick_params(labelsize=7)
    axes[-1, 0].set_xlabel(f"along the ego's travel [m] (map rotated by {-math.degrees(angle):.0f}°)")
    axes[0, 0].set_title(f"{scenario_label} — {variant_label}: {n} runs, every {interval_s:g} s")
    handles = [Patch(color=ego_color, alpha=0.6, label=f"ego ({variant_label}), each run"),
               Patch(color=OTHER_COLOR, alpha=0.5, label="other vehicles"),
               Patch(color=HUMAN_COLOR, alpha=0.8, label="recorded human")]
    if style.paper:
        legend_ax.legend(handles=handles, loc="center", ncol=3, frameon=False,
                         borderaxespad=0.0, handlelength=1.2, columnspacing=1.0)
    else:
        fig.legend(handles=handles, loc="lower center", ncol=3, fontsize=8, frameon=False,
                   bbox_to_anchor=(0.5, -0.02))
        fig.tight_layout(rect=(0, 0.03, 1, 1))
    return save(fig, out_dir, f"timelapse_{trace_stem(scenario)}_{trace_stem(variant)}", formats,
                style)


def plot_inputs(results, scenario, variant, out_dir, formats, style):
    traces = results.ego_traces(scenario, variant)
    if not traces:
        return []
    n = len(traces)
    alpha = max(0.03, min(0.8, 2.0 / n))
    color = results.colors.get(variant, EGO_COLOR)
    width = 1.0 if style.paper else 1.2
    fig, axes = plt.subplots(3, 1, figsize=style.size((8, 7), 0.8), sharex=True,
                             layout="constrained" if style.paper else None)
    for tr in traces:
        t, v, a, dtheta = columns(tr, "t", "v", "a", "dtheta")
        axes[0].plot(t, v, color=color, alpha=alpha, linewidth=width)
        axes[1].plot(t, a, color=color, alpha=alpha, linewidth=width, drawstyle="steps-post")
        axes[2].plot(t, np.degrees(dtheta), color=color, alpha=alpha, linewidth=width,
                     drawstyle="steps-post")
    human_path = os.path.join(results.trace_dir(scenario), "recorded_ego.csv")
    variant_label = results.label("variant", variant)
    handles = [Line2D([], [], color=color,
                      label=f"{variant_label} ({n} runs)" if style.paper
                      else f"{variant_label} ({n} runs; opacity: runs sharing a value)")]
    if os.path.exists(human_path):
        human = read_csv(human_path)
        if human:
            t, v = columns(human, "t", "v")
            axes[0].plot(t, v, color=HUMAN_COLOR, linestyle="--", linewidth=1.0)
            handles.append(Line2D([], [], color=HUMAN_COLOR, linestyle="--", label="recorded human"))
    axes[0].set_ylabel("v [m/s]")
    axes[1].set_ylabel("a [m/s²]")
    axes[2].set_ylabel("dθ [deg]")
    axes[2].set_xlabel("t [s]")
    for ax in axes:
        ax.grid(True, alpha=0.3)
    axes[0].legend(handles=handles, fontsize=None if style.paper else 7, loc="best")
    axes[0].set_title(f"{results.label('scenario', scenario)} — {variant_label}: speed and inputs")
    return save(fig, out_dir, f"inputs_{trace_stem(scenario)}_{trace_stem(variant)}", formats,
                style)


def plot_boxes(results, column, label, name, out_dir, formats, style, cap=None):
    scenarios = results.scenarios
    if style.paper and style.width_name == "column":
        # One column: the scenarios stacked, each panel as wide as the column.
        fig, axes = plt.subplots(len(scenarios), 1, figsize=(style.width, 1.45 * len(scenarios) + 0.2),
                                 squeeze=False, layout="constrained")
        panel_axes = axes[:, 0]
    elif style.paper:
        fig, axes = plt.subplots(1, len(scenarios), figsize=(style.width, 2.3), squeeze=False,
                                 layout="constrained")
        panel_axes = axes[0]
    else:
        fig, axes = plt.subplots(1, len(scenarios), figsize=(max(5, 1.0 + 0.9 * len(results.variants)) * len(scenarios) / 1.6 + 2, 4.2),
                                 squeeze=False)
        panel_axes = axes[0]
    for ax, scenario in zip(panel_axes, scenarios):
        data, labels = [], []
        for variant in results.variants:
            values = []
            for r in results.rows(scenario, variant):
                x = number(r[column])
                if cap is not None and not math.isnan(x):
                    x = min(x, cap)
                if math.isfinite(x):
                    values.append(x)
            data.append(values if values else [math.nan])
            labels.append(results.label("variant", variant))
        ax.boxplot(data, showmeans=True, showfliers=False,
                   meanprops={"marker": "^", "markerfacecolor": "white", "markeredgecolor": "black",
                              "markersize": 4 if style.paper else 5},
                   medianprops={"color": "black"})
        for i, (values, variant) in enumerate(zip(data, results.variants), start=1):
            jitter = np.linspace(-0.12, 0.12, len(values)) if len(values) > 1 else [0.0]
            ax.scatter(np.full(len(values), i) + jitter, values, s=4 if style.paper else 6,
                       color=results.colors.get(variant, EGO_COLOR), alpha=0.6, zorder=3)
        ax.set_xticks(range(1, len(labels) + 1))
        rotate = len(labels) > 3
        ax.set_xticklabels(labels, rotation=(25 if style.paper else 30) if rotate else 0,
                           ha="right" if rotate else "center",
                           fontsize=None if style.paper else 8)
        ax.set_title(results.label("scenario", scenario), fontsize=None if style.paper else 9)
        ax.set_ylabel(label)
        ax.grid(True, axis="y", alpha=0.3)
    if not style.paper:
        fig.tight_layout()
    return save(fig, out_dir, name, formats, style)


def plot_plan_cdf(results, out_dir, formats, style):
    fig, ax = plt.subplots(figsize=style.size((7, 4.5), 0.62 if style.width_name == "column" else 0.4),
                           layout="constrained" if style.paper else None)
    plotted = 0
    source = "every planning call"
    for variant in results.variants:
        values = []
        for tr in results.plan_traces(variant):
            values.extend(number(r["plan_ms"]) for r in tr)
        if not values:
            # Without traces: the runs' median planning times.
            values = [number(r["plan_ms_p50"]) for r in results.rows(None, variant)]
            if any(math.isfinite(v) for v in values):
                source = "per-run median (no traces)"
        values = np.sort([v for v in values if math.isfinite(v) and v > 0])
        if len(values) == 0:
            continue
        ax.step(values, np.arange(1, len(values) + 1) / len(values), where="post",
                color=results.colors.get(variant, EGO_COLOR),
                label=f"{results.label('variant', variant)} (n={len(values)})")
        plotted += 1
    if plotted == 0:
        ax.text(0.5, 0.5, "no planning calls (only the human reference)", ha="center", va="center",
                transform=ax.transAxes)
    else:
        ax.set_xscale("log")
        ax.legend(fontsize=None if style.paper else 7, loc="best")
    ax.set_xlabel("planning time [ms]")
    ax.set_ylabel("fraction of calls ≤ x")
    ax.set_title(f"Planning time per planner ({source})" if style.paper
                 else f"CDF of planning time per planner ({source})")
    ax.grid(True, which="both", alpha=0.3)
    return save(fig, out_dir, "cdf_plan_time", formats, style)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("results_dir")
    parser.add_argument("--out", help="figure folder (default RESULTS_DIR/figures)")
    parser.add_argument("--formats", default="png,pdf", help="comma-separated (default png,pdf)")
    parser.add_argument("--planners", help="only these variants (comma-separated) for per-planner figures")
    parser.add_argument("--scenarios", help="only these scenarios (comma-separated)")
    parser.add_argument("--interval", type=float, default=1.0, help="time-lapse interval [s] (default 1)")
    parser.add_argument("--width", choices=sorted(WIDTHS_IN),
                        help="draw for a paper: column (3.5 in) or text (7.16 in) wide, 8 pt text")
    args = parser.parse_args(argv)
    style = Style(args.width)

    results = Results(args.results_dir)
    out_dir = args.out or os.path.join(args.results_dir, "figures")
    os.makedirs(out_dir, exist_ok=True)
    formats = [f for f in args.formats.split(",") if f]
    scenarios = args.scenarios.split(",") if args.scenarios else results.scenarios
    variants = args.planners.split(",") if args.planners else results.variants
    written = []
    for scenario in scenarios:
        for variant in variants:
            written += plot_timelapse(results, scenario, variant, out_dir, formats, args.interval,
                                      style)
            written += plot_inputs(results, scenario, variant, out_dir, formats, style)
    written += plot_boxes(results, "merge_time_s", "merge time [s]", "box_merge_time", out_dir, formats,
                          style)
    ttc_label = (f"min TTC [s] (≤ {TTC_CAP_S:g})" if style.paper
                 else f"min TTC [s] (censored at {TTC_CAP_S:g} s)")
    written += plot_boxes(results, "min_ttc_s", ttc_label, "box_min_ttc", out_dir, formats, style,
                          cap=TTC_CAP_S)
    written += plot_plan_cdf(results, out_dir, formats, style)
    if not any(os.path.basename(p).startswith("timelapse_") for p in written):
        print("plot_results: no traces (write_traces: false?): time-lapse and input figures skipped",
              file=sys.stderr)
    try:
        for path in written:
            print(path)
    except BrokenPipeError:
        pass
    return 0


if __name__ == "__main__":
    sys.exit(main())
