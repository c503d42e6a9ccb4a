#!/usr/bin/env bash
# Benchmark: the interactive viewer, on one machine and under mpirun, with the same scripted
# session on the same store and wall, in one script: the fallback frame time it settles on
# (--min-fps calibration), frame times while dragging, and per refinement the time from the
# release to full detail and the bytes read from the brick files (cache and prefetch at work).
#
#   bench/view.sh [X,Y,Z] [workdir]      (default 128,128,128 Shepp-Logan phantom)
#
# Wall: hiperwall (10x5 tiles) in a 1280-px window; cluster runs use --windowed (50 tile
# windows of 128x80 on the same Xvfb). Session: wait idle, drag, wait idle, reset, wait idle,
# the same drag again, wait idle. Prints a Markdown table (docs/BENCHMARKS.md).
set -euo pipefail
DIMS=${1:-128,128,128}
WORK=${2:-/tmp/voxwall-bench-view}
VOXWALL=${VOXWALL:-$(cd "$(dirname "$0")/.." && pwd)/build/voxwall}
MPIRUN=${MPIRUN:-mpirun --allow-run-as-root --oversubscribe --mca btl_vader_single_copy_mechanism none}
RANKS=${RANKS:-1 3 5}
export LP_NUM_THREADS=${LP_NUM_THREADS:-1}
mkdir -p "$WORK"

"$VOXWALL" synth "$WORK/p.nii" --dims "$DIMS" --kind shepp-logan --force --no-progress >/dev/null
"$VOXWALL" convert "$WORK/p.nii" "$WORK/store" --depth 3 --levels 3 --force --no-progress >/dev/null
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

Xvfb :97 -screen 0 2700x600x24 -nolisten tcp >/dev/null 2>&1 &
XPID=$!
trap 'kill $XPID 2>/dev/null' EXIT
sleep 1
export DISPLAY=:97
ARGS="$WORK/store --wall hiperwall --window-width 1280 --zoom 2.2 --rotate 20,30,0 --budget 64k --refine-ms 40 --script $WORK/script.json"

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
