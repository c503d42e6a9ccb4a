#!/usr/bin/env bash
# Benchmark: convert and extract throughput and peak memory on a synthetic volume, side by side
# with a plain copy of the same bytes and with `zstd -1 -T0` on them, in one script on one machine.
#
#   bench/convert.sh [X,Y,Z] [workdir]      (default 1024,1024,1024 = 1 GiB of uint8)
#
# Prints a Markdown table (paste it into docs/BENCHMARKS.md). All files are read warm from the
# page cache (the synth step just wrote them); times are wall-clock seconds, CPU is user+sys.
set -euo pipefail
DIMS=${1:-1024,1024,1024}
WORK=${2:-/tmp/voxwall-bench}
VOXWALL=${VOXWALL:-$(cd "$(dirname "$0")/.." && pwd)/build/voxwall}
mkdir -p "$WORK"
RAW="$WORK/vol.raw"

measure() {  # label, command...: prints "label wall cpu maxrss_kb"
  local label=$1; shift
  /usr/bin/time -o "$WORK/time.txt" -f "%e %U %S %M" "$@" >/dev/null 2>&1
  read -r wall user sys rss <"$WORK/time.txt"
  echo "$label $wall $(echo "$user + $sys" | bc) $rss"
}

"$VOXWALL" synth "$RAW" --dims "$DIMS" --force --no-progress >/dev/null
BYTES=$(stat -c %s "$RAW")
MB=$(echo "scale=1; $BYTES / 1000000" | bc)

rows=()
rm -f "$WORK/copy.raw"; rows+=("$(measure "cp" cp "$RAW" "$WORK/copy.raw")"); rm -f "$WORK/copy.raw"
rm -f "$WORK/vol.zst"; rows+=("$(measure "zstd-1-T0" zstd -1 -T0 -q -f "$RAW" -o "$WORK/vol.zst")")
ZST=$(stat -c %s "$WORK/vol.zst"); rm -f "$WORK/vol.zst"
rows+=("$(measure "convert" "$VOXWALL" convert "$RAW" "$WORK/store" --dims "$DIMS" --type uint8 --force --no-progress)")
rows+=("$(measure "convert-depth2-levels2" "$VOXWALL" convert "$RAW" "$WORK/store2" --dims "$DIMS" --type uint8 --depth 2 --levels 2 --force --no-progress)")
STORED=$("$VOXWALL" info "$WORK/store" --json | python3 -c 'import json,sys; print(json.load(sys.stdin)["bytes_stored"])')
for k in 0 1 2; do
  rm -f "$WORK/x$k.raw"
  rows+=("$(measure "extract-level$k" "$VOXWALL" extract "$WORK/store" "$WORK/x$k.raw" --level $k)")
  rm -f "$WORK/x$k.raw"
done
rm -rf "$WORK/store2"

echo "Machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), $(free -g | awk '/Mem:/{print $2}') GiB RAM; load average at start $(cut -d' ' -f1 /proc/loadavg)"
echo "Input: synthetic $DIMS uint8 ($MB MB); zstd -1 output $(echo "scale=1; $ZST*100/$BYTES" | bc)% of raw, voxwall store $(echo "scale=1; $STORED*100/$BYTES" | bc)% of raw (lossless)"
echo
echo "| step | wall s | CPU s | MB/s of input voxels | vs zstd -1 -T0 (wall) | vs zstd (CPU) | peak RSS MB |"
echo "|---|---:|---:|---:|---:|---:|---:|"
zwall=$(echo "${rows[1]}" | cut -d' ' -f2); zcpu=$(echo "${rows[1]}" | cut -d' ' -f3)
for r in "${rows[@]}"; do
  read -r label wall cpu rss <<<"$r"
  echo "| $label | $wall | $cpu | $(echo "scale=0; $MB / $wall" | bc) | $(echo "scale=2; $zwall / $wall" | bc) | $(echo "scale=2; $zcpu / $cpu" | bc) | $(echo "$rss / 1024" | bc) |"
done
rm -rf "$WORK/store" "$RAW"
