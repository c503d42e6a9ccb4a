// fuzz/zarr.cpp — the Zarr reader (src/io ZarrReader: v2 and v3 metadata, blosc / zstd / gzip /
// zlib chunks): the input is one array folder, packed into one file.
//
//   u8 version (bit 0: 0 = v2, 1 = v3)
//   u16 LE n, n bytes: .zarray (v2) or zarr.json (v3)
//   u16 LE n, n bytes: .zattrs (v2 only; none when n = 0)
//   u8 k, k bytes: the chunk's key, its path inside the array ("0.0.0", "c/0/0/0", ...: only
//                  [0-9a-z._/], no "..", no leading '/'; a bad key gives no chunk file)
//   the rest: that chunk's bytes
//
// The folder scratchDir()/a.zarr is rebuilt for every input (no file of an earlier input stays),
// then opened with --format zarr --channel 0 and read when small (FuzzSupport.h). Seeds
// (fuzz/make_zarr_seeds.py): arrays written by Debian's python3-zarr (v2: blosc, zstd, gzip,
// zlib, no compressor; C and F order; "/" keys) and by the v3 core spec (zarr.json, sharding
// not included), packed as above.
#include <fstream>

#include "FuzzSupport.h"

namespace {

namespace fs = std::filesystem;

struct Cursor {
    const uint8_t* p;
    size_t left;
    bool take(size_t n, std::string& out) {
        if (n > left) return false;
        out.assign(reinterpret_cast<const char*>(p), n);
        p += n;
        left -= n;
        return true;
    }
    bool u8(size_t& v) {
        if (left < 1) return false;
        v = p[0];
        p += 1, left -= 1;
        return true;
    }
    bool u16(size_t& v) {
        if (left < 2) return false;
        v = size_t(p[0]) | size_t(p[1]) << 8;
        p += 2, left -= 2;
        return true;
    }
};

bool safeKey(const std::string& k) {
    if (k.empty() || k.front() == '/' || k.find("..") != std::string::npos) return false;
    for (const char c : k)
        if (!((c >= '0' && c <= '9') || (c >= 'a' && c <= 'z') || c == '.' || c == '_' || c == '/'))
            return false;
    return true;
}

void put(const fs::path& p, const std::string& bytes) {
    std::ofstream f(p, std::ios::binary | std::ios::trunc);
    f.write(bytes.data(), std::streamsize(bytes.size()));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    static const voxwall::io::ReaderOptions options = voxwall::fuzz::readerOptions("zarr");
    Cursor c{data, size};
    size_t version = 0, n1 = 0, n2 = 0, k = 0;
    std::string meta, attrs, key;
    if (!c.u8(version) || !c.u16(n1) || !c.take(n1, meta) || !c.u16(n2) || !c.take(n2, attrs) ||
        !c.u8(k) || !c.take(k, key))
        return 0;
    const bool v3 = version & 1;
    const fs::path dir = voxwall::fuzz::scratchDir() / "a.zarr";
    std::error_code ec;
    fs::remove_all(dir, ec);
    fs::create_directories(dir);
    put(dir / (v3 ? "zarr.json" : ".zarray"), meta);
    if (!v3 && n2 > 0) put(dir / ".zattrs", attrs);
    if (safeKey(key)) {
        const fs::path chunk = dir / key;
        fs::create_directories(chunk.parent_path(), ec);
        if (!ec && !fs::is_directory(chunk, ec))
            put(chunk, std::string(reinterpret_cast<const char*>(c.p), c.left));
    }
    voxwall::fuzz::openAndRead(dir, voxwall::fuzz::windowFor(options, size));
    return 0;
}
