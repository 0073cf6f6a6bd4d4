#include "experiments/progress.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <fmt/format.h>

namespace merge {

std::string FormatDuration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  const long total = static_cast<long>(std::lround(seconds));
  const long h = total / 3600, m = (total % 3600) / 60, s = total % 60;
  if (h > 0) return fmt::format("{}h{:02d}m{:02d}s", h, m, s);
  if (m > 0) return fmt::format("{}m{:02d}s", m, s);
  return fmt::format("{}s", s);
}

ProgressReporter::ProgressReporter(const std::map<std::string, int>& runs_per_planner,
                                   int resumed_runs, int jobs, bool enabled)
    : resumed_(resumed_runs),
      jobs_(std::max(1, jobs)),
      remaining_(runs_per_planner),
      enabled_(enabled),
      terminal_(isatty(fileno(stderr)) != 0),
      start_(std::chrono::steady_clock::now()),
      last_print_(start_) {
  for (const auto& [planner, runs] : runs_per_planner) total_ += runs;
}

void ProgressReporter::RunDone(const std::string& planner, double seconds) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto& [runs, total_seconds] = per_planner_[planner];
  ++runs;
  total_seconds += seconds;
  ++done_;
  auto left = remaining_.find(planner);
  if (left != remaining_.end() && left->second > 0) --left->second;
  Print(false);
}

void ProgressReporter::Print(bool final_line) {
  if (!enabled_ || total_ <= 0) return;
  const auto now = std::chrono::steady_clock::now();
  const int percent = 100 * done_ / total_;
  if (terminal_) {
    if (!final_line && done_ != total_ && now - last_print_ < std::chrono::milliseconds(200))
      return;
  } else if (!final_line && percent < last_printed_percent_ + 5 && done_ != total_) {
    return;
  }
  last_printed_percent_ = percent;
  last_print_ = now;
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  double eta = NAN;
  if (done_ > 0) {
    double all_seconds = 0.0;
    for (const auto& [name, stats] : per_planner_) all_seconds += stats.second;
    const double mean = all_seconds / done_;
    double work = 0.0;  // run-seconds left
    for (const auto& [name, left] : remaining_) {
      const auto it = per_planner_.find(name);
      work += left * (it == per_planner_.end() ? mean : it->second.second / it->second.first);
    }
    eta = work / std::min(jobs_, std::max(1, total_ - done_));
  }
  std::string rates;
  for (const auto& [name, stats] : per_planner_) {
    rates += fmt::format(" {} {:.2f}s/run", name, stats.second / std::max(1, stats.first));
  }
  const std::string resumed = resumed_ > 0 ? fmt::format(" (+{} resumed)", resumed_) : "";
  const std::string line = fmt::format("runs {}/{} ({}%){} elapsed {} ETA {} |{}", done_, total_,
                                       percent, resumed, FormatDuration(elapsed),
                                       FormatDuration(eta), rates);
  if (terminal_) {
    std::fprintf(stderr, "\r\033[K%s%s", line.c_str(), final_line ? "\n" : "");
  } else {
    std::fprintf(stderr, "%s\n", line.c_str());
  }
  std::fflush(stderr);
}

void ProgressReporter::Finish() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (done_ == total_ && !terminal_ && last_printed_percent_ == 100) return;
  Print(true);
}

}  // namespace merge
