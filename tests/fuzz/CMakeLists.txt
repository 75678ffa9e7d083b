# libFuzzer target for the scene loader (GRANFRAME_FUZZ=ON with clang; run by tools/fuzz.sh).
add_executable(fuzz_scene fuzz_scene.cpp)
target_link_libraries(fuzz_scene PRIVATE granframe_core yaml-cpp)
target_include_directories(fuzz_scene PRIVATE ${CMAKE_SOURCE_DIR}/core/src ${CMAKE_SOURCE_DIR}/core/src/scene
                           ${CMAKE_SOURCE_DIR}/core/src/plugins)
target_compile_options(fuzz_scene PRIVATE -fsanitize=fuzzer)
target_link_options(fuzz_scene PRIVATE -fsanitize=fuzzer)
