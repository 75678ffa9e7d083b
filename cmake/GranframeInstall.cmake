# `cmake --install`: the SDK headers, libgranframe_core, the granframe executable, the plugins
# (installed by granframe_add_plugin) and a CMake package for out-of-tree plugin projects.
include(CMakePackageConfigHelpers)

set(GRANFRAME_CMAKE_INSTALL_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/granframe)

# Relative run paths only, so that an installed tree can be moved as a whole.
file(RELATIVE_PATH granframe_bin_to_lib ${CMAKE_INSTALL_FULL_BINDIR} ${CMAKE_INSTALL_FULL_LIBDIR})
# Libraries outside the system folders (Debian keeps HDF5 in hdf5/serial) stay on the run path.
set_target_properties(granframe PROPERTIES INSTALL_RPATH "$ORIGIN/${granframe_bin_to_lib}"
  INSTALL_RPATH_USE_LINK_PATH TRUE)
set_target_properties(granframe_core PROPERTIES INSTALL_RPATH_USE_LINK_PATH TRUE)
set_target_properties(granframe_core PROPERTIES EXPORT_NAME sdk)

install(TARGETS granframe_core granframe EXPORT granframeTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/core/include/granframe DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES ${PROJECT_BINARY_DIR}/core/include/granframe/version.hpp
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/granframe)

install(EXPORT granframeTargets NAMESPACE granframe:: DESTINATION ${GRANFRAME_CMAKE_INSTALL_DIR})
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/granframeConfig.cmake.in
  ${PROJECT_BINARY_DIR}/cmake/granframeConfig.cmake
  INSTALL_DESTINATION ${GRANFRAME_CMAKE_INSTALL_DIR}
  PATH_VARS GRANFRAME_PLUGIN_INSTALL_DIR CMAKE_INSTALL_INCLUDEDIR)
# A plugin's build fingerprint names the granframe version: only the same version loads it.
write_basic_package_version_file(${PROJECT_BINARY_DIR}/cmake/granframeConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY ExactVersion)
install(FILES
  ${PROJECT_BINARY_DIR}/cmake/granframeConfig.cmake
  ${PROJECT_BINARY_DIR}/cmake/granframeConfigVersion.cmake
  ${PROJECT_SOURCE_DIR}/cmake/GranframePlugin.cmake
  DESTINATION ${GRANFRAME_CMAKE_INSTALL_DIR})
