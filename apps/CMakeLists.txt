add_executable(atlas atlas/main.cpp atlas/cmd_validate.cpp atlas/cmd_synth.cpp atlas/cmd_atlas.cpp atlas/cmd_register.cpp atlas/cmd_geodesic.cpp atlas/param_report.cpp atlas/cmd_param.cpp)
target_link_libraries(atlas PRIVATE ShapeAtlas::ShapeAtlas CLI11::CLI11 nlohmann_json::nlohmann_json atlas_warnings)
set_target_properties(atlas PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
