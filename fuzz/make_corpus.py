#!/usr/bin/env python3
"""Writes the reader seeds of the checked-in fuzz corpus (fuzz/corpus/<target>/), by hand with
the standard library only (struct, zlib, gzip): small valid NIfTI-1/-2 (.nii, .nii.gz), NRRD
(attached, gzip, detached), TIFF (strips, tiles, multi-page, Deflate, BigTIFF, RGB, float), PNG
(gray 1/8/16-bit, RGB, gray+alpha, pHYs), DICOM (CT int16/12-bit, implicit VR, big endian,
planar RGB, multi-frame RT Dose and US cine) and raw inputs. fuzz/make_corpus.sh runs it (and
fuzz_seeds for the brick and manifest seeds). Deterministic: the same bytes on every run."""
import gzip
import os
import struct
import sys
import zlib

OUT = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "corpus")


def put(target, name, data):
    d = os.path.join(OUT, target)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, name), "wb") as f:
        f.write(data)


def gz(data):
    return gzip.compress(data, compresslevel=6, mtime=0)


def ramp(n, mod=251):
    return bytes((i * 7 + 3) % mod for i in range(n))


# --- NIfTI ------------------------------------------------------------------------------------
DT = {"uint8": (2, 8), "int16": (4, 16), "int32": (8, 32), "float32": (16, 32),
      "float64": (64, 64), "rgb24": (128, 24), "int8": (256, 8), "uint16": (512, 16),
      "uint32": (768, 32)}


def nifti1(dims, dtype, data, big=False, slope=0.0, inter=0.0, units=2, pair=False):
    e = ">" if big else "<"
    h = bytearray(348)
    struct.pack_into(e + "i", h, 0, 348)
    dim = [len(dims)] + list(dims) + [1] * (7 - len(dims))
    struct.pack_into(e + "8h", h, 40, *dim)
    code, bits = DT[dtype]
    struct.pack_into(e + "hh", h, 70, code, bits)
    struct.pack_into(e + "8f", h, 76, 1.0, 0.9, 1.1, 2.0, 1, 1, 1, 1)
    struct.pack_into(e + "fff", h, 108, 0.0 if pair else 352.0, slope, inter)
    h[123] = units
    h[344:348] = b"ni1\0" if pair else b"n+1\0"
    return bytes(h) + (b"" if pair else b"\0\0\0\0") + data


def nifti2(dims, dtype, data, big=False, slope=0.0, inter=0.0):
    e = ">" if big else "<"
    h = bytearray(540)
    struct.pack_into(e + "i", h, 0, 540)
    h[4:12] = b"n+2\0\r\n\x1a\n"
    code, bits = DT[dtype]
    struct.pack_into(e + "hh", h, 12, code, bits)
    dim = [len(dims)] + list(dims) + [1] * (7 - len(dims))
    struct.pack_into(e + "8q", h, 16, *dim)
    struct.pack_into(e + "8d", h, 104, 1.0, 0.5, 0.5, 1.5, 1, 1, 1, 1)
    struct.pack_into(e + "qdd", h, 168, 544, slope, inter)
    struct.pack_into(e + "i", h, 500, 2)
    return bytes(h) + b"\0\0\0\0" + data


def samples(fmt, values, big=False):
    return struct.pack(("<" if not big else ">") + fmt * len(values), *values)


put("nifti", "n1_uint8_8x6x4.nii", nifti1((8, 6, 4), "uint8", ramp(192)))
put("nifti", "n1_int16_be_slope.nii", nifti1((5, 4, 3), "int16",
    samples("h", [(i * 97) % 3000 - 1000 for i in range(60)], big=True), big=True, slope=0.5,
    inter=-10))
put("nifti", "n1_float32_4x4x4.nii", nifti1((4, 4, 4), "float32",
    samples("f", [i * 0.25 - 3 for i in range(64)])))
put("nifti", "n1_4d_uint8.nii", nifti1((4, 4, 2, 2), "uint8", ramp(64)))
put("nifti", "n1_rgb24_4x3x2.nii", nifti1((4, 3, 2), "rgb24", ramp(72)))
put("nifti", "n1_uint16_2d.nii", nifti1((7, 5), "uint16", samples("H", range(0, 35000, 1000))))
put("nifti", "n2_uint16_6x5x4.nii", nifti2((6, 5, 4), "uint16",
    samples("H", [i * 331 % 65536 for i in range(120)])))
