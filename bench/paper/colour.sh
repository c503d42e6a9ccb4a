#!/usr/bin/env bash
# The paper's Table 1 and Fig. 8(a) on the paper's data type: an RGBA uint8 volume, 4 bytes a
# voxel as the paper's Toga (`voxwall synth --kind histology`, NRRD: pink translucent stroma,
# clear lumens, dense purple nuclei, clear outside), next to the same script's baselines.
#
#   bench/paper/colour.sh [X,Y,Z]        default 1024,1024,753 (the Toga size: 3.2 GB)
#
# Table 1 rows ($RESULTS/colour-table1.tsv, as table1.tsv): synth, cp and `zstd -1 -T0` of the
# NRRD's bytes, `voxwall convert` at depth 2 / 2 levels and at the default depth. Fig. 8(a) rows
# ($RESULTS/colour-fig8.tsv, as fig8.tsv, warm): `voxwall extract --level 0..3` of the whole
# volume and of its central 1/8 from a depth-3 store, against the slice reader (slices.py,
# --voxel-bytes 4) on one raw file per slice. REPS runs each (default 3), the median kept.
source "$(dirname "$0")/common.sh"
REPS=${REPS:-3}
dims=${1:-1024,1024,753}
IFS=, read -r X Y Z <<<"$dims"
name=rgba-${X}x${Y}x$Z
DIMS[$name]=$dims
nrrd=$WORK/$name.nrrd
OUT=$RESULTS/colour-table1.tsv
echo "# colour table1 $(machine_line)" >>"$OUT"
row() { read -r label wall cpu rss <<<"$1"; echo -e "$name\t$dims\t$vox\t$bytes\t$label\t$wall\t$cpu\t$rss\t$2" >>"$OUT"; }
vox=$((X * Y * Z)); bytes=-
r=$(measure synth-histology "$VOXWALL" synth "$nrrd" --kind histology --dims "$dims" --force --no-progress)
bytes=$(stat -c %s "$nrrd"); row "$r" "$bytes"
cat "$nrrd" >/dev/null                                      # warm
rm -f "$WORK/copy.raw"; r=$(measure cp cp "$nrrd" "$WORK/copy.raw"); row "$r" "$bytes"; rm -f "$WORK/copy.raw"
rm -f "$WORK/c.zst"; r=$(measure zstd-1-T0 zstd -1 -T0 -q -f "$nrrd" -o "$WORK/c.zst"); row "$r" "$(stat -c %s "$WORK/c.zst")"; rm -f "$WORK/c.zst"
s=$WORK/colour-store
r=$(measure convert-d2-l2 "$VOXWALL" convert "$nrrd" "$s" --depth 2 --levels 2 --force --no-progress)
row "$r" "$(du -sb "$s" | cut -f1)"; rm -rf "$s"
r=$(measure convert-default "$VOXWALL" convert "$nrrd" "$s" --force --no-progress)
row "$r" "$(du -sb "$s" | cut -f1)"; rm -rf "$s"
echo "wrote $OUT"

# Fig. 8(a): depth 3, levels 0..3, whole and the central 1/8, warm.
OUT=$RESULTS/colour-fig8.tsv
BOX=$((X / 4)),$((Y / 4)),$((Z / 4)),$((3 * X / 4)),$((3 * Y / 4)),$((3 * Z / 4))
echo "# colour fig8 reps=$REPS box=$BOX; $(machine_line)" >>"$OUT"
sl=$WORK/$name-slices
header=$("$PY" -c "import sys; print(open(sys.argv[1], 'rb').read(4096).index(b'\n\n') + 2)" "$nrrd")
[[ -d $sl ]] || "$PY" "$PAPER_DIR/slices.py" split "$nrrd" "$dims" "$sl" --voxel-bytes 4 --skip "$header"
s=$WORK/colour-store-d3
"$VOXWALL" convert "$nrrd" "$s" --depth 3 --levels 3 --force --no-progress >/dev/null
for region in whole box; do
  if [[ $region == whole ]]; then b=0,0,0,$dims; bopt=(); else b=$BOX; bopt=(--box "$BOX"); fi
  cat "$sl"/* >/dev/null
  run_rep a "$name" - raw-slices $region warm "$sl" "$PY" "$PAPER_DIR/slices.py" read "$sl" "$dims" "$b" --voxel-bytes 4 --out "$WORK/x.raw"
  for level in 0 1 2 3; do
    cat "$s"/bricks/* >/dev/null
    run_rep a "$name" 3 $level $region warm "$s" "$VOXWALL" extract "$s" "$WORK/x.raw" --level $level "${bopt[@]}" --force
  done
done
echo "wrote $OUT"
