# granframe_add_plugin(NAME <lib> TYPES <family/variant>... SOURCES <files>...)
# One helper for the plugins in this tree and for out-of-tree projects: it is installed beside
# granframeConfig.cmake, so `find_package(granframe)` gives a plugin project the same function.
include_guard(GLOBAL)
include(GNUInstallDirs)

# Where plugins are installed, relative to the install prefix. The kernel looks there (relative
# to libgranframe_core.so and to the executable); an out-of-tree project installs into its own
# prefix, which users then name in GRANFRAME_PLUGIN_PATH or --plugin-path.
if(NOT DEFINED GRANFRAME_PLUGIN_INSTALL_DIR)
  set(GRANFRAME_PLUGIN_INSTALL_DIR ${CMAKE_INSTALL_LIBDIR}/granframe/plugins)
endif()

# Builds a plugin MODULE and writes <lib>.types beside it: the kernel reads these manifests to
# load only the libraries that provide the types a scene names, without dlopen-ing the others.
# `cmake --install` copies both to GRANFRAME_PLUGIN_INSTALL_DIR.
function(granframe_add_plugin)
  cmake_parse_arguments(P "" "NAME" "TYPES;SOURCES" ${ARGN})
  if(NOT P_NAME OR NOT P_SOURCES OR NOT P_TYPES)
    message(FATAL_ERROR "granframe_add_plugin needs NAME, TYPES and SOURCES")
  endif()
  if(NOT TARGET granframe::sdk)
    message(FATAL_ERROR "granframe_add_plugin: no granframe::sdk target; call find_package(granframe) first")
  endif()
  set(target granframe_plugin_${P_NAME})
  add_library(${target} MODULE ${P_SOURCES})
  target_link_libraries(${target} PRIVATE granframe::sdk)
  # In the granframe tree, the runtime the kernel links (CMakeLists.txt); out of the tree, the
  # project's own OpenMP if it found one (its GOMP_ calls then bind to the runtime already loaded
  # with the kernel, LLVM's libomp providing them under libgomp's symbol versions).
  if(TARGET granframe_openmp)
    target_link_libraries(${target} PRIVATE granframe_openmp)
  elseif(TARGET OpenMP::OpenMP_CXX)
    target_link_libraries(${target} PRIVATE OpenMP::OpenMP_CXX)
  endif()
  if(GRANFRAME_WARNINGS)
    target_compile_options(${target} PRIVATE ${GRANFRAME_WARNINGS})
  endif()
  if(NOT GRANFRAME_PLUGIN_DIR)
    set(GRANFRAME_PLUGIN_DIR ${CMAKE_BINARY_DIR}/plugins)
  endif()
  # Installed plugins find libgranframe_core.so two folders up (<libdir>/granframe/plugins);
  # an out-of-tree plugin also keeps the path of the granframe it was linked against.
  set_target_properties(${target} PROPERTIES
    OUTPUT_NAME ${P_NAME} PREFIX "libgranframe_"
    LIBRARY_OUTPUT_DIRECTORY ${GRANFRAME_PLUGIN_DIR}
    CXX_VISIBILITY_PRESET hidden
    INSTALL_RPATH "$ORIGIN/../.."
    INSTALL_RPATH_USE_LINK_PATH TRUE)
  set(manifest ${GRANFRAME_PLUGIN_DIR}/libgranframe_${P_NAME}.types)
  string(REPLACE ";" "\n" types_text "${P_TYPES}")
  file(WRITE ${manifest} "${types_text}\n")
  install(TARGETS ${target} LIBRARY DESTINATION ${GRANFRAME_PLUGIN_INSTALL_DIR})
  install(FILES ${manifest} DESTINATION ${GRANFRAME_PLUGIN_INSTALL_DIR})
endfunction()