put("nifti", "n1_uint8.nii.gz", gz(nifti1((8, 6, 4), "uint8", ramp(192))))
put("nifti", "n2_float64_be.nii.gz", gz(nifti2((3, 3, 3), "float64",
    samples("d", [i * 1.5 for i in range(27)], big=True), big=True)))
put("nifti", "n1_int8_metres.nii", nifti1((4, 4, 4), "int8", ramp(64, 200), units=1))

# --- NRRD -------------------------------------------------------------------------------------
def nrrd(fields, data=b""):
    return ("NRRD0004\n# fuzz seed\n" + "".join(f"{k}: {v}\n" for k, v in fields) +
            "\n").encode() + data


put("nrrd", "uint8_raw.nrrd", nrrd([("type", "uint8"), ("dimension", 3), ("sizes", "4 3 2"),
    ("encoding", "raw"), ("spacings", "1 1 2.5")], ramp(24)))
put("nrrd", "int16_gzip_be.nrrd", nrrd([("type", "short"), ("dimension", 3),
    ("sizes", "5 4 3"), ("endian", "big"), ("encoding", "gzip"), ("space", "left-posterior-superior"),
    ("space directions", "(0.5,0,0) (0,0.5,0) (0,0,2)"), ("space origin", "(0,0,0)")],
    gz(samples("h", [(i * 37) % 2000 - 500 for i in range(60)], big=True))))
put("nrrd", "detached_uint16.nhdr", nrrd([("type", "uint16"), ("dimension", 3),
    ("sizes", "16 16 8"), ("endian", "little"), ("encoding", "raw"), ("data file", "data.raw")]))
put("nrrd", "detached_skip.nhdr", nrrd([("type", "uchar"), ("dimension", 3), ("sizes", "8 8 8"),
    ("encoding", "raw"), ("byte skip", 1024), ("datafile", "data.raw")]))
put("nrrd", "rgb_4d.nrrd", nrrd([("type", "uint8"), ("dimension", 4), ("sizes", "3 4 4 2"),
    ("kinds", "RGB-color domain domain domain"), ("encoding", "raw")], ramp(96)))
put("nrrd", "volumes_4d.nrrd", nrrd([("type", "float"), ("dimension", 4), ("sizes", "3 3 2 2"),
    ("kinds", "domain domain domain list"), ("encoding", "raw"), ("endian", "little")],
    samples("f", [i * 0.5 for i in range(36)])))
put("nrrd", "double_2d.nrrd", nrrd([("type", "double"), ("dimension", 2), ("sizes", "4 4"),
    ("encoding", "raw"), ("endian", "little")], samples("d", [i - 8.0 for i in range(16)])))
put("nrrd", "int32_line_skip.nrrd", nrrd([("type", "int"), ("dimension", 3), ("sizes", "2 2 2"),
    ("encoding", "raw"), ("endian", "little"), ("line skip", 0)], samples("i", range(8))))

# --- TIFF -------------------------------------------------------------------------------------
TYPES = {1: "B", 3: "H", 4: "I", 5: "II", 11: "f", 16: "Q"}


