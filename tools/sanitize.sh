#!/usr/bin/env bash
# Builds build-asan with AddressSanitizer + UBSan (GRANFRAME_SANITIZE=ON) and runs tests under
# them, stopping at the first error: tools/sanitize.sh [full]
#   (default) granframe_hostile_tests: malformed scenes, data files, plugins and checkpoints
#             (tests/errors), kill/resume, output, HDF5, checkpoint, registry, generator and CLI
#             tests, with the sanitized granframe executable and plugins (the CI run);
#   full      the whole Catch2 suite (slow: builds every test with ASan).
set -euo pipefail
cd "$(dirname "$0")/.."
build=${GRANFRAME_ASAN_BUILD:-build-asan}
jobs=${GRANFRAME_JOBS:-2}
if [ ! -f "$build/build.ninja" ]; then
  # -O1 keeps ASan stacks readable and the build fast; RelWithDebInfo gives file:line in reports.
  cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g" \
    -DGRANFRAME_SANITIZE=ON
fi
if [ "${1:-}" = "full" ]; then
  nice -n 10 ninja -C "$build" -j"$jobs"
else
  nice -n 10 ninja -C "$build" -j"$jobs" granframe_hostile_tests  # with granframe and every plugin
fi
# Leak checking stays on; an error anywhere (a plugin, the loader) stops the process non-zero.
export ASAN_OPTIONS=${ASAN_OPTIONS:-halt_on_error=1:abort_on_error=0:detect_leaks=1:strict_string_checks=1:detect_stack_use_after_return=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1}
# yaml-cpp, HDF5 and OpenMP are not instrumented; their one-off allocations are not our leaks.
export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$PWD/tools/lsan.supp:print_suppressions=0}
cd "$build"
if [ "${1:-}" = "full" ]; then
  nice -n 10 ./bin/granframe_tests
else
  nice -n 10 ./bin/granframe_hostile_tests
fi
echo "sanitize.sh: no ASan/UBSan error"
