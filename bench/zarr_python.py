#!/usr/bin/python3
# zarr_python.py — python-zarr's side of bench/io_readers.sh (Debian python3-zarr 2.13).
#
#   zarr_python.py write RAW X,Y,Z DIR   writes RAW (uint16 little endian, x fastest) as Zarr v2
#                                        arrays DIR/zarr-{blosc-lz4,zstd,raw}.zarr, chunks 64^3
#   zarr_python.py read ARRAY            reads ARRAY in slabs of 32 z-slices (as the voxwall
#                                        reader is read), prints "RESULT <voxel bytes> <seconds>"
import sys
import time

import numcodecs
import numpy as np
import zarr

if sys.argv[1] == 'write':
    x, y, z = map(int, sys.argv[3].split(','))
    vol = np.memmap(sys.argv[2], dtype='<u2', mode='r', shape=(z, y, x))
    for name, comp in [('blosc-lz4', numcodecs.Blosc('lz4', clevel=5, shuffle=numcodecs.Blosc.SHUFFLE)),
                       ('zstd', numcodecs.Zstd(level=1)),
                       ('raw', None)]:
        a = zarr.open(f'{sys.argv[4]}/zarr-{name}.zarr', mode='w', shape=vol.shape,
                      chunks=(64, 64, 64), dtype='<u2', compressor=comp)
        for k in range(0, z, 64):
            a[k:k + 64] = vol[k:k + 64]
else:
    t0 = time.monotonic()
    a = zarr.open(sys.argv[2], mode='r')
    total = 0
    for k in range(0, a.shape[0], 32):
        s = a[k:k + 32]
        total += int(s.flat[0])
    print(f'RESULT {a.nbytes} {time.monotonic() - t0:.3f} {total}')
