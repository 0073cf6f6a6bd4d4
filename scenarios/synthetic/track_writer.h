#pragma once
// The drone pipeline of the synthetic ExiD recordings: the simulated vehicles' true trajectories
// get tracking jitter (position and heading), are smoothed by a Rauch-Tung-Striebel smoother with
// a constant-acceleration model, and velocities / accelerations are then derived by central
// differences, as ExiD's pipeline does. Every lanelet column is filled from the map geometry
// (merge::Lane projections of the location), the neighbour columns from the frames' vehicles;
// values are rounded to the dataset's precision. A written box overlapping another one is an
// error.

#include <random>
#include <utility>
#include <vector>

#include "recordings/exid/exid_recording.h"
#include "scenarios/synthetic/location.h"
#include "scenarios/synthetic/traffic_core.h"

namespace merge::synthetic {

struct TrackWriterParams {
  int recording_id = 0;
  double frame_rate = 25.0;          ///< [Hz]
  double duration = 48.0;            ///< recording length [s]
  double jitter_sd = 0.03;           ///< drone tracking position jitter per axis [m]
  double heading_jitter_sd = 0.004;  ///< [rad]
};

struct WrittenTracks {
  Recording recording;
  std::vector<int> track_of;  ///< agent uid -> track id, -1 if not recorded
  std::vector<std::pair<int, int>> frames;  ///< per track: first and last frame
  double min_output_separation = kInf;      ///< over all written frames [m]
};

/// Writes every agent seen on the map for at least 13 frames as a track, ordered by first frame
/// (then uid). Draws the jitter from `rng`. Throws GenerationError for a vehicle that leaves and
/// re-enters the recorded area, a gap in a log, a track outside its lanelets or overlapping
/// written boxes.
WrittenTracks WriteTracks(const SyntheticLocation& location, const std::vector<Agent>& agents,
                          const TrackWriterParams& params, std::mt19937_64& rng);

}  // namespace merge::synthetic
