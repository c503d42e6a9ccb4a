// DicomSeriesReader.cpp — the DICOM reader's own checks of the files (File Meta, element
// lengths), the forked children, and the loading of its GDCM module (DicomGdcm.h), which does
// the scan (gdcm::Scanner) and the decoding (gdcm::ImageReader) in those children.
#include "voxwall/io/DicomSeriesReader.h"

#include <dlfcn.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <span>
#include <sstream>
#include <type_traits>

#include "DicomGdcm.h"
#include "FileHead.h"
#include "ForkedCall.h"
#include "Spacing.h"
#include "voxwall/core/Checked.h"
#include "voxwall/core/Error.h"
#include "voxwall/core/FileUtil.h"
#include "voxwall/io/SliceStackReader.h"

namespace voxwall::io {

namespace fs = std::filesystem;

namespace {

std::string trimmed(const char* s) {
    if (!s) return "";
    std::string t(s);
    while (!t.empty() && (t.back() == ' ' || t.back() == '\0')) t.pop_back();
    return t;
}

const char* const kAllVrs[] = {"AE", "AS", "AT", "CS", "DA", "DS", "DT", "FL", "FD",
                               "IS", "LO", "LT", "OB", "OD", "OF", "OL", "OV", "OW",
                               "PN", "SH", "SL", "SQ", "SS", "ST", "SV", "TM", "UC",
                               "UI", "UL", "UN", "UR", "US", "UT", "UV"};
// The VRs of explicit VR whose length is 4 bytes (after 2 reserved ones).
const char* const kLongVrs[] = {"OB", "OD", "OF", "OL", "OV", "OW", "SQ",
                                "SV", "UC", "UN", "UR", "UT", "UV"};

bool isVr(const unsigned char* p, std::span<const char* const> vrs) {
    for (const char* k : vrs)
        if (k[0] == char(p[0]) && k[1] == char(p[1])) return true;
    return false;
}

// Walks the File Meta Information (group 0002, always explicit VR little endian) before GDCM
// sees the file: Debian's GDCM asserts (aborts) on some malformed meta elements instead of
// reporting them.
// Returns the Transfer Syntax UID found there ("" if none) and, in `dataSetStart`, the offset
// of the data set after it (0 where not known: no meta, or a meta longer than the buffer).
std::string checkFileMeta(const fs::path& file, uint64_t& dataSetStart) {
    dataSetStart = 0;
    std::ifstream f(file, std::ios::binary);
    std::vector<unsigned char> b(64 * 1024);
    f.read(reinterpret_cast<char*>(b.data()), std::streamsize(b.size()));
    b.resize(size_t(f.gcount()));
    if (b.size() < 132 || std::memcmp(b.data() + 128, "DICM", 4) != 0)
        return "";               // no meta: GDCM guesses
    const bool whole = f.eof();  // the file is shorter than the buffer: b is all of it
    size_t i = 132;
    std::string ts;
    while (true) {
        if (i + 8 > b.size()) {
            if (whole)
                fail<FormatError>(file,
                                  "truncated DICOM file (it ends in the file meta information)");
            return ts;
        }
        const uint16_t group = uint16_t(b[i] | b[i + 1] << 8);
        if (group != 0x0002) {  // end of the meta group
            dataSetStart = i;
            return ts;
        }
        if (!isVr(b.data() + i + 4, kAllVrs))
            fail<FormatError>(file, "corrupt DICOM file meta information at byte {}", i);
        const bool longForm = isVr(b.data() + i + 4, kLongVrs);
        uint64_t len;
        size_t hdr;
        if (longForm) {
            if (i + 12 > b.size()) fail<FormatError>(file, "truncated DICOM file meta information");
            len = uint32_t(b[i + 8]) | uint32_t(b[i + 9]) << 8 | uint32_t(b[i + 10]) << 16 |
                  uint32_t(b[i + 11]) << 24;
            hdr = 12;
        } else {
            len = uint32_t(b[i + 6]) | uint32_t(b[i + 7]) << 8;
            hdr = 8;
        }
        if (len == 0xffffffffu || i + hdr + len > b.size())
            fail<FormatError>(file, "corrupt DICOM file meta information at byte {}", i);
        const uint16_t element = uint16_t(b[i + 2] | b[i + 3] << 8);
        if (element == 0x0010)
            ts = trimmed(std::string(reinterpret_cast<const char*>(b.data() + i + hdr), size_t(len))
                             .c_str());
        i += hdr + size_t(len);
    }
}

// Walks the element headers of the data set (from `start`, in the transfer syntax `ts`) before
// GDCM sees the file: every defined length must end inside the file. GDCM allocates (and
// zero-fills) a value's declared length before it reads it: a 592-byte file whose damaged
// element claimed 0xa7a7a7a7 bytes made it fill 2.8 GB for 28 s. Sequences (and their items)
// are walked into, so nested lengths are checked too; the walk stops, leaving the rest to GDCM,
// at encapsulated Pixel Data (fragments, not elements), at another value of undefined length
// that is not a sequence (UN holding implicit VR), at an element without a known VR (after
// checking the 4-byte length GDCM then reads), and in a deflated data set.
void checkDataSetLengths(const fs::path& file, const std::string& ts, uint64_t start) {
    if (start == 0 || ts == "1.2.840.10008.1.2.1.99") return;
    std::ifstream f(file, std::ios::binary | std::ios::ate);
    const uint64_t size = uint64_t(f.tellg());
    const bool big = ts == "1.2.840.10008.1.2.2";
    bool explicitVr = ts != "1.2.840.10008.1.2";
    auto u16 = [&](const unsigned char* p) {
        return big ? uint16_t(p[0] << 8 | p[1]) : uint16_t(p[0] | p[1] << 8);
    };
    auto u32 = [&](const unsigned char* p) {
        return big ? uint32_t(p[0]) << 24 | uint32_t(p[1]) << 16 | uint32_t(p[2]) << 8 | p[3]
                   : uint32_t(p[0]) | uint32_t(p[1]) << 8 | uint32_t(p[2]) << 16 |
                         uint32_t(p[3]) << 24;
    };
    auto refuse = [&](uint64_t at, uint16_t g, uint16_t e, uint64_t len) {
        fail<FormatError>(file,
                          "corrupt DICOM data element ({:04X},{:04X}) at byte {}: it claims {} "
                          "bytes, the file has {} after it",
                          g, e, at, len, size - std::min(size, at));
    };
    bool first = true;
    for (uint64_t pos = start; pos + 8 <= size;) {
        unsigned char h[12]{};
        f.seekg(std::streamoff(pos));
        f.read(reinterpret_cast<char*>(h), std::streamsize(std::min<uint64_t>(12, size - pos)));
        if (!f) return;
        const uint16_t g = u16(h), e = u16(h + 2);
        constexpr uint32_t kUndefined = 0xffffffffu;
        if (g == 0xfffe) {  // an item or a delimiter: no VR, a 4-byte length
            const uint32_t len = u32(h + 4);
            if (e == 0xe000 && len != kUndefined && pos + 8 + len > size) refuse(pos, g, e, len);
            pos += 8;  // into the item (a delimiter has no value)
            continue;
        }
        // GDCM reads a data set its transfer syntax calls explicit as implicit when its first
        // element has no VR (a known writer bug): so does this walk.
        if (first && explicitVr && !isVr(h + 4, kAllVrs)) explicitVr = false;
        first = false;
        uint32_t len;
        uint64_t hdr = 8;
        bool sequence = false;
        if (!explicitVr) {
            len = u32(h + 4);
            sequence = len == kUndefined && !(g == 0x7fe0 && e == 0x0010);
        } else if (!isVr(h + 4, kAllVrs)) {
            // No VR: GDCM reads a 4-byte length there, as implicit VR would.
            len = u32(h + 4);
            if (len != kUndefined && pos + 8 + len > size) refuse(pos, g, e, len);
            return;
        } else if (isVr(h + 4, kLongVrs)) {
            if (pos + 12 > size) return;
            len = u32(h + 8);
            hdr = 12;
            sequence = h[4] == 'S' && h[5] == 'Q';
        } else {
            len = u16(h + 6);
        }
        if (len == kUndefined) {
            if (!sequence) return;  // encapsulated Pixel Data, or UN of undefined length
            pos += hdr;             // into the sequence's items
            continue;
        }
        if (pos + hdr + len > size) refuse(pos, g, e, len);
        pos += sequence ? hdr : hdr + len;  // a sequence: into its items
    }
}

}  // namespace

bool DicomSeriesReader::looksLike(const fs::path& path) {
    const std::string head = fileHead(path, 132);
    return head.size() == 132 && head.compare(128, 4, "DICM") == 0;
}

namespace {

// The GDCM module (DicomGdcm.h), loaded once, on the first DICOM input: $VOXWALL_GDCM_MODULE, else
// libvoxwall_gdcm.so beside the executable or in ../lib/voxwall/ from it, else where this build
// wrote it.
const dicom::GdcmApi& gdcmApi() {
    static const dicom::GdcmApi* api = [] {
        const char* name = "libvoxwall_gdcm.so";
        std::vector<fs::path> where;
        std::error_code ec;
        if (const char* env = std::getenv("VOXWALL_GDCM_MODULE"); env && *env) {
            // The module the user named, and only it: a relative path is taken from the current
            // folder (dlopen would search the library path for a name without '/'), and one
            // that is no loadable file is an error, never a fall back to the default module.
            const fs::path given = fs::absolute(env, ec);
            const fs::path var = std::string("VOXWALL_GDCM_MODULE=") + env;
            const auto st = fs::status(given, ec);
            if (ec || !fs::exists(st))
                fail<IoError>(var, "no such file (the DICOM (GDCM) module {})", given.string());
            if (!fs::is_regular_file(st))
                fail<IoError>(var,
                              "{} is not a regular file (the DICOM (GDCM) module is a shared "
                              "library)",
                              given.string());
            where.push_back(given);
        }
        const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
        if (!ec) {
            where.push_back(exe.parent_path() / name);
            where.push_back(exe.parent_path().parent_path() / "lib" / "voxwall" / name);
        }
#ifdef VOXWALL_GDCM_MODULE_BUILT
        where.push_back(VOXWALL_GDCM_MODULE_BUILT);
#endif
        std::string looked;
        for (const auto& p : where) {
            looked += (looked.empty() ? "" : ", ") + p.string();
            if (!fs::is_regular_file(p, ec)) continue;
            void* h = ::dlopen(p.c_str(), RTLD_NOW | RTLD_LOCAL);
            if (!h) fail<RuntimeError>(p, "cannot load the DICOM (GDCM) module: {}", ::dlerror());
            using Entry = const dicom::GdcmApi* (*)();
            const auto entry = reinterpret_cast<Entry>(::dlsym(h, "voxwall_gdcm_api"));
            const dicom::GdcmApi* a = entry ? entry() : nullptr;
            if (!a || a->version != dicom::kGdcmApiVersion)
                fail<RuntimeError>(p, "not this voxwall's DICOM (GDCM) module");
            return a;
        }
        fail<RuntimeError>(name, "the DICOM (GDCM) module is missing (looked in: {})", looked);
    }();
    return *api;
}

// After a GDCM crash in the scan of all files: scans each alone, each in its own child, and
// returns the first that crashes GDCM (nullopt if none does alone).
std::optional<fs::path> blameScan(const std::vector<fs::path>& files) {
    for (const auto& f : files) {
        try {
            runForked({f}, f, "GDCM", [&](ForkedChannel& ch) {
                ch.progress(0);
                gdcmApi().scanOne(f);
                return std::vector<std::byte>{};
            });
        } catch (const FormatError&) {
            return f;
        }
    }
    return std::nullopt;
}

}  // namespace

DicomSeriesReader::DicomSeriesReader(const fs::path& input, const ReaderOptions& options)
    : mInput(input) {
    std::error_code ec;
    std::vector<fs::path> files;
    if (fs::is_directory(input, ec)) {
        files = listSlices(
            input,
            [](const fs::path& p) {
                const std::string n = p.filename().string();
                return n != "DICOMDIR" &&
                       (looksLike(p) || p.extension() == ".dcm" || p.extension() == ".DCM");
            },
            "DICOM", /*numberedSequence=*/false);  // ordered by position, never by name
    } else {
        files = {input};
    }
    // voxwall's own checks of the bytes GDCM will see run here, in this process (where the fuzz
    // target's sanitizers see them): the File Meta walk and the data set's element lengths.
    std::map<fs::path, std::string> transferSyntax;
    for (const auto& f : files) {
        checkRegularFile(f);  // GDCM's open of a FIFO would block forever
        uint64_t dataSetStart = 0;
        transferSyntax[f] = checkFileMeta(f, dataSetStart);
        checkDataSetLengths(f, transferSyntax[f], dataSetStart);
    }
    // GDCM runs in a forked child (ForkedCall.h says why): an abort there is an error here.
    const dicom::GdcmApi& api = gdcmApi();  // loaded here, so that every child inherits it
    dicom::ScanRequest request{input, files, transferSyntax, options.series, options.volume};
    const auto bytes = runForked(
        files, input, "GDCM",
        [&](ForkedChannel& ch) {
            return dicom::encode(api.scan(request, [&](uint32_t i) { ch.progress(i); }));
        },
        {}, [&] { return blameScan(files); });
    dicom::Scanned s = dicom::decode(bytes);
    // Colour: every channel (R, G, B[, A]) unless --channel K[,K...] chooses.
    const fs::path& first = s.frames.at(0).file;
    s.selected.clear();
    for (const int k : selectChannels(first, options, s.channels)) s.selected.push_back(k);
    const int c = int(s.selected.size());
    bool inOrder = c == s.channels;  // every channel, in the file's order
    for (int k = 0; k < c; ++k) inOrder = inOrder && s.selected[size_t(k)] == k;
    if (c == 1) {
        s.info.channels = defaultChannels(1, Interpretation::Grey);
        s.info.interpretation = Interpretation::Grey;
    } else if (inOrder && (c == 3 || c == 4)) {
        s.info.interpretation = c == 3 ? Interpretation::Rgb : Interpretation::Rgba;
        s.info.channels = defaultChannels(c, s.info.interpretation);
    } else {  // a subset of R, G, B, A: each keeps its name and colour
        const auto rgba = defaultChannels(4, Interpretation::Rgba);
        s.info.channels.clear();
        for (const int k : s.selected) s.info.channels.push_back(rgba[size_t(k)]);
        s.info.interpretation = Interpretation::Multichannel;
    }
    if (!s.warning.empty()) spdlog::warn("{}", s.warning);
    for (auto& f : s.frames) {
        mSlices.push_back({f.file, f.frame, f.slope, f.intercept});
        mFiles.push_back(f.file);
    }
    mInfo = s.info;
    // A Pixel Spacing or Spacing Between Slices that is no size: a negative one's magnitude,
    // 0 or NaN the documented 1 mm; either said (Spacing.h).
    for (size_t a = 0; a < 3; ++a) {
        double& v = mInfo.spacing[a];
        const char* tag = a < 2 ? "Pixel Spacing" : "Spacing Between Slices";
        if (std::isfinite(v) && v < 0)
            v = statedSize(first, tag, "xyz"[a], v);
        else if (!(v > 0) || !std::isfinite(v))
            v = unknownSize(first, fmt::format("{} {}", tag, v), "xyz"[a]);
    }
    mStored = s.stored;
    mChannels = s.channels;
    mSelected.assign(s.selected.begin(), s.selected.end());
    mFramesPerFile = s.framesPerFile;
    mPerSliceRescale = s.perSliceRescale;
}

void DicomSeriesReader::readSlices(int64_t z0, int64_t count, std::span<std::byte> dst) {
    VOXWALL_CHECK(z0 >= 0 && count >= 0 && z0 + count <= mInfo.dims.z);
    VOXWALL_CHECK(dst.size() == uint64_t(count) * mInfo.sliceBytes());
    // Slices are decoded in a forked child (ForkedCall.h), a batch of up to 64 MB at a time into
    // mCache, so that the window's slice-by-slice passes cost one fork per batch, not per slice.
    const uint64_t sliceBytes = mInfo.sliceBytes();
    const int64_t batch = std::max<int64_t>(1, int64_t((uint64_t(64) << 20) / sliceBytes));
    for (int64_t z = z0; z < z0 + count; ++z) {
        if (z < mCacheZ0 || z >= mCacheZ0 + mCacheCount) {
            const int64_t n = std::min(std::max(batch, z0 + count - z), mInfo.dims.z - z);
            mCache.resize(size_t(uint64_t(n) * sliceBytes));
            mCacheCount = 0;
            runForked(
                mFiles, mInput, "GDCM",
                [&](ForkedChannel& ch) {
                    dicom::DecodeRequest r;
                    for (const auto& sl : mSlices)
                        r.slices.push_back({sl.file, sl.frame, sl.slope, sl.intercept});
                    r.width = mInfo.dims.x;
                    r.height = mInfo.dims.y;
                    r.stored = mStored;
                    r.channels = mChannels;
                    r.selected = mSelected;
                    r.framesPerFile = mFramesPerFile;
                    r.perSliceRescale = mPerSliceRescale;
                    r.sliceBytes = sliceBytes;
                    r.z0 = z;
                    r.count = n;
                    std::vector<std::byte> out(mCache.size());
                    gdcmApi().decode(r, out, [&](uint32_t i) { ch.progress(i); });
                    return out;
                },
                mCache.span());
            mCacheZ0 = z;
            mCacheCount = n;
        }
        std::memcpy(dst.data() + uint64_t(z - z0) * sliceBytes,
                    mCache.data() + uint64_t(z - mCacheZ0) * sliceBytes, sliceBytes);
    }
}

}  // namespace voxwall::io
