#!/usr/bin/env bash
# Benchmark: `voxwall extract` (decode) at levels 0, 1, 2 against `zstd -d` writing the same
# volume, each repeated and interleaved so that every binary sees the same machine state.
#
#   bench/extract.sh [X,Y,Z] [workdir] [repeats]     (default 1024,1024,1024, 3 repeats)
#   VOXWALL=new/voxwall VOXWALL_BASE=old/voxwall bench/extract.sh ...   (before/after, same run)
#
# Why another script next to convert.sh: on a VM, writing a fresh GiB to the page cache costs
# anything from 0.3 to 3 s of kernel time depending on whether the host still backs the freed
# pages, and convert.sh measures each extract once right after a convert. Here every row is the
# best of `repeats` interleaved runs, and the user CPU time (the decoder's own work, which the
# kernel's write does not blur) is shown next to wall and total CPU. The zstd baseline
# decompresses `zstd -1` output of the same raw file to a file, as extract writes its level.
set -euo pipefail
DIMS=${1:-1024,1024,1024}
WORK=${2:-/tmp/voxwall-bench-extract}
REPEATS=${3:-3}
VOXWALL=${VOXWALL:-$(cd "$(dirname "$0")/.." && pwd)/build/voxwall}
VOXWALL_BASE=${VOXWALL_BASE:-}
mkdir -p "$WORK"
RAW="$WORK/vol.raw"

"$VOXWALL" synth "$RAW" --dims "$DIMS" --force --no-progress >/dev/null
BYTES=$(stat -c %s "$RAW")
MB=$(echo "scale=1; $BYTES / 1000000" | bc)
zstd -1 -T0 -q -f "$RAW" -o "$WORK/vol.zst"
"$VOXWALL" convert "$RAW" "$WORK/store" --dims "$DIMS" --type uint8 --force --no-progress >/dev/null
rm -f "$RAW"
LOAD=$(cut -d' ' -f1 /proc/loadavg)

declare -A best_wall best_cpu best_user
once() {  # label, output file, command...: keeps the best wall time per label
  local label=$1 out=$2; shift 2
  rm -f "$out"
  /usr/bin/time -o "$WORK/time.txt" -f "%e %U %S" "$@" >/dev/null 2>&1
  rm -f "$out"
  read -r wall user sys <"$WORK/time.txt"
  if [[ -z "${best_wall[$label]:-}" ]] || (($(echo "$wall < ${best_wall[$label]}" | bc))); then
    best_wall[$label]=$wall
    best_cpu[$label]=$(echo "$user + $sys" | bc)
    best_user[$label]=$user
  fi
}

labels=("zstd-d")
for k in 0 1 2; do
  [[ -n "$VOXWALL_BASE" ]] && labels+=("before-level$k")
  labels+=("extract-level$k")
done
for ((r = 0; r < REPEATS; ++r)); do
  once "zstd-d" "$WORK/z.raw" zstd -d -q -f "$WORK/vol.zst" -o "$WORK/z.raw"
  for k in 0 1 2; do
    [[ -n "$VOXWALL_BASE" ]] && once "before-level$k" "$WORK/b$k.raw" "$VOXWALL_BASE" extract "$WORK/store" "$WORK/b$k.raw" --level $k
    once "extract-level$k" "$WORK/x$k.raw" "$VOXWALL" extract "$WORK/store" "$WORK/x$k.raw" --level $k
  done
done

echo "Machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), $(free -g | awk '/Mem:/{print $2}') GiB RAM; load average at start $LOAD"
echo "Input: synthetic $DIMS uint8 ($MB MB); best of $REPEATS interleaved runs; MB/s of level-0 voxels"
echo
echo "| step | wall s | CPU s | user s | MB/s | vs zstd -d (wall) | vs zstd -d (user) |"
echo "|---|---:|---:|---:|---:|---:|---:|"
zw=${best_wall[zstd-d]}; zu=${best_user[zstd-d]}
for l in "${labels[@]}"; do
  w=${best_wall[$l]}; u=${best_user[$l]}
  div() { if (($(echo "$2 == 0" | bc))); then echo "-"; else echo "scale=$3; $1 / $2" | bc; fi; }
  echo "| $l | $w | ${best_cpu[$l]} | $u | $(div "$MB" "$w" 0) | $(div "$zw" "$w" 2) | $(div "$zu" "$u" 2) |"
done
rm -rf "$WORK/store" "$WORK/vol.zst"
