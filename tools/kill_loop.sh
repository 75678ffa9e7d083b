#!/usr/bin/env bash
# SIGKILLs real granframe runs at random times and reads what each leaves, as it lies and after
# `granframe recover` (the figures of docs/output.md, "How the file stays readable"):
#   tools/kill_loop.sh [-n KILLS] [-g GRANFRAME]      (default 300 kills, build/bin/granframe)
# The scene is the interrupt test's (64 spheres, a flush every 5000 steps, ~0.4 s a run); each
# run is killed after 5-355 ms. A file "reads" when h5py (Debian's, /usr/bin/python3) visits
# every dataset and attribute. Prints one line per kill, then the counts.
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
cat > "$work/scene.yaml" << 'EOF'
granframe: 1
name: interrupt
seed: 11
materials: {glass: {density: 2700}}
domain: {box: [[0, 0, 0], [0.0048, 0.0048, 0.0048]], periodic: true}
particles:
  - {generate: lattice, diameter: 0.001, spacing: 0.0012, material: glass, random_velocity: 0.05,
     region: {box: [[0, 0, 0], [0.0048, 0.0048, 0.0048]]}}
integrator: {type: velocity_verlet, dt: 1.0e-6}
interactions:
  - {type: elastic/linear, kn: 1000}
  - {type: damping/normal_viscous, alpha_n: 0.3}
observers:
  - {type: snapshot, every: 2000, at: end}
output: {series_every: 50, flush_every: 5000, checkpoint_every_s: 0.1}
stages:
  - {name: first, until: {steps: 40000}}
  - {name: second, set: {integrator.dt: 5.0e-7}, until: {steps: 60000}}
EOF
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
  "$exe" run "$work/scene.yaml" -o "$d" --quiet --threads 1 > /dev/null 2>&1 &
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
