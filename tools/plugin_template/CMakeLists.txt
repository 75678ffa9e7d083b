# An out-of-tree granframe plugin: a capillary law (capillary/linear_bridge), built against an
# installed granframe, with a test that runs a scene using it and checks the force it produced,
# and a second law (elastic/hertz_spring) in a library of its own.
cmake_minimum_required(VERSION 3.20)
project(granframe_bridges VERSION 0.1.0 LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Point CMake at the granframe installation: -DCMAKE_PREFIX_PATH=/where/granframe/is/installed
find_package(granframe REQUIRED)

# Builds plugins/libgranframe_bridges.so and its manifest plugins/libgranframe_bridges.types;
# `cmake --install` puts both in <prefix>/lib/granframe/plugins.
granframe_add_plugin(NAME bridges TYPES capillary/linear_bridge SOURCES linear_bridge.cpp)
# A second law, a library of its own: this line and its file are all it took.
granframe_add_plugin(NAME hertz TYPES elastic/hertz_spring SOURCES hertz_spring.cpp)

# The test: run the scene with the installed granframe, told where this build's plugin is,
# then compare what it wrote with the law (check_pair.cpp derives the expected values).
enable_testing()
add_executable(check_pair check_pair.cpp)
target_link_libraries(check_pair PRIVATE granframe::sdk)
add_test(NAME pair_scene_runs
  COMMAND granframe::granframe --plugin-path ${CMAKE_BINARY_DIR}/plugins
          run ${CMAKE_CURRENT_SOURCE_DIR}/scenes/pair.yaml -o ${CMAKE_BINARY_DIR}/out/pair --quiet)
set_tests_properties(pair_scene_runs PROPERTIES FIXTURES_SETUP pair_results)
add_test(NAME pair_force_and_motion_follow_the_linear_bridge_law
  COMMAND check_pair ${CMAKE_BINARY_DIR}/out/pair/results.h5)
set_tests_properties(pair_force_and_motion_follow_the_linear_bridge_law PROPERTIES FIXTURES_REQUIRED pair_results)
