# core/src is in rooms by job (docs/architecture.md); the CLI's main.cpp builds the executable.
file(GLOB_RECURSE GRANFRAME_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
list(FILTER GRANFRAME_CORE_SOURCES EXCLUDE REGEX ".*/cli/main\\.cpp$")

add_library(granframe_core SHARED ${GRANFRAME_CORE_SOURCES})
add_library(granframe::core ALIAS granframe_core)
# The plugin SDK: the name plugins link, in the tree and (exported) from an installation.
add_library(granframe::sdk ALIAS granframe_core)
target_include_directories(granframe_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(granframe_core PUBLIC cxx_std_20)
# simd.hpp's guarantee (the same numbers at every vector level) needs no FMA contraction.
target_compile_options(granframe_core INTERFACE $<$<COMPILE_LANG_AND_ID:CXX,GNU,Clang>:-ffp-contract=off>)
# And what lets a law's loop vectorise (the top-level CMakeLists.txt says why): an out-of-tree law
# gets the in-tree laws' code.
target_compile_options(granframe_core INTERFACE $<$<COMPILE_LANG_AND_ID:CXX,GNU,Clang>:-fno-math-errno>
                       $<$<COMPILE_LANG_AND_ID:CXX,GNU,Clang>:-fno-trapping-math>)
# A block loop that copies a column stays a loop the vectoriser compiles in place: as a call to
# memcpy (what GCC makes of it otherwise) it costs more than the copy.
target_compile_options(granframe_core PUBLIC $<$<COMPILE_LANG_AND_ID:CXX,GNU>:-fno-tree-loop-distribute-patterns>)
target_link_libraries(granframe_core
  PUBLIC Eigen3::Eigen spdlog::spdlog
  PRIVATE yaml-cpp ${HDF5_C_LIBRARIES} nlohmann_json::nlohmann_json granframe_openmp ${CMAKE_DL_LIBS})
# Internal headers are named from core/src ("run/simulation.hpp"); they are not part of the SDK.
target_include_directories(granframe_core PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src ${HDF5_C_INCLUDE_DIRS})
target_compile_definitions(granframe_core PRIVATE ${HDF5_C_DEFINITIONS})
target_compile_options(granframe_core PRIVATE ${GRANFRAME_WARNINGS})
if(GRANFRAME_NATIVE)
  target_compile_options(granframe_core PUBLIC -march=native)
endif()

# Version and build fingerprint: a plugin compiled against another kernel is refused.
# The plugin ABI: bumped whenever a change to the SDK headers breaks binary compatibility.
set(GRANFRAME_ABI_VERSION 7)
string(TIMESTAMP GRANFRAME_BUILD_DATE "%Y-%m-%d" UTC)
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/version.hpp.in
               ${CMAKE_CURRENT_BINARY_DIR}/include/granframe/version.hpp @ONLY)

add_executable(granframe ${CMAKE_CURRENT_SOURCE_DIR}/src/cli/main.cpp)
target_include_directories(granframe PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(granframe PRIVATE granframe_core CLI11::CLI11 nlohmann_json::nlohmann_json yaml-cpp granframe_openmp)
target_compile_options(granframe PRIVATE ${GRANFRAME_WARNINGS})
