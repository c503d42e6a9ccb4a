#!/usr/bin/env bash
# bench/render.sh [BUILD_DIR] — ms per tile at 640x400 and 2560x1600 on the real MRI head (the
# 0.5 mm ch2better template, 301x370x316) and the 256^3 Shepp-Logan phantom, four renderers on
# the same volume, image size, view, transfer function and sample distance (2 per voxel):
#   voxwall CPU  the CPU ray caster (CpuRayCaster, Highway SIMD) through voxwall_cpu_bench, which
#                keeps the volume's CellMap (the empty-space cells the CPU backend keeps per
#                uploaded level volume) over the frames, as a render node does
#                (`voxwall render --renderer cpu` once that flag exists: RENDERER_FLAG=1)
#   voxwall GL   `voxwall render --renderer gl --method raycast` (llvmpipe without a GPU; the
#                default `--renderer auto` picks the CPU renderer on llvmpipe). Both voxwall
#                renderers jitter their rays (RenderParams::jitter, on by default).
#   VTK fixed    vtkFixedPointVolumeRayCastMapper (VTK's CPU ray caster, every core)
#   VTK GPU      vtkGPUVolumeRayCastMapper (llvmpipe under Xvfb)
# Runs alternate (ROUNDS rounds of the four, in turn) so that a change in load hits all four;
# the table has each renderer's median over the rounds (each round: the fastest of REPEAT
# frames at 640x400, one frame at 2560x1600). voxwall's TF is written as tf.json and read by
# render_vtk.py. PSNR columns: voxwall CPU against voxwall GL, and VTK fixed-point against
# voxwall CPU (the same view; VTK does not jitter its rays). CPU-time column: the median frame's
# CPU time over all threads (voxwall_cpu_bench cpu_ms, render_vtk.py cpu_ms), the figure that
# holds when other work shares the cores; VTK fixed / voxwall CPU in brackets. Also prints the CPU renderer's
# samples/s per core and resident bytes. docs/BENCHMARKS.md "Rendering".
#
# Colour (COLOUR=1, the default, with the MRI head in VOLS): the head colourised by
# bench/colourise.py into RGBA uint8 (R, G, B, A = 255 x the mri TF's colour and opacity at the
# voxel's intensity: the grey picture, drawn from colour data) and into 3 channels of uint16 (the
# intensity x 257 and two shifted copies, each through the mri TF; three16rgb: the same channels
# tinted red, green and blue, voxwall_cpu_bench --tint, whose sum cannot saturate to white as
# three16's does), at 640x400, level 0: voxwall CPU on grey, RGBA and 3-channel uint16, and VTK's
# fixed-point mapper on the RGBA volume (4
# dependent components, IndependentComponentsOff, scalar opacity over A), alternating in ROUNDS
# rounds; medians of each round's fastest of REPEAT frames and of the CPU time per frame.
# GREY=0: the colour cases only (the first table is skipped).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
build=${1:-$here/../build}
V=${VOXWALL:-$build/voxwall}
CB=${VOXWALL_CPU_BENCH:-$build/voxwall_cpu_bench}
MRI=${VOXWALL_MRI_HEAD:-/usr/share/mricron/templates/ch2better.nii.gz}
PY=/usr/bin/python3
SIZES=${SIZES:-"640x400 2560x1600"}
VOLS=${VOLS:-"mri phantom"}
ROUNDS=${ROUNDS:-3}
BUDGET=${BUDGET:-1G}  # voxels per tile: level 0 of both volumes (the default 16M would draw the head at level 1)
work=$(mktemp -d /tmp/voxwall-render-bench.XXXXXX)
trap 'rm -rf "$work"' EXIT

for v in $VOLS; do
  case $v in
    phantom)
      "$V" -q demo --out "$work/demo" --size 256 >/dev/null 2>&1
      ln -s "$work/demo/phantom.store" "$work/phantom.store" ;;
    mri) "$V" -q convert "$MRI" "$work/mri.store" --no-progress >/dev/null ;;
  esac
  "$V" -q extract "$work/$v.store" "$work/$v.raw" --level 0 >/dev/null
