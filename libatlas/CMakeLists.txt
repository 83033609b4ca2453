# One static library per module (folder = namespace = target): ShapeAtlas::<module> (in the build
# tree and in the installed package alike), plus the umbrella ShapeAtlas::ShapeAtlas.
# DEPS are the modules (and imported targets) a module's headers and sources may use; the
# layering test (tests/CMakeLists.txt, cmake/CheckLayering.cmake) fails when an #include reaches a
# module that is not among them, directly or through their own DEPS.
set(ATLAS_MODULES "" CACHE INTERNAL "")
function(atlas_add_module name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(atlas_${name} STATIC ${ARG_SOURCES})
  add_library(ShapeAtlas::${name} ALIAS atlas_${name})
  set_target_properties(atlas_${name} PROPERTIES EXPORT_NAME ${name} POSITION_INDEPENDENT_CODE ON UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 0)
  target_include_directories(atlas_${name} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:include>)
  target_compile_features(atlas_${name} PUBLIC cxx_std_20)
  set(module_deps "")
  set(link_deps "")
  foreach(d IN LISTS ARG_DEPS)
    if(d MATCHES "^atlas::(.*)$")
      list(APPEND module_deps ${CMAKE_MATCH_1})
      list(APPEND link_deps atlas_${CMAKE_MATCH_1})
    else()
      list(APPEND link_deps ${d})
    endif()
  endforeach()
  target_link_libraries(atlas_${name} PUBLIC Eigen3::Eigen $<BUILD_INTERFACE:atlas_build_flags> ${link_deps}
                                      PRIVATE $<BUILD_INTERFACE:atlas_warnings> ${ARG_PRIVATE_DEPS})
  if(ATLAS_WITH_OPENMP)
    target_link_libraries(atlas_${name} PRIVATE OpenMP::OpenMP_CXX)
    target_compile_definitions(atlas_${name} PRIVATE ATLAS_WITH_OPENMP=1)
  endif()
  string(REPLACE ";" "," module_deps_csv "${module_deps}")
  set(ATLAS_MODULES "${ATLAS_MODULES};${name}:${module_deps_csv}" CACHE INTERNAL "")
endfunction()

configure_file(include/atlas/core/version.h.in ${CMAKE_CURRENT_BINARY_DIR}/generated/atlas/core/version.h @ONLY)

atlas_add_module(core SOURCES src/core/error.cpp src/core/log.cpp src/core/file_util.cpp src/core/sha256.cpp
                              src/core/allocator.cpp src/core/text_parse.cpp
                              src/core/process.cpp src/core/threads.cpp)
target_include_directories(atlas_core PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/generated>)

atlas_add_module(mesh
  SOURCES src/mesh/tri_mesh.cpp src/mesh/mesh_io.cpp src/mesh/off_format.cpp src/mesh/ply_format.cpp
          src/mesh/obj_format.cpp src/mesh/stl_format.cpp src/mesh/mesh_check.cpp
          src/mesh/mesh_repair.cpp src/mesh/closest_point.cpp src/mesh/heat_geodesic.cpp src/mesh/laplace_beltrami.cpp
  DEPS atlas::core
  PRIVATE_DEPS OpenMeshCore $<BUILD_INTERFACE:Spectra::Spectra>)

atlas_add_module(landmarks SOURCES src/landmarks/landmark_set.cpp src/landmarks/hks.cpp src/landmarks/mobius_voting.cpp src/landmarks/orientation_vote.cpp src/landmarks/typical_shape.cpp DEPS atlas::mesh)

atlas_add_module(sphere
  SOURCES src/sphere/grid.cpp src/sphere/grid_ops.cpp src/sphere/s2.cpp src/sphere/grid_io.cpp
          src/sphere/sphere_map.cpp src/sphere/surface_source.cpp src/sphere/landmark_layout.cpp
          src/sphere/landmark_warp.cpp src/sphere/landmark_flow.cpp src/sphere/angles.cpp
  DEPS atlas::core)
# the vectorised angles of the bilinear lookup: flags that change no result (angles.cpp), so the
# file is compiled on its own
set_source_files_properties(src/sphere/angles.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON
                            COMPILE_OPTIONS "-fno-math-errno;-fno-trapping-math")

atlas_add_module(basis SOURCES src/basis/real_sh.cpp src/basis/tangent_basis.cpp src/basis/tangent_transform.cpp
          src/basis/ring_sums.cpp
  DEPS atlas::sphere)
# the transforms' azimuthal sums, cloned for AVX2: compiled on their own (ring_sums.h)
set_source_files_properties(src/basis/ring_sums.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)

atlas_add_module(qmap SOURCES src/qmap/surface.cpp src/qmap/procrustes.cpp src/qmap/q_derivative.cpp
          src/qmap/area_kernels.cpp
  DEPS atlas::sphere)
# the area factor's vectorised ring kernel: flags that change no result (area_kernels.h)
set_source_files_properties(src/qmap/area_kernels.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON
                            COMPILE_OPTIONS "-fno-math-errno;-fno-trapping-math")

atlas_add_module(synth SOURCES src/synth/shapes.cpp src/synth/icosphere.cpp
  DEPS atlas::mesh atlas::sphere atlas::basis)

atlas_add_module(param
  SOURCES src/param/spherical_mesh.cpp src/param/spherical_embedding.cpp src/param/param_quality.cpp src/param/sphere_untangle.cpp
          src/param/parameterise_shape.cpp src/param/symmetric_embedding.cpp src/param/untangle_terms.cpp
  DEPS atlas::mesh atlas::sphere atlas::qmap)
# the untangling energy's vectorised face terms: flags that change no result (untangle_terms.cpp),
# so the file is compiled on its own
set_source_files_properties(src/param/untangle_terms.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON
                            COMPILE_OPTIONS "-fno-math-errno;-fno-trapping-math")

# HDF5 by its library files rather than FindHDF5's imported target, so that the installed
# package needs no FindHDF5 (which requires the C language) in its consumers.
atlas_add_module(atlas_io SOURCES src/atlas_io/atlas_file.cpp src/atlas_io/h5_util.cpp src/atlas_io/journal.cpp
  DEPS atlas::mesh atlas::sphere
  PRIVATE_DEPS ${HDF5_C_LIBRARIES})
target_include_directories(atlas_atlas_io PRIVATE ${HDF5_C_INCLUDE_DIRS})
target_compile_definitions(atlas_atlas_io PRIVATE ${HDF5_C_DEFINITIONS})

atlas_add_module(registration
  SOURCES src/registration/constrained_basis.cpp src/registration/floor_slide.cpp src/registration/register_surfaces.cpp
  DEPS atlas::qmap atlas::basis atlas::sphere)

atlas_add_module(geodesic SOURCES src/geodesic/path_straightening.cpp
  DEPS atlas::qmap atlas::basis atlas::sphere)
target_include_directories(atlas_geodesic PRIVATE ${LBFGSPP_INCLUDE_DIR})

atlas_add_module(shape_space
  SOURCES src/shape_space/pre_shape.cpp src/shape_space/field_space.cpp src/shape_space/tangent_space.cpp
          src/shape_space/exp_map.cpp src/shape_space/log_map.cpp src/shape_space/shape_distance.cpp
          src/shape_space/symmetry.cpp
  DEPS atlas::registration atlas::geodesic atlas::qmap atlas::basis atlas::sphere)

atlas_add_module(stats
  SOURCES src/stats/karcher_mean.cpp src/stats/tangent_pca.cpp src/stats/classify.cpp src/stats/retrieval.cpp
  DEPS atlas::shape_space atlas::sphere atlas::core
  PRIVATE_DEPS $<BUILD_INTERFACE:Spectra::Spectra>)  # header-only: nothing to link for consumers

atlas_add_module(pipeline
  SOURCES src/pipeline/mesh_input.cpp src/pipeline/prepared_shape.cpp src/pipeline/atlas_workflow.cpp src/pipeline/statistics_workflow.cpp
          src/pipeline/class_means.cpp src/pipeline/retrieval_workflow.cpp
          src/pipeline/options_json.cpp src/pipeline/grid_inputs.cpp src/pipeline/grid_export.cpp
          src/pipeline/symmetry_workflow.cpp src/pipeline/auto_landmarks.cpp src/pipeline/feature_maps.cpp
  DEPS atlas::stats atlas::shape_space atlas::registration atlas::geodesic atlas::param atlas::atlas_io atlas::landmarks atlas::mesh
       atlas::qmap atlas::sphere atlas::core
  PRIVATE_DEPS $<BUILD_INTERFACE:nlohmann_json::nlohmann_json>)

# The interactive report pages' JavaScript (the vendored three.js bundle, its licence and the
# viewer) is compiled into the library, so a report needs no file from the source tree.
set(ATLAS_VIEWER_ASSETS
  "three_js=${PROJECT_SOURCE_DIR}/third_party/three/three.min.js"
  "three_licence=${PROJECT_SOURCE_DIR}/third_party/three/LICENSE"
  "viewer_js=${CMAKE_CURRENT_SOURCE_DIR}/src/report/viewer/viewer.js")
string(REPLACE ";" "|" ATLAS_VIEWER_ASSETS "${ATLAS_VIEWER_ASSETS}")  # one argument for the command
set(ATLAS_VIEWER_FILES ${PROJECT_SOURCE_DIR}/third_party/three/three.min.js ${PROJECT_SOURCE_DIR}/third_party/three/LICENSE
                       ${CMAKE_CURRENT_SOURCE_DIR}/src/report/viewer/viewer.js)
add_custom_command(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/generated/viewer_assets.cpp
  COMMAND ${CMAKE_COMMAND} "-DASSETS=${ATLAS_VIEWER_ASSETS}" -DOUT=${CMAKE_CURRENT_BINARY_DIR}/generated/viewer_assets.cpp
          -P ${PROJECT_SOURCE_DIR}/cmake/EmbedText.cmake
  DEPENDS ${ATLAS_VIEWER_FILES} ${PROJECT_SOURCE_DIR}/cmake/EmbedText.cmake
  COMMENT "Embedding the report viewer's scripts"
  VERBATIM)

atlas_add_module(report
  SOURCES src/report/image.cpp src/report/render.cpp src/report/shape_quality.cpp src/report/study_report.cpp src/report/interactive.cpp
          ${CMAKE_CURRENT_BINARY_DIR}/generated/viewer_assets.cpp
  DEPS atlas::pipeline atlas::stats atlas::shape_space atlas::atlas_io atlas::mesh atlas::sphere atlas::core)
set_source_files_properties(${CMAKE_CURRENT_BINARY_DIR}/generated/viewer_assets.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)

atlas_add_module(study SOURCES src/study/study.cpp
  DEPS atlas::report atlas::pipeline atlas::stats atlas::atlas_io atlas::shape_space atlas::mesh atlas::sphere atlas::core)

# The MPI runner of distance matrices: always built; without MPI its session throws (mpi_distances.h).
if(ATLAS_MPI_ENABLED)
  set(ATLAS_MPI_LINK MPI::MPI_CXX)
else()
  set(ATLAS_MPI_LINK "")
endif()
atlas_add_module(cluster SOURCES src/cluster/mpi_distances.cpp
  DEPS atlas::pipeline atlas::shape_space atlas::sphere atlas::core
  PRIVATE_DEPS ${ATLAS_MPI_LINK})
target_compile_definitions(atlas_cluster PRIVATE ATLAS_WITH_MPI=$<BOOL:${ATLAS_MPI_ENABLED}>)

add_library(atlas_all INTERFACE)
add_library(ShapeAtlas::ShapeAtlas ALIAS atlas_all)
set_target_properties(atlas_all PROPERTIES EXPORT_NAME ShapeAtlas)
target_link_libraries(atlas_all INTERFACE atlas_core atlas_mesh atlas_landmarks atlas_sphere atlas_basis atlas_qmap
                                          atlas_synth atlas_param atlas_atlas_io atlas_registration atlas_geodesic
                                          atlas_shape_space atlas_stats atlas_pipeline atlas_report atlas_study atlas_cluster)
