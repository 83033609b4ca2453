# Finds every dependency through CMake's own package files; a missing one stops
# configure with the Debian package that provides it (scripts/install-deps.sh installs them all).
macro(atlas_require_package name debian)
  find_package(${name} ${ARGN} QUIET)
  if(NOT ${name}_FOUND)
    message(FATAL_ERROR "ShapeAtlas needs ${name}: install the Debian package '${debian}' "
                        "(or run: bash scripts/install-deps.sh)")
  endif()
endmacro()

atlas_require_package(Eigen3 libeigen3-dev 3.4 NO_MODULE)
atlas_require_package(spectra libspectra-dev)
atlas_require_package(OpenMesh libopenmesh-dev)
find_package(HDF5 COMPONENTS C QUIET)
if(NOT HDF5_FOUND)
  message(FATAL_ERROR "ShapeAtlas needs HDF5 (C): install the Debian package 'libhdf5-dev' "
                      "(or run: bash scripts/install-deps.sh)")
endif()
find_path(LBFGSPP_INCLUDE_DIR LBFGS.h PATH_SUFFIXES include)
if(NOT LBFGSPP_INCLUDE_DIR OR NOT EXISTS "${LBFGSPP_INCLUDE_DIR}/LBFGSpp/LineSearchNocedalWright.h")
  message(FATAL_ERROR "ShapeAtlas needs LBFGS++ (header-only L-BFGS): install the Debian package 'liblbfgspp-dev' "
                      "(or run: bash scripts/install-deps.sh)")
endif()
if(ATLAS_WITH_OPENMP)
  find_package(OpenMP QUIET)
  if(NOT OpenMP_CXX_FOUND)
    message(FATAL_ERROR "ShapeAtlas needs OpenMP: install the Debian package 'libgomp1' (part of g++), "
                        "or configure with -DATLAS_WITH_OPENMP=OFF")
  endif()
endif()
atlas_require_package(nlohmann_json nlohmann-json3-dev)
if(ATLAS_BUILD_APPS)
  atlas_require_package(CLI11 libcli11-dev)
  atlas_require_package(yaml-cpp libyaml-cpp-dev)  # the study configs of `atlas run`
endif()
if(ATLAS_BUILD_TESTS)
  atlas_require_package(Catch2 catch2)
endif()
# MPI (the distance-matrix runner over ranks, docs/cluster.md) is optional: AUTO builds it when
# CMake finds an MPI library (Debian: libopenmpi-dev), ON requires it, OFF leaves it out (the
# sanitizer build does: OpenMPI's own allocations would read as leaks).
set(ATLAS_WITH_MPI AUTO CACHE STRING "Build the MPI runner: AUTO (when MPI is found), ON or OFF")
set_property(CACHE ATLAS_WITH_MPI PROPERTY STRINGS AUTO ON OFF)
set(ATLAS_MPI_ENABLED OFF)
if(NOT ATLAS_WITH_MPI STREQUAL "OFF")
  find_package(MPI COMPONENTS CXX QUIET)
  if(MPI_CXX_FOUND)
    set(ATLAS_MPI_ENABLED ON)
  elseif(ATLAS_WITH_MPI STREQUAL "ON")
    message(FATAL_ERROR "ATLAS_WITH_MPI=ON needs MPI: install the Debian package 'libopenmpi-dev'")
  endif()
endif()
message(STATUS "ShapeAtlas: MPI runner ${ATLAS_MPI_ENABLED}")
