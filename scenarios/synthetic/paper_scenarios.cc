#include "scenarios/synthetic/paper_scenarios.h"

#include <fmt/format.h>

#include <cmath>
#include <sstream>

#include "scenarios/mining/merge_miner.h"
#include "scenarios/synthetic/paper_traffic.h"
#include "utilities/sampling.h"
#include "scenarios/synthetic/track_writer.h"

namespace merge::synthetic {

using sampling::AttemptGenerator;

std::string ScenarioSummary::Describe() const {
  return fmt::format(
      "attempt {}, {} tracks, merger track {} at {:.1f} m/s; lane change starts {:.1f} s after "
      "start_frame (duration {:.1f} s), crosses into the target lane at {:.1f} s (station "
      "{:.0f} m); gaps at lane-change start: front {:.1f} m (leader {:.1f} m/s), rear {:.1f} m "
      "(follower {:.1f} m/s); {} target-lane vehicles within 150 m at start{}; min box "
      "separation {:.2f} m simulated, {:.2f} m written",
      attempt, num_tracks, merger_track_id, merger_speed_at_start, lane_change_start_time,
      lane_change_duration, merge_crossing_time, merge_crossing_station, front_gap_at_start,
      lead_speed_at_start, rear_gap_at_start, follower_speed_at_start, target_lane_vehicles,
      passing_vehicle_speed > 0 ? fmt::format("; passing vehicle at {:.1f} m/s",
                                              passing_vehicle_speed)
                                : std::string(),
      min_box_separation, min_output_separation);
}

std::vector<SyntheticScenario> PaperScenarios() {
  return {{ScenarioKind::kEarlyMerge, 93, "scenario1_early_merge",
           "synthetic; merging vehicle at ~18 m/s, three vehicles in the target lane, the human "
           "changes lane early (within ~4 s)"},
          {ScenarioKind::kDenseMerge, 94, "scenario2_dense_merge",
           "synthetic; merging vehicle at ~22 m/s, dense target lane where no gap fits for 5 s "
           "until a driver moves left; the human merges after ~8 s"},
          {ScenarioKind::kLetPass, 95, "scenario3_let_pass",
           "synthetic; merging vehicle at ~20.5 m/s keeps its speed, lets a ~26 m/s vehicle in "
           "the target lane pass and merges behind it after ~8 s"}};
}

bool SimulateAttempt(const SyntheticLocation& location, const SyntheticScenario& spec,
                     const GeneratorParams& params, std::mt19937_64& rng,
                     GeneratedRecording* out, std::string* why) {
  const LocationParams& lp = location.params();
  const Design design = DesignFor(spec.kind);
  PaperTraffic sim(location, spec, params, rng);
  if (!sim.Run(why)) return false;
  ScenarioSummary summary = sim.summary();
  const double dt = 1.0 / params.frame_rate;
  std::vector<Agent>& agents = sim.agents();
  const Agent& merger = agents[sim.merger_uid()];
  const int fa = sim.arrival_frame();
  auto at_frame = [](const Agent& a, int frame) -> const Truth* {
    if (a.log.empty() || frame < a.log.front().frame || frame > a.log.back().frame) {
      return nullptr;
    }
    return &a.log[frame - a.log.front().frame];
  };
  const Truth* m_arrival = at_frame(merger, fa);
  if (m_arrival == nullptr) {
    *why = "the merger is not recorded at its arrival";
    return false;
  }
  summary.merger_speed_at_start = m_arrival->v;
  // Boundary crossing (centre passes the dashed line d = 0).
  int crossing_frame = -1;
  for (const Truth& tr : merger.log) {
    if (tr.frame >= fa && tr.d >= 0.0) {
      crossing_frame = tr.frame;
      summary.merge_crossing_station = tr.s;
      break;
    }
  }
  if (crossing_frame < 0) {
    *why = "the merger never crossed into the target lane";
    return false;
  }
  summary.merge_crossing_time = (crossing_frame - fa) * dt;
  if (summary.merge_crossing_time < design.crossing_min ||
      summary.merge_crossing_time > design.crossing_max) {
    *why = fmt::format("merge crossing at {:.2f} s outside [{}, {}]", summary.merge_crossing_time,
                       design.crossing_min, design.crossing_max);
    return false;
  }
  if (design.no_gap_within_reach_for > 0.0) {
    // The scenario's problem: for a while no gap near the merger fits it, by its own rule or
    // by the literature's critical gaps.
    const int frames = static_cast<int>(std::llround(design.no_gap_within_reach_for / dt));
    for (int f = fa; f <= fa + frames; ++f) {
      const Truth* m = at_frame(merger, f);
      if (m == nullptr) break;
      for (const LoggedGap& gap :
           TargetLaneGaps(location, agents, merger.uid, f, Corridor::kRightMain)) {
        if (gap.front <= -design.reach_m || gap.rear >= design.reach_m) continue;
        for (const bool literature : {false, true}) {
          if (GapFitsMerger(gap, merger.length, m->v, design.lc_duration, literature)) {
            *why = fmt::format("a gap within {:.0f} m fits the merger at {:.2f} s ({})",
                               design.reach_m, (f - fa) * dt,
                               literature ? "critical gaps" : "its rule");
            return false;
          }
        }
      }
    }
  }
  const int lc_end_frame =
      fa + static_cast<int>(std::llround((summary.lane_change_start_time +
                                          summary.lane_change_duration) / dt));
  const Truth* m_end = at_frame(merger, lc_end_frame);
  if (m_end == nullptr || m_end->s > lp.taper_start) {
    *why = "the merger's lane change does not end before the taper";
    return false;
  }
  int target_count = 0;
  for (const Agent& a : agents) {
    if (a.uid == merger.uid) continue;
    const Truth* tr = at_frame(a, fa);
    if (tr == nullptr || std::abs(tr->s - m_arrival->s) > 150.0) continue;
    const bool in_target = tr->lane == Corridor::kRightMain ||
                           (tr->in_lc && (tr->lc_to == Corridor::kRightMain ||
                                          tr->lc_from == Corridor::kRightMain));
    if (in_target) ++target_count;
  }
  summary.target_lane_vehicles = target_count;
  if (target_count < design.min_target_vehicles || target_count > design.max_target_vehicles) {
    *why = fmt::format("{} target-lane vehicles near the merger (want {}..{})", target_count,
                       design.min_target_vehicles, design.max_target_vehicles);
    return false;
  }
  if (design.passing_key >= 0) {
    int key_uid = -1;
    int seen = 0;
    for (const Agent& a : agents) {
      if (a.key && !a.merger && seen++ == design.passing_key) key_uid = a.uid;
    }
    const Truth* tr = key_uid >= 0 ? at_frame(agents[key_uid], fa) : nullptr;
    if (tr == nullptr || tr->s > m_arrival->s - 10.0 || tr->v < 25.0 || tr->v > 27.0) {
      *why = "the passing vehicle is not behind the merger at ~26 m/s at the start";
      return false;
    }
    summary.passing_vehicle_speed = tr->v;
    const Truth* later = at_frame(merger, fa + static_cast<int>(10.0 / dt));
    if (later == nullptr || std::abs(later->v - m_arrival->v) > 0.6) {
      *why = "the merger does not keep its speed";
      return false;
    }
  }
  summary.min_box_separation = sim.min_separation();

  TrackWriterParams writer;
  writer.recording_id = spec.recording_id;
  writer.frame_rate = params.frame_rate;
  writer.duration = params.duration;
  writer.jitter_sd = params.jitter_sd;
  writer.heading_jitter_sd = params.heading_jitter_sd;
  WrittenTracks written = WriteTracks(location, agents, writer, rng);
  summary.min_output_separation = written.min_output_separation;
  const std::vector<int>& track_of = written.track_of;
  const int num_tracks = static_cast<int>(written.frames.size());
  out->recording = std::move(written.recording);
  out->ego_track_id = track_of[merger.uid];
  out->start_frame = fa;
  out->duration_s = params.scenario_duration;
  out->target_lanelet_id =
      location.LaneletAtStation(Corridor::kRightMain, lp.accel_start + 1.0).id;
  summary.num_tracks = num_tracks;
  summary.merger_track_id = out->ego_track_id;
  out->lane_changes = sim.lane_changes();
  for (std::size_t i = 0; i < out->lane_changes.size(); ++i) {
    LaneChangeRecord& record = out->lane_changes[i];
    const int uid = sim.lc_agent()[i];
    const int track = track_of[uid];
    const int start_frame = static_cast<int>(std::llround(record.start_time / dt));
    if (track >= 0 && start_frame >= written.frames[track].first &&
        start_frame <= written.frames[track].second) {
      record.track_id = track;
    }
  }
  out->summary = summary;
  out->merger_uid = merger.uid;
  out->agents = std::move(agents);
  return true;
}

GeneratedRecording GenerateRecording(const SyntheticLocation& location,
                                     const SyntheticScenario& spec, const GeneratorParams& params) {
  std::string reasons;
  for (int attempt = 0; attempt < params.max_attempts; ++attempt) {
    std::mt19937_64 rng = AttemptGenerator(params.seed, spec.recording_id, attempt);
    GeneratedRecording out;
    std::string why;
    if (SimulateAttempt(location, spec, params, rng, &out, &why)) {
      out.summary.attempt = attempt;
      return out;
    }
    if (params.verbose) {
      fmt::print(stderr, "recording {} attempt {} rejected: {}\n", spec.recording_id, attempt,
                 why);
    }
    if (attempt < 5) reasons += "\n  attempt " + std::to_string(attempt) + ": " + why;
  }
  throw GenerationError(fmt::format("synthetic recording {} ({}): no attempt of {} met the "
                                    "scenario's criteria; first reasons:{}",
                                    spec.recording_id, spec.name, params.max_attempts, reasons));
}

std::string ScenarioYaml(const SyntheticLocation& location, const SyntheticScenario& spec,
                         const GeneratedRecording& generated, const std::string& dataset_dir) {
  const mining::MinerMap miner_map(LoadedRoadOf(location));
  const mining::RecordingMergeResult mined = mining::MineRecording(generated.recording, miner_map);
  const mining::MergeRecord* merge = nullptr;
  for (const mining::MergeRecord& m : mined.merges) {
    if (m.ego_track_id == generated.ego_track_id) merge = &m;
  }
  if (merge == nullptr) {
    throw GenerationError(fmt::format("recording {} ({}): the merge miner does not find the "
                                      "merger's (track {}) merge",
                                      spec.recording_id, spec.name, generated.ego_track_id));
  }
  std::string comment =
      "# Generated by generate_synthetic_exid (scenarios/synthetic/paper_scenarios.h); do not "
      "edit.\n"
      "# Its fields are what mine_merges finds for the scripted merger.\n";
  std::string text = generated.summary.Describe();
  // Wrap the summary into comment lines of at most ~96 characters.
  std::size_t line_size = 1;  // the current line's, "#" included
  comment += '#';
  std::istringstream words(text);
  std::string word;
  while (words >> word) {
    if (line_size + 1 + word.size() > 96) {
      comment += "\n#";
      line_size = 1;
    }
    comment += ' ';
    comment += word;
    line_size += 1 + word.size();
  }
  comment += '\n';
  return comment + mining::MergeScenarioYaml(*merge, spec.name, spec.description, dataset_dir);
}

}  // namespace merge::synthetic
