// NiftiReaderTest.cpp — NIfTI-1/2 files written per the spec here (and by nibabel when present),
// plus Debian's real MRI head.
#include "voxwall/io/NiftiReader.h"

#include <zlib.h>

#include <bit>
#include <cmath>

#include "TestFiles.h"
#include "voxwall/io/WindowedReader.h"

namespace voxwall::io::test {
namespace {

struct Nifti1Spec {
    int16_t dim[8] = {3, 1, 1, 1, 1, 1, 1, 1};
    int16_t datatype = 2;
    int16_t bitpix = 8;
    float pixdim[8] = {1, 1, 1, 1, 1, 1, 1, 1};
    float voxOffset = 352;
    float sclSlope = 0, sclInter = 0;
    uint8_t units = 2;  // mm
    bool pair = false;
    bool bigEndian = false;
};

/// A 3D volume of x * y * z samples of NIfTI datatype `datatype` (bitpix bits each).
Nifti1Spec spec(int16_t x, int16_t y, int16_t z, int16_t datatype, int16_t bitpix) {
    Nifti1Spec s;
    s.dim[1] = x, s.dim[2] = y, s.dim[3] = z;
    s.datatype = datatype, s.bitpix = bitpix;
    return s;
}

template <class T>
void put(std::vector<uint8_t>& h, size_t off, T v, bool swap) {
    if (swap) {
        auto* b = reinterpret_cast<uint8_t*>(&v);
        std::reverse(b, b + sizeof(T));
    }
    std::memcpy(h.data() + off, &v, sizeof(T));
}

std::vector<uint8_t> nifti1Header(const Nifti1Spec& s) {
    std::vector<uint8_t> h(348, 0);
    const bool sw = s.bigEndian;
    put<int32_t>(h, 0, 348, sw);
    for (int i = 0; i < 8; ++i) put<int16_t>(h, 40 + 2 * size_t(i), s.dim[i], sw);
    put<int16_t>(h, 70, s.datatype, sw);
    put<int16_t>(h, 72, s.bitpix, sw);
    for (int i = 0; i < 8; ++i) put<float>(h, 76 + 4 * size_t(i), s.pixdim[i], sw);
    put<float>(h, 108, s.pair ? 0.0f : s.voxOffset, sw);
    put<float>(h, 112, s.sclSlope, sw);
    put<float>(h, 116, s.sclInter, sw);
    h[123] = s.units;
    std::memcpy(h.data() + 344, s.pair ? "ni1\0" : "n+1\0", 4);
    return h;
}

// A single-file .nii: header, 4 bytes of extension flag, then the data.
template <class T>
void writeNifti1(const fs::path& p, Nifti1Spec s, const std::vector<T>& data) {
    auto h = nifti1Header(s);
    h.resize(size_t(s.voxOffset), 0);
    std::vector<T> d = data;
    if (s.bigEndian)
        for (auto& v : d) {
            auto* b = reinterpret_cast<uint8_t*>(&v);
            std::reverse(b, b + sizeof(T));
        }
    h.insert(h.end(), reinterpret_cast<const uint8_t*>(d.data()),
             reinterpret_cast<const uint8_t*>(d.data()) + d.size() * sizeof(T));
    writeVector(p, h);
}

void gzipFile(const fs::path& from, const fs::path& to) {
    auto b = readBytes(from);
    gzFile f = gzopen(to.c_str(), "wb6");
    ASSERT_TRUE(f);
    ASSERT_EQ(gzwrite(f, b.data(), unsigned(b.size())), int(b.size()));
    gzclose(f);
}

std::vector<uint16_t> ramp16(size_t n, uint16_t mul = 37) {
    std::vector<uint16_t> v(n);
    for (size_t i = 0; i < n; ++i) v[i] = uint16_t(i * mul + 1000);
    return v;
}

TEST(NiftiReader, RealMriHeadLoads) {
    const fs::path p = VOXWALL_MRI_HEAD;
    if (!fs::exists(p)) GTEST_SKIP() << "mricron-data not installed";
    auto r = openVolume(p, {});
    EXPECT_EQ(r->info().format, "nifti1");
    EXPECT_EQ(r->info().dims, (Vec3i{181, 217, 181}));
    EXPECT_EQ(r->info().sampleType, SampleType::UInt8);
    EXPECT_EQ(r->info().spacing, (std::array<double, 3>{1, 1, 1}));
    EXPECT_TRUE(r->info().mapping.originalType.empty());
    const auto got = readAll(*r, 16);
    // Independently: gunzip the whole file and take the bytes after vox_offset.
    gzFile f = gzopen(p.c_str(), "rb");
    std::vector<std::byte> whole(352 + got.size() + 16);
    const int n = gzread(f, whole.data(), unsigned(whole.size()));
    gzclose(f);
    ASSERT_EQ(size_t(n), 352 + got.size());
    EXPECT_TRUE(std::equal(got.begin(), got.end(), whole.begin() + 352));
}

TEST(NiftiReader, Uint16NiiAndGzipExactWithSpacing) {
    TempDir dir;
    Nifti1Spec s = spec(5, 4, 3, 512, 16);
    s.pixdim[1] = 0.5f, s.pixdim[2] = 0.75f, s.pixdim[3] = 2.0f;
    const auto data = ramp16(60);
    writeNifti1(dir / "a.nii", s, data);
    gzipFile(dir / "a.nii", dir / "b.nii.gz");
    for (const char* name : {"a.nii", "b.nii.gz"}) {
        auto r = openVolume(dir / name, {});
        EXPECT_EQ(r->info().dims, (Vec3i{5, 4, 3}));
        EXPECT_EQ(r->info().sampleType, SampleType::UInt16);
        EXPECT_EQ(r->info().spacing, (std::array<double, 3>{0.5, 0.75, 2.0}));
        EXPECT_EQ(readAllAs<uint16_t>(*r, 2), data) << name;
        EXPECT_EQ(r->readsRegions(), std::string(name) == "a.nii");
    }
    auto r = openVolume(dir / "a.nii", {});
    expectRegionsMatch(*r);
}

TEST(NiftiReader, AnalyzeStylePairAndBigEndian) {
    TempDir dir;
    Nifti1Spec s = spec(3, 2, 4, 512, 16);
    s.pair = true;
    s.bigEndian = true;
    const auto data = ramp16(24, 1001);
    writeVector(dir / "p.hdr", nifti1Header(s));
    std::vector<uint16_t> be = data;
    for (auto& v : be) v = uint16_t((v << 8) | (v >> 8));
    writeVector(dir / "p.img", be);
    for (const char* name : {"p.hdr", "p.img"}) {
        auto r = openVolume(dir / name, {});
        EXPECT_EQ(r->info().dims, (Vec3i{3, 2, 4}));
        EXPECT_EQ(readAllAs<uint16_t>(*r, 1), data) << name;
        expectRegionsMatch(*r);
    }
}

TEST(NiftiReader, Int16WithSlopeIsWindowedExactlyAtTheEnds) {
    TempDir dir;
    Nifti1Spec s = spec(4, 1, 2, 4, 16);
    s.sclSlope = 2.0f, s.sclInter = -1024.0f;
    // values: 2*raw - 1024
    const std::vector<int16_t> raw = {0, 312, 512, 712, 1024, -100, 2000, 600};
    writeNifti1(dir / "ct.nii", s, raw);
    ReaderOptions o;
    o.window = std::array<double, 2>{-400.0, 400.0};
    auto r = openVolume(dir / "ct.nii", o);
    EXPECT_EQ(r->info().sampleType, SampleType::UInt16);
    EXPECT_EQ(r->info().mapping.originalType, "int16");
    ASSERT_TRUE(r->info().mapping.window);
    EXPECT_EQ(*r->info().mapping.window, (std::array<double, 2>{-400, 400}));
    const auto v = readAllAs<uint16_t>(*r, 2);
    // -1024 -> 0 (clamped), -400 -> 0, 0 -> 32768 (rounded), 400 -> 65535, 1024 -> 65535
    EXPECT_EQ(v, (std::vector<uint16_t>{0, 0, 32768, 65535, 65535, 0, 65535, 47185}));
    // original = slope*stored + intercept
    EXPECT_DOUBLE_EQ(r->info().mapping.slope * 0 + r->info().mapping.intercept, -400);
    EXPECT_DOUBLE_EQ(r->info().mapping.slope * 65535 + r->info().mapping.intercept, 400);
    o.type = SampleType::UInt8;
    auto r8 = openVolume(dir / "ct.nii", o);
    EXPECT_EQ(r8->info().sampleType, SampleType::UInt8);
    const auto v8 = readAllAs<uint8_t>(*r8, 2);
    expectRegionsMatch(*r8);  // windowed in pieces
    EXPECT_EQ(v8, (std::vector<uint8_t>{0, 0, 128, 255, 255, 0, 255, 184}));
}

TEST(NiftiReader, Float32DefaultWindowIsThePercentileRange) {
    TempDir dir;
    Nifti1Spec s = spec(100, 10, 10, 16, 32);  // 10000 samples
    std::vector<float> data(10000);
    for (size_t i = 0; i < data.size(); ++i) data[i] = float(i) * 0.25f - 100.0f;
    data[5] = -1e6f;  // outliers below 0.1 % and above 99.9 %
    data[7] = 1e6f;
    writeNifti1(dir / "f.nii", s, data);
    auto r = openVolume(dir / "f.nii", {});
    ASSERT_TRUE(r->info().mapping.window);
    const auto w = *r->info().mapping.window;
    EXPECT_EQ(r->info().mapping.originalType, "float32");
    // Ranks 9 and 9990 of 10000 sorted values; the histogram has 2^20 bins over 2e6.
    EXPECT_NEAR(w[0], -100 + 9 * 0.25, 2.0);
    EXPECT_NEAR(w[1], -100 + 9990 * 0.25, 2.0);
    const auto v = readAllAs<uint16_t>(*r, 4);
    EXPECT_EQ(v[5], 0);
    EXPECT_EQ(v[7], 65535);
}

TEST(NiftiReader, Int16DefaultWindowIsTheExactPercentiles) {
    TempDir dir;
    Nifti1Spec s = spec(100, 100, 1, 4, 16);
    s.sclSlope = 1.0f, s.sclInter = -1000.0f;
    std::vector<int16_t> raw(10000);
    for (size_t i = 0; i < raw.size(); ++i)
        raw[i] = int16_t((i * 7919) % 10000);  // 0..9999, shuffled
    writeNifti1(dir / "p.nii", s, raw);
    auto r = openVolume(dir / "p.nii", {});
    // Ranks floor(0.001 * 9999) = 9 and ceil(0.999 * 9999) = 9990, plus the intercept.
    ASSERT_TRUE(r->info().mapping.window);
    EXPECT_EQ(*r->info().mapping.window, (std::array<double, 2>{9 - 1000.0, 9990 - 1000.0}));
    const auto v = readAllAs<uint16_t>(*r);
    for (size_t i = 0; i < raw.size(); ++i) {
        if (raw[i] <= 9) {
            EXPECT_EQ(v[i], 0);
        }
        if (raw[i] >= 9990) {
            EXPECT_EQ(v[i], 65535);
        }
    }
}

TEST(NiftiReader, Float64AndInt8AndInt32WithExplicitWindow) {
    TempDir dir;
    ReaderOptions o;
    o.window = std::array<double, 2>{-10.0, 10.0};
    Nifti1Spec s;
    s.dim[1] = 3;
    s.datatype = 64, s.bitpix = 64;
    writeNifti1(dir / "d.nii", s, std::vector<double>{-10, 0, 10});
    EXPECT_EQ(readAllAs<uint16_t>(*openVolume(dir / "d.nii", o)),
              (std::vector<uint16_t>{0, 32768, 65535}));
    s.datatype = 256, s.bitpix = 8;
    writeNifti1(dir / "b.nii", s, std::vector<int8_t>{-10, 0, 10});
    EXPECT_EQ(readAllAs<uint16_t>(*openVolume(dir / "b.nii", o)),
              (std::vector<uint16_t>{0, 32768, 65535}));
    s.datatype = 8, s.bitpix = 32;
    writeNifti1(dir / "i.nii", s, std::vector<int32_t>{-10, 0, 10});
    EXPECT_EQ(readAllAs<uint16_t>(*openVolume(dir / "i.nii", o)),
              (std::vector<uint16_t>{0, 32768, 65535}));
}

TEST(NiftiReader, FourDimensionalNeedsVolume) {
    TempDir dir;
    Nifti1Spec s;
    s.dim[0] = 4, s.dim[1] = 2, s.dim[2] = 2, s.dim[3] = 2, s.dim[4] = 3;
    s.datatype = 2;
    std::vector<uint8_t> data(24);
    for (size_t i = 0; i < data.size(); ++i) data[i] = uint8_t(i);
    writeNifti1(dir / "t.nii", s, data);
    expectError<FormatError>([&] { openVolume(dir / "t.nii", {}); }, dir / "t.nii", "`volume`");
    ReaderOptions o;
    o.volume = 2;
    EXPECT_EQ(readAllAs<uint8_t>(*openVolume(dir / "t.nii", o)),
              (std::vector<uint8_t>{16, 17, 18, 19, 20, 21, 22, 23}));
    o.volume = 3;
    expectError<ValueError>([&] { openVolume(dir / "t.nii", o); }, dir / "t.nii", "`volume`");
}

TEST(NiftiReader, RgbAllChannelsOrOne) {
    TempDir dir;
    Nifti1Spec s = spec(2, 1, 1, 128, 24);
    writeNifti1(dir / "rgb.nii", s, std::vector<uint8_t>{1, 2, 3, 4, 5, 6});
    expectRgbOfTwoVoxels(dir / "rgb.nii", 1);
}

TEST(NiftiReader, Errors) {
    TempDir dir;
    Nifti1Spec s;
    s.dim[1] = 4, s.dim[2] = 4, s.dim[3] = 4;
    writeNifti1(dir / "ok.nii", s, std::vector<uint8_t>(64, 7));
    // Truncated, uncompressed: caught at open.
    auto b = readBytes(dir / "ok.nii");
    writeBytes(dir / "short.nii", b.data(), b.size() - 10);
    expectError<FormatError>([&] { openVolume(dir / "short.nii", {}); }, dir / "short.nii",
                             "truncated");
    // Truncated, gzipped: caught when the data ends.
    gzipFile(dir / "short.nii", dir / "short.nii.gz");
    expectError<FormatError>(
        [&] {
            auto r = openVolume(dir / "short.nii.gz", {});
            readAll(*r);
        },
        dir / "short.nii.gz", "truncated");
    // Corrupt gzip stream.
    gzipFile(dir / "ok.nii", dir / "bad.nii.gz");
    auto g = readBytes(dir / "bad.nii.gz");
    for (size_t i = 20; i < g.size() - 8; i += 3) g[i] = std::byte(0x55);
    writeBytes(dir / "bad.nii.gz", g.data(), g.size());
    expectReadError(dir / "bad.nii.gz");
    // Unsupported datatype (complex64).
    s.datatype = 32, s.bitpix = 64;
    writeNifti1(dir / "c.nii", s, std::vector<uint64_t>(64));
    expectError<FormatError>([&] { openVolume(dir / "c.nii", {}); }, dir / "c.nii", "complex64");
    // Not NIfTI at all.
    writeText(dir / "junk.nii", std::string(400, 'x'));
    expectError<FormatError>([&] { openVolume(dir / "junk.nii", {}); }, dir / "junk.nii");
    writeText(dir / "tiny.nii", "abc");
    expectError<FormatError>([&] { openVolume(dir / "tiny.nii", {}); }, dir / "tiny.nii");
    // Pair without its image.
    s.datatype = 2, s.bitpix = 8, s.pair = true;
    writeVector(dir / "lonely.hdr", nifti1Header(s));
    expectError<IoError>([&] { openVolume(dir / "lonely.hdr", {}); }, dir / "lonely.img");
}

// NIfTI-2, written per the spec's 540-byte layout.
std::vector<uint8_t> nifti2Header(Vec3i d, int16_t datatype, int16_t bitpix,
                                  std::array<double, 3> sp, double slope, double inter) {
    std::vector<uint8_t> h(544, 0);
    put<int32_t>(h, 0, 540, false);
    std::memcpy(h.data() + 4, "n+2\0\r\n\032\n", 8);
    put<int16_t>(h, 12, datatype, false);
    put<int16_t>(h, 14, bitpix, false);
    const int64_t dim[8] = {3, d.x, d.y, d.z, 1, 1, 1, 1};
    for (int i = 0; i < 8; ++i) put<int64_t>(h, 16 + 8 * size_t(i), dim[i], false);
    const double pix[8] = {1, sp[0], sp[1], sp[2], 1, 1, 1, 1};
    for (int i = 0; i < 8; ++i) put<double>(h, 104 + 8 * size_t(i), pix[i], false);
    put<int64_t>(h, 168, 544, false);
    put<double>(h, 176, slope, false);
    put<double>(h, 184, inter, false);
    put<int32_t>(h, 500, 2, false);
    return h;
}

TEST(NiftiReader, Nifti2ByHand) {
    TempDir dir;
    auto h = nifti2Header({3, 2, 2}, 512, 16, {0.25, 0.5, 3.0}, 0, 0);
    const auto data = ramp16(12);
    h.insert(h.end(), reinterpret_cast<const uint8_t*>(data.data()),
             reinterpret_cast<const uint8_t*>(data.data()) + 24);
    writeVector(dir / "n2.nii", h);
    auto r = openVolume(dir / "n2.nii", {});
    EXPECT_EQ(r->info().format, "nifti2");
    EXPECT_EQ(r->info().dims, (Vec3i{3, 2, 2}));
    EXPECT_EQ(r->info().spacing, (std::array<double, 3>{0.25, 0.5, 3.0}));
    EXPECT_EQ(readAllAs<uint16_t>(*r), data);
    // uint16 with a slope: stored as is, the scaling recorded.
    auto h2 = nifti2Header({3, 2, 2}, 512, 16, {1, 1, 1}, 0.5, 10);
    h2.insert(h2.end(), reinterpret_cast<const uint8_t*>(data.data()),
              reinterpret_cast<const uint8_t*>(data.data()) + 24);
    writeVector(dir / "s.nii", h2);
    auto r2 = openVolume(dir / "s.nii", {});
    EXPECT_EQ(readAllAs<uint16_t>(*r2), data);
    EXPECT_EQ(r2->info().mapping.slope, 0.5);
    EXPECT_EQ(r2->info().mapping.intercept, 10);
}

// NIfTI-2 and NIfTI-1 written by nibabel (python3-nibabel), when it is installed.
TEST(NiftiReader, WrittenByNibabel) {
    if (std::system("/usr/bin/python3 -c 'import nibabel' > /dev/null 2>&1") != 0)
        GTEST_SKIP() << "python3-nibabel not installed";
    TempDir dir;
    const std::string script = fmt::format(R"(
import numpy as np, nibabel as nib
d = (np.arange(4*3*2, dtype=np.int32).reshape((2,3,4)).transpose() * 3 - 20).astype(np.int16)
img = nib.Nifti2Image(d, np.diag([0.5, 0.8, 1.5, 1]))
img.header.set_zooms((0.5, 0.8, 1.5))
img.header.set_slope_inter(2.0, 5.0)
nib.save(img, '{0}/nb2.nii.gz')
u = np.arange(4*3*2, dtype=np.uint16).reshape((2,3,4)).transpose() * 1000
nib.save(nib.Nifti1Image(u, np.eye(4)), '{0}/nb1.nii')
)",
                                           dir.path().string());
    writeText(dir / "w.py", script);
    ASSERT_EQ(std::system(("/usr/bin/python3 " + (dir / "w.py").string()).c_str()), 0);
    auto r1 = openVolume(dir / "nb1.nii", {});
    EXPECT_EQ(r1->info().format, "nifti1");
    EXPECT_EQ(r1->info().dims, (Vec3i{4, 3, 2}));
    const auto v1 = readAllAs<uint16_t>(*r1);
    for (size_t i = 0; i < v1.size(); ++i) EXPECT_EQ(v1[i], i * 1000);
    // values 2*(3i-20)+5 for i = 0..23: -35 .. 103; window on those values.
    ReaderOptions o;
    o.window = std::array<double, 2>{-35.0, 103.0};
    auto r2 = openVolume(dir / "nb2.nii.gz", o);
    EXPECT_EQ(r2->info().format, "nifti2");
    EXPECT_EQ(r2->info().dims, (Vec3i{4, 3, 2}));
    EXPECT_NEAR(r2->info().spacing[0], 0.5, 1e-6);
    EXPECT_NEAR(r2->info().spacing[1], 0.8, 1e-6);
    EXPECT_NEAR(r2->info().spacing[2], 1.5, 1e-6);
    const auto v2 = readAllAs<uint16_t>(*r2);
    EXPECT_EQ(v2.front(), 0);
    EXPECT_EQ(v2.back(), 65535);
    for (size_t i = 0; i < v2.size(); ++i)
        EXPECT_EQ(v2[i], std::lround((2.0 * (3.0 * double(i) - 20) + 5 + 35) / 138.0 * 65535));
}

}  // namespace
}  // namespace voxwall::io::test
