#!/usr/bin/env bash
# ctest test: a granframe run's results.xdmf opens in Debian's ParaView and renders a PNG.
# Skips (exit 77) when pvpython or xvfb-run is missing: install them with tools/setup_paraview.sh.
set -euo pipefail
granframe=$1
work=$2
here=$(cd "$(dirname "$0")" && pwd)
if ! command -v pvpython >/dev/null 2>&1; then
  echo "SKIPPED: pvpython not found; install ParaView with tools/setup_paraview.sh"
  exit 77
fi
# Debian's ParaView renders through X11 OpenGL only: without a display, a virtual one.
run_pv=(pvpython --force-offscreen-rendering)
if [ -z "${DISPLAY:-}" ]; then
  if ! command -v xvfb-run >/dev/null 2>&1; then
    echo "SKIPPED: no DISPLAY and no xvfb-run; install xvfb with tools/setup_paraview.sh"
    exit 77
  fi
  # -noreset: ParaView probes the display with a first connection; a server that resets when
  # that client leaves refuses the next one ("bad X server connection") about one time in three.
  run_pv=(xvfb-run -a -s "-screen 0 1024x768x24 -noreset" pvpython)
fi
rm -rf "$work"
"$granframe" run "$here/scene.yaml" -o "$work" --quiet
test -f "$work/results.xdmf"
# 64 spheres, snapshots at steps 500, 1000, 1500.
"${run_pv[@]}" "$here/render_xdmf.py" "$work/results.xdmf" "$work/last_snapshot.png" 64 3
