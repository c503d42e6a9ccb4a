#!/usr/bin/env python3
"""numpy -> store -> read at every level -> render, as in docs/PYTHON.md.

    PYTHONPATH=build/python python3 examples/numpy_to_wall.py [OUT_DIR]

Writes OUT_DIR/ball.store and OUT_DIR/ball.png (with matplotlib where it is installed; a raw
640x400 RGBA file otherwise).
"""

import os
import sys

import numpy as np

import voxwall


def main(out):
    os.makedirs(out, exist_ok=True)
    z, y, x = np.mgrid[-1:1:96j, -1:1:128j, -1:1:160j]
    shell = np.exp(-((np.sqrt(x**2 + y**2 + z**2) - 0.6) / 0.08) ** 2)
    volume = (255 * shell * (0.6 + 0.4 * np.sin(6 * x) * np.cos(4 * y))).clip(0, 255)
    volume = volume.astype(np.uint8)

    path = os.path.join(out, "ball.store")
    seen = []
    store = voxwall.convert(volume, path, spacing=(1, 1, 1.25), force=os.path.exists(path),
                            progress=lambda done, total: seen.append(done / total))
    print(store, f"({len(seen)} progress calls)")
    assert (store.read() == volume).all(), "level 0 is the array"
    for level, vol, stats in store.read_progressive():
        print(f"level {level}: {vol.shape}, {stats['bytes_read']} bytes read")

    image = voxwall.render(store, tf="hot", rotate=(25, 35, 0), size=(640, 400))
    print("render:", image.shape, image.dtype)
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        plt.imsave(os.path.join(out, "ball.png"), image)
        print("wrote", os.path.join(out, "ball.png"))
    except ImportError:
        image.tofile(os.path.join(out, "ball-640x400.rgba"))
        print("matplotlib is not installed: wrote", os.path.join(out, "ball-640x400.rgba"))


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "voxwall-python-example")
