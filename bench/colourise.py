#!/usr/bin/python3
"""bench/colourise.py GREY.raw TF.json RGBA.raw THREE16.raw X,Y,Z — colour and multichannel versions of
a grey uint8 volume for bench/render.sh: RGBA uint8 with R, G, B, A = 255 x the TF's colour and
opacity at each voxel's intensity (the TF that `voxwall render` wrote as tf.json, ParaView JSON in
stored values: opacity a ramp over the intensity), so the RGBA store's picture is the grey
picture's; and 3 channels of uint16, the intensity x 257 and two copies of it shifted 3 voxels
along x and y, to draw each through the same TF (its window x 257)."""
import json
import sys

import numpy as np


def main():
    grey_path, tf_path, rgba_path, three_path = sys.argv[1:5]
    grey = np.fromfile(grey_path, dtype=np.uint8)
    cmap = json.load(open(tf_path))[0]
    rgb = np.array(cmap["RGBPoints"], dtype=np.float64).reshape(-1, 4)
    pts = np.array(cmap["Points"], dtype=np.float64).reshape(-1, 4)
    levels = np.arange(256, dtype=np.float64)
    table = np.stack([np.interp(levels, rgb[:, 0], rgb[:, 1 + c]) for c in range(3)] +
                     [np.interp(levels, pts[:, 0], pts[:, 1])], axis=1)
    table = np.clip(np.rint(table * 255), 0, 255).astype(np.uint8)
    table[grey].tofile(rgba_path)
    dims = [int(v) for v in sys.argv[5].split(",")]
    vol = grey.reshape(dims[2], dims[1], dims[0]).astype(np.uint16) * 257
    three = np.stack([vol, np.roll(vol, 3, axis=2), np.roll(vol, 3, axis=1)], axis=3)
    three.astype("<u2").tofile(three_path)


if __name__ == "__main__":
    main()
