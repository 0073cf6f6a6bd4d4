// merge_map_info: summary of a lanelet2 map as merge-bench sees it, for researchers checking their
// own maps (ExiD's maps/lanelet2/<loc>_<name>/location<loc>.osm or any lanelet2 OSM file).
//
//   merge_map_info MAP.osm --utm-origin X Y [--csv]
//
// Prints per lane its index, lanelets, length, mean width and whether it ends; then one row per
// neighbour interval (lane, side, neighbor, from_m, to_m, change_allowed; positions along the
// lane). With --csv: the lane table as CSV, a blank line, then the neighbour table, each with a
// header. Exits non-zero with the error message on bad input.

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "recordings/lanelet2/road_builder.h"

namespace {

// Mean of w(p) over the lane (trapezoid rule, about every 0.5 m) [m].
double MeanWidth(const merge::Lane& lane) {
  const int steps = std::max(1, static_cast<int>(std::ceil(lane.length() / 0.5)));
  double sum = 0.0;
  for (int k = 0; k <= steps; ++k) {
    const double weight = (k == 0 || k == steps) ? 0.5 : 1.0;
    sum += weight * lane.Width(lane.length() * k / steps);
  }
  return sum / steps;
}

std::string LaneletList(const merge::Lane& lane, const char* separator) {
  std::string text;
  for (const merge::LaneletSpan& span : lane.lanelets()) {
    if (!text.empty()) text += separator;
    text += std::to_string(span.lanelet_id);
  }
  return text;
}

const char* Bool(bool value) { return value ? "true" : "false"; }

void PrintCsv(const merge::Road& road) {
  fmt::print("lane,lanelets,length_m,mean_width_m,ends\n");
  for (const merge::Lane& lane : road.lanes()) {
    fmt::print("{},{},{:.3f},{:.3f},{}\n", lane.index(), LaneletList(lane, ";"), lane.length(),
               MeanWidth(lane), Bool(road.attributes(lane.index()).ends));
  }
  fmt::print("\nlane,side,neighbor,from_m,to_m,change_allowed\n");
  for (const merge::Lane& lane : road.lanes()) {
    for (const merge::NeighborInterval& interval : road.neighbors(lane.index())) {
      fmt::print("{},{},{},{:.3f},{:.3f},{}\n", lane.index(), merge::ToString(interval.side),
                 interval.neighbor, interval.from_p, interval.to_p,
                 Bool(interval.change_allowed));
    }
  }
}

void PrintTable(const merge::LoadedRoad& loaded) {
  const merge::Road& road = loaded.road;
  fmt::print("{}: {} lanelets, {} lanes\n\n", loaded.map.source, loaded.map.lanelets.size(),
             road.num_lanes());
  fmt::print("{:>4}  {:>10}  {:>12}  {:>4}  {}\n", "lane", "length_m", "mean_width_m", "ends",
             "lanelets");
  for (const merge::Lane& lane : road.lanes()) {
    fmt::print("{:>4}  {:>10.3f}  {:>12.3f}  {:>4}  {}\n", lane.index(), lane.length(),
               MeanWidth(lane), road.attributes(lane.index()).ends ? "yes" : "no",
               LaneletList(lane, " "));
  }
  fmt::print("\n{:>4}  {:>5}  {:>8}  {:>10}  {:>10}  {}\n", "lane", "side", "neighbor", "from_m",
             "to_m", "change_allowed");
  for (const merge::Lane& lane : road.lanes()) {
    for (const merge::NeighborInterval& interval : road.neighbors(lane.index())) {
      fmt::print("{:>4}  {:>5}  {:>8}  {:>10.3f}  {:>10.3f}  {}\n", lane.index(),
                 merge::ToString(interval.side), interval.neighbor, interval.from_p,
                 interval.to_p, interval.change_allowed ? "yes" : "no");
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Summarise a lanelet2 map (ExiD format) as merge-bench's lanes and neighbours"};
  std::string map_path;
  std::vector<double> utm_origin;
  bool csv = false;
  app.add_option("map", map_path, "lanelet2 OSM file, e.g. maps/lanelet2/.../location1.osm")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--utm-origin", utm_origin,
                 "the recording's xUtmOrigin yUtmOrigin (UTM zone 32N) [m], from recordingMeta")
      ->required()
      ->expected(2);
  app.add_flag("--csv", csv, "print CSV: lane table, blank line, neighbour table");
  CLI11_PARSE(app, argc, argv);

  try {
    const merge::LoadedRoad loaded = merge::LoadRoad(map_path, utm_origin[0], utm_origin[1]);
    if (csv) {
      PrintCsv(loaded.road);
    } else {
      PrintTable(loaded);
    }
  } catch (const std::exception& error) {
    std::fprintf(stderr, "merge_map_info: %s\n", error.what());
    return 1;
  }
  return 0;
}
