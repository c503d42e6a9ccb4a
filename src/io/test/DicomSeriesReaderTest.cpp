// DicomSeriesReaderTest.cpp — series written with GDCM's gdcm::ImageWriter: order by position
// along the slice normal (names deliberately shuffled), rescale, signed CT, mixed series.
#include "voxwall/io/DicomSeriesReader.h"

#include <gdcmAttribute.h>
#include <gdcmImageWriter.h>
#include <gdcmTrace.h>
#include <gdcmUIDGenerator.h>

#include "TestFiles.h"

namespace voxwall::io::test {
namespace {

struct DicomSlice {
    uint32_t width = 4, height = 3;
    gdcm::PixelFormat::ScalarType type = gdcm::PixelFormat::INT16;
    std::array<double, 3> position{0, 0, 0};
    std::array<double, 6> orientation{1, 0, 0, 0, 1, 0};
    std::array<double, 2> spacing{0.5, 0.7};  // x (column), y (row)
    double slope = 1, intercept = 0;
    std::string seriesUid = "1.2.826.0.1.3680043.2.1125.1";
    int instance = 1;
    bool explicitVr = false;  // GDCM's default is implicit VR little endian
};

void writeDicom(const fs::path& p, const DicomSlice& s, const std::vector<uint8_t>& pixels) {
    gdcm::Trace::WarningOff();  // GDCM's notes on stderr would only clutter the test output
    gdcm::ImageWriter w;
    gdcm::Image& im = w.GetImage();
    im.SetNumberOfDimensions(2);
    im.SetDimension(0, s.width);
    im.SetDimension(1, s.height);
    im.SetPixelFormat(gdcm::PixelFormat(s.type));
    im.SetPhotometricInterpretation(gdcm::PhotometricInterpretation::MONOCHROME2);
    im.SetOrigin(s.position.data());
    im.SetOrigin(2, s.position[2]);
    im.SetDirectionCosines(s.orientation.data());
    im.SetSpacing(0, s.spacing[0]);
    im.SetSpacing(1, s.spacing[1]);
    im.SetSlope(s.slope);
    im.SetIntercept(s.intercept);
    if (s.explicitVr) im.SetTransferSyntax(gdcm::TransferSyntax::ExplicitVRLittleEndian);
    gdcm::DataElement pixeldata(gdcm::Tag(0x7fe0, 0x0010));
    pixeldata.SetByteValue(reinterpret_cast<const char*>(pixels.data()), uint32_t(pixels.size()));
    im.SetDataElement(pixeldata);
    gdcm::DataSet& ds = w.GetFile().GetDataSet();
    gdcm::Attribute<0x0008, 0x0016> sop;
    sop.SetValue("1.2.840.10008.5.1.4.1.1.2");  // CT Image Storage: has the image plane module
    ds.Replace(sop.GetAsDataElement());
    gdcm::UIDGenerator gen;
    gdcm::Attribute<0x0008, 0x0018> inst;
    inst.SetValue(gen.Generate());
    ds.Replace(inst.GetAsDataElement());
    gdcm::Attribute<0x0020, 0x000e> series;
    series.SetValue(s.seriesUid);
    ds.Replace(series.GetAsDataElement());
    gdcm::Attribute<0x0020, 0x0013> number;
    number.SetValue(s.instance);
    ds.Replace(number.GetAsDataElement());
    gdcm::Attribute<0x0008, 0x0060> modality;
    modality.SetValue("CT");
    ds.Replace(modality.GetAsDataElement());
    w.SetFileName(p.c_str());
    ASSERT_TRUE(w.Write()) << p;
}

std::vector<uint8_t> int16Slice(int z, size_t n) {
    std::vector<int16_t> v(n);
    for (size_t i = 0; i < n; ++i) v[i] = int16_t(-1000 + z * 300 + int(i) * 10);
    std::vector<uint8_t> b(n * 2);
    std::memcpy(b.data(), v.data(), b.size());
    return b;
}

TEST(DicomSeriesReader, SortedByPositionAlongTheNormal) {
    TempDir dir;
    // Slices along a tilted normal; file names in the reverse of the spatial order.
    const std::array<double, 6> cosines{1, 0, 0, 0, 0.8, -0.6};  // normal = (0, 0.6, 0.8)
    std::vector<int> order = {3, 0, 4, 1, 2};
    for (size_t k = 0; k < order.size(); ++k) {
        const int z = order[k];
        DicomSlice s;
        s.orientation = cosines;
        s.position = {10.0, 5.0 + 0.6 * 2.5 * z,
                      -20.0 + 0.8 * 2.5 * z};  // 2.5 mm apart along the normal
        s.slope = 1, s.intercept = -1024;
        s.instance = 10 - z;  // instance numbers disagree with the positions: positions win
        writeDicom(dir / fmt::format("IM{}.dcm", k), s, int16Slice(z, 12));
    }
    ReaderOptions o;
    o.window =
        std::array<double, 2>{-2024.0, 176.0};  // raw -1000 -> -2024 -> 0 ... raw 1200 -> 176
    auto r = openVolume(dir.path(), o);
    EXPECT_EQ(r->info().format, "dicom");
    EXPECT_EQ(r->info().dims, (Vec3i{4, 3, 5}));
    EXPECT_NEAR(r->info().spacing[0], 0.5, 1e-9);
    EXPECT_NEAR(r->info().spacing[1], 0.7, 1e-9);
    EXPECT_NEAR(r->info().spacing[2], 2.5, 1e-6);
    EXPECT_EQ(r->info().mapping.originalType, "int16");
    const auto v = readAllAs<uint16_t>(*r, 2);
    for (int z = 0; z < 5; ++z)
        for (int i = 0; i < 12; ++i) {
            const double hu = -1000 + z * 300 + i * 10 - 1024;
            const double t = std::clamp((hu + 2024.0) / 2200.0, 0.0, 1.0);
            EXPECT_EQ(v[size_t(z * 12 + i)], uint16_t(std::lround(t * 65535))) << z << " " << i;
        }
    EXPECT_EQ(v.front(), 0);
}

TEST(DicomSeriesReader, UnsignedStoredAsIsWithRescaleRecorded) {
    TempDir dir;
    for (int z = 0; z < 3; ++z) {
        DicomSlice s;
        s.type = gdcm::PixelFormat::UINT16;
        s.position = {0, 0, 1.25 * z};
        s.slope = 2, s.intercept = 10;
        std::vector<uint16_t> px(12);
        for (size_t i = 0; i < px.size(); ++i) px[i] = uint16_t(z * 1000 + int(i));
        std::vector<uint8_t> b(24);
        std::memcpy(b.data(), px.data(), 24);
        writeDicom(dir / fmt::format("s{}", 2 - z), s, b);  // no extension: found by the DICM magic
    }
    auto r = openVolume(dir.path(), {});
    EXPECT_EQ(r->info().sampleType, SampleType::UInt16);
    EXPECT_EQ(r->info().mapping.slope, 2);
    EXPECT_EQ(r->info().mapping.intercept, 10);
    EXPECT_NEAR(r->info().spacing[2], 1.25, 1e-9);
    const auto v = readAllAs<uint16_t>(*r);
    for (int z = 0; z < 3; ++z)
        for (int i = 0; i < 12; ++i) EXPECT_EQ(v[size_t(z * 12 + i)], z * 1000 + i);
}

TEST(DicomSeriesReader, MixedSeriesNeedSeries) {
    TempDir dir;
    for (int z = 0; z < 4; ++z) {
        DicomSlice s;
        s.position = {0, 0, double(z)};
        s.seriesUid = z % 2 ? "1.2.3.4.5.2" : "1.2.3.4.5.1";
        writeDicom(dir / fmt::format("x{}.dcm", z), s, int16Slice(z, 12));
    }
    expectError<FormatError>([&] { openVolume(dir.path(), {}); }, dir.path(), "1.2.3.4.5.2");
    ReaderOptions o;
    o.series = "1.2.3.4.5.2";
    o.window = std::array<double, 2>{-1000, 1000};
    auto r = openVolume(dir.path(), o);
    EXPECT_EQ(r->info().dims, (Vec3i{4, 3, 2}));
    EXPECT_NEAR(r->info().spacing[2], 2.0, 1e-9);
    o.series = "9.9";
    expectError<ValueError>([&] { openVolume(dir.path(), o); }, dir.path(), "1.2.3.4.5.1");
}

TEST(DicomSeriesReader, Errors) {
    TempDir dir;
    DicomSlice s;
    writeDicom(dir / "a.dcm", s, int16Slice(0, 12));
    s.position = {0, 0, 1};
    s.width = 3, s.height = 4;
    writeDicom(dir / "b.dcm", s, int16Slice(1, 12));
    expectError<FormatError>([&] { openVolume(dir.path(), {}); }, dir / "b.dcm", "4x3");
    fs::remove(dir / "b.dcm");
    s.width = 4, s.height = 3, s.position = {0, 0, 0};
    writeDicom(dir / "c.dcm", s, int16Slice(1, 12));
    expectError<FormatError>([&] { openVolume(dir.path(), {}); }, dir / "c.dcm",
                             "same image position");
    fs::remove(dir / "c.dcm");
    // Truncated pixel data.
    s.position = {0, 0, 1};
    writeDicom(dir / "d.dcm", s, int16Slice(1, 12));
    auto b = readBytes(dir / "d.dcm");
    writeBytes(dir / "d.dcm", b.data(), b.size() - 10);
    ReaderOptions o;
    o.window = std::array<double, 2>{-1000, 1000};
    expectError<FormatError>(
        [&] {
            auto r = openVolume(dir.path(), o);
            readAll(*r);
        },
        dir / "d.dcm");
}

}  // namespace
}  // namespace voxwall::io::test

