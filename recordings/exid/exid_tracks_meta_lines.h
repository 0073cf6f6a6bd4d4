#pragma once
// What the ExiD reader's files share (internal to recordings/exid/): tracksMeta with the line of
// every entry, which the tracks parser cross-checks against.

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include "recordings/recording.h"

namespace merge::exid_internal {

struct TracksMetaWithLines {
  std::vector<TrackMeta> tracks;  // sorted by id
  std::vector<std::size_t> lines;  // line of each entry of `tracks`
};

/// Parses XX_tracksMeta.csv (sorted by track id; a repeated id is an error naming both lines).
TracksMetaWithLines ParseTracksMetaWithLines(std::string_view text, const std::string& file_name,
                                             int expected_recording_id);

}  // namespace merge::exid_internal
