#!/usr/bin/env bash
# Benchmark: the interactive viewer, on one machine and under mpirun, with the same scripted
# run on the same store and wall, in one script: the fallback frame time it settles on
# (--min-fps calibration), frame times while dragging, and per refinement the time from the
# release to full detail and the bytes read from the brick files (cache and prefetch at work).
#
#   bench/view.sh [X,Y,Z] [workdir]      (default 128,128,128 Shepp-Logan phantom)
#   KIND=histology bench/view.sh ...      the same on an RGBA volume (voxwall synth --kind
#                                         histology: colour from the data, opacity from A)
#   KIND=histology-alpha bench/view.sh ... the same volume in grey: its A channel as a uint8
#                                         volume through a grey TF of alpha A / 255 (a .1dt
#                                         written here): the RGBA frame's opacity, so the same
#                                         rays, leaps and stops
#   TF=PRESET|FILE                        the TF of the viewer and of the CPU table (default gray)
#
# Wall: hiperwall (10x5 tiles) in a 1280-px window; cluster runs use --windowed (50 tile
# windows of 128x80 on the same Xvfb). Session: wait idle, drag, wait idle, reset, wait idle,
# the same drag again, wait idle. Prints a Markdown table (docs/BENCHMARKS.md).
#
# Then the CPU renderer's fallback frame: the same 50 tiles at window scale (128x80 each), view
# (--zoom 2.2 --rotate 20,30,0) and TF, drawn from the store's level L extracted whole, L = 0..3,
# by voxwall_cpu_bench --all-tiles (CpuRayCaster, every core); fps = 1000 / median frame ms.
# CPU_THREADS (default: every core) sets its thread count. "fps if the cores were free":
# 1000 / (CPU ms per frame / threads), what the frame's CPU time allows when no other work
# shares the cores (the development VM is shared by several builds). RANKS="" skips the viewer runs.
set -euo pipefail
DIMS=${1:-128,128,128}
WORK=${2:-/tmp/voxwall-bench-view}
VOXWALL=${VOXWALL:-$(cd "$(dirname "$0")/.." && pwd)/build/voxwall}
MPIRUN=${MPIRUN:-mpirun --allow-run-as-root --oversubscribe --mca btl_vader_single_copy_mechanism none}
RANKS=${RANKS-1 3 5}
CPU_BENCH=${VOXWALL_CPU_BENCH:-$(dirname "$VOXWALL")/voxwall_cpu_bench}
export LP_NUM_THREADS=${LP_NUM_THREADS:-1}
mkdir -p "$WORK"

KIND=${KIND:-shepp-logan}
SRC="$WORK/p.nii"
COLOUR_ARGS=()
CONVERT_ARGS=()
case $KIND in
  histology)
    SRC="$WORK/p.nrrd"  # the RGBA kind is written as NRRD only
    COLOUR_ARGS=(--channels 4 --interp rgba) ;;
  histology-alpha)
    "$VOXWALL" synth "$WORK/rgba.nrrd" --dims "$DIMS" --kind histology --force --no-progress >/dev/null
    "$VOXWALL" convert "$WORK/rgba.nrrd" "$WORK/rgba.store" --levels 0 --force --no-progress >/dev/null
    rm -f "$WORK/rgba.raw"
    "$VOXWALL" -q extract "$WORK/rgba.store" "$WORK/rgba.raw" --level 0 >/dev/null
    python3 -c "import sys; open(sys.argv[2], 'wb').write(open(sys.argv[1], 'rb').read()[3::4])" \
      "$WORK/rgba.raw" "$WORK/p.raw"
    SRC="$WORK/p.raw"
    CONVERT_ARGS=(--format raw --dims "$DIMS" --type uint8)
    # grey and alpha = the value over 255 (the gray preset's alpha tops at 0.5)
    python3 -c "print(256); [print(*[i / 255] * 4) for i in range(256)]" > "$WORK/alpha.1dt"
    TF=${TF:-$WORK/alpha.1dt} ;;
