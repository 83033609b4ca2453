# One target per module (folder = namespace = target), plus the umbrella atlas::atlas.
# A module links only the modules below it, so an upward #include fails to build.
function(atlas_add_module name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(atlas_${name} STATIC ${ARG_SOURCES})
  add_library(atlas::${name} ALIAS atlas_${name})
  target_include_directories(atlas_${name} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:include>)
  target_link_libraries(atlas_${name} PUBLIC atlas_build_flags Eigen3::Eigen ${ARG_DEPS}
                                      PRIVATE atlas_warnings ${ARG_PRIVATE_DEPS})
  if(ATLAS_WITH_OPENMP)
    target_link_libraries(atlas_${name} PRIVATE OpenMP::OpenMP_CXX)
    target_compile_definitions(atlas_${name} PRIVATE ATLAS_WITH_OPENMP=1)
  endif()
  set_target_properties(atlas_${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endfunction()

configure_file(include/atlas/core/version.h.in ${CMAKE_CURRENT_BINARY_DIR}/generated/atlas/core/version.h @ONLY)

atlas_add_module(core SOURCES src/core/error.cpp src/core/log.cpp src/core/file_util.cpp src/core/sha256.cpp src/core/allocator.cpp src/core/text_parse.cpp)
target_include_directories(atlas_core PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/generated>)

atlas_add_module(mesh
  SOURCES src/mesh/tri_mesh.cpp src/mesh/mesh_io.cpp src/mesh/off_format.cpp src/mesh/mesh_check.cpp
          src/mesh/mesh_repair.cpp src/mesh/closest_point.cpp src/mesh/heat_geodesic.cpp
  DEPS atlas::core
  PRIVATE_DEPS OpenMeshCore)

atlas_add_module(landmarks SOURCES src/landmarks/landmark_set.cpp DEPS atlas::mesh)

atlas_add_module(sphere SOURCES src/sphere/grid.cpp src/sphere/grid_ops.cpp src/sphere/s2.cpp src/sphere/grid_io.cpp DEPS atlas::core)

atlas_add_module(basis SOURCES src/basis/real_sh.cpp src/basis/tangent_basis.cpp src/basis/tangent_transform.cpp
  DEPS atlas::sphere)

atlas_add_module(qmap SOURCES src/qmap/surface.cpp src/qmap/procrustes.cpp src/qmap/q_derivative.cpp DEPS atlas::sphere)

atlas_add_module(synth SOURCES src/synth/shapes.cpp src/synth/icosphere.cpp
  DEPS atlas::mesh atlas::sphere atlas::basis)

atlas_add_module(param SOURCES src/param/spherical_mesh.cpp src/param/spherical_embedding.cpp src/param/param_quality.cpp DEPS atlas::mesh atlas::sphere)

atlas_add_module(registration
  SOURCES src/registration/landmark_layout.cpp src/registration/landmark_warp.cpp
          src/registration/constrained_basis.cpp src/registration/surface_source.cpp
          src/registration/register_pair.cpp
  DEPS atlas::qmap atlas::basis atlas::sphere atlas::param)

atlas_add_module(geodesic SOURCES src/geodesic/path_straightening.cpp src/geodesic/shape_distance.cpp
  DEPS atlas::registration atlas::qmap atlas::basis atlas::sphere)
target_include_directories(atlas_geodesic PRIVATE ${LBFGSPP_INCLUDE_DIR})

atlas_add_module(prepare SOURCES src/prepare/parameterize_shape.cpp
  DEPS atlas::param atlas::registration atlas::qmap atlas::sphere atlas::mesh)

atlas_add_module(atlas_io SOURCES src/atlas_io/atlas_file.cpp src/atlas_io/h5_util.cpp
  DEPS atlas::mesh atlas::sphere
  PRIVATE_DEPS HDF5::HDF5)

add_library(atlas_atlas INTERFACE)
add_library(atlas::atlas ALIAS atlas_atlas)
target_link_libraries(atlas_atlas INTERFACE atlas::core atlas::mesh atlas::landmarks atlas::sphere atlas::basis
                                            atlas::qmap atlas::synth atlas::param atlas::registration atlas::geodesic atlas::prepare atlas::atlas_io)
