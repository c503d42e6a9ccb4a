#!/usr/bin/env bash
# Paper Table 1: preprocessing time at octree depth 2 and 2 wavelet levels, for the skull-,
# mandible- and Toga-sized volumes (8-bit synthetic, voxwall synth) and the MRI head, with two
# baselines on the same bytes in the same script: a plain copy (cp) and `zstd -1 -T0`.
# Also: the converter reading the paper's input format, a folder of raw slice files.
#
#   bench/paper/table1.sh [NAME ...]        (default: skull mandible toga)
#
# Appends rows "name dims voxels input_bytes step wall_s cpu_s maxrss_kb out_bytes" to
# $RESULTS/table1.tsv (one header line with the machine first). Inputs are read warm from the
# page cache (synth has just written them), as every row reads the same bytes.
source "$(dirname "$0")/common.sh"
if (($#)); then NAMES=("$@"); else NAMES=(skull mandible toga); fi
OUT=$RESULTS/table1.tsv
echo "# table1 $(machine_line)" >>"$OUT"
for name in "${NAMES[@]}"; do
  synth "$name"
  raw=$WORK/$name.raw; dims=${DIMS[$name]}
  bytes=$(stat -c %s "$raw"); vox=$bytes
  cat "$raw" >/dev/null                                    # warm
  row() { read -r label wall cpu rss <<<"$1"; echo -e "$name\t$dims\t$vox\t$bytes\t$label\t$wall\t$cpu\t$rss\t$2" >>"$OUT"; }
  rm -f "$WORK/copy.raw"; r=$(measure cp cp "$raw" "$WORK/copy.raw"); row "$r" "$bytes"; rm -f "$WORK/copy.raw"
  rm -f "$WORK/c.zst"; r=$(measure zstd-1-T0 zstd -1 -T0 -q -f "$raw" -o "$WORK/c.zst"); row "$r" "$(stat -c %s "$WORK/c.zst")"; rm -f "$WORK/c.zst"
  s=$WORK/t1-store
  r=$(measure convert-d2-l2 "$VOXWALL" convert "$raw" "$s" --dims "$dims" --type uint8 --depth 2 --levels 2 --force --no-progress)
  row "$r" "$(du -sb "$s" | cut -f1)"; rm -rf "$s"
  # the paper's input: one file per slice
  sl=$WORK/$name-slices; [[ -d $sl ]] || "$PY" "$PAPER_DIR/slices.py" split "$raw" "$dims" "$sl"
  cat "$sl"/* >/dev/null
  r=$(measure convert-d2-l2-slices "$VOXWALL" convert "$sl" "$s" --dims "${dims%,*}" --type uint8 --depth 2 --levels 2 --force --no-progress)
  row "$r" "$(du -sb "$s" | cut -f1)"; rm -rf "$s"
  # the default octree (bricks <= 64^3) for comparison
  r=$(measure convert-default "$VOXWALL" convert "$raw" "$s" --dims "$dims" --type uint8 --force --no-progress)
  row "$r" "$(du -sb "$s" | cut -f1)"; rm -rf "$s"
done
# The real MRI head (NIfTI, gzip), depth 2, 2 levels.
if [[ ${WITH_MRI:-1} == 1 ]]; then
  mri=/usr/share/mricron/templates/ch2.nii.gz; s=$WORK/t1-store
  r=$(measure convert-d2-l2 "$VOXWALL" convert "$mri" "$s" --depth 2 --levels 2 --force --no-progress)
  read -r label wall cpu rss <<<"$r"
  echo -e "mri\t181,217,181\t7109137\t$(stat -c %s $mri)\t$label\t$wall\t$cpu\t$rss\t$(du -sb "$s" | cut -f1)" >>"$OUT"; rm -rf "$s"
fi
echo "wrote $OUT"