def tiff(pages, big=False):
    """pages: list of (entries, data blocks); entries: [(tag, type, [values])]; a value of
    ("data", i) is the offset of the page's data block i."""
    out = bytearray(b"II" + (struct.pack("<HHHQ", 43, 8, 0, 0) if big else
                             struct.pack("<HI", 42, 0)))
    first_at = 8 if big else 4
    prev = first_at
    for entries, blocks in pages:
        offs = []
        for b in blocks:
            if len(out) % 2:
                out += b"\0"
            offs.append(len(out))
            out += b
        if len(out) % 2:
            out += b"\0"
        ifd = len(out)
        struct.pack_into("<Q" if big else "<I", out, prev, ifd)
        entries = sorted(entries)
        out += struct.pack("<Q" if big else "<H", len(entries))
        inline = 8 if big else 4
        extra = []
        body = bytearray()
        for tag, typ, vals in entries:
            vals = [offs[v[1]] if isinstance(v, tuple) and v[0] == "data" else v for v in vals]
            fmt = TYPES[typ]
            if typ == 5:
                raw = b"".join(struct.pack("<II", *v) if isinstance(v, tuple) else
                               struct.pack("<II", v, 1) for v in vals)
            else:
                raw = struct.pack("<" + fmt * len(vals), *vals)
            count = len(vals)
            body += struct.pack("<HHQ" if big else "<HHI", tag, typ, count)
            if len(raw) <= inline:
                body += raw + b"\0" * (inline - len(raw))
            else:
                extra.append((len(body), raw))
                body += b"\0" * inline
        ifd_size = (8 if big else 2) + len(body) + (8 if big else 4)
        data_at = ifd + ifd_size
        tail = bytearray()
        for pos, raw in extra:
            struct.pack_into("<Q" if big else "<I", body, pos, data_at + len(tail))
            tail += raw + (b"\0" if len(raw) % 2 else b"")
        out += body
        prev = len(out)
        out += b"\0" * (8 if big else 4)
        out += tail
    return bytes(out)


def gray_page(w, h, bits, data, compression=1, fmt=1, spp=1, extra=()):
    e = [(256, 3, [w]), (257, 3, [h]), (258, 3, [bits] * spp), (259, 3, [compression]),
         (262, 3, [2 if spp == 3 else 1]), (273, 4, [("data", 0)]), (277, 3, [spp]),
         (278, 3, [h]), (279, 4, [len(data)]), (282, 5, [(72, 1)]), (283, 5, [(72, 1)]),
         (296, 3, [2]), (339, 3, [fmt] * spp)]
    return (e + list(extra), [data])


put("tiff", "gray8_8x6.tif", tiff([gray_page(8, 6, 8, ramp(48))]))
put("tiff", "gray16_3pages.tif", tiff([gray_page(5, 4, 16, samples("H", [(z * 20 + i) * 500
    for i in range(20)])) for z in range(3)]))
put("tiff", "deflate8_2pages.tif", tiff([gray_page(16, 8, 8, zlib.compress(ramp(128)), 8)
    for _ in range(2)]))
put("tiff", "rgb8_4x4.tif", tiff([gray_page(4, 4, 8, ramp(48), spp=3)]))
put("tiff", "float32_4x3.tif", tiff([gray_page(4, 3, 32, samples("f", [i * 0.1 for i in
    range(12)]), fmt=3)]))
put("tiff", "int16_4x4.tif", tiff([gray_page(4, 4, 16, samples("h", range(-8, 8)), fmt=2)]))
tile = ramp(256)
put("tiff", "tiled8_20x20.tif", tiff([([(256, 3, [20]), (257, 3, [20]), (258, 3, [8]),
    (259, 3, [1]), (262, 3, [1]), (277, 3, [1]), (322, 3, [16]), (323, 3, [16]),
    (324, 4, [("data", i) for i in range(4)]), (325, 4, [256] * 4)], [tile] * 4)]))
put("tiff", "bigtiff8_6x5.tif", tiff([gray_page(6, 5, 8, ramp(30))], big=True))

# --- PNG --------------------------------------------------------------------------------------
def png(w, h, depth, color, rows, phys=None):
    def chunk(t, d):
        return struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d))
    raw = b"".join(b"\0" + r for r in rows)
    out = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, depth, color, 0,
                                                             0, 0))
    if phys:
        out += chunk(b"pHYs", struct.pack(">IIB", phys, phys, 1))
    return out + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b"")


put("png", "gray8_8x6.png", png(8, 6, 8, 0, [ramp(8) for _ in range(6)], phys=2000))
put("png", "gray16_5x5.png", png(5, 5, 16, 0, [samples("H", [y * 9000 + x * 100 for x in
    range(5)], big=True) for y in range(5)]))
put("png", "gray1_16x4.png", png(16, 4, 1, 0, [b"\xaa\x55"] * 4))
put("png", "rgb8_4x4.png", png(4, 4, 8, 2, [ramp(12) for _ in range(4)]))
put("png", "gray_alpha8_3x3.png", png(3, 3, 8, 4, [ramp(6) for _ in range(3)]))
put("png", "rgba16_2x2.png", png(2, 2, 16, 6, [ramp(16) for _ in range(2)]))

