add_executable(atlas atlas/main.cpp atlas/cmd_validate.cpp atlas/cmd_synth.cpp atlas/cmd_atlas.cpp atlas/cmd_register.cpp atlas/cmd_geodesic.cpp atlas/param_report.cpp atlas/cmd_param.cpp atlas/cmd_stats.cpp atlas/cmd_query.cpp atlas/cmd_symmetry.cpp atlas/cmd_run.cpp atlas/cmd_landmarks.cpp)
target_link_libraries(atlas PRIVATE ShapeAtlas::ShapeAtlas CLI11::CLI11 nlohmann_json::nlohmann_json yaml-cpp atlas_warnings)
set_target_properties(atlas PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
# One translation unit for the whole program: the commands are thin, and each would otherwise
# compile the CLI11 and JSON code it uses again (a third of a clean build on 2 cores).
set_target_properties(atlas PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 0)
