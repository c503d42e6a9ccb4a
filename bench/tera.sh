#!/usr/bin/env bash
# bench/tera.sh [WORK] — a tera-scale-shaped volume on one machine: an 8192x8192x2048 uint8 raw
# file (137 GB, sparse: holes read as zeros) with the MRI head (mricron's ch2, 181x217x181)
# written into three places of it. Convert memory: the build before bounded memory
# ($VOXWALL_BEFORE, if given), the default --memory-mb 1024 (regions) and --memory-mb 8192 (whole
# slabs), alternating, twice; then the default options in both brick layouts
# (`--layout files`, `--layout shards`). Prints convert wall and CPU time and
# peak resident memory (/usr/bin/time), files, manifest and index bytes, the time and memory of
# `plan` and `info` per layout (a node's start-up: manifest, index, clipping), the store's
# levels (`voxwall info`), `mpirun -np 1` vs `-np 2` convert time, the whole-wall plan on the Hiperwall (`voxwall plan`: every tile's level
# and whether it is within the budget) and the fallback texture's level (`voxwall render
# --fallback`, its log line). Then the per-brick costs a model of larger converts needs, on a
# dense 2048x2048x512 volume (the head tiled, every brick stored): convert with 1 and 2 threads
# into a store on tmpfs (/dev/shm: no disk in the write), and reading the raw file from the page
# cache. Deletes the raw files and the stores at the end (the disk holds the sparse one only
# sparsely, a few hundred MB).
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
VOXWALL=${VOXWALL:-$ROOT/build/voxwall}
VOXWALL_BEFORE=${VOXWALL_BEFORE:-}  # a voxwall built before bounded convert memory
WORK=${1:-/tmp/voxwall-bench-tera}
mkdir -p "$WORK"
RAW=$WORK/tera.raw
STORE=$WORK/tera.store
DENSE=$WORK/dense.raw
SHM=/dev/shm/voxwall-bench-tera
trap 'rm -rf "$RAW" "$DENSE" "$STORE" "$STORE.partial" "$WORK"/tera-*.store* "$WORK/render" "$SHM"' EXIT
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
# Convert memory: before, the default bound, whole slabs; alternating, twice (shards layout).
for round in 1 2; do
  for which in before default whole; do
    exe=$VOXWALL; extra=()
    case $which in
      before) [ -n "$VOXWALL_BEFORE" ] || continue; exe=$VOXWALL_BEFORE ;;
      whole) extra=(--memory-mb 8192) ;;
    esac
    S=$WORK/tera-mem.store
    rm -rf "$S"
    /usr/bin/time -f "convert $which (round $round): %e s wall, %U s user, %S s sys, %M KB max resident" \
      "$exe" convert "$RAW" "$S" --dims 8192,8192,2048 --type uint8 --no-progress "${extra[@]}" | head -n 1
    [ "$which" = default ] && [ "$round" = 1 ] && cp -r "$S" "$WORK/tera-default.store"
    if [ "$which" != default ] && [ -d "$WORK/tera-default.store" ]; then
      if diff -rq "$WORK/tera-default.store/bricks" "$S/bricks" >/dev/null; then
        echo "  $which bricks/ == default bricks/"
      else
        echo "  $which bricks/ DIFFER from default"
      fi
    fi
    rm -rf "$S"
  done
done
rm -rf "$WORK/tera-default.store"
# Both layouts, one after the other, twice (alternating, the machine may be shared): convert
# time and memory, files, manifest and index bytes, and what a node's start-up costs (`plan`:
# the manifest, the index of every shard a tile of the whole wall shows, the clipping).
for round in 1; do
  for layout in files shards; do
    S=$WORK/tera-$layout.store
    rm -rf "$S"
    /usr/bin/time -f "convert --layout $layout (round $round): %e s wall, %U s user, %S s sys, %M KB max resident" \
      "$VOXWALL" convert "$RAW" "$S" --dims 8192,8192,2048 --type uint8 --no-progress --layout "$layout" | head -n 1
    echo "  $layout: manifest $(stat -c %s "$S/manifest.json") bytes; files: $(find "$S/bricks" -type f | wc -l); $("$VOXWALL" info "$S" | grep -E '^layout')"
    /usr/bin/time -f "  plan --layout $layout: %e s wall, %M KB max resident" "$VOXWALL" plan "$S" --wall hiperwall >/dev/null
    /usr/bin/time -f "  info --layout $layout: %e s wall, %M KB max resident" "$VOXWALL" info "$S" >/dev/null
  done