namespace voxwall::io::test {
namespace {

TEST(DicomSeriesReader, PerSliceRescaleAndSingleFile) {
    TempDir dir;
    for (int z = 0; z < 2; ++z) {
        DicomSlice s;
        s.position = {0, 0, 3.0 * z};
        s.intercept = z == 0 ? -1024 : -1000;  // differs per slice: applied by the reader
        std::vector<int16_t> px(12, int16_t(1024));
        std::vector<uint8_t> b(24);
        std::memcpy(b.data(), px.data(), 24);
        writeDicom(dir / fmt::format("r{}.dcm", z), s, b);
    }
    ReaderOptions o;
    o.window = std::array<double, 2>{0, 24};
    auto r = openVolume(dir.path(), o);
    EXPECT_EQ(r->info().mapping.originalType, "float32");
    const auto v = readAllAs<uint16_t>(*r);
    EXPECT_EQ(v[0], 0);       // 1024 - 1024 = 0  -> LO
    EXPECT_EQ(v[12], 65535);  // 1024 - 1000 = 24 -> HI
    auto one = openVolume(dir / "r1.dcm", o);
    EXPECT_EQ(one->info().dims, (Vec3i{4, 3, 1}));
    EXPECT_EQ(readAllAs<uint16_t>(*one)[0], 65535);
}

}  // namespace
}  // namespace voxwall::io::test