done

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
median() { "$PY" -c "import statistics,sys; print(round(statistics.median(map(float,sys.argv[1:])),1))" "$@"; }

notes=""
if [ "${GREY:-1}" = 1 ]; then  # GREY=0: the colour cases only
echo "| volume | image | voxwall CPU ms | voxwall GL ms | VTK fixed-point ms | VTK GPU ms | VTK fixed / CPU | GL / CPU | CPU-time ms: voxwall CPU / VTK fixed (ratio) | PSNR CPU vs GL | PSNR VTK fixed vs CPU |"
echo "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"
notes=""
for vol in $VOLS; do
  store="$work/$vol.store"
  tf=mri; [ "$vol" = phantom ] && tf=ct-soft
  dims=$(json "$store/manifest.json" '",".join(map(str,d["dims"]))')
  spacing=$(json "$store/manifest.json" '",".join(map(str,d["spacing"]))')
  for size in $SIZES; do
    w=${size%x*}; h=${size#*x}
    wall=$(wallfile "$w" "$h")
    repeat=1; [ "$w" -le 1000 ] && repeat=${REPEAT:-3}
    gl="$work/gl-$vol-$size"
    cpu=() glms=() vfix=() vgpu=() cpuc=() vfixc=()
    for round in $(seq "$ROUNDS"); do
      # voxwall CPU
      if [ -n "${RENDERER_FLAG:-}" ]; then
        "$V" -q render "$store" --wall "$wall" --budget "$BUDGET" --renderer cpu --tf "$tf" --repeat "$repeat" --out "$work/cpu-$vol-$size" >/dev/null
        cpu+=("$(json "$work/cpu-$vol-$size/stats.json" 'd["tiles"][0]["render_ms"]')")
        cp "$work/cpu-$vol-$size/tile_0_0.png" "$work/cpu-$vol-$size.png"
      else
        [ -f "$gl/tf.json" ] || "$V" -q render "$store" --wall "$wall" --renderer gl --method raycast --budget "$BUDGET" --tf "$tf" --repeat 1 --out "$gl" >/dev/null
        out=$("$CB" --raw "$work/$vol.raw" --dims "$dims" --spacing "$spacing" --tf "$gl/tf.json" --wall "$wall" --jitter \
              --repeat "$repeat" --png "$work/cpu-$vol-$size.png")
        cpu+=("$(echo "$out" | "$PY" -c "import json,sys; print(json.load(sys.stdin)['min_ms'])")")
        cpuc+=("$(echo "$out" | "$PY" -c "import json,sys; print(json.load(sys.stdin)['cpu_ms'])")")
        echo "$out" > "$work/cpu-$vol-$size.json"
      fi
      # voxwall GL
      "$V" -q render "$store" --wall "$wall" --renderer gl --method raycast --budget "$BUDGET" --tf "$tf" --repeat "$repeat" --out "$gl" >/dev/null
      glms+=("$(json "$gl/stats.json" 'd["tiles"][0]["render_ms"]')")
      # VTK, both mappers
      for mapper in fixed gpu; do
        r=$(xvfb-run -a -s "-screen 0 ${w}x${h}x24" "$PY" "$here/render_vtk.py" --mapper "$mapper" --raw "$work/$vol.raw" \
            --dims "$dims" --spacing "$spacing" --tf "$gl/tf.json" --width "$w" --height "$h" --repeat "$repeat" \
            --png "$work/vtk-$mapper-$vol-$size.png" --compare "$work/cpu-$vol-$size.png" | tail -1)
        ms=$(echo "$r" | "$PY" -c "import json,sys; print(json.load(sys.stdin)['ms'])")
        if [ "$mapper" = fixed ]; then
          vfix+=("$ms")
          vfixc+=("$(echo "$r" | "$PY" -c "import json,sys; print(json.load(sys.stdin)['cpu_ms'])")")
          vpsnr=$(echo "$r" | "$PY" -c "import json,sys; print(json.load(sys.stdin).get('psnr_vs_voxwall','-'))")
        else vgpu+=("$ms"); fi
      done
    done
    mc=$(median "${cpu[@]}"); mg=$(median "${glms[@]}"); mf=$(median "${vfix[@]}"); mv=$(median "${vgpu[@]}")
    cc="-"
    if [ ${#cpuc[@]} -gt 0 ]; then
      mcc=$(median "${cpuc[@]}"); mfc=$(median "${vfixc[@]}")
      cc="$mcc / $mfc ($("$PY" -c "print(f'{$mfc / $mcc:.2f}')"))"
    fi
    cpsnr=$("$PY" "$here/render_vtk.py" --psnr-only "$work/cpu-$vol-$size.png" "$gl/tile_0_0.png")
    echo "| $vol ${dims//,/x} | ${w}x${h} | $mc | $mg | $mf | $mv | $("$PY" -c "print(f'{$mf / $mc:.2f}')") | $("$PY" -c "print(f'{$mg / $mc:.2f}')") | $cc | $cpsnr dB | $vpsnr dB |"
    if [ -f "$work/cpu-$vol-$size.json" ]; then
      notes+="$vol $size CPU: $("$PY" -c "
import json,sys; d=json.load(open(sys.argv[1])); ms=float(sys.argv[2])
print(f\"{d['samples']/1e6:.1f} M samples, {d['samples']/(ms/1000)/d['threads']/1e6:.1f} M samples/s per core ({d['threads']} threads, {d['simd']}), resident {d['rss_after_render']/1e6:.1f} MB with {d['data_bytes']/1e6:.1f} MB of level data and a {d['image_bytes']/1e6:.1f} MB float image (the renderer's RSS, data + what rendering added, over data + image: {(d['rss_after_render']-d['rss_loaded']+d['data_bytes'])/(d['data_bytes']+d['image_bytes']):.3f}; the whole process over its baseline: {(d['rss_after_render']-d['rss_before_load'])/(d['data_bytes']+d['image_bytes']):.3f}), first frame {d['first_frame_ms']:.1f} ms (LUT tables, the cell map's scan and distances)\")
" "$work/cpu-$vol-$size.json" "$mc")"$'\n'
    fi
    if [ -n "${KEEP:-}" ]; then cp "$work"/*-"$vol-$size".png "$gl/tile_0_0.png" "$KEEP/" 2>/dev/null || true; cp "$gl/tile_0_0.png" "$KEEP/gl-$vol-$size.png"; fi
  done
done
fi
if [ "${COLOUR:-1}" = 1 ] && [[ " $VOLS " == *" mri "* ]]; then
  vol=mri; w=640; h=400; wall=$(wallfile "$w" "$h"); store="$work/mri.store"
  dims=$(json "$store/manifest.json" '",".join(map(str,d["dims"]))')
  spacing=$(json "$store/manifest.json" '",".join(map(str,d["spacing"]))')
  gl="$work/gl-mri-${w}x$h"
  [ -f "$gl/tf.json" ] || "$V" -q render "$store" --wall "$wall" --renderer gl --method raycast --budget "$BUDGET" --tf mri --repeat 1 --out "$gl" >/dev/null
  "$PY" "$here/colourise.py" "$work/mri.raw" "$gl/tf.json" "$work/mri-rgba.raw" "$work/mri-three16.raw" "$dims"
  win16=$(json "$gl/tf.json" '",".join(str(257 * f(d[0]["RGBPoints"][i::4])) for f, i in ((min, 0), (max, 0)))')
  repeat=${REPEAT:-3}
  declare -A ms cpums samples
  cb() {  # case, args...: one voxwall_cpu_bench run, kept in ms / cpums / samples
    local c=$1; shift
    local out; out=$("$CB" --dims "$dims" --spacing "$spacing" --tf "$gl/tf.json" --wall "$wall" --jitter --repeat "$repeat" --png "$work/colour-$c.png" "$@")
    ms[$c]+="$(echo "$out" | "$PY" -c "import json,sys; print(json.load(sys.stdin)['min_ms'])") "
    cpums[$c]+="$(echo "$out" | "$PY" -c "import json,sys; print(json.load(sys.stdin)['cpu_ms'])") "
    samples[$c]=$(echo "$out" | "$PY" -c "import json,sys; d=json.load(sys.stdin); print(f\"{d['samples']/1e6:.1f} M, {d['simd']}\")")
  }
  for round in $(seq "$ROUNDS"); do
    cb grey --raw "$work/mri.raw"
    cb rgba --raw "$work/mri-rgba.raw" --channels 4
    cb three16 --raw "$work/mri-three16.raw" --type uint16 --channels 3 --interp multichannel --window "$win16"
    cb three16rgb --raw "$work/mri-three16.raw" --type uint16 --channels 3 --interp multichannel --window "$win16" --tint
    r=$(xvfb-run -a -s "-screen 0 ${w}x${h}x24" "$PY" "$here/render_vtk.py" --mapper fixed --components 4 --raw "$work/mri-rgba.raw" \
        --dims "$dims" --spacing "$spacing" --width "$w" --height "$h" --repeat "$repeat" \
        --png "$work/colour-vtk.png" --compare "$work/colour-rgba.png" | tail -1)
    ms[vtk]+="$(echo "$r" | "$PY" -c "import json,sys; print(json.load(sys.stdin)['ms'])") "
    cpums[vtk]+="$(echo "$r" | "$PY" -c "import json,sys; print(json.load(sys.stdin)['cpu_ms'])") "
    samples[vtk]="PSNR vs voxwall RGBA $(echo "$r" | "$PY" -c "import json,sys; print(json.load(sys.stdin).get('psnr_vs_voxwall','-'))") dB"
  done
  echo
  echo "| mri ${dims//,/x} at ${w}x$h | ms | CPU-time ms | ms / grey | CPU ms / grey | samples, PSNR |"
  echo "| --- | ---: | ---: | ---: | ---: | --- |"
  g=$(median ${ms[grey]}); gc=$(median ${cpums[grey]})
  for c in grey rgba three16 three16rgb vtk; do
    m=$(median ${ms[$c]}); mc=$(median ${cpums[$c]})
    extra=${samples[$c]}
    [ "$c" != grey ] && [ "$c" != vtk ] && extra+=", PSNR vs grey $("$PY" "$here/render_vtk.py" --psnr-only "$work/colour-$c.png" "$work/colour-grey.png") dB"
    echo "| $c | $m | $mc | $("$PY" -c "print(f'{$m / $g:.2f}')") | $("$PY" -c "print(f'{$mc / $gc:.2f}')") | $extra |"
  done
  echo "VTK fixed / voxwall RGBA: $("$PY" -c "print(f'{$(median ${ms[vtk]}) / $(median ${ms[rgba]}):.2f}')") wall-clock, $("$PY" -c "print(f'{$(median ${cpums[vtk]}) / $(median ${cpums[rgba]}):.2f}')") CPU time"
  if [ -n "${KEEP:-}" ]; then cp "$work"/colour-*.png "$KEEP/"; fi
fi
echo
printf "%s" "$notes"
[ "${GREY:-1}" = 1 ] && printf "voxwall GL: %s; " "$(json "$work/gl-$(echo $VOLS | cut -d' ' -f1)-$(echo $SIZES | cut -d' ' -f1)/stats.json" 'd["gl"]')"
echo "$(nproc) cores, LP_NUM_THREADS=${LP_NUM_THREADS:-default}; load $(cut -d' ' -f1-3 /proc/loadavg); $ROUNDS rounds; $(date -u +%Y-%m-%dT%H:%MZ)"
