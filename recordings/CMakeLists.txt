# merge::recordings — the readers and writers of recordings and maps, one folder per format:
#   exid/      the ExiD drone dataset (recordingMeta, tracksMeta, tracks CSVs; the dataset layout)
#   lanelet2/  lanelet2 OSM maps and the road (models/road.h) built from one
# recording.h is what every format's reader produces: tracks in the map's local frame, per-frame
# states, sizes and classes, with the indexes the scenario loader, the miner and the simulator use.
file(GLOB_RECURSE MERGE_RECORDINGS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(merge_recordings ${MERGE_RECORDINGS_SOURCES})
add_library(merge::recordings ALIAS merge_recordings)
# Written recordings and built roads must be the same bytes with every compiler and on every
# machine: no fused multiply-adds (g++ contracts by default where the target has FMA).
target_compile_options(merge_recordings PRIVATE $<$<COMPILE_LANG_AND_ID:CXX,GNU,Clang>:-ffp-contract=off>)
target_include_directories(merge_recordings PUBLIC ${MERGE_SOURCE_ROOT} PRIVATE ${GeographicLib_INCLUDE_DIRS})
target_link_libraries(merge_recordings PUBLIC merge::utilities merge::models PRIVATE pugixml::pugixml ${GeographicLib_LIBRARIES} fmt::fmt)
