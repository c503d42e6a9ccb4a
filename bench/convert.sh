#!/usr/bin/env bash
# Benchmark: convert and extract throughput and peak memory, side by side with a plain copy of
# the same bytes and with zstd on them, in one script on one machine.
#
#   bench/convert.sh [X,Y,Z] [workdir]      synthetic volume (default 1024,1024,1024 uint8)
#   bench/convert.sh real [workdir] [rounds] real data (default 5 rounds)
#
# synthetic: prints a Markdown table of convert/extract against cp and `zstd -1 -T0`.
# real: the mricron-data MRI head (ch2, 181x217x181 uint8), the same head upsampled 2x per axis
# with noise (uint8), a colour head (NIfTI RGB24: the head through a warm colour map, noise per
# channel) and a 3-channel uint16 head (the head x200 with noise, a blurred copy, a thresholded
# copy; 5D NIfTI), all made here with /usr/bin/python3 (nibabel, numpy, scipy). For each input,
# `voxwall convert` of the uncompressed .nii against `zstd -1 -T0` and `zstd -3` (one thread,
# its default) on the same file, alternating (every round runs each tool once on each input, in
# turn), each timing a loop of several runs; the table gives the median CPU time (user+sys) per
# run over the rounds, the store size and the ratios. CPU time rather than wall time: the
# machine may be shared (say its load with the numbers).
set -euo pipefail
VOXWALL=${VOXWALL:-$(cd "$(dirname "$0")/.." && pwd)/build/voxwall}

if [[ "${1:-}" == real ]]; then
  WORK=${2:-/tmp/voxwall-bench-real}
  ROUNDS=${3:-5}
  mkdir -p "$WORK"
  /usr/bin/python3 - "$WORK" <<'PY'
import sys, os
import nibabel as nib, numpy as np
from scipy import ndimage
w = sys.argv[1]
im = nib.load('/usr/share/mricron/templates/ch2.nii.gz')
raw = np.asarray(im.dataobj)
a = raw.astype(np.float32)
rng = np.random.default_rng(1)
def save(arr, name):
    if not os.path.exists(os.path.join(w, name)):
        nib.save(nib.Nifti1Image(arr, im.affine), os.path.join(w, name))
save(raw, 'head.nii')
up = ndimage.zoom(a, 2, order=1)
save(np.clip(up + rng.normal(0, 3, up.shape) * (up > 5), 0, 255).astype(np.uint8), 'head2x.nii')
t = a / 255.0
m = a > 5
ch = [np.sqrt(t), t, t * t]
rgb = np.stack([np.clip(255 * c + rng.normal(0, 4, a.shape), 0, 255) * m for c in ch], -1)
rgb = rgb.astype(np.uint8).view(np.dtype([('R', 'u1'), ('G', 'u1'), ('B', 'u1')]))
save(rgb.reshape(a.shape), 'head_rgb.nii')
u16 = np.clip(a * 200 + rng.normal(0, 300, a.shape) * m, 0, 65535).astype(np.uint16)
c1 = ndimage.gaussian_filter(u16.astype(np.float32), 2).astype(np.uint16)
c2 = np.where(u16 > 30000, u16, 0).astype(np.uint16)
save(np.stack([u16, c1, c2], -1)[:, :, :, None, :], 'head_3ch_u16.nii')
PY
  inputs=(head head2x head_rgb head_3ch_u16)
  declare -A loops=([head]=10 [head2x]=2 [head_rgb]=4 [head_3ch_u16]=3)
  tools=(zstd1 zstd3 convert)
  run() {  # tool input
    local f="$WORK/$2.nii"
    case $1 in
      zstd1) zstd -1 -T0 -q -f "$f" -o "$WORK/out.zst" ;;
      zstd3) zstd -3 -q -f "$f" -o "$WORK/out.zst" ;;
      convert) "$VOXWALL" convert "$f" "$WORK/$2.store" --force --no-progress >/dev/null ;;
    esac
  }
  cpu() {  # tool input: CPU seconds of `loops` runs
    local n=${loops[$2]}
    /usr/bin/time -o "$WORK/time.txt" -f "%U %S" bash -c "$(declare -f run); VOXWALL='$VOXWALL' WORK='$WORK'; for i in \$(seq $n); do run $1 $2; done"
    read -r user sys <"$WORK/time.txt"
    echo "scale=4; ($user + $sys) / $n" | bc
  }
  declare -A samples
  load0=$(cut -d' ' -f1 /proc/loadavg)
  for r in $(seq "$ROUNDS"); do
    for i in "${inputs[@]}"; do
      # Rotate the order each round, so that no tool always runs right after another.
      for k in 0 1 2; do
        t=${tools[$(((k + r) % 3))]}
        samples[$t.$i]+="$(cpu "$t" "$i") "
      done
    done
  done
  load1=$(cut -d' ' -f1 /proc/loadavg)
  median() { tr ' ' '\n' | grep . | sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
  echo "Machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), $(free -g | awk '/Mem:/{print $2}') GiB RAM; load average $load0 at start, $load1 at end; $ROUNDS rounds"
  echo
  echo "| input | MB | convert CPU s | zstd -1 -T0 CPU s | zstd -3 CPU s | convert / zstd -1 | convert / zstd -3 | store % of raw | zstd -1 % | zstd -3 % |"
  echo "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
  for i in "${inputs[@]}"; do
    f="$WORK/$i.nii"
    bytes=$(stat -c %s "$f")
    c=$(echo "${samples[convert.$i]}" | median)
    z1=$(echo "${samples[zstd1.$i]}" | median)
    z3=$(echo "${samples[zstd3.$i]}" | median)
    zstd -1 -T0 -q -f "$f" -o "$WORK/out.zst"; s1=$(stat -c %s "$WORK/out.zst")
    zstd -3 -q -f "$f" -o "$WORK/out.zst"; s3=$(stat -c %s "$WORK/out.zst")
    run convert "$i"
    stored=$("$VOXWALL" info "$WORK/$i.store" --json | /usr/bin/python3 -c 'import json,sys; j=json.load(sys.stdin); print(j["bytes_stored"], j.get("colour_transform", "none"))')
    read -r sb ct <<<"$stored"
    label=$i
    if [[ $ct == rct ]]; then label="$i (rct)"; fi
    echo "| $label | $(echo "scale=1; $bytes / 1000000" | bc) | $c | $z1 | $z3 | $(echo "scale=2; $c / $z1" | bc) | $(echo "scale=2; $c / $z3" | bc) | $(echo "scale=1; $sb * 100 / $bytes" | bc) | $(echo "scale=1; $s1 * 100 / $bytes" | bc) | $(echo "scale=1; $s3 * 100 / $bytes" | bc) |"
    rm -rf "$WORK/$i.store"
  done
  rm -f "$WORK/out.zst" "$WORK/time.txt"
  exit 0
fi

DIMS=${1:-1024,1024,1024}
WORK=${2:-/tmp/voxwall-bench}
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
