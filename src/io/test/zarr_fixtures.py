#!/usr/bin/python3
# zarr_fixtures.py OUT — the Zarr arrays ZarrReaderTest reads, and what each must read as.
#
# Zarr v2 arrays and an OME-Zarr 0.4 group are written by Debian's python3-zarr (2.13, which
# cannot write v3); the Zarr v3 arrays and the NGFF 0.5 group are written here by the v3 core
# spec (zarr.json + chunk files, compressed by numcodecs). Beside each array, NAME.expected holds
# the samples the reader must give: z, y, x (and channel fastest), little endian.
import json
import os
import sys

import numcodecs
import numpy as np
import zarr

out = sys.argv[1]
os.makedirs(out, exist_ok=True)


def expected(name, data, channel_axis=None):
    d = np.asarray(data)
    if channel_axis is not None:
        d = np.moveaxis(d, channel_axis, -1)
    d = np.ascontiguousarray(d.astype(d.dtype.newbyteorder('<')))
    with open(os.path.join(out, name + '.expected'), 'wb') as f:
        f.write(d.tobytes())


def ramp(shape, dtype, mul=7, add=3):
    n = int(np.prod(shape))
    v = (np.arange(n, dtype=np.int64) * mul + add)
    info = np.iinfo(dtype) if np.dtype(dtype).kind in 'iu' else None
    if info is not None:
        v = v % (int(info.max) - int(info.min) + 1) + int(info.min)
    return v.reshape(shape).astype(dtype)


def v2(name, data, **kw):
    z = zarr.open(os.path.join(out, name), mode='w', shape=data.shape, dtype=data.dtype, **kw)
    z[...] = data
    expected(name, data)


shape = (7, 10, 13)  # z, y, x: chunks of 3, 4, 5 leave partial edge chunks on every axis
chunks = (3, 4, 5)
u2 = ramp(shape, np.uint16, 37, 1000)
# Every blosc inner codec with each shuffle.
for cname in ['lz4', 'lz4hc', 'blosclz', 'zstd', 'zlib']:
    for shuffle, sname in [(numcodecs.Blosc.NOSHUFFLE, 'noshuffle'),
                           (numcodecs.Blosc.SHUFFLE, 'shuffle'),
                           (numcodecs.Blosc.BITSHUFFLE, 'bitshuffle')]:
        v2(f'blosc-{cname}-{sname}.zarr', u2, chunks=chunks,
           compressor=numcodecs.Blosc(cname=cname, clevel=5, shuffle=shuffle))
v2('zlib.zarr', u2, chunks=chunks, compressor=numcodecs.Zlib(level=6))
v2('gzip.zarr', u2, chunks=chunks, compressor=numcodecs.GZip(level=6))
v2('zstd.zarr', u2, chunks=chunks, compressor=numcodecs.Zstd(level=3))
v2('raw.zarr', u2, chunks=chunks, compressor=None)
v2('forder.zarr', u2, chunks=chunks, compressor=numcodecs.Zlib(), order='F')
v2('slash.zarr', u2, chunks=chunks, compressor=None, dimension_separator='/')
v2('u1.zarr', ramp(shape, np.uint8), chunks=chunks, compressor=numcodecs.Blosc('lz4'))
v2('be-u2.zarr', u2.astype('>u2'), chunks=chunks, compressor=None)
v2('be-u2-blosc.zarr', u2.astype('>u2'), chunks=chunks,
   compressor=numcodecs.Blosc('zstd', shuffle=numcodecs.Blosc.SHUFFLE))
f4 = (np.sin(np.arange(np.prod(shape)).reshape(shape) * 0.1) * 1000).astype(np.float32)
v2('f4.zarr', f4, chunks=chunks, compressor=numcodecs.Blosc('lz4', shuffle=2))
v2('be-f4.zarr', f4.astype('>f4'), chunks=chunks, compressor=numcodecs.Zlib(), order='F')
v2('f8.zarr', f4.astype(np.float64) / 3, chunks=chunks, compressor=numcodecs.Zstd())
v2('i2.zarr', ramp(shape, np.int16, 911, -20000), chunks=chunks,
   compressor=numcodecs.Blosc('zstd', shuffle=1))
