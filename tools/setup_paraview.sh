#!/usr/bin/env bash
# Installs Debian's ParaView (pvpython, pvbatch) for the XDMF rendering test; kept apart from
# tools/setup.sh because it is large (about 140 packages, several hundred MB) and only that test
# needs it. Debian builds ParaView against X11 OpenGL (no EGL/OSMesa), so rendering without a
# display needs a virtual X server: xvfb (xvfb-run -a -s "-screen 0 1024x768x24 -noreset" pvpython ...).
set -euo pipefail
if command -v pvpython >/dev/null 2>&1 && command -v xvfb-run >/dev/null 2>&1; then
  echo "setup_paraview: pvpython present ($(command -v pvpython))"
  exit 0
fi
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
start=$(date +%s)
$SUDO apt-get update -qq
# No recommends: the GUI documentation and examples are not needed to render offscreen.
$SUDO apt-get install -y -qq --no-install-recommends paraview python3-paraview xvfb xauth
echo "setup_paraview: installed in $(( $(date +%s) - start )) s"
