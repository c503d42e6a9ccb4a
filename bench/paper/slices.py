#!/usr/bin/python3
"""The paper's "unoptimized system": a volume stored as one raw file per slice.

  slices.py split RAW X,Y,Z DIR [--skip B]  write DIR/slice0000.raw ... (one per z, uint8;
                                            the first B bytes of RAW, a header, skipped)
  slices.py read  DIR X,Y,Z x0,y0,z0,x1,y1,z1 [--out FILE]
        read the box [x0,x1)x[y0,y1)x[z0,z1) from the slice files into one contiguous buffer
        (per slice: one seek and one read of rows y0..y1-1, then copy columns x0..x1-1 of each
        row), the way a plain slice-stack loader does it; prints the bytes read and seconds.
        The whole volume is the box 0,0,0,X,Y,Z (slices loaded sequentially into RAM).
  --voxel-bytes N (both commands): N bytes a voxel (4 for RGBA), interleaved; default 1.
"""
import os, sys, time
import numpy as np


def parse(s, n):
    v = [int(t) for t in s.split(",")]
    assert len(v) == n, s
    return v


def split(raw, dims, out, n=1, skip=0):
    X, Y, Z = dims
    os.makedirs(out, exist_ok=True)
    with open(raw, "rb") as f:
        f.seek(skip)
        for z in range(Z):
            b = f.read(X * Y * n)
            assert len(b) == X * Y * n
            with open(os.path.join(out, f"slice{z:04d}.raw"), "wb") as g:
                g.write(b)


def read(folder, dims, box, out=None, n=1):
    X, Y, Z = dims
    x0, y0, z0, x1, y1, z1 = box
    t0 = time.perf_counter()
    vol = np.empty((z1 - z0, y1 - y0, x1 - x0, n), dtype=np.uint8)
    nread = 0
    for z in range(z0, z1):
        with open(os.path.join(folder, f"slice{z:04d}.raw"), "rb", buffering=0) as f:
            f.seek(y0 * X * n)
            rows = f.read((y1 - y0) * X * n)
            nread += len(rows)
        vol[z - z0] = np.frombuffer(rows, dtype=np.uint8).reshape(y1 - y0, X, n)[:, x0:x1]
    dt = time.perf_counter() - t0
    if out:
        vol.tofile(out)
    print(f"{nread} bytes read in {dt:.4f} s; box {vol.nbytes} bytes")


def option(name, default=None):
    return sys.argv[sys.argv.index(name) + 1] if name in sys.argv else default


if __name__ == "__main__":
    cmd = sys.argv[1]
    n = int(option("--voxel-bytes", 1))
    if cmd == "split":
        split(sys.argv[2], parse(sys.argv[3], 3), sys.argv[4], n, int(option("--skip", 0)))
    elif cmd == "read":
        read(sys.argv[2], parse(sys.argv[3], 3), parse(sys.argv[4], 6), option("--out"), n)
    else:
        sys.exit(__doc__)
