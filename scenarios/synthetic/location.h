#pragma once
// A synthetic highway entry written as a lanelet2 OSM map the way ExiD ships its maps.
//
// All stations s run along the reference line (the right edge of the right main lane, in driving
// direction); lateral offsets d are taken from it, left positive:
//   num_main_lanes (2 or 3) main lanes of lane_width over s in [0, road_length]; a hard shoulder
//   (emergency_lane) to their right upstream of the ramp's gore nose and downstream of the taper;
//   an on-ramp joining from the right (a quintic S-curve from d = -ramp_offset at ramp_start to the
//   acceleration lane at accel_start: ramp_offset and the ramp's length set the joining angle); a
//   parallel acceleration lane over [accel_start, taper_start] whose left bound is the dashed
//   right bound of the right main lane; a linear taper to zero width over [taper_start,
//   taper_end] (the lane ends there, no successor). Optionally an exit downstream (weaving when
//   close): a deceleration lane opening linearly over [exit_start, exit_start + exit_taper],
//   parallel for exit_parallel, then an exit ramp curving away to the right (quintic, to
//   d = -exit_offset over exit_ramp_length); its lanelets are tagged offramp. The reference line
//   has one curve of signed radius curve_radius (left positive, negative = right, infinite =
//   straight) with clothoid transitions over [curve_in, curve_full] and [curve_out, curve_end].

#include <cstdint>
#include <filesystem>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "models/lane.h"
#include "recordings/lanelet2/lanelet2_map.h"
#include "recordings/lanelet2/road_builder.h"

namespace merge::synthetic {

/// Geometry of a synthetic location. Lengths [m], angles [rad]. The defaults are the paper's
/// location 7 (the shipped data/exid_synthetic map).
struct LocationParams {
  int location_id = 7;
  std::string location_name = "synthetic_onramp";
  UtmOrigin utm_origin{300000.0, 5630000.0};  ///< xUtmOrigin / yUtmOrigin, UTM zone 32N [m]
  Vec2 start_point{60.0, -520.0};             ///< reference line at s = 0, local frame [m]
  double start_heading = 0.30;                ///< reference heading at s = 0, CCW from +x [rad]
  double road_length = 1000.0;                ///< mainline length [m]
  int num_main_lanes = 2;                     ///< 2 or 3
  double lane_width = 3.75;                   ///< main, ramp and acceleration lanes [m]
  double shoulder_width = 2.75;               ///< hard shoulder [m]
  double ramp_start = 50.0;                   ///< station where the ramp enters the map [m]
  double ramp_offset = 45.0;                  ///< lateral distance of the ramp at ramp_start [m]
  double accel_start = 350.0;                 ///< station where the acceleration lane begins [m]
  double taper_start = 600.0;                 ///< end of the parallel part (250 m) [m]
  double taper_end = 660.0;                   ///< end of the 60 m taper, width 0 [m]
  /// Signed radius of the curve over the merge zone: > 0 left, < 0 right, infinite straight [m].
  double curve_radius = 1200.0;
  double curve_in = 220.0;                    ///< clothoid entry begins [m]
  double curve_full = 280.0;                  ///< full curvature from here [m]
  double curve_out = 720.0;                   ///< clothoid exit begins [m]
  double curve_end = 780.0;                   ///< straight again from here [m]
  /// Exit: the deceleration lane starts opening here; 0 = no exit [m].
  double exit_start = 0.0;
  double exit_taper = 60.0;                   ///< opening taper of the deceleration lane [m]
  double exit_parallel = 120.0;               ///< parallel deceleration lane [m]
  double exit_ramp_length = 160.0;            ///< the exit ramp curving away [m]
  double exit_offset = 30.0;                  ///< lateral distance the exit ramp reaches [m]
  double node_spacing = 10.0;                 ///< target distance of boundary nodes [m]
  double speed_limit_kmh = 120.0;             ///< speed_limit tag of every lanelet [km/h]

  bool has_exit() const { return exit_start > 0.0; }
  /// Where the exit ramp leaves the mainline (end of the parallel deceleration lane) [m].
  double exit_diverge() const { return exit_start + exit_taper + exit_parallel; }
  double exit_end() const { return exit_diverge() + exit_ramp_length; }
};

/// The lanes of a location as the generator's traffic sees them. The first five are those of the
/// paper's location (their numbering is kept); kMiddleMain exists with three main lanes, kExit
/// with an exit. kLeftMain is always the leftmost lane.
enum class Corridor { kLeftMain = 0, kRightMain = 1, kMerge = 2, kShoulderUp = 3,
                      kShoulderDown = 4, kMiddleMain = 5, kExit = 6 };
inline constexpr int kNumCorridors = 7;
inline int CorridorIndex(Corridor c) { return static_cast<int>(c); }

struct SynthNode {
  std::int64_t id = 0;
  Vec2 xy = Vec2::Zero();  ///< local frame [m]
};

struct SynthWay {
  std::int64_t id = 0;
  std::vector<std::int64_t> node_ids;
  std::string type;     ///< line_thin, road_border, virtual
  std::string subtype;  ///< solid, dashed (empty for road_border / virtual)
};

struct SynthLanelet {
  std::int64_t id = 0;
  std::int64_t left_way = 0;
  std::int64_t right_way = 0;
  Corridor corridor = Corridor::kRightMain;
  std::string subtype = "highway";  ///< highway or emergency_lane
  bool onramp = false;              ///< tagged onramp=yes (ramp and acceleration lane)
  double from_s = 0.0;              ///< station range of the lanelet [m]
  double to_s = 0.0;
  bool offramp = false;             ///< tagged offramp=yes (deceleration lane and exit ramp)
};

class SyntheticLocation {
 public:
  /// Throws std::invalid_argument for inconsistent parameters.
  explicit SyntheticLocation(const LocationParams& params = LocationParams());

