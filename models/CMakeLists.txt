# merge::models — road geometry (lanes as cubic splines), vehicle dynamics, IDM/MOBIL, collision.
file(GLOB MERGE_MODELS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(merge_models ${MERGE_MODELS_SOURCES})
add_library(merge::models ALIAS merge_models)
target_include_directories(merge_models PUBLIC ${MERGE_SOURCE_ROOT})
target_link_libraries(merge_models PUBLIC merge::utilities Eigen3::Eigen PRIVATE fcl)
# yielding.cc is shared with the reactive traffic, whose numbers must be the same bits with every
# compiler and on every machine (simulation/CMakeLists.txt): no fused multiply-adds there.
set_source_files_properties(yielding.cc PROPERTIES COMPILE_OPTIONS
                            $<$<COMPILE_LANG_AND_ID:CXX,GNU,Clang>:-ffp-contract=off>)
