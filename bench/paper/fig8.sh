#!/usr/bin/env bash
# Paper Fig. 8: (a) time to load the mandible-sized volume, whole and a subvolume, at wavelet
# levels 0..3 from the store (octree depth 3, `voxwall extract`), next to loading the same region
# from one raw file per slice (bench/paper/slices.py: the paper's "unoptimized system", full
# resolution only); (b) load time against octree depth 1..5 at levels 0..3, for the skull-sized
# volume (whole, as in the paper) and the mandible-sized one (the subvolume).
#
#   bench/paper/fig8.sh            PARTS=a or PARTS=b: only that part (default both)
#
# Every load is a whole command (process start, read, decode, write the result to a raw file in
# $WORK, as the slice reader also writes its box), timed by GNU time; warm = files in the page
# cache, cold = the files to be read evicted first (posix_fadvise DONTNEED). REPS runs each, the
# median is kept. Rows of $RESULTS/fig8.tsv: part name depth level region cache wall_s cpu_s
#   maxrss_kb bricks_read bytes_read out_voxels (files read for the slice reader; out_voxels of
#   rows before 2026-12-12T19:20Z hold only the z extent: report.py recomputes it)
source "$(dirname "$0")/common.sh"
REPS=${REPS:-3}
PARTS=${PARTS:-ab}
OUT=$RESULTS/fig8.tsv
BOX=256,256,94,768,768,281          # mandible centre, 512x512x187 = 1/8 of the volume
echo "# fig8 reps=$REPS box=$BOX; $(machine_line)" >>"$OUT"

# (a) mandible, depth 3, levels 0..3 vs slice files
if [[ $PARTS == *a* ]]; then
name=mandible; dims=${DIMS[$name]}
synth $name
sl=$WORK/$name-slices; [[ -d $sl ]] || "$PY" "$PAPER_DIR/slices.py" split "$WORK/$name.raw" "$dims" "$sl"
s=$(store $name 3 3)
for cache in warm cold; do
  for region in whole box; do
    if [[ $region == whole ]]; then b=0,0,0,$dims; bopt=(); else b=$BOX; bopt=(--box "$BOX"); fi
    [[ $cache == warm ]] && cat "$sl"/* >/dev/null
    run_rep a $name - raw-slices $region $cache "$sl" "$PY" "$PAPER_DIR/slices.py" read "$sl" "$dims" "$b" --out "$WORK/x.raw"
    for level in 0 1 2 3; do
      [[ $cache == warm ]] && cat "$s"/bricks/* >/dev/null
      run_rep a $name 3 $level $region $cache "$s" "$VOXWALL" extract "$s" "$WORK/x.raw" --level $level "${bopt[@]}" --force
    done
  done
done
fi

# (b) load time vs octree depth
[[ $PARTS == *b* ]] && for name in skull mandible; do
  if [[ $name == skull ]]; then region=whole; bopt=(); else region=box; bopt=(--box "$BOX"); fi
  for depth in 1 2 3 4 5; do
    s=$(store $name $depth 3)
    for cache in warm cold; do
      for level in 0 1 2 3; do
        [[ $cache == warm ]] && cat "$s"/bricks/* >/dev/null
        run_rep b $name $depth $level $region $cache "$s" "$VOXWALL" extract "$s" "$WORK/x.raw" --level $level "${bopt[@]}" --force
      done
    done
  done
done
echo "wrote $OUT"
