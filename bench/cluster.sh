#!/usr/bin/env bash
# Benchmark: the cluster render loop on the hiperwall preset (10x5 tiles, 25 nodes) at reduced
# scale, for 1, 3, 5 and 9 ranks: frame time while interacting (fallback texture) and while
# refining, and the time to full detail after a view change (paper 5.2, Fig. 7).
#
#   bench/cluster.sh [X,Y,Z] [workdir]      (default 256,256,256 uint8 synthetic)
#
# 1 rank is one process without mpirun (front-end and node at once); N > 1 is mpirun -np N:
# rank 0 the front-end, N-1 render ranks sharing the 50 tiles (the wall has 25 nodes, so the
# tiles are spread, with a warning). Tiles are rendered at --scale 0.05 (128x80 px), the tile
# budget and fallback budget are scaled down with the volume. --refine-ms 0: the refinement
# steps as fast as every node's loads allow, so "full detail" measures loading + drawing.
# Prints a Markdown table (paste it into docs/BENCHMARKS.md).
set -euo pipefail
DIMS=${1:-256,256,256}
WORK=${2:-/tmp/voxwall-bench-cluster}
VOXWALL=${VOXWALL:-$(cd "$(dirname "$0")/.." && pwd)/build/voxwall}
MPIRUN=${MPIRUN:-mpirun --allow-run-as-root --oversubscribe --mca btl_vader_single_copy_mechanism none}
RANKS=${RANKS:-1 3 5 9}
export LP_NUM_THREADS=${LP_NUM_THREADS:-1}
mkdir -p "$WORK"

"$VOXWALL" synth "$WORK/vol.raw" --dims "$DIMS" --force --no-progress >/dev/null
"$VOXWALL" convert "$WORK/vol.raw" "$WORK/store" --dims "$DIMS" --levels 4 --force --no-progress >/dev/null
cat >"$WORK/path.json" <<'JSON'
[
  {"view": {"rotate": [0, 0, 0]}, "interacting": true, "frames": 4, "to": {"rotate": [10, 30, 0]}},
  {"until": "refined"},
  {"interacting": true, "frames": 4, "to": {"rotate": [20, 60, 5], "zoom": 1.3}},
  {"until": "refined"}
]
JSON
ARGS=(-q render "$WORK/store" --wall hiperwall --scale 0.05 --budget 128k --fallback-budget 32k
      --camera-path "$WORK/path.json" --refine-ms 0 --no-tile-images)

echo "Machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), $(free -g | awk '/Mem:/{print $2}') GiB RAM; load average at start $(cut -d' ' -f1 /proc/loadavg); LP_NUM_THREADS=$LP_NUM_THREADS"
echo "Volume: synthetic $DIMS uint8, 4 levels; wall: hiperwall (50 tiles) at scale 0.05; tile budget 128k voxels, fallback 32k"
echo
echo "| ranks | render ranks | tiles per render rank | interacting frame ms | refining frame ms | time to full detail ms (mean of 2 view changes) | refinement frames | vs 1 rank (full detail) |"
echo "|---:|---:|---:|---:|---:|---:|---:|---:|"
base=""
for n in $RANKS; do
  out="$WORK/out-$n"
  rm -rf "$out"
  if [ "$n" = 1 ]; then
    "$VOXWALL" "${ARGS[@]}" --out "$out" >/dev/null 2>&1
  else
    $MPIRUN -np "$n" "$VOXWALL" "${ARGS[@]}" --out "$out" >/dev/null 2>&1
  fi
  row=$(python3 - "$out/stats.json" "$n" "${base:-0}" <<'PY'
import json, sys
s = json.load(open(sys.argv[1])); n = int(sys.argv[2]); base = float(sys.argv[3])
fr = s["frames"]
inter = [f["ms"] for f in fr if f["interacting"]]
still = [f["ms"] for f in fr if not f["interacting"]]
ref = s["refinements"]
full = sum(r["ms"] for r in ref) / len(ref)
frames = sum(r["frames"] for r in ref) / len(ref)
workers = max(1, n - 1)
speed = "1.00" if base == 0 else "%.2f" % (base / full)
print("%d|%d|%d|%.0f|%.0f|%.0f|%.1f|%s|%.3f" % (n, workers, (50 + workers - 1) // workers,
      sum(inter) / len(inter), sum(still) / len(still), full, frames, speed, full))
PY
)
  IFS='|' read -r c1 c2 c3 c4 c5 c6 c7 c8 full <<<"$row"
  [ -z "$base" ] && base=$full
  echo "| $c1 | $c2 | $c3 | $c4 | $c5 | $c6 | $c7 | $c8 |"
done
rm -rf "$WORK"
