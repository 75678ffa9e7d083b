#!/usr/bin/env bash
# Fuzzes the scene loader with libFuzzer for a bounded time: tools/fuzz.sh [seconds] (default 60).
# Builds build-fuzz with clang (ASan + UBSan + coverage), runs tests/fuzz/fuzz_scene on the seed
# corpus tests/fuzz/corpus, and exits non-zero if an input crashed; the input is saved in
# build-fuzz/crashes/ (add it to tests/errors/scenes/ once the loader is fixed).
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-60}
build=${GRANFRAME_FUZZ_BUILD:-build-fuzz}
jobs=${GRANFRAME_JOBS:-2}
command -v clang++ >/dev/null || { echo "fuzz.sh: clang++ not found (apt-get install clang libclang-rt-14-dev)" >&2; exit 2; }
if [ ! -f "$build/build.ninja" ]; then
  cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
    -DGRANFRAME_FUZZ=ON -DGRANFRAME_BUILD_TESTS=OFF
fi
# The plugins are needed too: the loader dlopen()s those providing a scene's types.
nice -n 10 ninja -C "$build" -j"$jobs"
mkdir -p "$build/crashes" "$build/corpus"
# New inputs found go to build-fuzz/corpus (kept between runs); the committed seeds stay read-only.
export ASAN_OPTIONS=${ASAN_OPTIONS:-halt_on_error=1:detect_leaks=0:allocator_may_return_null=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1}
status=0
nice -n 10 "$build/bin/fuzz_scene" "$build/corpus" tests/fuzz/corpus \
  -dict=tests/fuzz/scene.dict -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
  -max_len=4096 -artifact_prefix="$build/crashes/" -print_final_stats=1 || status=$?
if [ "$status" -ne 0 ]; then
  echo "fuzz.sh: the loader failed on an input; see $build/crashes/" >&2
  ls -l "$build/crashes" >&2
  exit 1
fi
echo "fuzz.sh: no crash in ${seconds} s"
