# Install rules and the relocatable CMake package: find_package(ShapeAtlas) gives ShapeAtlas::<module>
# and ShapeAtlas::ShapeAtlas (everything), with their dependencies found by ShapeAtlasConfig.cmake.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(ATLAS_EXPORTED_TARGETS atlas_all)
foreach(entry IN LISTS ATLAS_MODULES)
  if(entry MATCHES "^([a-z_]+):")
    list(APPEND ATLAS_EXPORTED_TARGETS atlas_${CMAKE_MATCH_1})
  endif()
endforeach()
install(TARGETS ${ATLAS_EXPORTED_TARGETS} EXPORT ShapeAtlasTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/libatlas/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
        FILES_MATCHING PATTERN "*.h")
install(FILES ${PROJECT_BINARY_DIR}/libatlas/generated/atlas/core/version.h
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/atlas/core)
if(TARGET atlas)
  install(TARGETS atlas RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
install(FILES ${PROJECT_SOURCE_DIR}/LICENSE DESTINATION ${CMAKE_INSTALL_DATADIR}/doc/ShapeAtlas)

set(ATLAS_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/ShapeAtlas)
install(EXPORT ShapeAtlasTargets NAMESPACE ShapeAtlas:: DESTINATION ${ATLAS_CMAKE_DIR})
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/ShapeAtlasConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/ShapeAtlasConfig.cmake
                              INSTALL_DESTINATION ${ATLAS_CMAKE_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/ShapeAtlasConfigVersion.cmake
                                 VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/ShapeAtlasConfig.cmake ${PROJECT_BINARY_DIR}/ShapeAtlasConfigVersion.cmake
        DESTINATION ${ATLAS_CMAKE_DIR})
