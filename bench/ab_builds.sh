#!/bin/bash
# A/B of granframe builds on one scene: runs each build in turn, alternating, pinned, and prints
# per build its times (s per particle-step, the run's own step-loop figure), their median, and
# the median of each timer-table row (us per step). A "build" is a build tree
# or a copy of its bin/, lib/ and plugins/ (cp -r build/{bin,lib,plugins} /tmp/old): the
# library path is set to its lib/, from which the kernel finds ../plugins.
#
#   bench/ab_builds.sh [-n RUNS] [-t THREADS] [-c CPUS] SCENE BUILD...
#   bench/ab_builds.sh -n 5 -t 2 -c 0,1 bench/dry_periodic_8000.yaml /tmp/old build
#
# Pinned (taskset -c CPUS, default core 1 for one thread, 0,1 otherwise) with
# OMP_WAIT_POLICY=active, as bench/run_bench.py runs a quiet machine. Run nothing else
# meanwhile: alternation cancels slow drifts of the machine, not a competing job.
set -euo pipefail
runs=5 threads=1 cpus=""
while getopts "n:t:c:" o; do
  case $o in
    n) runs=$OPTARG ;;
    t) threads=$OPTARG ;;
    c) cpus=$OPTARG ;;
    *) sed -n '2,13p' "$0" >&2; exit 2 ;;
  esac
done
shift $((OPTIND - 1))
if [ $# -lt 2 ]; then sed -n '2,13p' "$0" >&2; exit 2; fi
scene=$1; shift
[ -n "$cpus" ] || { [ "$threads" = 1 ] && cpus=1 || cpus=0,1; }
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
for b in "$@"; do
  [ -x "$b/bin/granframe" ] || { echo "ab_builds: $b/bin/granframe: no such executable" >&2; exit 2; }
done
for r in $(seq "$runs"); do
  for b in "$@"; do
    log="$out/$(echo "$b" | tr '/' '_').$r"
    OMP_WAIT_POLICY=active LD_LIBRARY_PATH="$b/lib" taskset -c "$cpus" "$b/bin/granframe" run "$scene" \
      -o "$out/run" --threads "$threads" > "$log" 2>&1 || { echo "ab_builds: $b failed, see its log:" >&2; tail -5 "$log" >&2; exit 1; }
  done
done
for b in "$@"; do
  key=$(echo "$b" | tr '/' '_')
  cat "$out/$key".* | awk -v name="$b" '
    function median(list,   n, a, i, j, t) {
      n = split(list, a, " ")
      for (i = 1; i <= n; i++) for (j = i + 1; j <= n; j++) if (a[j] < a[i]) { t = a[i]; a[i] = a[j]; a[j] = t }
      return n % 2 ? a[(n + 1) / 2] : (a[n / 2] + a[n / 2 + 1]) / 2
    }
    /s per particle-step\)/ { match($0, /, [0-9.e+-]+ s per particle-step/); t = substr($0, RSTART + 2, RLENGTH - 21); times = times " " t }
    / us\/step / { row = $0; sub(/.*us\/step  /, "", row); per[row] = per[row] " " $5 }
    END {
      printf "%s\n  s per particle-step: %s   median %.4g\n", name, times, median(times)
      n = 0
      for (row in per) { n++; name_of[n] = row; m[n] = median(per[row]) }
      for (i = 1; i <= n; i++) for (j = i + 1; j <= n; j++)
        if (m[j] > m[i]) { t = m[i]; m[i] = m[j]; m[j] = t; t = name_of[i]; name_of[i] = name_of[j]; name_of[j] = t }
      for (i = 1; i <= n; i++) printf "  %-60s median %8.2f us/step\n", name_of[i], m[i]
    }'
done
