# The Python package `shapeatlas` (docs/python.md): the native module shapeatlas._core (pybind11)
# and the package's Python files, laid out in the build tree as ${CMAKE_BINARY_DIR}/python/shapeatlas
# so that `PYTHONPATH=build/python python3 -c "import shapeatlas"` works without installing.
# Debian's pybind11 and NumPy are built for Debian's python3 (/usr/bin/python3), so that is the
# interpreter looked for first (another python3 earlier on PATH, e.g. pyenv's, lacks them).
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3)
endif()
set(PYBIND11_FINDPYTHON ON)
find_package(Python COMPONENTS Interpreter Development.Module QUIET)
find_package(pybind11 CONFIG QUIET)
if(NOT Python_FOUND OR NOT pybind11_FOUND)
  message(STATUS "ShapeAtlas: Python package OFF (needs Debian's pybind11-dev and python3-dev)")
  set(ATLAS_PYTHON_ENABLED OFF PARENT_SCOPE)
  return()
endif()
set(ATLAS_PYTHON_ENABLED ON PARENT_SCOPE)
set(ATLAS_PYTHON_EXECUTABLE ${Python_EXECUTABLE} PARENT_SCOPE)
message(STATUS "ShapeAtlas: Python package ON (${Python_EXECUTABLE})")

set(ATLAS_PYTHON_DIR ${CMAKE_BINARY_DIR}/python)
pybind11_add_module(shapeatlas_core MODULE NO_EXTRAS src/module.cpp src/geometry.cpp src/analysis.cpp src/atlas_file.cpp)
target_link_libraries(shapeatlas_core PRIVATE ShapeAtlas::ShapeAtlas)
set_target_properties(shapeatlas_core PROPERTIES OUTPUT_NAME _core LIBRARY_OUTPUT_DIRECTORY ${ATLAS_PYTHON_DIR}/shapeatlas)
if(ATLAS_WITH_OPENMP)
  target_link_libraries(shapeatlas_core PRIVATE OpenMP::OpenMP_CXX)
endif()
# the package's Python files, copied next to the module whenever they change
set(ATLAS_PY_FILES ${CMAKE_CURRENT_SOURCE_DIR}/shapeatlas/__init__.py)
set(ATLAS_PY_COPIES "")
foreach(f IN LISTS ATLAS_PY_FILES)
  get_filename_component(name ${f} NAME)
  add_custom_command(OUTPUT ${ATLAS_PYTHON_DIR}/shapeatlas/${name}
                     COMMAND ${CMAKE_COMMAND} -E copy_if_different ${f} ${ATLAS_PYTHON_DIR}/shapeatlas/${name}
                     DEPENDS ${f} VERBATIM)
  list(APPEND ATLAS_PY_COPIES ${ATLAS_PYTHON_DIR}/shapeatlas/${name})
endforeach()
add_custom_target(shapeatlas_files ALL DEPENDS ${ATLAS_PY_COPIES})
add_dependencies(shapeatlas_core shapeatlas_files)
if(ATLAS_INSTALL)
  # into Python's site directory under the install prefix (Debian, prefix /usr/local:
  # /usr/local/lib/python3.X/dist-packages, on Debian python3's path)
  # (Debian's default scheme, posix_local, adds a /local the prefix already has)
  execute_process(COMMAND ${Python_EXECUTABLE} -c [=[
import sys, sysconfig
if sysconfig.get_default_scheme() == "posix_local":
    print("lib/python%d.%d/dist-packages" % sys.version_info[:2])
else:
    print(sysconfig.get_path("platlib", vars={"platbase": "", "base": ""}).lstrip("/"))
]=] OUTPUT_VARIABLE ATLAS_PY_SITE OUTPUT_STRIP_TRAILING_WHITESPACE)
  set(ATLAS_PYTHON_INSTALL_DIR ${ATLAS_PY_SITE} CACHE STRING "Where `cmake --install` puts the shapeatlas package (relative to the prefix)")
  install(TARGETS shapeatlas_core LIBRARY DESTINATION ${ATLAS_PYTHON_INSTALL_DIR}/shapeatlas)
  install(FILES ${ATLAS_PY_FILES} DESTINATION ${ATLAS_PYTHON_INSTALL_DIR}/shapeatlas)
endif()