# --- raw --------------------------------------------------------------------------------------
def raw(dims, uint16, big, header, data):
    return struct.pack("<IIIBBHQ", *dims, int(uint16), int(big), 0, header) + data


put("raw", "uint8_4x3x2.bin", raw((4, 3, 2), False, False, 0, ramp(24)))
put("raw", "uint16_be_3x3x3.bin", raw((3, 3, 3), True, True, 0, samples("H", range(27),
    big=True)))
put("raw", "uint16_header16.bin", raw((2, 2, 2), True, False, 16, b"H" * 16 +
    samples("H", range(8))))
put("raw", "uint8_1x1x1.bin", raw((1, 1, 1), False, False, 0, b"\x2a"))

# --- DICOM (Part 10 files; explicit VR little endian unless said) ----------------------------
def dcm_el(g, e, vr, value, big=False, implicit=False):
    if isinstance(value, str):
        value = value.encode()
    if len(value) % 2:
        value += b"\0" if vr in ("UI", "OB") else b" "
    o = ">" if big else "<"
    if implicit:
        return struct.pack(o + "HHI", g, e, len(value)) + value
    if vr in ("OB", "OW", "SQ", "UN", "UT"):
        return struct.pack(o + "HH", g, e) + vr.encode() + b"\0\0" + struct.pack(o + "I",
                                                                               len(value)) + value
    return struct.pack(o + "HH", g, e) + vr.encode() + struct.pack(o + "H", len(value)) + value


def dicom(sop, ts, elements, big=False, implicit=False):
    """elements: (group, element, VR, value) in ascending tag order, pixel data last."""
    meta = (dcm_el(2, 1, "OB", b"\0\1") + dcm_el(2, 2, "UI", sop) +
            dcm_el(2, 3, "UI", "1.2.826.0.1.3680043.2.1125.16.1") + dcm_el(2, 0x10, "UI", ts))
    out = b"\0" * 128 + b"DICM" + dcm_el(2, 0, "UL", struct.pack("<I", len(meta))) + meta
    for g, e, vr, v in [(8, 0x16, "UI", sop), (8, 0x18, "UI", "1.2.826.0.1.3680043.2.1125.16.2")]:
        out += dcm_el(g, e, vr, v, big, implicit)
    for g, e, vr, v in elements:
        out += dcm_el(g, e, vr, v, big, implicit)
    return out


def us(v, big=False):
    return struct.pack(">H" if big else "<H", v)


def image(rows, cols, bits, stored, signed, spp=1, photometric="MONOCHROME2", big=False,
          extra=()):
    el = [(0x28, 2, "US", us(spp, big)), (0x28, 4, "CS", photometric)]
    el += [x for x in extra if x[0] == 0x28 and x[1] < 0x10]
    el += [(0x28, 0x10, "US", us(rows, big)), (0x28, 0x11, "US", us(cols, big))]
    el += [x for x in extra if x[0] == 0x28 and 0x11 < x[1] < 0x100]
    el += [(0x28, 0x100, "US", us(bits, big)), (0x28, 0x101, "US", us(stored, big)),
           (0x28, 0x102, "US", us(stored - 1, big)), (0x28, 0x103, "US", us(int(signed), big))]
    el += [x for x in extra if x[0] == 0x28 and x[1] > 0x103]
    return el


CT = "1.2.840.10008.5.1.4.1.1.2"
EVRLE, IVRLE, EVRBE = "1.2.840.10008.1.2.1", "1.2.840.10008.1.2", "1.2.840.10008.1.2.2"
geo = [(0x20, 0xE, "UI", "1.2.826.0.1.3680043.2.1125.16.3"), (0x20, 0x32, "DS", "0\\0\\0"),
       (0x20, 0x37, "DS", "1\\0\\0\\0\\1\\0")]
ct12 = samples("h", [(v * 37 - 2000) & 0x0FFF for v in range(12)])
put("dicom", "ct_int16_4x3.dcm", dicom(CT, EVRLE, [(8, 0x60, "CS", "CT")] + geo + image(
    3, 4, 16, 16, True, extra=[(0x28, 0x30, "DS", "0.7\\0.5"), (0x28, 0x1052, "DS", "-1024"),
                               (0x28, 0x1053, "DS", "1")]) +
    [(0x7FE0, 0x10, "OW", samples("h", [v * 100 - 600 for v in range(12)]))]))
