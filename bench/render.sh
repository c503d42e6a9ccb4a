#!/usr/bin/env bash
# bench/render.sh [BUILD_DIR] — ms per tile of `voxwall render` (slice and raycast) at 2560x1600
# and 640x400, on the real MRI head and the 256^3 Shepp-Logan phantom, side by side with VTK's
# GPU ray caster (Debian python3-vtk9, offscreen under Xvfb) on the same volume, image size,
# view and transfer function (voxwall writes its TF as tf.json; render_vtk.py reads it).
# Prints a Markdown table (docs/BENCHMARKS.md "Rendering") and the PSNR of VTK's picture
# against voxwall's ray-cast one. Runs unchanged on an NVIDIA GPU (EGL device platform); the
# VTK column needs an X server there. A few minutes on 2 cores with llvmpipe.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
build=${1:-$here/../build}
V=${VOXWALL:-$build/voxwall}
MRI=${VOXWALL_MRI_HEAD:-/usr/share/mricron/templates/ch2.nii.gz}
PY=/usr/bin/python3
SIZES=${SIZES:-"2560x1600 640x400"}
work=$(mktemp -d /tmp/voxwall-render-bench.XXXXXX)
trap 'rm -rf "$work"' EXIT

"$V" -q demo --out "$work/demo" --size 256 >/dev/null 2>&1
"$V" -q extract "$work/demo/phantom.store" "$work/phantom.raw" --level 0 >/dev/null
vols="phantom"
if [ -f "$MRI" ]; then
  "$V" -q convert "$MRI" "$work/mri.store" --no-progress >/dev/null
  "$V" -q extract "$work/mri.store" "$work/mri.raw" --level 0 >/dev/null
  vols="mri phantom"
fi

wallfile() {  # a 1x1 wall of W x H pixels
  cat > "$work/wall_$1x$2.json" <<JSON
{ "format": "voxwall-wall", "name": "bench-$1x$2", "layout": { "columns": 1, "rows": 1 },
  "resolution": { "width": $1, "height": $2 },
  "dimensions": { "tile_width": $(awk "BEGIN{print $1 * 0.0002}"), "tile_height": $(awk "BEGIN{print $2 * 0.0002}"),
                  "tile_borders": { "left": 0, "right": 0, "top": 0, "bottom": 0 } },
  "nodes": [ { "host": "localhost", "tiles": [ { "column": 0, "row": 0, "display": 0 } ] } ] }
JSON
  echo "$work/wall_$1x$2.json"
}
json() { "$PY" -c "import json,sys; d=json.load(open(sys.argv[1])); print(eval(sys.argv[2]))" "$@"; }

gl=""
echo "| volume | image | voxwall slice ms | voxwall raycast ms | VTK GPU ray caster ms | VTK / raycast | PSNR VTK vs raycast |"
echo "| --- | --- | ---: | ---: | ---: | ---: | ---: |"
for vol in $vols; do
  store="$work/$vol.store"; [ "$vol" = phantom ] && store="$work/demo/phantom.store"
  tf=mri; [ "$vol" = phantom ] && tf=ct-soft
  dims=$(json "$store/manifest.json" '",".join(map(str,d["dims"]))')
  spacing=$(json "$store/manifest.json" '",".join(map(str,d["spacing"]))')
  for size in $SIZES; do
    w=${size%x*}; h=${size#*x}
    wall=$(wallfile "$w" "$h")
    repeat=1; [ "$w" -le 1000 ] && repeat=3
    declare -A ms
    for method in slice raycast; do
      out="$work/out-$vol-$size-$method"
      "$V" -q render "$store" --wall "$wall" --method "$method" --tf "$tf" --repeat "$repeat" --out "$out" >/dev/null
      ms[$method]=$(json "$out/stats.json" 'd["tiles"][0]["render_ms"]')
      gl=$(json "$out/stats.json" 'd["gl"]')
    done
    vtk=$(xvfb-run -a -s "-screen 0 ${w}x${h}x24" "$PY" "$here/render_vtk.py" --raw "$work/$vol.raw" --dims "$dims" \
          --spacing "$spacing" --tf "$work/out-$vol-$size-raycast/tf.json" --width "$w" --height "$h" \
          --repeat "$repeat" --png "$work/vtk-$vol-$size.png" --compare "$work/out-$vol-$size-raycast/tile_0_0.png" | tail -1)
    vms=$(echo "$vtk" | "$PY" -c "import json,sys; print(json.load(sys.stdin)['ms'])")
    vpsnr=$(echo "$vtk" | "$PY" -c "import json,sys; print(json.load(sys.stdin).get('psnr_vs_voxwall','-'))")
    ratio=$("$PY" -c "print(f'{$vms / ${ms[raycast]}:.2f}')")
    echo "| $vol ${dims//,/x} | ${w}x${h} | ${ms[slice]} | ${ms[raycast]} | $vms | $ratio | $vpsnr dB |"
    if [ -n "${KEEP:-}" ]; then cp "$work/vtk-$vol-$size.png" "$work/out-$vol-$size-raycast/tile_0_0.png" "$KEEP/" 2>/dev/null || true; fi
  done
done
echo
echo "voxwall: $gl; $(nproc) cores, LP_NUM_THREADS=${LP_NUM_THREADS:-default}; $(date -u +%Y-%m-%d)"
