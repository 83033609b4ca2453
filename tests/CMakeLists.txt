include(Catch)

# The layering check: #include lines against the module DEPS (cmake/CheckLayering.cmake).
set(modules_file "${CMAKE_CURRENT_BINARY_DIR}/atlas_modules.txt")
string(REPLACE ";" "\n" modules_text "${ATLAS_MODULES}")
file(WRITE "${modules_file}" "${modules_text}\n")
add_test(NAME layering COMMAND ${CMAKE_COMMAND} -DROOT=${PROJECT_SOURCE_DIR} -DMODULES_FILE=${modules_file}
                               -P ${PROJECT_SOURCE_DIR}/cmake/CheckLayering.cmake)
set_tests_properties(layering PROPERTIES LABELS fast)

# The installed package: a downstream project builds against it (cmake/CheckPackage.cmake).
if(ATLAS_INSTALL)
  add_test(NAME package_consumer COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR}
           -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/package
           "-DGENERATOR=${CMAKE_GENERATOR}" -P ${PROJECT_SOURCE_DIR}/cmake/CheckPackage.cmake)
  set_tests_properties(package_consumer PROPERTIES LABELS slow)
endif()
# The Catch2 main and the precompiled header every test reuses (catch.hpp and Eigen are most of a
# test file's compile time); the test executables share these flags, so the header is built once.
set(ATLAS_TEST_DEFINITIONS
  ATLAS_TEST_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
  ATLAS_TEST_SHARED_DATA="${ATLAS_SHARED_DATA}"
  ATLAS_TEST_OUTPUT_DIR="${CMAKE_CURRENT_BINARY_DIR}/out"
  ATLAS_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
add_library(atlas_test_main OBJECT support/test_main.cpp support/pch_anchor.cpp)
target_link_libraries(atlas_test_main PUBLIC ShapeAtlas::ShapeAtlas Catch2::Catch2 atlas_warnings)
target_include_directories(atlas_test_main PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_compile_definitions(atlas_test_main PRIVATE ${ATLAS_TEST_DEFINITIONS})
if(ATLAS_WITH_OPENMP)
  target_link_libraries(atlas_test_main PUBLIC OpenMP::OpenMP_CXX)
endif()
target_precompile_headers(atlas_test_main PRIVATE <catch2/catch.hpp> <Eigen/Dense> <vector> <string> <functional>)
# the main defines CATCH_CONFIG_MAIN before catch.hpp, so it cannot take the header precompiled
set_source_files_properties(support/test_main.cpp PROPERTIES SKIP_PRECOMPILE_HEADERS ON)

# Every Catch2 test case becomes a CTest test, labelled by its tags: `data` (needs ../shared/data;
# reported as skipped, not passed, when the data are absent), `slow` (more than a few seconds; the
# browser test is reported as skipped when no Chromium is installed),
# `fast` (the rest). `ctest -L fast` is the quick check; the sanitizer build runs the fast ones.
function(atlas_add_test name)
  add_executable(${name} ${ARGN} $<TARGET_OBJECTS:atlas_test_main>)
  target_link_libraries(${name} PRIVATE ShapeAtlas::ShapeAtlas Catch2::Catch2 atlas_warnings)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support)
  target_compile_definitions(${name} PRIVATE ${ATLAS_TEST_DEFINITIONS})
  if(ATLAS_WITH_OPENMP)
    target_link_libraries(${name} PRIVATE OpenMP::OpenMP_CXX)
  endif()
  target_precompile_headers(${name} REUSE_FROM atlas_test_main)
  set_target_properties(${name} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 0)
  list(APPEND ATLAS_TEST_TARGETS ${name})
  set(ATLAS_TEST_TARGETS ${ATLAS_TEST_TARGETS} PARENT_SCOPE)
  set(env "OMP_NUM_THREADS=2")
  # a name CTest cannot pass back to Catch (a ';' splits it) would select no test and pass: that
  # is a failure
  catch_discover_tests(${name} TEST_SPEC "~[slow]~[data]" PROPERTIES LABELS fast ENVIRONMENT "${env}"
                       FAIL_REGULAR_EXPRESSION "No tests ran")
  catch_discover_tests(${name} TEST_SPEC "[slow]~[data]" PROPERTIES LABELS slow ENVIRONMENT "${env}"
                       SKIP_REGULAR_EXPRESSION "SKIPPED: no Chromium found" FAIL_REGULAR_EXPRESSION "No tests ran")  # the browser test
  catch_discover_tests(${name} TEST_SPEC "[data]" PROPERTIES LABELS data ENVIRONMENT "${env}"
                       SKIP_REGULAR_EXPRESSION "SKIPPED: real data not found" FAIL_REGULAR_EXPRESSION "No tests ran")
endfunction()

atlas_add_test(test_mesh unit/mesh_io_test.cpp unit/mesh_check_test.cpp unit/closest_point_test.cpp unit/heat_geodesic_test.cpp)
atlas_add_test(test_landmarks unit/landmark_set_test.cpp unit/laplace_test.cpp unit/mobius_voting_test.cpp unit/orientation_vote_test.cpp unit/typical_shape_test.cpp)
atlas_add_test(test_sphere unit/grid_test.cpp unit/s2_test.cpp unit/landmark_flow_test.cpp)
atlas_add_test(test_basis unit/real_sh_test.cpp unit/tangent_basis_test.cpp unit/tangent_transform_test.cpp)
atlas_add_test(test_qmap unit/surface_test.cpp unit/procrustes_test.cpp unit/q_derivative_test.cpp unit/kernels_test.cpp)
atlas_add_test(test_synth unit/shapes_test.cpp)
atlas_add_test(test_cli e2e/cli_validate_test.cpp e2e/landmarks_cli_test.cpp)
add_dependencies(test_cli atlas)
atlas_add_test(test_real_data e2e/real_data_test.cpp)
atlas_add_test(test_registration unit/register_surfaces_test.cpp unit/registration_features_test.cpp unit/floor_slide_test.cpp)
atlas_add_test(test_registration_real e2e/registration_real_test.cpp)
atlas_add_test(test_geodesic unit/path_straightening_test.cpp unit/missing_part_test.cpp)
atlas_add_test(test_param unit/spherical_mesh_test.cpp unit/spherical_embedding_test.cpp unit/parameterise_shape_test.cpp
  unit/sphere_untangle_test.cpp)
atlas_add_test(test_geodesic_real e2e/geodesic_real_test.cpp)
atlas_add_test(test_param_real e2e/param_real_test.cpp)
atlas_add_test(test_cli_register e2e/cli_register_test.cpp)
add_dependencies(test_cli_register atlas)
atlas_add_test(test_atlas_io unit/atlas_file_test.cpp)
target_link_libraries(test_atlas_io PRIVATE HDF5::HDF5)
atlas_add_test(test_atlas_e2e e2e/atlas_crash_test.cpp)
atlas_add_test(test_hostile e2e/hostile_input_test.cpp e2e/fuzz_test.cpp)
add_dependencies(test_atlas_e2e atlas)
atlas_add_test(test_shape_space unit/shape_space_test.cpp)
atlas_add_test(test_shape_space_real e2e/shape_space_real_test.cpp)
atlas_add_test(test_pipeline unit/pipeline_test.cpp)
add_dependencies(test_pipeline atlas)
atlas_add_test(test_stats unit/stats_test.cpp e2e/statistics_cli_test.cpp)
atlas_add_test(test_retrieval unit/retrieval_test.cpp e2e/retrieval_cli_test.cpp)
add_dependencies(test_retrieval atlas)
atlas_add_test(test_symmetry unit/symmetry_test.cpp)
add_dependencies(test_symmetry atlas)
atlas_add_test(test_report unit/shape_quality_test.cpp)
atlas_add_test(test_study e2e/study_cli_test.cpp)
atlas_add_test(test_report_browser e2e/report_browser_test.cpp)
atlas_require_package(ZLIB zlib1g-dev)  # the screenshot reader (support/png_read.h)
target_link_libraries(test_report_browser PRIVATE ZLIB::ZLIB)
add_dependencies(test_report_browser atlas)
add_dependencies(test_study atlas)

# `cmake --build build --target atlas_tests`: the test executables and what they run (not the
# benchmarks), which is what scripts/test.sh builds.
add_custom_target(atlas_tests DEPENDS ${ATLAS_TEST_TARGETS})
if(TARGET atlas)
  add_dependencies(atlas_tests atlas)
endif()
# `--target atlas_fast_tests`: only the executables that hold fast tests (what scripts/sanitize.sh
# runs), leaving out those whose every test is slow or needs the data.
set(ATLAS_FAST_TEST_TARGETS ${ATLAS_TEST_TARGETS})
list(REMOVE_ITEM ATLAS_FAST_TEST_TARGETS test_real_data test_registration_real test_geodesic_real test_param_real
                                          test_shape_space_real test_report_browser)
add_custom_target(atlas_fast_tests DEPENDS ${ATLAS_FAST_TEST_TARGETS})
if(TARGET atlas)
  add_dependencies(atlas_fast_tests atlas)
endif()

# The MPI runner of atlas distances (when built with MPI): 3 ranks against one process, and
# resumption after a killed rank and a stopped job (tests/mpi/mpi_distances_test.sh).
if(ATLAS_MPI_ENABLED AND MPIEXEC_EXECUTABLE AND TARGET atlas)
  add_test(NAME mpi_distances COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mpi/mpi_distances_test.sh $<TARGET_FILE:atlas>
                                      ${MPIEXEC_EXECUTABLE} ${CMAKE_CURRENT_BINARY_DIR}/out/mpi_distances)
  set_tests_properties(mpi_distances PROPERTIES LABELS slow TIMEOUT 300 PASS_REGULAR_EXPRESSION "PASSED")
endif()

# The Python package (when built): pytest on python/tests against the atlas command of this build;
# the real-data round trips apart (label data, reported as skipped without ../shared/data).
if(ATLAS_PYTHON_ENABLED AND TARGET atlas)
  set(py_env "PYTHONPATH=${CMAKE_BINARY_DIR}/python;ATLAS_BIN=$<TARGET_FILE:atlas>;ATLAS_TEST_WORK=${CMAKE_CURRENT_BINARY_DIR}/out/python;OMP_NUM_THREADS=2")
  set(pytest ${ATLAS_PYTHON_EXECUTABLE} -m pytest -q -rs -p no:cacheprovider ${PROJECT_SOURCE_DIR}/python/tests)
  add_test(NAME python_package COMMAND ${pytest} -k "not real_pairs")
  set_tests_properties(python_package PROPERTIES LABELS slow TIMEOUT 600 ENVIRONMENT "${py_env}")
  add_test(NAME python_package_real_data COMMAND ${pytest} -k "real_pairs")
  set_tests_properties(python_package_real_data PROPERTIES LABELS data TIMEOUT 600 ENVIRONMENT "${py_env}"
                       SKIP_REGULAR_EXPRESSION "SKIPPED: real data not found")
  add_dependencies(atlas_tests shapeatlas_core)
endif()
