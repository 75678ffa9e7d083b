#!/usr/bin/env bash
# SIGKILLs real granframe runs at random times and reads what each leaves, as it lies and after
# `granframe recover` (the figures of docs/output.md, "How the file stays readable"):
#   tools/kill_loop.sh [-n KILLS] [-g GRANFRAME]      (default 300 kills, build/bin/granframe)
# The scene is the interrupt tests' (tests/support/interrupt.yaml: 64 spheres, a flush every 5000
# steps, ~0.4 s a run); each run is killed after 5-355 ms. A file "reads" when h5py (Debian's,
# /usr/bin/python3) visits every dataset and attribute. Prints one line per kill, then the counts.
set -euo pipefail
cd "$(dirname "$0")/.."
kills=300 exe=build/bin/granframe
while getopts "n:g:" o; do
  case $o in
    n) kills=$OPTARG ;;
    g) exe=$OPTARG ;;
    *) sed -n '2,7p' "$0" >&2; exit 2 ;;
  esac
done
if ! /usr/bin/python3 -c 'import h5py' 2> /dev/null; then
  echo "kill_loop: /usr/bin/python3 has no h5py (apt-get install python3-h5py)" >&2
  exit 2
fi
[ -x "$exe" ] || { echo "kill_loop: no granframe at $exe (build first, or -g PATH)" >&2; exit 2; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cat > "$work/read.py" << 'EOF'
import sys, h5py
with h5py.File(sys.argv[1], "r") as f:
    def visit(name, obj):
        if isinstance(obj, h5py.Dataset):
            obj[()]
        for k in obj.attrs:
            obj.attrs[k]
    f.visititems(visit)
EOF
reads() { /usr/bin/python3 "$work/read.py" "$1" > /dev/null 2>&1; }
ended=0 broken_raw=0 broken_after=0 rolled=0
for k in $(seq 1 "$kills"); do
  d=$work/run
  rm -rf "$d"
  "$exe" run tests/support/interrupt.yaml -o "$d" --quiet --threads 1 > /dev/null 2>&1 &
  pid=$!
  t=0.$(printf "%03d" $((RANDOM % 350 + 5)))
  sleep "$t"
  kill -9 "$pid" 2> /dev/null || true
  wait "$pid" 2> /dev/null || true
  if [ ! -f "$d/results.h5.tmp" ]; then
    ended=$((ended + 1)); echo "$k: killed at ${t} s: the run had ended"; continue
  fi
  cp "$d/results.h5.tmp" "$work/raw.h5"
  raw=reads; reads "$work/raw.h5" || { raw=broken; broken_raw=$((broken_raw + 1)); }
  said=$("$exe" recover "$d")
  case $said in *"rolled back"*) rolled=$((rolled + 1)) ;; esac
  after=reads; reads "$d/results.h5.tmp" || { after=broken; broken_after=$((broken_after + 1)); }
  echo "$k: killed at ${t} s: as it lay $raw, after recover $after; ${said#*: }"
done
echo "kills: $kills; after the run had ended: $ended; files that did not read as they lay: $broken_raw;" \
     "journals rolled back: $rolled; files that did not read after granframe recover: $broken_after"
