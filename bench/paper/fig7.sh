#!/usr/bin/env bash
# Paper Fig. 7: on the hiperwall preset (10x5 tiles of 2560x1600, 16M-voxel texture budget per
# tile), per octree depth 1..5 and data set: (a) the average clip + load + upload + render time per
# tile, (b) the average wavelet level and percentage of original voxels shown over the tiles that
# show data. One fixed view for all runs (VIEW below).
#
#   bench/paper/fig7.sh [NAME ...]          (default: skull mandible toga mri)
#
# CACHES (default "warm cold") picks the runs. Each store is converted once (3 levels: 0..3)
# and kept in $WORK/stores for fig8.sh. Per store:
# `voxwall plan --json` (clip and levels, no GL), then `voxwall render` twice: warm (the store's
# files in the page cache: just written) and cold (its files evicted from the page cache first,
# posix_fadvise DONTNEED, so loads read the disk). Rendering is Mesa llvmpipe (no GPU here) at
# --scale $SCALE of the tiles' pixels, so render_ms is CPU rasterisation of small tiles; clip and
# load do not depend on the scale.
# Rows of $RESULTS/fig7.tsv: name depth cache bricks tiles_with_data average_level percent_voxels
#   bytes_total clip_ms load_ms upload_ms render_ms (means per tile with data) sd_total_ms
#   wall_s cpu_s maxrss_kb
source "$(dirname "$0")/common.sh"
if (($#)); then NAMES=("$@"); else NAMES=(skull mandible toga mri); fi
VIEW=(--wall hiperwall --rotate 20,30,0 --zoom 2.5)
SCALE=${SCALE:-0.025}
METHOD=${METHOD:-slice}
OUT=$RESULTS/fig7.tsv
echo "# fig7 view: ${VIEW[*]} --scale $SCALE --method $METHOD; $(machine_line)" >>"$OUT"
for name in "${NAMES[@]}"; do
  for depth in 1 2 3 4 5; do
    s=$(store "$name" "$depth" 3)
    "$VOXWALL" plan "$s" "${VIEW[@]}" --json >"$WORK/plan.json"
    for cache in ${CACHES:-warm cold}; do
      [[ $cache == cold ]] && evict "$s"
      rm -rf "$WORK/render"
      r=$(measure render "$VOXWALL" render "$s" "${VIEW[@]}" --out "$WORK/render" --scale "$SCALE" --method "$METHOD" --no-tile-images)
      read -r _ wall cpu rss <<<"$r"
      "$PY" - "$WORK/plan.json" "$WORK/render/stats.json" "$s/manifest.json" <<PYEOF >>"$OUT"
import json, sys, statistics as st
plan, stats, man = (json.load(open(p)) for p in sys.argv[1:4])
t = [x for x in stats["tiles"] if x["level"] is not None]
m = lambda k: sum(x[k] for x in t) / len(t)
tot = [x["clip_ms"] + x["load_ms"] + x["upload_ms"] + x["render_ms"] for x in t]
print("\t".join(str(v) for v in ["$name", $depth, "$cache", len(man["bricks"]), plan["tiles_with_data"],
      round(plan["average_level"], 3), round(plan["percent_voxels"], 3), plan["bytes_total"],
      round(m("clip_ms"), 3), round(m("load_ms"), 2), round(m("upload_ms"), 2), round(m("render_ms"), 2),
      round(st.pstdev(tot), 2), "$wall", "$cpu", "$rss"]))
PYEOF
      cp "$WORK/render/levels.png" "$WORK/levels-$name-d$depth.png"
      cp "$WORK/render/wall.png" "$WORK/wall-$name-d$depth.png"
    done
  done
done
echo "wrote $OUT"
