#include "scenarios/synthetic/track_writer.h"

#include <fmt/format.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "models/collision.h"
#include "utilities/sampling.h"
#include "utilities/yaml_fields.h"

namespace merge::synthetic {

using sampling::Normal;
using sampling::kPi;
namespace {

// Rauch-Tung-Striebel smoother with a constant-acceleration (white jerk) model for one axis of a
// track sampled every dt; measurement variance r [m^2], jerk spectral density q [m^2/s^5].
std::vector<double> RtsSmooth(const std::vector<double>& z, double dt, double r, double q) {
  const std::size_t n = z.size();
  using M3 = Eigen::Matrix3d;
  using V3 = Eigen::Vector3d;
  M3 F;
  F << 1, dt, 0.5 * dt * dt, 0, 1, dt, 0, 0, 1;
  M3 Q;
  const double d2 = dt * dt, d3 = d2 * dt, d4 = d3 * dt, d5 = d4 * dt;
  Q << d5 / 20, d4 / 8, d3 / 6, d4 / 8, d3 / 3, d2 / 2, d3 / 6, d2 / 2, dt;
  Q *= q;
  std::vector<V3> xf(n), xp(n);
  std::vector<M3> Pf(n), Pp(n);
  V3 x(z[0], n > 1 ? (z[1] - z[0]) / dt : 0.0, 0.0);
  M3 P = M3::Zero();
  P.diagonal() << r, 4.0, 4.0;
  for (std::size_t k = 0; k < n; ++k) {
    if (k > 0) {
      x = F * x;
      P = F * P * F.transpose() + Q;
    }
    xp[k] = x;
    Pp[k] = P;
    const double innovation = z[k] - x(0);
    const double s = P(0, 0) + r;
    const V3 gain = P.col(0) / s;
    x += gain * innovation;
    P -= gain * P.row(0);
    xf[k] = x;
    Pf[k] = P;
  }
  std::vector<double> out(n);
  V3 xs = xf[n - 1];
  out[n - 1] = xs(0);
  for (std::size_t k = n - 1; k-- > 0;) {
    const M3 C = Pf[k] * F.transpose() * Pp[k + 1].inverse();
    xs = xf[k] + C * (xs - xp[k + 1]);
    out[k] = xs(0);
  }
  return out;
}

// Rounds to `decimals` decimal places; dividing by the power of ten (not multiplying by its
// inverse) gives the double nearest to the decimal, whose shortest text has at most `decimals`
// decimals.
double RoundTo(double value, int decimals) {
  const double scale = std::pow(10.0, decimals);
  return std::isfinite(value) ? std::round(value * scale) / scale : value;
}

// Central differences (one-sided at the ends).
std::vector<double> Differentiate(const std::vector<double>& x, double dt) {
  const std::size_t n = x.size();
  std::vector<double> d(n, 0.0);
  if (n < 2) return d;
  d[0] = (x[1] - x[0]) / dt;
  d[n - 1] = (x[n - 1] - x[n - 2]) / dt;
  for (std::size_t k = 1; k + 1 < n; ++k) d[k] = (x[k + 1] - x[k - 1]) / (2.0 * dt);
  return d;
}

// Centred moving average over [k - half, k + half], truncated at the ends of the track.
std::vector<double> CentredMovingAverage(const std::vector<double>& x, int half) {
  const int n = static_cast<int>(x.size());
  std::vector<double> out(x.size());
  for (int k = 0; k < n; ++k) {
    const int lo = std::max(0, k - half), hi = std::min(n - 1, k + half);
    double sum = 0.0;
    for (int j = lo; j <= hi; ++j) sum += x[j];
    out[k] = sum / (hi - lo + 1);
  }
  return out;
}

std::optional<Corridor> NeighbourCorridor(const SyntheticLocation& loc, Corridor c, Side side,
                                          double s) {
  const LocationParams& p = loc.params();
  const bool three = loc.Has(Corridor::kMiddleMain);
  switch (c) {
    case Corridor::kLeftMain:
      if (side == Side::kRight) return three ? Corridor::kMiddleMain : Corridor::kRightMain;
      return std::nullopt;
    case Corridor::kMiddleMain:
      return side == Side::kRight ? Corridor::kRightMain : Corridor::kLeftMain;
    case Corridor::kRightMain:
      if (side == Side::kLeft) return three ? Corridor::kMiddleMain : Corridor::kLeftMain;
      if (s >= p.accel_start && s <= p.taper_end) return Corridor::kMerge;
      if (p.has_exit() && s >= p.exit_start && s <= p.exit_diverge()) return Corridor::kExit;
      return std::nullopt;
    case Corridor::kMerge:
      if (side == Side::kLeft && s >= p.accel_start) return Corridor::kRightMain;
      return std::nullopt;
    case Corridor::kExit:
      if (side == Side::kLeft && s <= p.exit_diverge()) return Corridor::kRightMain;
      return std::nullopt;
    default:
      return std::nullopt;
  }
}

// Everything computed for one row before the neighbour relations are known.
struct RowData {
  int frame = 0;
  double x = 0, y = 0, heading = 0, vx = 0, vy = 0, ax = 0, ay = 0;
  double lon_v = 0, lat_v = 0, lon_a = 0, lat_a = 0, traveled = 0;
  double s = 0, d = 0;  // truth station / offset (longitudinal ordering)
  Corridor corridor = Corridor::kRightMain;
  std::int64_t lanelet = 0;
  double lat_offset = 0, lane_width = 0, lon_pos = 0, lanelet_length = 0;
  int lane_change = 0;
  double lead_dhw = std::numeric_limits<double>::quiet_NaN();
  double lead_dv = std::numeric_limits<double>::quiet_NaN();
  double lead_thw = std::numeric_limits<double>::quiet_NaN();
  double lead_ttc = std::numeric_limits<double>::quiet_NaN();
  int lead = -1, rear = -1, left_lead = -1, left_rear = -1, right_lead = -1, right_rear = -1;
  std::vector<int> left_alongside, right_alongside;
};

struct TrackData {
  int track_id = -1;
  int uid = -1;
  double length = 0, width = 0;
  bool truck = false;
  std::vector<RowData> rows;
};

}  // namespace

WrittenTracks WriteTracks(const SyntheticLocation& location, const std::vector<Agent>& agents,
                          const TrackWriterParams& params, std::mt19937_64& rng) {
  const LocationParams& lp = location.params();
  const double dt = 1.0 / params.frame_rate;
  // ---- Tracks: jitter, smoothing, differentiation, lanelet columns --------------------------
  // First and one-past-last visible log entry of each agent.
  std::vector<std::pair<std::size_t, std::size_t>> visible_range(agents.size(), {0, 0});
  std::vector<int> order;
  for (const Agent& a : agents) {
    std::size_t first = a.log.size(), last = 0, count = 0;
    for (std::size_t k = 0; k < a.log.size(); ++k) {
      if (!a.log[k].visible) continue;
      first = std::min(first, k);
      last = k + 1;
      ++count;
    }
    if (count >= 13) {
      if (count != last - first) {
        throw GenerationError(
            fmt::format("synthetic recording {}: vehicle {} leaves and "
                        "re-enters the recorded area",
                        params.recording_id, a.uid));
      }
      visible_range[a.uid] = {first, last};
      order.push_back(a.uid);
    }
  }
  std::sort(order.begin(), order.end(), [&](int x, int y) {
    const int fx = agents[x].log[visible_range[x].first].frame;
    const int fy = agents[y].log[visible_range[y].first].frame;
    return fx != fy ? fx < fy : x < y;
  });
  std::vector<int> track_of(agents.size(), -1);
  std::vector<TrackData> tracks;
  for (int uid : order) {
    const Agent& a = agents[uid];
    for (std::size_t k = 1; k < a.log.size(); ++k) {
      if (a.log[k].frame != a.log[k - 1].frame + 1) {
        throw GenerationError(fmt::format("synthetic recording {}: vehicle {} has a gap in its "
                                          "log", params.recording_id, uid));
      }
    }
    TrackData td;
    td.track_id = static_cast<int>(tracks.size());
    td.uid = uid;
    td.length = a.length;
    td.width = a.width;
    td.truck = a.truck;
    track_of[uid] = td.track_id;
    const std::size_t n = a.log.size();
    std::vector<double> tx(n), ty(n), mx(n), my(n), yaw(n);
    for (std::size_t k = 0; k < n; ++k) {
      tx[k] = a.log[k].x;
      ty[k] = a.log[k].y;
      mx[k] = tx[k] + Normal(rng, 0.0, params.jitter_sd);
      my[k] = ty[k] + Normal(rng, 0.0, params.jitter_sd);
    }
    // The true heading from the true motion; a standing vehicle keeps the heading it had (or,
    // standing from the start, the one it will have), as a tracker holds it.
    std::vector<double> motion(n, std::numeric_limits<double>::quiet_NaN());
    for (std::size_t k = 0; k < n; ++k) {
      const std::size_t k0 = k == 0 ? 0 : k - 1, k1 = std::min(n - 1, k + 1);
      if (std::hypot(ty[k1] - ty[k0], tx[k1] - tx[k0]) > 1e-3) {
        motion[k] = std::atan2(ty[k1] - ty[k0], tx[k1] - tx[k0]);
      }
    }
    for (std::size_t k = 1; k < n; ++k) {
      if (std::isnan(motion[k])) motion[k] = motion[k - 1];
    }
    for (std::size_t k = n - 1; k-- > 0;) {
      if (std::isnan(motion[k])) motion[k] = motion[k + 1];
    }
    for (std::size_t k = 0; k < n; ++k) {
      yaw[k] = (std::isnan(motion[k]) ? 0.0 : motion[k]) +
               Normal(rng, 0.0, params.heading_jitter_sd);
    }
    const double r = params.jitter_sd * params.jitter_sd;
    const std::vector<double> xs = RtsSmooth(mx, dt, r, 0.5);
    const std::vector<double> ys = RtsSmooth(my, dt, r, 0.5);
    const std::vector<double> vx = Differentiate(xs, dt), vy = Differentiate(ys, dt);
    const std::vector<double> ax = Differentiate(vx, dt), ay = Differentiate(vy, dt);
    // Unwrapped before averaging, so that a heading near +-pi averages to itself (a no-op for
    // headings that never wrap, as at the paper location).
    for (std::size_t k = 1; k < n; ++k) {
      const double step = yaw[k] - yaw[k - 1];
      if (std::abs(step) > kPi) yaw[k] -= 2.0 * kPi * std::round(step / (2.0 * kPi));
    }
    const std::vector<double> heading = CentredMovingAverage(yaw, 8);
    std::vector<double> hint_p(kNumCorridors, -1.0);
    double traveled = 0.0;
    Corridor previous = Corridor::kRightMain;
    for (std::size_t k = visible_range[uid].first; k < visible_range[uid].second; ++k) {
      RowData row;
      row.frame = a.log[k].frame;
      row.x = xs[k];
      row.y = ys[k];
      row.heading = std::fmod(heading[k] + 4.0 * kPi, 2.0 * kPi);
      row.vx = vx[k];
      row.vy = vy[k];
      row.ax = ax[k];
      row.ay = ay[k];
      const double c = std::cos(heading[k]), sn = std::sin(heading[k]);
      row.lon_v = vx[k] * c + vy[k] * sn;
      row.lat_v = -vx[k] * sn + vy[k] * c;
      row.lon_a = ax[k] * c + ay[k] * sn;
      row.lat_a = -ax[k] * sn + ay[k] * c;
      if (k > visible_range[uid].first)
        traveled += std::hypot(xs[k] - xs[k - 1], ys[k] - ys[k - 1]);
      row.traveled = traveled;
      row.s = a.log[k].s;
      row.d = a.log[k].d;
      // The lanelet holding the (smoothed) centre, among the corridors the vehicle is in.
      std::vector<Corridor> candidates{a.log[k].lane};
      if (a.log[k].in_lc) candidates = {a.log[k].lc_from, a.log[k].lc_to};
      const Vec2 xy(row.x, row.y);
      double best_excess = kInf;
      for (Corridor cand : candidates) {
        const Lane& lane = location.lane(cand);
        double& hint = hint_p[CorridorIndex(cand)];
        const LanePoint lp_point = hint < 0 ? lane.Project(xy) : lane.ProjectNear(xy, hint);
        hint = lp_point.p;
        const double width = lane.Width(lp_point.p);
        const double excess = std::abs(lp_point.d) - 0.5 * width;
        if (excess < best_excess) {
          best_excess = excess;
          const LaneletSpan& span = lane.SpanAt(lp_point.p);
          row.corridor = cand;
          row.lanelet = span.lanelet_id;
          row.lat_offset = lp_point.d;
          row.lane_width = width;
          row.lon_pos = lp_point.p - span.from_p;
          row.lanelet_length = span.to_p - span.from_p;
        }
      }
      if (best_excess > 0.05) {
        throw GenerationError(fmt::format(
            "synthetic recording {}: track {} at frame {} is {:.2f} m outside its lanelets",
            params.recording_id, td.track_id, row.frame, best_excess));
      }
      row.lane_change = (k > visible_range[uid].first && row.corridor != previous) ? 1 : 0;
      previous = row.corridor;
      td.rows.push_back(std::move(row));
    }
    tracks.push_back(std::move(td));
  }

  // ---- Neighbour relations per frame ---------------------------------------------------------
  const int num_frames = static_cast<int>(std::llround(params.duration * params.frame_rate));
  std::vector<std::vector<std::pair<int, int>>> by_frame(num_frames);  // (track, row)
  for (const TrackData& td : tracks) {
    for (std::size_t k = 0; k < td.rows.size(); ++k) {
      if (td.rows[k].frame < 0 || td.rows[k].frame >= num_frames) {
        throw GenerationError(fmt::format("synthetic recording {}: track {} has frame {} outside "
                                          "the recording's {} frames",
                                          params.recording_id, td.track_id, td.rows[k].frame,
                                          num_frames));
      }
      by_frame[td.rows[k].frame].emplace_back(td.track_id, static_cast<int>(k));
    }
  }
  double min_output_separation = kInf;
  for (int f = 0; f < num_frames; ++f) {
    auto& present = by_frame[f];
    for (auto& [ti, ri] : present) {
      RowData& me = tracks[ti].rows[ri];
      const double g = 1.0 - location.ReferenceCurvature(me.s) * me.d;
      // Same lane: lead / rear.
      double best_ahead = kInf, best_behind = kInf;
      for (const auto& [tj, rj] : present) {
        if (tj == ti) continue;
        const RowData& o = tracks[tj].rows[rj];
        const double half = 0.5 * (tracks[ti].length + tracks[tj].length);
        const double gap_centre = (o.s - me.s) * g;
        if (o.corridor == me.corridor) {
          if (gap_centre > 0 && gap_centre < best_ahead) {
            best_ahead = gap_centre;
            me.lead = tj;
            me.lead_dhw = gap_centre - half;
            me.lead_dv = me.lon_v - o.lon_v;
          } else if (gap_centre <= 0 && -gap_centre < best_behind) {
            best_behind = -gap_centre;
            me.rear = tj;
          }
        }
      }
      if (me.lead >= 0) {
        me.lead_thw = me.lon_v > 0.1 ? me.lead_dhw / me.lon_v
                                     : std::numeric_limits<double>::quiet_NaN();
        me.lead_ttc = me.lead_dv > 0.0 ? me.lead_dhw / me.lead_dv
                                       : std::numeric_limits<double>::quiet_NaN();
      }
      for (Side side : {Side::kLeft, Side::kRight}) {
        const std::optional<Corridor> nb = NeighbourCorridor(location, me.corridor, side, me.s);
        if (!nb) continue;
        int lead = -1, rear = -1;
        double la = kInf, lb = kInf;
        std::vector<int> alongside;
        for (const auto& [tj, rj] : present) {
          if (tj == ti) continue;
          const RowData& o = tracks[tj].rows[rj];
          if (o.corridor != *nb) continue;
          const double half = 0.5 * (tracks[ti].length + tracks[tj].length);
          const double gap_centre = (o.s - me.s) * g;
          if (std::abs(gap_centre) < half) {
            alongside.push_back(tj);
          } else if (gap_centre > 0 && gap_centre < la) {
            la = gap_centre;
            lead = tj;
          } else if (gap_centre < 0 && -gap_centre < lb) {
            lb = -gap_centre;
            rear = tj;
          }
        }
        std::sort(alongside.begin(), alongside.end());
        if (side == Side::kLeft) {
          me.left_lead = lead;
          me.left_rear = rear;
          me.left_alongside = alongside;
        } else {
          me.right_lead = lead;
          me.right_rear = rear;
          me.right_alongside = alongside;
        }
      }
    }
    // No two written boxes may overlap.
    for (std::size_t i = 0; i < present.size(); ++i) {
      const TrackData& ta = tracks[present[i].first];
      const RowData& a = ta.rows[present[i].second];
      const OrientedBox ba{Vec2(a.x, a.y), a.heading, ta.length, ta.width};
      for (std::size_t j = i + 1; j < present.size(); ++j) {
        const TrackData& tb = tracks[present[j].first];
        const RowData& b = tb.rows[present[j].second];
        if (std::abs(a.s - b.s) > 30.0) continue;
        const OrientedBox bb{Vec2(b.x, b.y), b.heading, tb.length, tb.width};
        min_output_separation = std::min(min_output_separation, BoxSeparation(ba, bb));
        if (BoxesOverlap(ba, bb)) {
          throw GenerationError(fmt::format(
              "synthetic recording {}: written boxes of tracks {} and {} overlap at frame {}",
              params.recording_id, ta.track_id, tb.track_id, f));
        }
      }
    }
  }
  // ---- Assemble the Recording ----------------------------------------------------------------
  RecordingMeta meta;
  meta.recording_id = params.recording_id;
  meta.location_id = lp.location_id;
  meta.frame_rate = params.frame_rate;
  meta.speed_limit = lp.speed_limit_kmh / 3.6;
  static const char* kWeekdays[] = {"monday", "tuesday", "wednesday", "thursday", "friday"};
  meta.weekday = kWeekdays[params.recording_id % 5];
  meta.start_time = std::to_string(8 + params.recording_id % 9);
  meta.duration = params.duration;
  meta.num_tracks = static_cast<int>(tracks.size());
  meta.num_vehicles = meta.num_tracks;
  meta.num_vrus = 0;
  const auto [lat, lon] = LocalToLatLon(location.ReferencePoint(0.5 * lp.road_length),
                                        lp.utm_origin);
  meta.lat_location = std::round(lat * 1e6) / 1e6;
  meta.lon_location = std::round(lon * 1e6) / 1e6;
  meta.x_utm_origin = lp.utm_origin.x;
  meta.y_utm_origin = lp.utm_origin.y;
  meta.ortho_px_to_meter = 0.0499967249445942;
  std::vector<TrackMeta> track_metas;
  TrackColumns columns;
  std::size_t total_rows = 0;
  for (const TrackData& td : tracks) total_rows += td.rows.size();
  columns.Reserve(total_rows);
  for (const TrackData& td : tracks) {
    TrackMeta tm;
    tm.track_id = td.track_id;
    tm.initial_frame = td.rows.front().frame;
    tm.final_frame = td.rows.back().frame;
    tm.num_frames = static_cast<int>(td.rows.size());
    tm.width = std::round(td.width * 1000.0) / 1000.0;
    tm.length = std::round(td.length * 1000.0) / 1000.0;
    tm.class_name = td.truck ? "truck" : "car";
    track_metas.push_back(tm);
    for (std::size_t k = 0; k < td.rows.size(); ++k) {
      RowData r = td.rows[k];
      // The dataset's precision: 1e-4 in every unit (m, m/s, m/s^2, s, deg).
      for (double* v : {&r.x, &r.y, &r.vx, &r.vy, &r.ax, &r.ay, &r.lon_v, &r.lat_v, &r.lon_a,
                        &r.lat_a, &r.traveled, &r.lat_offset, &r.lane_width, &r.lon_pos,
                        &r.lanelet_length, &r.lead_dhw, &r.lead_dv, &r.lead_thw, &r.lead_ttc}) {
        *v = RoundTo(*v, 4);
      }
      r.heading = yaml::DegreesToRadians(RoundTo(r.heading / yaml::kRadiansPerDegree, 4));
      if (r.heading >= 2.0 * kPi) r.heading = 0.0;
      TrackRow row;
      row.track_id = td.track_id;
      row.frame = r.frame;
      row.track_lifetime = static_cast<int>(k);
      row.x_center = r.x;
      row.y_center = r.y;
      row.heading = r.heading;
      row.width = tm.width;
      row.length = tm.length;
      row.x_velocity = r.vx;
      row.y_velocity = r.vy;
      row.x_acceleration = r.ax;
      row.y_acceleration = r.ay;
      row.lon_velocity = r.lon_v;
      row.lat_velocity = r.lat_v;
      row.lon_acceleration = r.lon_a;
      row.lat_acceleration = r.lat_a;
      row.traveled_distance = r.traveled;
      row.lat_lane_center_offset = std::span<const double>(&r.lat_offset, 1);
      row.lane_width = std::span<const double>(&r.lane_width, 1);
      row.lanelet_id = std::span<const std::int64_t>(&r.lanelet, 1);
      row.lane_change = r.lane_change;
      row.lon_lanelet_pos = std::span<const double>(&r.lon_pos, 1);
      row.lanelet_length = std::span<const double>(&r.lanelet_length, 1);
      row.lead_dhw = r.lead_dhw;
      row.lead_dv = r.lead_dv;
      row.lead_thw = r.lead_thw;
      row.lead_ttc = r.lead_ttc;
      row.lead_id = r.lead;
      row.rear_id = r.rear;
      row.left_lead_id = r.left_lead;
      row.left_rear_id = r.left_rear;
      row.left_alongside_id = r.left_alongside;
      row.right_lead_id = r.right_lead;
      row.right_rear_id = r.right_rear;
      row.right_alongside_id = r.right_alongside;
      columns.AppendRow(row);
    }
  }
  WrittenTracks written;
  written.recording = Recording(meta, std::move(track_metas), std::move(columns), false);
  written.track_of = std::move(track_of);
  written.min_output_separation = min_output_separation;
  for (const TrackData& td : tracks) {
    written.frames.emplace_back(td.rows.front().frame, td.rows.back().frame);
  }
  return written;
}

}  // namespace merge::synthetic
