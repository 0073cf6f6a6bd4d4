# The MPC baseline ("mpc"): Ceres Solver, private to merge::planners (no Ceres type in a header).
find_package(Ceres REQUIRED)
target_sources(merge_planners PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/mpc_gaps.cc
                                      ${CMAKE_CURRENT_SOURCE_DIR}/mpc_params.cc
                                      ${CMAKE_CURRENT_SOURCE_DIR}/mpc_planner.cc
                                      ${CMAKE_CURRENT_SOURCE_DIR}/mpc_problem.cc
                                      ${CMAKE_CURRENT_SOURCE_DIR}/mpc_scene.cc
                                      ${CMAKE_CURRENT_SOURCE_DIR}/mpc_solve.cc)
target_link_libraries(merge_planners PRIVATE Ceres::ceres)
