#!/usr/bin/env bash
# Scale checks: (1) a >= 3 GB conversion with peak memory under 1 GB; (2) rendering a
# store without holding it in memory or in the page cache.
#
#   bench/paper/scale.sh [X,Y,Z]           (default 1024,1024,3072: 3.2 GB of uint8)
#
# (1) voxwall synth, then `voxwall convert` at the default depth, 3 levels; `cp` of the same bytes
#     as the baseline; peak RSS from GNU time.
# (2) The page cache of this shared machine cannot be limited from here (no cgroup of our own:
#     the memory cgroups are not this script's to change; drop_caches would flush
#     every other engineer's cache). Instead: the store's files are evicted before the render and
#     then again every 0.2 s while it runs (posix_fadvise DONTNEED), so the render cannot rely on
#     the store being cached, and the render runs under `ulimit -v` (address space) smaller than
#     twice the store. Reported: the store size, the bytes the plan reads, peak RSS, how much of
#     the store is resident afterwards (fincore), and the render's tile timings.
# Rows of $RESULTS/scale.tsv: step dims wall_s cpu_s maxrss_kb bytes note
source "$(dirname "$0")/common.sh"
D=${1:-1024,1024,3072}
OUT=$RESULTS/scale.tsv
echo "# scale $(machine_line)" >>"$OUT"
raw=$WORK/big.raw; s=$WORK/stores/big
if [[ ${RENDER_ONLY:-0} != 1 || ! -f $s/manifest.json ]]; then   # RENDER_ONLY=1: reuse the store
[[ -f $raw ]] || "$VOXWALL" synth "$raw" --dims "$D" --force --no-progress >/dev/null
bytes=$(stat -c %s "$raw")
cat "$raw" >/dev/null
rm -f "$WORK/copy.raw"; r=$(measure cp cp "$raw" "$WORK/copy.raw"); rm -f "$WORK/copy.raw"
read -r l w c m <<<"$r"; echo -e "$l\t$D\t$w\t$c\t$m\t$bytes\tinput bytes" >>"$OUT"
r=$(measure convert-default "$VOXWALL" convert "$raw" "$s" --dims "$D" --type uint8 --force --no-progress)
read -r l w c m <<<"$r"
depth=$("$PY" -c "import json; print(json.load(open('$s/manifest.json'))['depth'])")
echo -e "$l\t$D\t$w\t$c\t$m\t$(du -sb "$s" | cut -f1)\tstore bytes, depth $depth" >>"$OUT"
rm -f "$raw"
fi

VIEW=(--wall hiperwall --rotate 20,30,0 --zoom 2.5)
"$VOXWALL" plan "$s" "${VIEW[@]}" --json >"$WORK/plan-big.json"
planbytes=$("$PY" -c "import json; print(json.load(open('$WORK/plan-big.json'))['bytes_total'])")
sbytes=$(du -sb "$s" | cut -f1)
# LIMITS: multiples of the store's size for ulimit -v (at 0.9 the render ends with an
# out-of-memory error: see docs/PAPER.md).
for f in ${LIMITS:-2}; do
limit_kb=$(echo "$sbytes * $f / 1024" | bc | cut -d. -f1)
evict "$s"
( while :; do evict "$s"; sleep 0.2; done ) & evpid=$!
rm -rf "$WORK/render-big"
set +e
r=$( ulimit -v "$limit_kb"; measure render-cold-evicting "$VOXWALL" render "$s" "${VIEW[@]}" --out "$WORK/render-big" --scale 0.05 --method slice --no-tile-images )
rc=$?
set -e
kill "$evpid"; wait "$evpid" 2>/dev/null || true
resident=$(fincore -b -n -o RES "$s"/bricks/* | awk '{s+=$1} END {print s}')
read -r l w c m <<<"$r"
echo -e "$l\t$D\t$w\t$c\t$m\t$planbytes\trc=$rc; store $sbytes B; ulimit -v $limit_kb kB; plan reads $planbytes B; resident after: $resident B" >>"$OUT"
[[ -f $WORK/render-big/stats.json ]] && cp "$WORK/render-big/stats.json" "$RESULTS/scale-render-stats.json"
cp "$WORK/render-big/wall.png" "$WORK/wall-big.png" 2>/dev/null || true
done
echo "wrote $OUT"
