cmake_minimum_required(VERSION 3.20)
project(granframe VERSION 0.1.0 LANGUAGES C CXX)

# Release unless asked otherwise: a DEM code built without optimisation is unusable.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(GRANFRAME_BUILD_TESTS "Build the test suite" ON)
option(GRANFRAME_NATIVE "Optimise for this machine's CPU (-march=native)" OFF)
option(GRANFRAME_SANITIZE "Build everything with AddressSanitizer and UBSan (tools/sanitize.sh)" OFF)
option(GRANFRAME_FUZZ "Build the libFuzzer target of the scene loader, tests/fuzz (clang only; tools/fuzz.sh)" OFF)

# Value-safe floating-point options (IEEE results unchanged, no reassociation): nothing here reads
# errno after a math call or the FP exception flags, and without them std::sqrt carries an errno
# branch and a possible call, and a select between a division and 0 cannot be made branch-free,
# which kept the contact loops scalar (docs/performance.md).
# -ffp-contract=off: no a*b+c fused into one FMA (rounded once instead of twice), so that the
# kernels simd.hpp compiles for AVX2/AVX-512 give the baseline build's numbers bit for bit (Clang
# contracts by default). It is also an interface option of the SDK, for plugins built outside.
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  add_compile_options($<$<COMPILE_LANGUAGE:CXX>:-fno-math-errno> $<$<COMPILE_LANGUAGE:CXX>:-fno-trapping-math>
                      $<$<COMPILE_LANGUAGE:CXX>:-ffp-contract=off>)
endif()

# Sanitizers apply to every target, plugins included, so that a bad read anywhere is caught.
if(GRANFRAME_SANITIZE OR GRANFRAME_FUZZ)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(GRANFRAME_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "GRANFRAME_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang")
  endif()
  # Coverage feedback for the whole kernel; only the fuzz target links the libFuzzer driver.
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(spdlog REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS CXX)

# Every granframe artefact lands in one tree so the executable finds the plugins beside it.
set(GRANFRAME_PLUGIN_DIR ${CMAKE_BINARY_DIR}/plugins)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

set(GRANFRAME_WARNINGS -Wall -Wextra -Wpedantic -Wno-unused-parameter)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_SOURCE_DIR}/cmake)
include(GNUInstallDirs)
include(GranframePlugin)

add_subdirectory(core)
add_subdirectory(plugins)
# cmake --install: a prefix with bin/granframe, the SDK, the plugins and find_package(granframe).
include(GranframeInstall)

if(GRANFRAME_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(GRANFRAME_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
