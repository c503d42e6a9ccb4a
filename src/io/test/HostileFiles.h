// HostileFiles.h — small crafted hostile inputs (headers claiming more than their file
// holds, dims whose products wrap, a DICOM that makes GDCM abort), written byte by byte so that
// no library's writer refuses them. Shared by the io tests and the CLI tests (app/test).
#pragma once

#include <zlib.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

namespace voxwall::hostile {

using Bytes = std::vector<uint8_t>;

template <class T>
void putAt(Bytes& b, size_t off, T v) {
    if (b.size() < off + sizeof(T)) b.resize(off + sizeof(T), 0);
    std::memcpy(b.data() + off, &v, sizeof(T));
}

/// A single-file NIfTI-2 (.nii): 540-byte header, 4 bytes of extension flag, then `data`.
inline Bytes nifti2(const int64_t (&dim)[8], int16_t datatype, int16_t bitpix, const Bytes& data,
                    double slope = 0, double inter = 0) {
    Bytes h(544, 0);
    putAt<int32_t>(h, 0, 540);
    std::memcpy(h.data() + 4, "n+2\0\r\n\032\n", 8);
    putAt<int16_t>(h, 12, datatype);
    putAt<int16_t>(h, 14, bitpix);
    for (size_t i = 0; i < 8; ++i) putAt<int64_t>(h, 16 + 8 * i, dim[i]);
    for (size_t i = 0; i < 8; ++i) putAt<double>(h, 104 + 8 * i, 1.0);
    putAt<int64_t>(h, 168, 544);
    putAt<double>(h, 176, slope);
    putAt<double>(h, 184, inter);
    putAt<int32_t>(h, 500, 2);  // mm
    h.insert(h.end(), data.begin(), data.end());
    return h;
}

/// A single-file NIfTI-1 (.nii): 348-byte header, 4 bytes of extension flag, then `data`.
inline Bytes nifti1(const int16_t (&dim)[8], int16_t datatype, int16_t bitpix, const Bytes& data) {
    Bytes h(352, 0);
    putAt<int32_t>(h, 0, 348);
    for (size_t i = 0; i < 8; ++i) putAt<int16_t>(h, 40 + 2 * i, dim[i]);
    putAt<int16_t>(h, 70, datatype);
    putAt<int16_t>(h, 72, bitpix);
    for (size_t i = 0; i < 8; ++i) putAt<float>(h, 76 + 4 * i, 1.0f);
    putAt<float>(h, 108, 352.0f);
    std::memcpy(h.data() + 344, "n+1\0", 4);
    h.insert(h.end(), data.begin(), data.end());
    return h;
}

/// `in` as one gzip member.
inline Bytes gzip(const Bytes& in) {
    Bytes out(compressBound(uLong(in.size())) + 64);
    z_stream z{};
    deflateInit2(&z, 9, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY);
    z.next_in = const_cast<Bytef*>(in.data());
    z.avail_in = uInt(in.size());
    z.next_out = out.data();
    z.avail_out = uInt(out.size());
    deflate(&z, Z_FINISH);
    out.resize(z.total_out);
    deflateEnd(&z);
    return out;
}

/// A classic little-endian 8-bit grayscale TIFF of one page whose header says `w` x `h` (in one
/// strip, or in one tile of `tw` x `th` when tw > 0) but that stores only `stored` bytes.
inline Bytes tiff(uint32_t w, uint32_t h, uint32_t tw = 0, uint32_t th = 0, uint32_t stored = 8) {
    struct Entry {
        uint16_t tag, type;
        uint32_t value;
    };
    const bool tiled = tw > 0;
    std::vector<Entry> e = {{256, 4, w}, {257, 4, h}, {258, 3, 8}, {259, 3, 1}, {262, 3, 1}};
    const uint32_t ifdEntries = tiled ? 10 : 9;
    const uint32_t dataAt = 8 + 2 + 12 * ifdEntries + 4;
    if (tiled) {
        e.push_back({277, 3, 1});
        e.push_back({322, 4, tw});
        e.push_back({323, 4, th});
        e.push_back({324, 4, dataAt});
        e.push_back({325, 4, stored});
    } else {
        e.push_back({273, 4, dataAt});
        e.push_back({277, 3, 1});
        e.push_back({278, 4, h});
        e.push_back({279, 4, stored});
    }
    Bytes b = {'I', 'I', 42, 0, 8, 0, 0, 0};
    putAt<uint16_t>(b, 8, uint16_t(e.size()));
    for (size_t i = 0; i < e.size(); ++i) {
        const size_t at = 10 + 12 * i;
        putAt<uint16_t>(b, at, e[i].tag);
        putAt<uint16_t>(b, at + 2, e[i].type);
        putAt<uint32_t>(b, at + 4, 1);
        if (e[i].type == 3)
            putAt<uint16_t>(b, at + 8, uint16_t(e[i].value));
        else
            putAt<uint32_t>(b, at + 8, e[i].value);
    }
    putAt<uint32_t>(b, 10 + 12 * e.size(), 0);
    b.resize(dataAt + stored, 0x5a);
    return b;
}

/// A real (readable) Deflate TIFF of w x h zeros, 8-bit, in strips of `rps` rows that all share
/// one compressed blob: a file of ~100 KB that decodes to w*h bytes (10 GB for 100000^2).
inline Bytes sharedStripTiff(uint32_t w, uint32_t h, uint32_t rps) {
    Bytes blob;
    {
        z_stream z{};
        deflateInit(&z, 9);
        const Bytes zeros(1 << 20, 0);
        uint64_t left = uint64_t(w) * rps;
        Bytes out(1 << 16);
        for (;;) {
            const uInt n = uInt(std::min<uint64_t>(left, zeros.size()));
            left -= n;
            z.next_in = const_cast<Bytef*>(zeros.data());
            z.avail_in = n;
            const int flush = left == 0 ? Z_FINISH : Z_NO_FLUSH;
            int rc;
            do {
                z.next_out = out.data();
                z.avail_out = uInt(out.size());
                rc = deflate(&z, flush);
                blob.insert(blob.end(), out.data(), out.data() + (out.size() - z.avail_out));
            } while (z.avail_out == 0);
            if (flush == Z_FINISH || rc == Z_STREAM_END) break;
        }
        deflateEnd(&z);
    }
    const uint32_t strips = (h + rps - 1) / rps;
    const uint32_t entries = 9, ifdEnd = 8 + 2 + 12 * entries + 4;
    const uint32_t offsetsAt = ifdEnd, countsAt = offsetsAt + 4 * strips,
                   dataAt = countsAt + 4 * strips;
    Bytes b = {'I', 'I', 42, 0, 8, 0, 0, 0};
    putAt<uint16_t>(b, 8, uint16_t(entries));
    struct Entry {
        uint16_t tag, type;
        uint32_t count, value;
    };
    const Entry e[] = {{256, 4, 1, w}, {257, 4, 1, h},   {258, 3, 1, 8},
                       {259, 3, 1, 8}, {262, 3, 1, 1},   {273, 4, strips, offsetsAt},
                       {277, 3, 1, 1}, {278, 4, 1, rps}, {279, 4, strips, countsAt}};
    for (size_t i = 0; i < entries; ++i) {
        const size_t at = 10 + 12 * i;
        putAt<uint16_t>(b, at, e[i].tag);
        putAt<uint16_t>(b, at + 2, e[i].type);
        putAt<uint32_t>(b, at + 4, e[i].count);
        if (e[i].type == 3)
            putAt<uint16_t>(b, at + 8, uint16_t(e[i].value));
        else
            putAt<uint32_t>(b, at + 8, e[i].value);
    }
    putAt<uint32_t>(b, 10 + 12 * entries, 0);
    for (uint32_t i = 0; i < strips; ++i) {
        putAt<uint32_t>(b, offsetsAt + 4 * i, dataAt);
        putAt<uint32_t>(b, countsAt + 4 * i, uint32_t(blob.size()));
    }
    b.insert(b.end(), blob.begin(), blob.end());
    return b;
}

namespace detail {
inline void element(Bytes& b, uint16_t g, uint16_t el, const char* vr, std::string v) {
    const std::string svr(vr);
    if (v.size() % 2) v += svr == "UI" || svr == "OB" ? '\0' : ' ';
    putAt<uint16_t>(b, b.size(), g);
    putAt<uint16_t>(b, b.size(), el);
    b.push_back(uint8_t(vr[0]));
    b.push_back(uint8_t(vr[1]));
    if (svr == "OB" || svr == "OW") {
        putAt<uint16_t>(b, b.size(), 0);
        putAt<uint32_t>(b, b.size(), uint32_t(v.size()));
    } else {
        putAt<uint16_t>(b, b.size(), uint16_t(v.size()));
    }
    b.insert(b.end(), v.begin(), v.end());
}
inline std::string u16(uint16_t v) {
    return std::string(reinterpret_cast<const char*>(&v), 2);
}
}  // namespace detail

/// An RT Dose (explicit VR little endian) with a Grid Frame Offset Vector of two frames but no
/// Number of Frames: Debian's GDCM 3.0 asserts on it (gdcmAttribute.h: Tag(0028,0008) ==
/// de.GetTag()) and aborts the process.
/// With `numberOfFrames`, the same file made valid (Number of Frames 2): a multi-frame RT Dose.
inline Bytes rtDoseWithoutNumberOfFrames(bool numberOfFrames = false) {
    using detail::element;
    using detail::u16;
    const std::string sop = "1.2.840.10008.5.1.4.1.1.481.2";
    Bytes meta;
    element(meta, 2, 1, "OB", std::string("\0\1", 2));
    element(meta, 2, 2, "UI", sop);
    element(meta, 2, 3, "UI", "1.2.3.4");
    element(meta, 2, 0x10, "UI", "1.2.840.10008.1.2.1");
    Bytes b(132, 0);
    std::memcpy(b.data() + 128, "DICM", 4);
    element(b, 2, 0, "UL", std::string("\0\0\0\0", 4));
    putAt<uint32_t>(b, b.size() - 4, uint32_t(meta.size()));
    b.insert(b.end(), meta.begin(), meta.end());
    element(b, 8, 0x16, "UI", sop);
    element(b, 8, 0x18, "UI", "1.2.3.4");
    element(b, 8, 0x60, "CS", "RTDOSE");
    element(b, 0x20, 0xd, "UI", "1.2.3");
    element(b, 0x20, 0xe, "UI", "1.2.3.5");
    element(b, 0x20, 0x32, "DS", "0\\0\\0");
    element(b, 0x20, 0x37, "DS", "1\\0\\0\\0\\1\\0");
    element(b, 0x28, 2, "US", u16(1));
    element(b, 0x28, 4, "CS", "MONOCHROME2");
    if (numberOfFrames) element(b, 0x28, 8, "IS", "2");
    element(b, 0x28, 9, "AT", u16(0x3004) + u16(0x000c));
    element(b, 0x28, 0x10, "US", u16(4));
    element(b, 0x28, 0x11, "US", u16(4));
    element(b, 0x28, 0x30, "DS", "1\\1");
    element(b, 0x28, 0x100, "US", u16(16));
    element(b, 0x28, 0x101, "US", u16(16));
    element(b, 0x28, 0x102, "US", u16(15));
    element(b, 0x28, 0x103, "US", u16(0));
    element(b, 0x3004, 2, "CS", "GY");
    element(b, 0x3004, 4, "CS", "PHYSICAL");
    element(b, 0x3004, 0xa, "CS", "PLAN");
    element(b, 0x3004, 0xc, "DS", "0\\2");
    element(b, 0x3004, 0xe, "DS", "0.001");
    std::string px(64, '\0');
    for (size_t i = 0; i < px.size(); ++i) px[i] = char(i);
    element(b, 0x7fe0, 0x10, "OW", px);
    return b;
}

}  // namespace voxwall::hostile
