#!/usr/bin/env bash
# Makes docs/images/colour-*.png and multichannel-*.png (README "Colour and multichannel"):
# - colour-head.png: the real MRI head (mricron-data ch2) through a warm colour map (R = sqrt t,
#   G = t, B = t^2 of t = value / 255), written as NIfTI RGB24, rendered as rgb (colour from the
#   data, opacity from the gray TF over the luminance);
# - multichannel-cells*.png: a synthetic two-channel fluorescence-like volume (ImageJ hyperstack,
#   uint16): channel 0 "nuclei" (blobs, green), channel 1 "membranes" (thin shells around them,
#   magenta); both additive, and each channel alone.
# Usage: docs/images/colour-images.sh [VOXWALL] [WORK]
set -euo pipefail
VOXWALL=${1:-build/src/app/voxwall}
WORK=${2:-/tmp/voxwall-colour-images}
OUT=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$WORK"
/usr/bin/python3 - "$WORK" <<'PY'
import sys, os
import nibabel as nib, numpy as np, tifffile
w = sys.argv[1]
im = nib.load('/usr/share/mricron/templates/ch2.nii.gz')
t = np.asarray(im.dataobj).astype(np.float32) / 255.0
m = t > 0.02
rgb = np.stack([255 * c * m for c in (np.sqrt(t), t, t * t)], -1).astype(np.uint8)
rgb = rgb.view(np.dtype([('R', 'u1'), ('G', 'u1'), ('B', 'u1')])).reshape(t.shape)
nib.save(nib.Nifti1Image(rgb, im.affine), os.path.join(w, 'head_rgb.nii'))
# Cells: 40 nuclei in a 128 x 128 x 64 volume; membranes 4 voxels outside each nucleus.
rng = np.random.default_rng(3)
Z, Y, X = 64, 128, 128
z, y, x = np.mgrid[0:Z, 0:Y, 0:X].astype(np.float32)
nuc = np.zeros((Z, Y, X), np.float32)
mem = np.zeros((Z, Y, X), np.float32)
for _ in range(40):
    cz, cy, cx = rng.uniform(10, Z - 10), rng.uniform(14, Y - 14), rng.uniform(14, X - 14)
    r = rng.uniform(5, 9)
    d = np.sqrt((z - cz) ** 2 * 2.0 + (y - cy) ** 2 + (x - cx) ** 2)
    nuc = np.maximum(nuc, np.clip(r - d, 0, 2) / 2 * rng.uniform(0.5, 1.0))
    mem = np.maximum(mem, np.exp(-((d - r - 4) ** 2) / 2.0) * rng.uniform(0.4, 1.0))
noise = lambda: rng.normal(0, 0.02, (Z, Y, X))
stack = np.stack([np.clip(nuc + noise(), 0, 1), np.clip(mem + noise(), 0, 1)], 1)
tifffile.imwrite(os.path.join(w, 'cells.tif'), (stack * 4000).astype(np.uint16), imagej=True,
                 metadata={'axes': 'ZCYX'})
PY
"$VOXWALL" -q convert "$WORK/head_rgb.nii" "$WORK/head_rgb.store" --force --no-progress
"$VOXWALL" -q convert "$WORK/cells.tif" "$WORK/cells.store" --force --no-progress
R="--wall desktop --scale 0.4 --no-tile-images --renderer cpu"
"$VOXWALL" render "$WORK/head_rgb.store" $R --rotate -90,0,110 --zoom 0.95 --opacity 0.06 --window 40,255 \
  --out "$WORK/head"
cp "$WORK/head/wall.png" "$OUT/colour-head.png"
for c in 0,1 0 1; do
  "$VOXWALL" render "$WORK/cells.store" $R --rotate -30,20,0 --zoom 1.2 --channels $c \
    --out "$WORK/cells-$c"
done
cp "$WORK/cells-0,1/wall.png" "$OUT/multichannel-cells.png"
cp "$WORK/cells-0/wall.png" "$OUT/multichannel-cells-nuclei.png"
cp "$WORK/cells-1/wall.png" "$OUT/multichannel-cells-membranes.png"
