# The closed-loop simulation, in two targets:
#   merge::observation  what a planner sees of a run and the limits the simulator holds it to: the
#                       observation types (observation.h), their features for learned planners
#                       (observation_features.*), the lane-end guard's stop limits
#                       (lane_end_guard.*). Planners link this, never merge::simulation.
#   merge::simulation   the simulator (simulator.*: a scenario's recording, the ego, the noise, the
#                       guard, the trace), the reactive traffic model and its drivers
#                       (traffic_model.*, traffic_driving.cc, traffic_drivers.cc, the overlap guard
#                       traffic_overlaps.cc), the drivers calibrated to their recording
#                       (driver_calibration*: the fit with Ceres, private to this target, and its
#                       cache), where recorded vehicles are on the road (recorded_locations.*)
#                       and the trace a run writes (trace.h).
# The simulation must give the same numbers with every compiler and on every machine: no fused
# multiply-adds (g++ contracts by default where the target has FMA).
set(MERGE_NO_FP_CONTRACT $<$<COMPILE_LANG_AND_ID:CXX,GNU,Clang>:-ffp-contract=off>)

add_library(merge_observation observation_features.cc lane_end_guard.cc)
add_library(merge::observation ALIAS merge_observation)
target_compile_options(merge_observation PRIVATE ${MERGE_NO_FP_CONTRACT})
target_include_directories(merge_observation PUBLIC ${MERGE_SOURCE_ROOT})
target_link_libraries(merge_observation PUBLIC merge::models)

find_package(Ceres REQUIRED)
add_library(merge_simulation simulator.cc recorded_locations.cc traffic_model.cc traffic_driving.cc
            traffic_drivers.cc traffic_overlaps.cc traffic_lanes.cc driver_calibration.cc driver_calibration_io.cc)
add_library(merge::simulation ALIAS merge_simulation)
target_compile_options(merge_simulation PRIVATE ${MERGE_NO_FP_CONTRACT})
target_include_directories(merge_simulation PUBLIC ${MERGE_SOURCE_ROOT})
target_link_libraries(merge_simulation PUBLIC merge::observation merge::scenarios merge::recordings
                      merge::utilities PRIVATE fmt::fmt Ceres::ceres)
