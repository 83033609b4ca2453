# Benchmarks: plain executables printing a table (run them from the build tree: ./build/bin/NAME).
function(atlas_add_bench name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE ShapeAtlas::ShapeAtlas atlas_warnings)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
  target_compile_definitions(${name} PRIVATE ATLAS_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                             ATLAS_SHARED_DATA="${ATLAS_SHARED_DATA}"
                                             ATLAS_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
  if(ATLAS_WITH_OPENMP)
    target_link_libraries(${name} PRIVATE OpenMP::OpenMP_CXX)
  endif()
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
endfunction()

atlas_add_bench(register_bench)
atlas_add_bench(geodesic_bench)
atlas_add_bench(param_bench)
atlas_add_bench(correspondence)
atlas_add_bench(missing_parts)
atlas_add_bench(thread_load)
if(TARGET atlas)
  add_dependencies(thread_load atlas)
endif()
atlas_add_bench(shape_space_bench)