  const LocationParams& params() const { return params_; }

  // Reference line (defined for every s, extended straight before 0 and after road_length).
  double ReferenceHeading(double s) const;    ///< [rad]
  double ReferenceCurvature(double s) const;  ///< [1/m], left positive
  Vec2 ReferencePoint(double s) const;        ///< local frame [m]
  /// R(s) + d N(s) with N the left normal [m].
  Vec2 ToGlobal(double s, double d) const;

  /// Whether the location has the corridor (kMiddleMain: three lanes; kExit: an exit).
  bool Has(Corridor corridor) const;
  /// The main lanes from right to left (kRightMain, [kMiddleMain,] kLeftMain).
  const std::vector<Corridor>& main_lanes() const { return main_lanes_; }
  /// The corridors traffic drives on: the main lanes, kMerge and (with an exit) kExit.
  const std::vector<Corridor>& drive_corridors() const { return drive_corridors_; }

  // Corridors in station coordinates: centre offset c(s), its slope dc/ds and the full width.
  double CentreOffset(Corridor corridor, double s) const;
  double CentreSlope(Corridor corridor, double s) const;
  double Width(Corridor corridor, double s) const;
  /// Station interval where the corridor is drivable in the simulation (the main lanes and the
  /// ramp extend virtually beyond the map so that traffic can warm up outside the recording).
  double SimBegin(Corridor corridor) const;
  double SimEnd(Corridor corridor) const;
  /// Station interval covered by the corridor's lanelets (what a drone recording sees).
  double MapBegin(Corridor corridor) const;
  double MapEnd(Corridor corridor) const;
  /// Station where the shoulder upstream ends at the ramp's gore nose.
  double gore_nose() const { return gore_nose_; }

  // lanelet2 content; ids of each element type count up from 1000 independently.
  const std::vector<SynthNode>& nodes() const { return nodes_; }
  const std::vector<SynthWay>& ways() const { return ways_; }
  const std::vector<SynthLanelet>& lanelets() const { return lanelets_; }
  const SynthNode& node(std::int64_t id) const;
  const SynthWay& way(std::int64_t id) const;
  /// Bound points of a lanelet in driving direction, local frame [m].
  std::vector<Vec2> BoundPoints(const SynthLanelet& lanelet, bool left) const;

  /// The merge::Lane of a corridor the location has, built from its lanelet chain exactly as the
  /// map reader's lanes are: the recording's lanelet columns are computed on these. Throws
  /// std::out_of_range for a corridor the location does not have.
  const Lane& lane(Corridor corridor) const;
  /// The lanelet of `corridor` containing station s (clamped to the corridor's map range).
  const SynthLanelet& LaneletAtStation(Corridor corridor, double s) const;

 private:
  void BuildMap();
  std::int64_t AddNode(const Vec2& xy);
  std::int64_t AddWay(const std::vector<std::int64_t>& node_ids, std::string type,
                      std::string subtype);
  double CurveCurvature() const;

  LocationParams params_;
  double gore_nose_ = 0.0;
  std::vector<Corridor> main_lanes_;
  std::vector<Corridor> drive_corridors_;
  // Reference line samples every kReferenceStep from kReferenceFrom.
  std::vector<Vec2> reference_points_;
  std::vector<SynthNode> nodes_;
  std::vector<SynthWay> ways_;
  std::vector<SynthLanelet> lanelets_;
  std::vector<std::optional<Lane>> lanes_;  // index = corridor
};

/// The location's lanelet2 map as OSM XML text: nodes with lat/lon (UTM zone 32N of the local
/// coordinates plus utm_origin, GeographicLib) and an ele tag, ways with type/subtype, lanelet
/// relations with left/right members and tags type, subtype, location, one_way, region,
/// speed_limit (and onramp / offramp).
std::string Lanelet2OsmText(const SyntheticLocation& location);
/// Writes Lanelet2OsmText to `path` (parent folders created). Throws std::runtime_error.
void WriteLanelet2Osm(const SyntheticLocation& location, const std::filesystem::path& path);
/// The location's map read back as the map reader reads the OSM file (Lanelet2OsmText), and its
/// road: what the miner and the simulator see of it.
LoadedRoad LoadedRoadOf(const SyntheticLocation& location);
/// maps/lanelet2/<id>_<name>/location<id>.osm below a dataset root.
std::filesystem::path MapPathIn(const std::filesystem::path& dataset_root,
                                const LocationParams& params);

}  // namespace merge::synthetic
