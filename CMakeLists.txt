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
# which kept the contact loops scalar (docs/performance.md, "Vector levels").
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
# The OpenMP runtime every target links (one per process): with GCC, LLVM's libomp where it is
# installed (Debian's libomp-dev, which tools/setup.sh installs), else GCC's libgomp. GCC's code
# calls the GOMP_ entry points, which libomp provides under the same symbol versions; its
# barrier spins where libgomp's makes a futex call at every region, and a step has a dozen
# regions (bench/omp_loop.cpp; docs/performance.md, "Threads and their share plan").
# `-DGRANFRAME_OPENMP_RUNTIME=gnu` keeps libgomp.
set(GRANFRAME_OPENMP_RUNTIME "auto" CACHE STRING "OpenMP runtime with GCC: auto (llvm if found), llvm or gnu")
set_property(CACHE GRANFRAME_OPENMP_RUNTIME PROPERTY STRINGS auto llvm gnu)
add_library(granframe_openmp INTERFACE)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND NOT GRANFRAME_OPENMP_RUNTIME STREQUAL "gnu")
  find_package(Threads REQUIRED)
  find_library(GRANFRAME_LIBOMP NAMES omp5 omp)
  if(NOT GRANFRAME_LIBOMP AND GRANFRAME_OPENMP_RUNTIME STREQUAL "llvm")
    message(FATAL_ERROR "GRANFRAME_OPENMP_RUNTIME=llvm: no libomp found (Debian: apt-get install libomp-dev)")
  endif()
endif()
if(GRANFRAME_LIBOMP AND NOT GRANFRAME_OPENMP_RUNTIME STREQUAL "gnu" AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  # -fopenmp to compile the pragmas; at the link, libomp instead of -fopenmp's -lgomp.
  target_compile_options(granframe_openmp INTERFACE $<$<COMPILE_LANGUAGE:CXX>:${OpenMP_CXX_FLAGS}>)
  target_link_libraries(granframe_openmp INTERFACE ${GRANFRAME_LIBOMP} Threads::Threads)
  message(STATUS "granframe: OpenMP runtime ${GRANFRAME_LIBOMP}")
else()
  target_link_libraries(granframe_openmp INTERFACE OpenMP::OpenMP_CXX)
  message(STATUS "granframe: OpenMP runtime of the compiler (${OpenMP_CXX_LIB_NAMES})")
endif()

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
