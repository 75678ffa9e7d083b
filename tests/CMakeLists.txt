find_package(Catch2 2 REQUIRED)
include(Catch)

# Unit and law tests: one Catch2 executable; each TEST_CASE becomes a ctest test. A plugin's own
# tests live beside it (plugins/<plugin>/tests/); those here exercise the kernel or several
# plugins together.
file(GLOB GRANFRAME_TEST_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/unit/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/laws/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/scenes/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/errors/*.cpp
  ${CMAKE_SOURCE_DIR}/plugins/*/tests/*.cpp ${CMAKE_SOURCE_DIR}/plugins/*/*/tests/*.cpp)
add_executable(granframe_tests ${GRANFRAME_TEST_SOURCES})
target_link_libraries(granframe_tests PRIVATE granframe_core granframe_laplace_young_solver Catch2::Catch2 yaml-cpp nlohmann_json::nlohmann_json ${HDF5_C_LIBRARIES}
                      granframe_openmp)  # test_simd runs simd::for_blocks on two threads
# The kernel's internal headers by their own names ("simulation.hpp") and by their rooms' ("run/simulation.hpp").
set(GRANFRAME_INTERNAL_INCLUDES ${CMAKE_SOURCE_DIR}/core/src ${CMAKE_SOURCE_DIR}/core/src/run ${CMAKE_SOURCE_DIR}/core/src/scene
    ${CMAKE_SOURCE_DIR}/core/src/plugins ${CMAKE_SOURCE_DIR}/core/src/io)
target_include_directories(granframe_tests PRIVATE ${HDF5_C_INCLUDE_DIRS} ${CMAKE_CURRENT_SOURCE_DIR}/support ${GRANFRAME_INTERNAL_INCLUDES}
                           ${CMAKE_SOURCE_DIR}/plugins)  # plugins' own headers (capillary/laplace_young)
target_compile_definitions(granframe_tests PRIVATE
  GRANFRAME_SOURCE_DIR="${CMAKE_SOURCE_DIR}" GRANFRAME_BINARY_DIR="${CMAKE_BINARY_DIR}"
  GRANFRAME_EXE="$<TARGET_FILE:granframe>")
add_dependencies(granframe_tests granframe)
# A case that prints "SKIPPED:" (a WARN before returning) is reported as skipped, not passed.
catch_discover_tests(granframe_tests WORKING_DIRECTORY ${CMAKE_BINARY_DIR}
                     PROPERTIES SKIP_REGULAR_EXPRESSION "SKIPPED:")

add_subdirectory(plugins)

# The installed package and the generated reference (Python's standard library only).
find_package(Python3 COMPONENTS Interpreter)
if(Python3_FOUND)
  # cmake --install to a temporary prefix, then tools/plugin_template built and tested against it,
  # following docs/writing-a-plugin.md command by command. Needs the whole build (run after it).
  add_test(NAME install_and_build_out_of_tree_plugin
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/install/test_install.py
            --build ${CMAKE_BINARY_DIR} --source ${CMAKE_SOURCE_DIR} --cxx ${CMAKE_CXX_COMPILER})
  set_tests_properties(install_and_build_out_of_tree_plugin PROPERTIES TIMEOUT 300 LABELS install)
  # docs/reference/ must be what tools/gen_reference.py writes from the current declarations.
  add_test(NAME reference_docs_are_up_to_date
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_SOURCE_DIR}/tools/gen_reference.py
            --granframe $<TARGET_FILE:granframe> --check)
  set_tests_properties(reference_docs_are_up_to_date PROPERTIES LABELS docs)
  # tools/reproduce's table rules, without a run: rows by construction or derived are not counted,
  # "close" is 1.5 times the agreement band, the header names the commit (a throw-away git repo).
  add_test(NAME reproduction_table_rules
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_SOURCE_DIR}/tools/test_reproduce_table.py)
  set_tests_properties(reproduction_table_rules PROPERTIES LABELS tools)
else()
  message(WARNING "no python3: the install, reference-docs and reproduction-table tests are not registered")
endif()

# ParaView opens results.xdmf and renders a PNG (skipped, exit 77, without pvpython: see
# tools/setup_paraview.sh).
add_test(NAME paraview_opens_xdmf_and_renders_png
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/paraview/test_paraview.sh $<TARGET_FILE:granframe> ${CMAKE_BINARY_DIR}/paraview_test)
set_tests_properties(paraview_opens_xdmf_and_renders_png PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 180 LABELS paraview)

# Under GRANFRAME_SANITIZE: a smaller executable with the hostile-input, output, interrupt and
# loader tests, so that tools/sanitize.sh (CI) does not have to build the whole suite with ASan.
if(GRANFRAME_SANITIZE)
  file(GLOB GRANFRAME_HOSTILE_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/errors/*.cpp)
  list(APPEND GRANFRAME_HOSTILE_TEST_SOURCES
    ${CMAKE_CURRENT_SOURCE_DIR}/unit/main.cpp ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_interrupt.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_output.cpp ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_hdf5.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_hdf5_journal.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_checkpoint.cpp ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_registry.cpp
    ${CMAKE_SOURCE_DIR}/plugins/generators/tests/test_generators.cpp ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_cli.cpp)
  add_executable(granframe_hostile_tests ${GRANFRAME_HOSTILE_TEST_SOURCES})
  target_link_libraries(granframe_hostile_tests PRIVATE granframe_core Catch2::Catch2 yaml-cpp nlohmann_json::nlohmann_json ${HDF5_C_LIBRARIES})
  target_include_directories(granframe_hostile_tests PRIVATE ${HDF5_C_INCLUDE_DIRS} ${CMAKE_CURRENT_SOURCE_DIR}/support ${GRANFRAME_INTERNAL_INCLUDES})
  target_compile_definitions(granframe_hostile_tests PRIVATE
    GRANFRAME_SOURCE_DIR="${CMAKE_SOURCE_DIR}" GRANFRAME_BINARY_DIR="${CMAKE_BINARY_DIR}"
    GRANFRAME_EXE="$<TARGET_FILE:granframe>")
  # The executable, the deliberately broken plugins and every real plugin the scenes load.
  add_dependencies(granframe_hostile_tests granframe test_plugin_bad_abi test_plugin_not_a_plugin)
  get_property(plugin_dirs DIRECTORY ${CMAKE_SOURCE_DIR}/plugins PROPERTY SUBDIRECTORIES)
  foreach(d ${plugin_dirs})
    get_property(plugin_targets DIRECTORY ${d} PROPERTY BUILDSYSTEM_TARGETS)
    if(plugin_targets)
      add_dependencies(granframe_hostile_tests ${plugin_targets})
    endif()
  endforeach()
endif()
