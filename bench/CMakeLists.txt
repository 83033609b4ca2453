# Benchmarks: plain executables printing a table (run them from the build tree).
add_executable(register_bench register_bench.cpp)
target_link_libraries(register_bench PRIVATE atlas::atlas atlas_warnings)
target_include_directories(register_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
target_compile_definitions(register_bench PRIVATE ATLAS_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                   ATLAS_SHARED_DATA="${ATLAS_SHARED_DATA}")
if(ATLAS_WITH_OPENMP)
  target_link_libraries(register_bench PRIVATE OpenMP::OpenMP_CXX)
endif()
set_target_properties(register_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

add_executable(geodesic_bench geodesic_bench.cpp)
target_link_libraries(geodesic_bench PRIVATE atlas::atlas atlas_warnings)
target_include_directories(geodesic_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
target_compile_definitions(geodesic_bench PRIVATE ATLAS_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                  ATLAS_SHARED_DATA="${ATLAS_SHARED_DATA}")
if(ATLAS_WITH_OPENMP)
  target_link_libraries(geodesic_bench PRIVATE OpenMP::OpenMP_CXX)
endif()
set_target_properties(geodesic_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