done
# mpirun -np 1 vs -np 2 (shares of the layers of shards), alternating, twice; the 2-rank store
# must be the 1-rank one byte for byte (the manifest's creation time aside).
MPIRUN="mpirun --allow-run-as-root --oversubscribe --mca btl_vader_single_copy_mechanism none"
for round in 1 2; do
  for np in 1 2; do
    S=$WORK/tera-np$np.store
    rm -rf "$S"
    /usr/bin/time -f "mpirun -np $np convert (round $round): %e s wall, %M KB max resident (one rank)" \
      $MPIRUN -np "$np" "$VOXWALL" convert "$RAW" "$S" --dims 8192,8192,2048 --type uint8 --no-progress | head -n 1
  done
  if diff -rq "$WORK/tera-np1.store/bricks" "$WORK/tera-np2.store/bricks" >/dev/null; then
    echo "  -np 2 bricks/ == -np 1 bricks/"
  else
    echo "  -np 2 bricks/ DIFFER from -np 1"
  fi
  rm -rf "$WORK"/tera-np*.store
done
mv "$WORK/tera-shards.store" "$STORE"
rm -rf "$WORK/tera-files.store"
"$VOXWALL" info "$STORE"
"$VOXWALL" plan "$STORE" --wall hiperwall | tail -n 4
/usr/bin/time -f 'render --fallback: %e s wall, %M KB max resident' \
  "$VOXWALL" render "$STORE" --wall hiperwall --scale 0.05 --fallback \
  --out "$WORK/render" 2>&1 | grep -E 'fallback texture|render --fallback' || true
# Per-brick costs on a dense volume: every brick stored (the head tiled; depth 5, bricks of
# 64x64x16).
/usr/bin/python3 - "$DENSE" <<'PY'
import gzip, struct, sys
import numpy as np
nii = gzip.open('/usr/share/mricron/templates/ch2.nii.gz').read()
dim = struct.unpack_from('<8h', nii, 40)
off = int(struct.unpack_from('<f', nii, 108)[0])
nx, ny, nz = dim[1], dim[2], dim[3]
head = np.frombuffer(nii, np.uint8, nx * ny * nz, off).reshape(nz, ny, nx)
reps = (-(-512 // nz), -(-2048 // ny), -(-2048 // nx))
vol = np.tile(head, reps)[:512, :2048, :2048].copy()
vol[vol == 0] = 1  # no empty brick: every one is coded
vol.tofile(sys.argv[1])
PY
cat "$DENSE" > /dev/null  # into the page cache
# Reading and writing alone, through a user buffer as the converter does (cat may splice).
/usr/bin/time -f "read dense from the page cache (dd, 1 MiB blocks): %e s wall, %S s sys for 2147 MB" \
  dd if="$DENSE" of=/dev/null bs=1M status=none
mkdir -p "$SHM"
/usr/bin/time -f "write 876 MB to tmpfs (dd, 1 MiB blocks): %e s wall, %S s sys" \
  dd if=/dev/zero of="$SHM/w.bin" bs=1M count=836 status=none
rm -f "$SHM/w.bin"
mkdir -p "$SHM"
for round in 1 2; do
  for threads in 1 2; do
    rm -rf "$SHM/d.store"
    /usr/bin/time -f "convert dense --threads $threads (round $round): %e s wall, %U s user, %S s sys, %M KB max resident" \
      "$VOXWALL" convert "$DENSE" "$SHM/d.store" --dims 2048,2048,512 --type uint8 --no-progress \
      --threads "$threads" | head -n 1
  done
done
echo "  dense store: $(du -sb "$SHM/d.store" | cut -f1) bytes"
# The same convert from and to the disk (the page cache holds the input; the store is written).
rm -rf "$WORK/d.store"
/usr/bin/time -f "convert dense to the disk --threads 2: %e s wall, %U s user, %S s sys" \
  "$VOXWALL" convert "$DENSE" "$WORK/d.store" --dims 2048,2048,512 --type uint8 --no-progress \
  --threads 2 | head -n 1
sync
rm -rf "$WORK/d.store"
echo "load at the end: $(uptime | sed 's/.*load average: //')"
