#!/usr/bin/env bash
# Benchmark: a render node's windowed frame with the GL backend: the plain path (render
# offscreen, read the RGBA32F target back, composite on the CPU, upload into each window,
# downscale the mosaic's copy on the CPU) against the TilePicture path (windows sharing the
# backend's context draw its texture in-GPU; only the mosaic-size copy is read back). One
# process, alternating frames, 2 tiles per node, on its own Xvfb.
#
#   bench/node_windows.sh [sizes...]      (default 1280x800 2560x1600)
set -euo pipefail
BENCH=${BENCH:-$(cd "$(dirname "$0")/.." && pwd)/build/voxwall_present_bench}
SIZES=${*:-1280x800 2560x1600}
export LP_NUM_THREADS=${LP_NUM_THREADS:-1}
exec 3< <(Xvfb -displayfd 1 -screen 0 2600x1700x24 -noreset 2>/dev/null)
XPID=$!
read -r -u 3 DISPLAYNO
trap 'kill $XPID 2>/dev/null || true' EXIT
export DISPLAY=":$DISPLAYNO"
echo "Machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), $(free -g | awk '/Mem:/{print $2}') GiB RAM; load average at start $(cut -d' ' -f1 /proc/loadavg); LP_NUM_THREADS=$LP_NUM_THREADS"
# A small volume: the draw is the same in both paths; what differs is what follows it.
for s in $SIZES; do
  for g in 0 0.2; do
    "$BENCH" --tiles 2 --size "$s" --mosaic-div 4 --frames "${FRAMES:-5}" --dims 16 --background "$g"
  done
done
echo "load average at end $(cut -d' ' -f1 /proc/loadavg)"
