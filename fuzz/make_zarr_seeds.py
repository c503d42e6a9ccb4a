#!/usr/bin/python3
"""Writes the seeds of the zarr fuzz target (fuzz/corpus/zarr/): small arrays written by Debian's
python3-zarr (Zarr v2) and by hand after the v3 core spec, each packed as fuzz/zarr.cpp reads
them (version byte, metadata, .zattrs, one chunk's key and bytes). Deterministic.
Usage: /usr/bin/python3 fuzz/make_zarr_seeds.py OUT"""
import json
import os
import struct
import sys
import tempfile

import numcodecs
import numpy as np
import zarr

OUT = os.path.join(sys.argv[1] if len(sys.argv) > 1 else "fuzz/corpus", "zarr")
os.makedirs(OUT, exist_ok=True)


def pack(version, meta, attrs, key, chunk):
    return (bytes([version]) + struct.pack("<H", len(meta)) + meta + struct.pack("<H", len(attrs)) +
            attrs + bytes([len(key)]) + key.encode() + chunk)


def put(name, data):
    with open(os.path.join(OUT, name), "wb") as f:
        f.write(data)


def v2(name, data, attrs=None, **kw):
    """One chunk holding the whole array (chunks = shape), written by python3-zarr."""
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "a.zarr")
        z = zarr.open(path, mode="w", shape=data.shape, chunks=data.shape, dtype=data.dtype, **kw)
        z[...] = data
        if attrs:
            z.attrs.update(attrs)
        sep = kw.get("dimension_separator", ".")
        key = sep.join("0" for _ in data.shape)
        meta = open(os.path.join(path, ".zarray"), "rb").read()
        at = open(os.path.join(path, ".zattrs"), "rb").read() if attrs else b""
        chunk = open(os.path.join(path, key), "rb").read()
    put(name, pack(0, meta, at, key, chunk))


def v3(name, data, codecs, chunk):
    meta = {"zarr_format": 3, "node_type": "array", "shape": list(data.shape),
            "data_type": str(data.dtype), "chunk_grid": {"name": "regular", "configuration": {
                "chunk_shape": list(data.shape)}},
            "chunk_key_encoding": {"name": "default", "configuration": {"separator": "/"}},
            "fill_value": 0, "codecs": codecs}
    key = "c/" + "/".join("0" for _ in data.shape)
    put(name, pack(1, json.dumps(meta).encode(), b"", key, chunk))


def ramp(shape, dtype):
    n = int(np.prod(shape))
    return (np.arange(n) * 7 + 3).astype(dtype).reshape(shape)


u8 = ramp((3, 4, 5), np.uint8)
u16 = ramp((2, 3, 4), np.uint16)
v2("v2_u8_blosc.bin", u8)
v2("v2_u16_zstd.bin", u16, compressor=numcodecs.Zstd(level=1))
v2("v2_u8_gzip.bin", u8, compressor=numcodecs.GZip(level=1))
v2("v2_u8_zlib.bin", u8, compressor=numcodecs.Zlib(level=1))
v2("v2_u8_raw_forder.bin", u8, compressor=None, order="F")
v2("v2_i16_nested.bin", ramp((2, 3, 4), np.int16), compressor=None, dimension_separator="/")
v2("v2_f32_blosc.bin", ramp((2, 3, 4), np.float32))
v2("v2_u8_4d_channels.bin", ramp((2, 2, 3, 4), np.uint8), compressor=None)
v2("v2_ome_attrs.bin", u8, compressor=None, attrs={"multiscales": [{
    "version": "0.4", "axes": [{"name": n, "type": "space", "unit": "micrometer"} for n in "zyx"],
    "datasets": [{"path": "0", "coordinateTransformations": [{"type": "scale",
                                                             "scale": [2.0, 0.5, 0.5]}]}]}]})
bytes_le = [{"name": "bytes", "configuration": {"endian": "little"}}]
v3("v3_u8_raw.bin", u8, bytes_le, u8.tobytes())
v3("v3_u16_zstd.bin", u16, bytes_le + [{"name": "zstd", "configuration": {"level": 1}}],
   numcodecs.Zstd(level=1).encode(u16.astype("<u2").tobytes()))
v3("v3_u16_gzip_big.bin", u16, [{"name": "bytes", "configuration": {"endian": "big"}},
                                 {"name": "gzip", "configuration": {"level": 1}}],
   numcodecs.GZip(level=1).encode(u16.astype(">u2").tobytes()))
v3("v3_u8_transpose.bin", u8, [{"name": "transpose", "configuration": {"order": [2, 1, 0]}}] +
   bytes_le, np.ascontiguousarray(u8.transpose(2, 1, 0)).tobytes())
