#!/usr/bin/env python3
"""Writes the hand-made reproducers of known hostile-input bugs (fuzz/findings/<target>/known-*),
small inputs crafted from their descriptions; what the fuzzer itself found is kept beside them
(crash-*, oom-*, ... : libFuzzer's own names). .ci/fuzz.sh runs all of them as regression
inputs: each must pass once the bug is fixed. Usage: fuzz/make_findings.py [OUT]"""
import gzip
import os
import shutil
import struct
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = sys.argv[1] if len(sys.argv) > 1 else os.path.join(HERE, "findings")
# make_corpus's writers; importing it writes its seeds, into a folder removed at once.
_seeds = tempfile.mkdtemp()
sys.argv = sys.argv[:1] + [_seeds]
import make_corpus as mc  # noqa: E402
shutil.rmtree(_seeds)


def put(target, name, data):
    d = os.path.join(OUT, target)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, "known-" + name), "wb") as f:
        f.write(data)


# Brick: chunk sizes whose sum wraps modulo 2^64. A valid 0-level brick whose
# one chunk size is 2^64 - 1, so that the prefix level 0 needs (header + chunk) wraps to 31
# bytes, which the file has: the decoder hands zstd a chunk of 2^64 - 1 bytes. zstd decodes the
# real frame, then skips the skippable frame that follows (2^31 bytes long, it says: zstd is
# told the chunk holds that much) and reads the next frame header 2 GiB past the buffer.
# (zstd's own reads are not instrumented: a chunk that ends a few bytes past the buffer
# reads the heap unnoticed; this one reads unmapped memory, a SEGV.)
with open(os.path.join(HERE, "corpus", "brick", "uint8_8x8x8_l0_smooth.vxb"), "rb") as f:
    b = bytearray(f.read())
assert b[5] == 0
struct.pack_into("<Q", b, 24, (1 << 64) - 1)
b += struct.pack("<II", 0x184D2A50, 0x7FFFFFF0)
put("brick", "chunk-size-sum-wraps.vxb", bytes(b))

# The same wrap, a little: a valid 1-level brick cut after its chunk 0, chunk 0's size 100 bytes
# more than the file has and chunk 1's 2^64 - 100, so that level 0's prefix (their sum) is the
# file: zstd is handed a chunk 0 that runs 100 bytes past the buffer (caught by fuzz_brick's
# guard page; in the store it reads whatever lies beyond the prefix in the scratch buffer).
with open(os.path.join(HERE, "corpus", "brick", "uint16_8x8x8_l1_smooth.vxb"), "rb") as f:
    b = bytearray(f.read())
assert b[5] == 1
(c0,) = struct.unpack_from("<Q", b, 24)
struct.pack_into("<QQ", b, 24, c0 + 100, (1 << 64) - 100)
put("brick", "chunk-past-end.vxb", bytes(b[:40 + c0]))

# NIfTI-2 dims 2^32 x 2^32 x 1.
put("nifti", "nifti2-dims-2e32.nii", mc.nifti2((1 << 32, 1 << 32, 1), "uint8", b"\0" * 16))
# NIfTI-2 dim[4] = 2^62, dim[5] = 4: the volume count overflows int64.
put("nifti", "nifti2-volumes-overflow.nii",
    mc.nifti2((2, 2, 2, 1 << 62, 4), "uint8", b"\0" * 16))
# A 384-byte .nii.gz claiming 16384 x 16384 x 1.
put("nifti", "gz-16384x16384.nii.gz", gzip.compress(mc.nifti1((16384, 16384, 1), "uint8",
    b"\0" * 64), mtime=0))

# float64 samples -1e308 and 1e308, auto-windowed (a size that is a multiple of 8: FuzzSupport.h
# windowFor): hi - lo overflows to inf, size_t(NaN).
win = mc.nifti1((2, 2, 1), "float64", mc.samples("d", [-1e308, 1e308, 0.0, 5.0]))
assert len(win) % 8 == 0
put("nifti", "window-1e308.nii", win)

# The same, converted: the converter's slabs are sized from the header (fuzz/convert.cpp).
put("convert", "gz-16384x16384.nii.gz", b"\0" + gzip.compress(mc.nifti1((16384, 16384, 1),
    "uint8", b"\0" * 64), mtime=0))

# NRRD sizes 2^32 x 2^32 x 1 and 99999999999999999999.
put("nrrd", "sizes-2e32.nrrd", mc.nrrd([("type", "uint8"), ("dimension", 3),
    ("sizes", "4294967296 4294967296 1"), ("encoding", "raw")], b"\0" * 16))
put("nrrd", "sizes-saturate.nrrd", mc.nrrd([("type", "uint8"), ("dimension", 3),
    ("sizes", "99999999999999999999 1 1"), ("encoding", "raw")], b"\0" * 16))

# TIFF: 2147483647 x 1 in a 170-byte file; a 16 x 16 image with a 65520 x 65520 tile.
wide = mc.gray_page(1, 1, 8, b"\0" * 16)
wide[0][0] = (256, 4, [2147483647])  # ImageWidth as a LONG
put("tiff", "width-2147483647.tif", mc.tiff([wide]))
put("tiff", "tile-65520.tif", mc.tiff([([(256, 3, [16]), (257, 3, [16]), (258, 3, [8]),
    (259, 3, [1]), (262, 3, [1]), (277, 3, [1]), (322, 3, [65520]), (323, 3, [65520]),
    (324, 4, [("data", 0)]), (325, 4, [64])], [b"\0" * 64])]))

put("convert", "width-2147483647.tif", b"\2" + mc.tiff([wide]))

# raw --dims 4194304,4194304,1048576 on an empty file: the product wraps to 0.
put("raw", "dims-product-wraps.bin", mc.raw((4194304, 4194304, 1048576), False, False, 0, b""))

# Manifest dims [2^31, 2^31, 4].
m = ('{"format": "voxwall-store", "format_version": 1, "dims": [2147483648, 2147483648, 4], '
     '"sample_type": "uint8", "spacing": [1, 1, 1], "depth": 0, "levels": 0, '
     '"brick_size": [2147483648, 2147483648, 4], "bricks": []}')
put("manifest", "dims-2e31.json", m.encode())