esac
[ "$KIND" = histology-alpha ] || "$VOXWALL" synth "$SRC" --dims "$DIMS" --kind "$KIND" --force --no-progress >/dev/null
"$VOXWALL" convert "$SRC" "$WORK/store" "${CONVERT_ARGS[@]}" --depth 3 --levels 3 --force --no-progress >/dev/null
cat >"$WORK/script.json" <<'JSON'
{"events": [
  {"type": "wait", "until": "idle", "timeout": 300},
  {"type": "drag", "from": [0.5, 0.55], "to": [0.55, 0.3], "frames": 8},
  {"type": "wait", "until": "idle", "timeout": 300},
  {"type": "key", "key": "r"},
  {"type": "wait", "until": "idle", "timeout": 300},
  {"type": "drag", "from": [0.5, 0.55], "to": [0.55, 0.3], "frames": 8},
  {"type": "wait", "until": "idle", "timeout": 300},
  {"type": "quit"}
]}
JSON

Xvfb :97 -screen 0 2700x600x24 -nolisten tcp -noreset >/dev/null 2>&1 &
XPID=$!
trap 'kill $XPID 2>/dev/null' EXIT
sleep 1
export DISPLAY=:97
ARGS="$WORK/store --wall hiperwall --window-width 1280 --zoom 2.2 --rotate 20,30,0 --budget 64k --refine-ms 40 --script $WORK/script.json${TF:+ --tf $TF}"

echo "| ranks | fallback level | fallback frame ms | drag frame ms (mean) | full detail ms after release (1/2/3/4) | KB read by refinement (1/2/3/4) | KB prefetched |"
echo "| --- | --- | --- | --- | --- | --- | --- |"
for n in $RANKS; do
  log="$WORK/log-$n.jsonl"
  if [ "$n" = 1 ]; then
    "$VOXWALL" view $ARGS --log "$log" >/dev/null 2>&1
  else
    $MPIRUN -x LP_NUM_THREADS -x DISPLAY -np "$n" "$VOXWALL" view $ARGS --windowed --log "$log" >/dev/null 2>&1
  fi
  python3 - "$log" "$n" <<'PY'
import json, sys
ev = [json.loads(l) for l in open(sys.argv[1]) if l.strip()]
fb = [e for e in ev if e["event"] == "fallback"][-1]
drag = [e["ms"] for e in ev if e["event"] == "frame" and e["dragging"]]
done = [e for e in ev if e["event"] == "refined"]
full = "/".join(f'{e["sinceReleaseMs"]:.0f}' for e in done)
kb = "/".join(f'{e["stats"]["bytesRead"] / 1024:.0f}' for e in done)
pre = [e for e in ev if e["event"] == "exit"][-1]["prefetchStats"]["bytesRead"] / 1024
print(f'| {sys.argv[2]} | {fb["level"]} | {fb["frameMs"]:.0f} | {sum(drag) / max(1, len(drag)):.0f} | {full} | {kb} | {pre:.0f} |')
PY
done

echo
echo "CPU renderer, 50-tile fallback frame of the $KIND volume (128x80 tiles, $(nproc) cores, load $(cut -d' ' -f1 /proc/loadavg)):"
echo
echo "| level | level dims | frame ms (median of 10) | fps | CPU ms per frame (all threads) | fps if the cores were free | M samples per frame | M samples/s per core |"
echo "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: |"
for level in 0 1 2 3; do
  rm -f "$WORK/level$level.raw"
  "$VOXWALL" -q extract "$WORK/store" "$WORK/level$level.raw" --level "$level" >/dev/null
  ldims=$(python3 -c "import math,sys; d=[int(v) for v in sys.argv[1].split(',')]; print(','.join(str(math.ceil(v / 2**int(sys.argv[2]))) for v in d))" "$DIMS" "$level")
  r=$("$CPU_BENCH" --raw "$WORK/level$level.raw" --dims "$ldims" --wall hiperwall --all-tiles --tile-size 128x80 \
      --zoom 2.2 --rotate 20,30,0 --tf "${TF:-gray}" --repeat 10 ${CPU_THREADS:+--threads $CPU_THREADS} \
      "${COLOUR_ARGS[@]}")
  python3 - "$r" "$level" "$ldims" <<'PY'
import json, sys
d = json.loads(sys.argv[1])
free = 1000.0 / (d["cpu_ms"] / d["threads"])
print(f'| {sys.argv[2]} | {sys.argv[3].replace(",", "x")} | {d["ms"]:.1f} | {d["fps"]:.0f} | {d["cpu_ms"]:.1f} | {free:.0f} | {d["samples"] / 1e6:.2f} | {d["samples_per_s_per_thread"] / 1e6:.1f} |')
PY
done
