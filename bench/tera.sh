#!/usr/bin/env bash
# bench/tera.sh [WORK] — a tera-scale-shaped volume on one machine: an 8192x8192x2048 uint8 raw
# file (137 GB, sparse: holes read as zeros) with the MRI head (mricron's ch2, 181x217x181)
# written into three places of it, converted with the default options. Prints convert wall and
# CPU time and peak resident memory (/usr/bin/time), the store's levels, files and manifest
# size (`voxwall info`), the whole-wall plan on the Hiperwall (`voxwall plan`: every tile's level
# and whether it is within the budget) and the fallback texture's level (`voxwall render
# --fallback`, its log line). Deletes the raw file and the store at the end (the disk
# holds them only sparsely, a few hundred MB).
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
VOXWALL=${VOXWALL:-$ROOT/build/voxwall}
WORK=${1:-/tmp/voxwall-bench-tera}
mkdir -p "$WORK"
RAW=$WORK/tera.raw
STORE=$WORK/tera.store
trap 'rm -rf "$RAW" "$STORE" "$STORE.partial" "$WORK/render"' EXIT
rm -f "$RAW"
truncate -s $((8192 * 8192 * 2048)) "$RAW"
/usr/bin/python3 - "$RAW" <<'PY'
import gzip, os, struct, sys
nii = gzip.open('/usr/share/mricron/templates/ch2.nii.gz').read()
dim = struct.unpack_from('<8h', nii, 40)
datatype, = struct.unpack_from('<h', nii, 70)
off = int(struct.unpack_from('<f', nii, 108)[0])
nx, ny, nz = dim[1], dim[2], dim[3]
assert datatype == 2, datatype  # uint8
head = nii[off:off + nx * ny * nz]
X, Y = 8192, 8192
fd = os.open(sys.argv[1], os.O_WRONLY)
for (ox, oy, oz) in [(1000, 1200, 100), (4000, 5000, 900), (7000, 300, 1700)]:
    for z in range(nz):
        for y in range(ny):
            row = head[(z * ny + y) * nx:(z * ny + y + 1) * nx]
            os.pwrite(fd, row, ((oz + z) * Y + oy + y) * X + ox)
os.close(fd)
PY
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2), load: $(uptime | sed 's/.*load average: //')"
/usr/bin/time -f 'convert: %e s wall, %U s user, %S s sys, %M KB max resident' \
  "$VOXWALL" convert "$RAW" "$STORE" --dims 8192,8192,2048 --type uint8 --no-progress
"$VOXWALL" info "$STORE"
echo "manifest: $(stat -c %s "$STORE/manifest.json") bytes; files: $(find "$STORE/bricks" -type f | wc -l)"
"$VOXWALL" plan "$STORE" --wall hiperwall | tail -n 4
/usr/bin/time -f 'render --fallback: %e s wall, %M KB max resident' \
  "$VOXWALL" render "$STORE" --wall hiperwall --scale 0.05 --fallback \
  --out "$WORK/render" 2>&1 | grep -E 'fallback texture|render --fallback' || true
echo "load at the end: $(uptime | sed 's/.*load average: //')"