v2('i1.zarr', ramp(shape, np.int8, 3), chunks=chunks, compressor=None)
v2('u4.zarr', ramp(shape, np.uint32, 100003), chunks=chunks, compressor=numcodecs.Zlib())
v2('i4.zarr', ramp(shape, np.int32, -100003), chunks=chunks, compressor=numcodecs.Zlib())
v2('yx.zarr', ramp((10, 13), np.uint16), chunks=(4, 5), compressor=None)

# Missing chunks: only some written, the rest read as the fill value.
sparse = np.full(shape, 42, dtype=np.uint16)
sparse[0:3, 4:8, 5:10] = 7
sparse[6, 9, 12] = 9
z = zarr.open(os.path.join(out, 'sparse.zarr'), mode='w', shape=shape, chunks=chunks,
              dtype=np.uint16, fill_value=42, compressor=numcodecs.Blosc('lz4'))
z[0:3, 4:8, 5:10] = 7
z[6, 9, 12] = 9
expected('sparse.zarr', sparse)
written = sorted(f for f in os.listdir(os.path.join(out, 'sparse.zarr')) if not f.startswith('.'))
assert written == ['0.1.1', '2.2.2'], written

# OME-Zarr 0.4: c z y x, 2 channels, 2 levels, scale in micrometers, omero channels.
czyx = np.stack([u2, (u2 // 3).astype(np.uint16)])
g = zarr.open_group(os.path.join(out, 'ome.zarr'), mode='w')
g.create_dataset('0', data=czyx, chunks=(1,) + chunks, compressor=numcodecs.Blosc('zstd', shuffle=1))
level1 = czyx[:, ::2, ::2, ::2]
g.create_dataset('1', data=level1, chunks=(2, 2, 2, 2), compressor=numcodecs.Zlib())
axes = [{'name': 'c', 'type': 'channel'},
        {'name': 'z', 'type': 'space', 'unit': 'micrometer'},
        {'name': 'y', 'type': 'space', 'unit': 'micrometer'},
        {'name': 'x', 'type': 'space', 'unit': 'micrometer'}]
g.attrs['multiscales'] = [{
    'version': '0.4', 'name': 'ome', 'axes': axes,
    'datasets': [
        {'path': '0', 'coordinateTransformations': [{'type': 'scale', 'scale': [1, 2.0, 0.5, 0.25]}]},
        {'path': '1', 'coordinateTransformations': [{'type': 'scale', 'scale': [1, 4.0, 1.0, 0.5]},
                                                     {'type': 'translation', 'translation': [0, 1, 0.25, 0.125]}]}],
    'coordinateTransformations': [{'type': 'scale', 'scale': [1, 1, 1, 2]}]}]
g.attrs['omero'] = {'channels': [{'label': 'DAPI', 'color': '0000FF'},
                                 {'label': 'GFP', 'color': '00FF00'}]}
expected('ome.zarr', czyx, channel_axis=0)
expected('ome.zarr-c1', czyx[1])
expected('ome.zarr-level1', level1, channel_axis=0)

# t c z y x: 3 time points, 1 channel, nanometre units.
tczyx = np.stack([u2 + 1000 * t for t in range(3)])[:, None].astype(np.uint16)
g = zarr.open_group(os.path.join(out, 'time.zarr'), mode='w')
g.create_dataset('0', data=tczyx, chunks=(1, 1) + chunks, compressor=numcodecs.Zlib())
g.attrs['multiscales'] = [{'version': '0.4', 'axes': [
    {'name': 't', 'type': 'time', 'unit': 'second'}, {'name': 'c', 'type': 'channel'},
    {'name': 'z', 'type': 'space', 'unit': 'nanometer'},
    {'name': 'y', 'type': 'space', 'unit': 'nanometer'},
    {'name': 'x', 'type': 'space', 'unit': 'nanometer'}],
    'datasets': [{'path': '0', 'coordinateTransformations': [
        {'type': 'scale', 'scale': [1, 1, 300, 100, 100]}]}]}]
expected('time.zarr-t2', tczyx[2, 0])


# Zarr v3, written by the v3 core spec.
def v3(path, data, chunk_shape, codecs, key='default', sep='/', fill=0, names=None, skip=(),
       dtype=None):
    os.makedirs(path, exist_ok=True)
    meta = {'zarr_format': 3, 'node_type': 'array', 'shape': list(data.shape),
            'data_type': dtype or str(data.dtype),
            'chunk_grid': {'name': 'regular', 'configuration': {'chunk_shape': list(chunk_shape)}},
            'chunk_key_encoding': {'name': key, 'configuration': {'separator': sep}},
            'fill_value': fill, 'codecs': codecs}
    if names:
        meta['dimension_names'] = names
    with open(os.path.join(path, 'zarr.json'), 'w') as f:
        json.dump(meta, f)
    grid = [range(0, s, c) for s, c in zip(data.shape, chunk_shape)]
    for origin in np.ndindex(*[len(r) for r in grid]):
        if origin in skip:
            continue
        chunk = np.full(chunk_shape, fill, dtype=data.dtype)
        sl = tuple(slice(i * c, min((i + 1) * c, s)) for i, c, s in zip(origin, chunk_shape, data.shape))
        part = data[sl]
        chunk[tuple(slice(0, n) for n in part.shape)] = part
        endian = '<'
        for c in codecs:
            if c['name'] == 'transpose':
                chunk = np.transpose(chunk, c['configuration']['order'])
            if c['name'] == 'bytes' and c.get('configuration', {}).get('endian') == 'big':
                endian = '>'
        buf = np.ascontiguousarray(chunk).astype(chunk.dtype.newbyteorder(endian))
        for c in codecs:
            n = c['name']
            if n == 'zstd':
                buf = numcodecs.Zstd(level=c['configuration']['level']).encode(buf)
            elif n == 'gzip':
                buf = numcodecs.GZip(level=c['configuration']['level']).encode(buf)
            elif n == 'blosc':
                conf = c['configuration']
                sh = {'noshuffle': 0, 'shuffle': 1, 'bitshuffle': 2}[conf['shuffle']]
                buf = numcodecs.Blosc(cname=conf['cname'], clevel=conf['clevel'], shuffle=sh).encode(buf)
        rel = ('c' + sep + sep.join(map(str, origin))) if key == 'default' else sep.join(map(str, origin))
        p = os.path.join(path, rel)
        os.makedirs(os.path.dirname(p), exist_ok=True)
        with open(p, 'wb') as f:
            f.write(bytes(buf))


filled = u2.copy()
filled[3:6, 4:8, 10:13] = 9  # chunk (1, 1, 2) is not written: the fill value
v3(os.path.join(out, 'v3-zstd.zarr'), filled, chunks,
   [{'name': 'bytes', 'configuration': {'endian': 'little'}},
    {'name': 'zstd', 'configuration': {'level': 3, 'checksum': False}}],
   fill=9, names=['z', 'y', 'x'], skip=[(1, 1, 2)])
expected('v3-zstd.zarr', filled)
v3(os.path.join(out, 'v3-transpose.zarr'), f4, chunks,
   [{'name': 'transpose', 'configuration': {'order': [2, 0, 1]}},
    {'name': 'bytes', 'configuration': {'endian': 'big'}},
    {'name': 'gzip', 'configuration': {'level': 5}}],
   key='v2', sep='.', fill=0.0)
expected('v3-transpose.zarr', f4)
# NGFF 0.5: a v3 group with attributes.ome, z y x in millimetres, blosc.
group = os.path.join(out, 'v3-ome.zarr')
os.makedirs(group, exist_ok=True)
with open(os.path.join(group, 'zarr.json'), 'w') as f:
    json.dump({'zarr_format': 3, 'node_type': 'group', 'attributes': {'ome': {
        'version': '0.5', 'multiscales': [{'name': 'v3', 'axes': [
            {'name': 'z', 'type': 'space', 'unit': 'millimeter'},
            {'name': 'y', 'type': 'space', 'unit': 'millimeter'},
            {'name': 'x', 'type': 'space', 'unit': 'millimeter'}],
            'datasets': [{'path': 's0', 'coordinateTransformations': [
                {'type': 'scale', 'scale': [1.5, 0.75, 0.5]}]}]}]}}}, f)
v3(os.path.join(group, 's0'), u2, chunks,
   [{'name': 'bytes', 'configuration': {'endian': 'little'}},
    {'name': 'blosc', 'configuration': {'cname': 'lz4', 'clevel': 5, 'shuffle': 'shuffle',
                                        'typesize': 2, 'blocksize': 0}}])
expected('v3-ome.zarr', u2)