put("dicom", "ct_12bit_masked.dcm", dicom(CT, EVRLE, geo + image(3, 4, 16, 12, True) +
    [(0x7FE0, 0x10, "OW", ct12)]))
put("dicom", "ct_implicit.dcm", dicom(CT, IVRLE, geo + image(3, 4, 16, 16, False) +
    [(0x7FE0, 0x10, "OW", samples("H", range(12)))], implicit=True))
put("dicom", "ct_big_endian.dcm", dicom(CT, EVRBE, geo + image(3, 4, 16, 16, False, big=True) +
    [(0x7FE0, 0x10, "OW", samples("H", range(12), big=True))], big=True))
put("dicom", "rgb_planar1.dcm", dicom("1.2.840.10008.5.1.4.1.1.7", EVRLE, image(
    2, 3, 8, 8, False, spp=3, photometric="RGB", extra=[(0x28, 6, "US", us(1))]) +
    [(0x7FE0, 0x10, "OB", ramp(18))]))
put("dicom", "rtdose_2frames.dcm", dicom("1.2.840.10008.5.1.4.1.1.481.2", EVRLE, [
    (8, 0x60, "CS", "RTDOSE")] + geo + image(4, 4, 16, 16, False, extra=[
        (0x28, 8, "IS", "2"), (0x28, 9, "AT", us(0x3004) + us(0x000C)),
        (0x28, 0x30, "DS", "2\\2")]) + [(0x3004, 0xC, "DS", "0\\2.5"),
                                          (0x7FE0, 0x10, "OW", samples("H", range(32)))]))
put("dicom", "us_cine_3frames.dcm", dicom("1.2.840.10008.5.1.4.1.1.3.1", EVRLE, image(
    3, 4, 8, 8, False, extra=[(0x28, 8, "IS", "3")]) + [(0x7FE0, 0x10, "OB", ramp(36))]))

# --- convert: every reader seed above, behind the byte that picks its format ----------------
for i, target in enumerate(["nifti", "nrrd", "tiff", "png", "raw"]):
    d = os.path.join(OUT, target)
    for name in sorted(os.listdir(d)):
        with open(os.path.join(d, name), "rb") as f:
            put("convert", f"{target}_{name}", bytes([i]) + f.read())

# --- ome: a page count byte, a samples-per-pixel byte, then an ImageDescription ------------------
def ome(attrs, inside=""):
    return ('<?xml version="1.0" encoding="UTF-8"?><OME xmlns="http://www.openmicroscopy.org/'
            'Schemas/OME/2016-06"><Image ID="Image:0"><Pixels ID="Pixels:0" SizeX="4" SizeY="3" '
            'Type="uint8" ' + attrs + '>' + inside + '</Pixels></Image></OME>').encode()

put("ome", "xyczt_2c3z.xml", bytes([5, 0]) + ome(
    'DimensionOrder="XYCZT" SizeC="2" SizeZ="3" SizeT="1" PhysicalSizeX="0.5" '
    'PhysicalSizeY="0.5" PhysicalSizeZ="2" PhysicalSizeZUnit="mm"',
    '<Channel ID="Channel:0:0" Name="DAPI" Color="-16776961"/><Channel ID="Channel:0:1" '
    'Name="GFP"/>'))
put("ome", "tiffdata_xyztc.xml", bytes([3, 0]) + ome(
    'DimensionOrder="XYZTC" SizeC="2" SizeZ="2" SizeT="1"',
    '<TiffData IFD="0" PlaneCount="2"/><TiffData FirstC="1" IFD="2" PlaneCount="2">'
    '<UUID FileName="input.ome.tif">urn:uuid:1</UUID></TiffData>'))
put("ome", "rgb.xml", bytes([0, 1]) + ome(
    'DimensionOrder="XYCZT" SizeC="3" SizeZ="1" SizeT="1"', '<Channel SamplesPerPixel="3"/>'))
put("ome", "imagej.txt", bytes([11, 0]) +
    b"ImageJ=1.54f\nimages=12\nchannels=2\nslices=3\nframes=2\nhyperstack=true\nspacing=2.5\n")