namespace voxwall::io::test {
namespace {

std::vector<uint8_t> fileBytes(const fs::path& p) {
    const auto b = readBytes(p);
    const auto* u = reinterpret_cast<const uint8_t*>(b.data());
    return {u, u + b.size()};
}

// The offset of `pattern` in `b` (the test fails if it is not there).
size_t find(const std::vector<uint8_t>& b, const std::vector<uint8_t>& pattern) {
    const auto it = std::search(b.begin(), b.end(), pattern.begin(), pattern.end());
    EXPECT_NE(it, b.end());
    return it == b.end() ? 0 : size_t(it - b.begin());
}

// Findings of fuzz/dicom.cpp (fuzz/findings/dicom/): element lengths past the end of the file,
// refused by the reader's own walk of the data set before GDCM sees the file. GDCM allocated and
// zero-filled such a length first (2.8 GB for a 592-byte file: 28 s) or asserted (abort).
TEST(DicomSeriesReader, ElementLengthPastTheEndIsRefusedBeforeGdcm) {
    TempDir dir;
    DicomSlice s;
    s.explicitVr = true;
    writeDicom(dir / "a.dcm", s, int16Slice(0, 12));
    const auto good = fileBytes(dir / "a.dcm");
    // Columns (0028,0011) US with a 2-byte length of 0xa102 (crash-0452...: GDCM asserted in
    // FileMetaInformation::ReadCompat).
    auto b = good;
    const size_t cols = find(b, {0x28, 0x00, 0x11, 0x00, 'U', 'S', 0x02, 0x00});
    b[cols + 6] = 0x02, b[cols + 7] = 0xa1;
    writeBytes(dir / "a.dcm", b.data(), b.size());
    expectError<FormatError>([&] { openVolume(dir / "a.dcm", {}); }, dir / "a.dcm",
                             "corrupt DICOM data element (0028,0011)");
    // An element header overwritten with 0xa7 bytes: no VR, so GDCM reads a 4-byte length,
    // 0xa7a7a7a7 (oom-aa6b...).
    b = good;
    const size_t uid = find(b, {0x20, 0x00, 0x0e, 0x00, 'U', 'I'});
    std::fill(b.begin() + ptrdiff_t(uid), b.begin() + ptrdiff_t(uid + 8), uint8_t{0xa7});
    writeBytes(dir / "a.dcm", b.data(), b.size());
    expectError<FormatError>(
        [&] { openVolume(dir / "a.dcm", {}); }, dir / "a.dcm",
        "(A7A7,A7A7) at byte " + std::to_string(uid) + ": it claims 2812782503");
    // An item inside a sequence whose length runs past the end: nested lengths are walked too.
    b = good;
    const size_t pixels = find(b, {0xe0, 0x7f, 0x10, 0x00});
    const std::vector<uint8_t> sq = {0x08, 0x00, 0x15, 0x11, 'S',  'Q',  0,
                                     0,    0xff, 0xff, 0xff, 0xff, 0xfe, 0xff,
                                     0x00, 0xe0, 0x00, 0x00, 0x01, 0x00};  // an item of 65536 bytes
    b.insert(b.begin() + ptrdiff_t(pixels), sq.begin(), sq.end());
    writeBytes(dir / "a.dcm", b.data(), b.size());
    expectError<FormatError>([&] { openVolume(dir / "a.dcm", {}); }, dir / "a.dcm",
                             "(FFFE,E000) at byte " + std::to_string(pixels + 12));
    // The untouched file still reads.
    writeBytes(dir / "a.dcm", good.data(), good.size());
    EXPECT_EQ(openVolume(dir / "a.dcm", {})->info().dims, (Vec3i{4, 3, 1}));
    // Implicit VR: the same Columns with a 4-byte length past the end.
    s.explicitVr = false;
    writeDicom(dir / "i.dcm", s, int16Slice(0, 12));
    b = fileBytes(dir / "i.dcm");
    const size_t icols = find(b, {0x28, 0x00, 0x11, 0x00, 0x02, 0x00, 0x00, 0x00});
    b[icols + 5] = 0xa1;
    writeBytes(dir / "i.dcm", b.data(), b.size());
    expectError<FormatError>([&] { openVolume(dir / "i.dcm", {}); }, dir / "i.dcm",
                             "corrupt DICOM data element (0028,0011) at byte " +
                                 std::to_string(icols) + ": it claims 41218 bytes");
}

// crash-042a...: a Recognition Code (0008,0010) that is not "ACR-NEMA" makes GDCM's PixmapReader
// assert (abort) in the forked child; the reader turns the child's SIGABRT into one line naming
// the file (what `voxwall convert` prints, exit 4), with GDCM's assertion in it.
TEST(DicomSeriesReader, GdcmAbortInTheChildIsOneErrorNamingTheFile) {
    TempDir dir;
    DicomSlice s;
    s.explicitVr = true;
    writeDicom(dir / "a.dcm", s, int16Slice(0, 12));
    auto b = fileBytes(dir / "a.dcm");
    // Rows (0028,0010) becomes (0008,0010), Recognition Code, of 2 bytes: still a valid layout.
    const size_t rows = find(b, {0x28, 0x00, 0x10, 0x00, 'U', 'S', 0x02, 0x00});
    b[rows] = 0x08;
    writeBytes(dir / "a.dcm", b.data(), b.size());
    expectError<FormatError>([&] { openVolume(dir / "a.dcm", {}); }, dir / "a.dcm",
                             "GDCM crashed reading it (signal 6 SIGABRT)");
}

}  // namespace
}  // namespace voxwall::io::test
