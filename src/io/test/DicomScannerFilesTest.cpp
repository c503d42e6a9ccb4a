// DicomScannerFilesTest.cpp — DICOM as scanners, TPS and PACS write it, each file made
// at test time by pydicom (python3-pydicom) or GDCM: numbered names with gaps, a TIFF-magic
// preamble, Enhanced CT, RT Dose, NM, US cine, Secondary Capture spacing, Bits Stored 13 of 16 in
// native, JPEG-LS and JPEG 2000 streams, planar colour, a localizer.
#include <gdcmImageChangeTransferSyntax.h>
#include <gdcmImageReader.h>
#include <gdcmImageWriter.h>
#include <gdcmTrace.h>

#include <spdlog/sinks/ostream_sink.h>
#include <spdlog/spdlog.h>

#include <sstream>

#include "TestFiles.h"
#include "voxwall/io/DicomSeriesReader.h"

namespace voxwall::io::test {
namespace {

const char* kScript = R"PY(
import sys, numpy as np
from pydicom.dataset import Dataset, FileMetaDataset
from pydicom.sequence import Sequence
from pydicom.uid import ExplicitVRLittleEndian, generate_uid

def base(sop, modality, rows, cols, frames=None):
    ds = Dataset()
    meta = FileMetaDataset()
    meta.MediaStorageSOPClassUID = sop
    meta.MediaStorageSOPInstanceUID = generate_uid()
    meta.TransferSyntaxUID = ExplicitVRLittleEndian
    ds.file_meta = meta
    ds.is_little_endian = True
    ds.is_implicit_VR = False
    ds.SOPClassUID = sop
    ds.SOPInstanceUID = meta.MediaStorageSOPInstanceUID
    ds.Modality = modality
    ds.StudyInstanceUID = generate_uid()
    ds.SeriesInstanceUID = generate_uid()
    ds.Rows, ds.Columns = rows, cols
    ds.SamplesPerPixel = 1
    ds.PhotometricInterpretation = "MONOCHROME2"
    ds.BitsAllocated = 16
    ds.BitsStored = 16
    ds.HighBit = 15
    ds.PixelRepresentation = 1
    if frames is not None:
        ds.NumberOfFrames = frames
    return ds

def item(**kw):
    d = Dataset()
    for k, v in kw.items():
        setattr(d, k, v)
    return d

def enhanced(path, kind):
    # 4x3 pixels, frames along z = 2.5 mm at z positions; stored in shuffled order
    rows, cols = 3, 4
    zs = [2, 0, 3, 1]
    times = [1]
    slopes = None
    if kind == "enhanced-time":
        times = [1, 2]
    frames = []
    for t in times:
        for z in zs:
            frames.append((t, z))
    ds = base("1.2.840.10008.5.1.4.1.1.2.1", "CT", rows, cols, len(frames))
    shared = item(PixelMeasuresSequence=Sequence([item(PixelSpacing=[0.7, 0.5], SliceThickness=2.5)]),
                  PlaneOrientationSequence=Sequence([item(ImageOrientationPatient=[1, 0, 0, 0, 1, 0])]))
    if kind != "enhanced-rescale":
        shared.PixelValueTransformationSequence = Sequence([item(RescaleIntercept=-1024, RescaleSlope=1, RescaleType="HU")])
    ds.SharedFunctionalGroupsSequence = Sequence([shared])
    per = []
    px = []
    for i, (t, z) in enumerate(frames):
        it = item(PlanePositionSequence=Sequence([item(ImagePositionPatient=[10, 20, -30 + 2.5 * z])]),
                  FrameContentSequence=Sequence([item(StackID="1", InStackPositionNumber=z + 1, TemporalPositionIndex=t)]))
        if kind == "enhanced-rescale":
            it.PixelValueTransformationSequence = Sequence([item(RescaleIntercept=-1000 - z, RescaleSlope=0.5 * (z + 1), RescaleType="HU")])
        per.append(it)
        px.append((np.arange(rows * cols) * 10 + z * 300 + (t - 1) * 5000 - 1000).astype('<i2'))
    ds.PerFrameFunctionalGroupsSequence = Sequence(per)
    ds.PixelData = np.concatenate(px).tobytes()
    ds.save_as(path, write_like_original=False)

def rtdose(path):
    rows, cols = 3, 4
    ds = base("1.2.840.10008.5.1.4.1.1.481.2", "RTDOSE", rows, cols, 3)
    ds.PixelRepresentation = 0
    ds.ImagePositionPatient = [0, 0, 50]
    ds.ImageOrientationPatient = [1, 0, 0, 0, 1, 0]
    ds.PixelSpacing = [2, 3]
    ds.GridFrameOffsetVector = [0, -2.5, -5]  # descending: frame 0 is the top
    ds.FrameIncrementPointer = 0x3004000C
    ds.DoseGridScaling = 0.001
    ds.DoseUnits = "GY"
    ds.DoseType = "PHYSICAL"
    ds.DoseSummationType = "PLAN"
    px = [(np.arange(rows * cols) + f * 100).astype('<u2') for f in range(3)]
    ds.PixelData = np.concatenate(px).tobytes()
    ds.save_as(path, write_like_original=False)

def nm(path, windows, spacing=(4.5, [4, 4])):
    rows, cols = 3, 4
    per = 3
    ds = base("1.2.840.10008.5.1.4.1.1.20", "NM", rows, cols, per * windows)
    ds.PixelRepresentation = 0
    ds.NumberOfEnergyWindows = windows
    ds.NumberOfDetectors = 1
    ds.SpacingBetweenSlices = spacing[0]
    ds.PixelSpacing = spacing[1]
    ds.FrameIncrementPointer = [0x00540010, 0x00540080]
    ds.EnergyWindowVector = [w + 1 for w in range(windows) for _ in range(per)]
    ds.SliceVector = [s + 1 for _ in range(windows) for s in range(per)]
    px = [(np.arange(rows * cols) + f * 100).astype('<u2') for f in range(per * windows)]
    ds.PixelData = np.concatenate(px).tobytes()
    ds.save_as(path, write_like_original=False)

def us(path):
    rows, cols = 3, 4
    ds = base("1.2.840.10008.5.1.4.1.1.3.1", "US", rows, cols, 5)
    ds.BitsAllocated = 8; ds.BitsStored = 8; ds.HighBit = 7; ds.PixelRepresentation = 0
    ds.FrameTime = 33.3
    ds.FrameIncrementPointer = 0x00181063
    px = [(np.arange(rows * cols) + f * 20).astype('u1') for f in range(5)]
    ds.PixelData = np.concatenate(px).tobytes()
    ds.save_as(path, write_like_original=False)

def sc(path, tag):
    rows, cols = 3, 4
    ds = base("1.2.840.10008.5.1.4.1.1.7", "OT", rows, cols)
    ds.PixelRepresentation = 0
    setattr(ds, tag, [0.2, 0.3])
    ds.PixelData = (np.arange(rows * cols)).astype('<u2').tobytes()
    ds.save_as(path, write_like_original=False)

def signed13(path):
    # CT with Bits Stored 13: values -2000..1896 stored as 13-bit two's complement, the three
    # high bits zero (as a JPEG 2000 / JPEG-LS decoder hands them back)
    rows, cols = 4, 4
    ds = base("1.2.840.10008.5.1.4.1.1.2", "CT", rows, cols)
    ds.BitsStored = 13; ds.HighBit = 12
    v = np.linspace(-2000, 1896, rows * cols).round().astype(np.int32)
    ds.PixelData = (v & 0x1fff).astype('<u2').tobytes()
    ds.ImagePositionPatient = [0, 0, 0]
    ds.ImageOrientationPatient = [1, 0, 0, 0, 1, 0]
    ds.save_as(path, write_like_original=False)

def planar(path, pc):
    rows, cols = 2, 3
    ds = base("1.2.840.10008.5.1.4.1.1.7", "OT", rows, cols)
    ds.SamplesPerPixel = 3
    ds.PhotometricInterpretation = "RGB"
    ds.PlanarConfiguration = pc
    ds.BitsAllocated = 8; ds.BitsStored = 8; ds.HighBit = 7; ds.PixelRepresentation = 0
    n = rows * cols
    r = np.arange(n) + 10; g = np.arange(n) + 100; b = np.arange(n) + 200
    if pc == 0:
        data = np.stack([r, g, b], axis=1).ravel()
    else:
        data = np.concatenate([r, g, b])
    ds.PixelData = data.astype('u1').tobytes()
    ds.save_as(path, write_like_original=False)

def ct_slice(path, z, iop, series, pos=None):
    rows, cols = 3, 4
    ds = base("1.2.840.10008.5.1.4.1.1.2", "CT", rows, cols)
    ds.SeriesInstanceUID = series
    ds.InstanceNumber = int(z) + 1
    ds.ImageOrientationPatient = iop
    ds.ImagePositionPatient = pos if pos is not None else [0, 0, 2.0 * z]
    ds.PixelSpacing = [0.7, 0.5]
    ds.PixelData = (np.arange(rows * cols) + int(z) * 100).astype('<i2').tobytes()
    ds.save_as(path, write_like_original=False)

kind, path = sys.argv[1], sys.argv[2]
if kind == "slices":  # slices FOLDER NAME:Z:PLANE ...: a series, one file each
    import os
    uid = "1.2.826.0.1.3680043.2.1125.15"
    planes = {"ax": [1, 0, 0, 0, 1, 0], "sag": [0, 1, 0, 0, 0, -1], "cor": [1, 0, 0, 0, 0, -1],
              "ax~": [1, 0.0006, 0, -0.0006, 1, 0]}  # axial, as a writer rounds it
    for spec in sys.argv[3:]:
        name, z, plane = spec.split(":")
        ct_slice(os.path.join(path, name), float(z), planes[plane], uid)
    sys.exit(0)
if kind.startswith("enhanced"): enhanced(path, kind)
elif kind == "rtdose": rtdose(path)
elif kind == "nm": nm(path, 1)
elif kind == "nm2": nm(path, 2)
elif kind == "nm0": nm(path, 1, (0, [0, 0]))
elif kind == "nm-": nm(path, 1, (-4.5, [4, 4]))
elif kind == "us": us(path)
elif kind.startswith("sc-"): sc(path, kind[3:])
elif kind == "signed13": signed13(path)
elif kind == "planar0": planar(path, 0)
elif kind == "planar1": planar(path, 1)
)PY";

// Runs the script: `kind` `path` [args].
void pydicom(const TempDir& dir, const std::string& args) {
    const fs::path script = dir / "mk.py";
    if (!fs::exists(script)) writeText(script, kScript);
    const std::string cmd = "/usr/bin/python3 '" + script.string() + "' " + args;
    ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
}

// The stored samples of a DICOM input, as the reader gives them (before any window).
template <class T>
std::vector<T> samples(DicomSeriesReader& r) {
    std::vector<T> v(size_t(r.info().dims.z) * r.info().sliceSamples() *
                     size_t(r.info().channelCount()));
    r.readSlices(0, r.info().dims.z, std::as_writable_bytes(std::span(v)));
    return v;
}

ReaderOptions windowed(double lo, double hi) {
    ReaderOptions o;
    o.window = std::array<double, 2>{lo, hi};
    return o;
}

std::vector<int16_t> ramp(int first, int step, int n) {
    std::vector<int16_t> v;
    for (int i = 0; i < n; ++i) v.push_back(int16_t(first + i * step));
    return v;
}

// A PACS export names files by instance number, 1, 5, 9 ...: DICOM is ordered by position, the
// numbered-sequence gap check of slice folders does not apply (it said "missing slice").
TEST(DicomScannerFiles, NumberedNamesWithGapsAreOrderedByPosition) {
    TempDir dir;
    // Names against the spatial order too: 1 is z = 2, 5 is z = 0, 9 is z = 1.
    pydicom(dir, "slices " + dir.path().string() + " 1:2:ax 5:0:ax 9:1:ax");
    auto r = openVolume(dir.path(), windowed(0, 1000));
    EXPECT_EQ(r->info().format, "dicom");
    DicomSeriesReader d(dir.path(), {});
    EXPECT_EQ(d.info().dims, (Vec3i{4, 3, 3}));
    EXPECT_EQ(d.info().spacing, (std::array<double, 3>{0.5, 0.7, 2.0}));
    auto want = ramp(0, 1, 12);
    for (int z = 1; z < 3; ++z)
        for (int i = 0; i < 12; ++i) want.push_back(int16_t(z * 100 + i));
    EXPECT_EQ(samples<int16_t>(d), want);
}

// Dual-format files: the 128-byte preamble may hold a TIFF header (DICOM PS3.10 7.5); "DICM" at
// byte 128 decides, before any other magic (libtiff would fail on it in TIFFReadDirectory).
TEST(DicomScannerFiles, TiffMagicInThePreambleIsDicom) {
    TempDir dir;
    fs::create_directories(dir / "s");
    pydicom(dir, "slices " + (dir / "s").string() + " one.dcm:0:ax");
    auto b = readBytes(dir / "s" / "one.dcm");
    const unsigned char tiff[8] = {'I', 'I', 42, 0, 8, 0, 0, 0};
    std::memcpy(b.data(), tiff, 8);
    const fs::path p = dir / "dual.dcm";
    writeBytes(p, b.data(), b.size());
    auto r = openVolume(p, windowed(0, 11));
    EXPECT_EQ(r->info().format, "dicom");
    EXPECT_EQ(r->info().dims, (Vec3i{4, 3, 1}));
    const auto v = readAllAs<uint16_t>(*r);
    EXPECT_EQ(v.front(), 0);
    EXPECT_EQ(v.back(), 65535);
}

// A localizer (scout): three orthogonal planes. Not a 3-slice volume (it was, 151 mm apart):
// with one slice per plane there is no stack to take, an error lists them; beside a stack, the
// stack is read with a warning, and --volume picks another.
TEST(DicomScannerFiles, LocalizerPlanesAreNotOneVolume) {
    TempDir dir;
    fs::create_directories(dir / "loc");
    pydicom(dir, "slices " + (dir / "loc").string() + " a:0:ax b:0:sag c:0:cor");
    expectError<FormatError>([&] { DicomSeriesReader(dir / "loc", {}); }, dir / "loc",
                             "3 volumes in one series (stacks, time points or orientations)");
    fs::create_directories(dir / "mix");
    pydicom(dir, "slices " + (dir / "mix").string() +
                     " s0:0:ax s1:1:ax~ s2:2:ax s3:3:ax s4:4:ax~ scout1:0:sag scout2:0:cor");
    DicomSeriesReader r(dir / "mix", {});  // (cosines 0.0006 apart are one stack)
    EXPECT_EQ(r.info().dims, (Vec3i{4, 3, 5}));
    EXPECT_EQ(samples<int16_t>(r)[12], 100);
    ReaderOptions o;
    o.volume = 1;  // the groups in order of the (naturally sorted) files: s0.., scout1, scout2
    DicomSeriesReader sag(dir / "mix", o);
    EXPECT_EQ(sag.info().dims.z, 1);
    o.volume = 3;
    expectError<ValueError>([&] { DicomSeriesReader(dir / "mix", o); }, dir / "mix",
                            "`volume` 3 out of range");
}

// Enhanced CT (what current scanners write): one file, frames stored out of spatial order, the
// geometry and rescale in shared and per-frame functional groups.
TEST(DicomScannerFiles, EnhancedMultiFrameSortedByPosition) {
    TempDir dir;
    const fs::path p = dir / "enh.dcm";
    pydicom(dir, "enhanced " + p.string());
    DicomSeriesReader r(p, {});
    EXPECT_EQ(r.info().dims, (Vec3i{4, 3, 4}));
    EXPECT_EQ(r.info().spacing, (std::array<double, 3>{0.5, 0.7, 2.5}));
    EXPECT_EQ(r.info().type, ScalarType::Int16);
    EXPECT_EQ(r.info().intercept, -1024);
    std::vector<int16_t> want;
    for (int z = 0; z < 4; ++z)
        for (int i = 0; i < 12; ++i) want.push_back(int16_t(i * 10 + z * 300 - 1000));
    EXPECT_EQ(samples<int16_t>(r), want);
    // Per-frame rescale that differs between frames: applied exactly here (float values).
    const fs::path q = dir / "rescale.dcm";
    pydicom(dir, "enhanced-rescale " + q.string());
    DicomSeriesReader f(q, {});
    EXPECT_EQ(f.info().type, ScalarType::Float32);
    const auto v = samples<float>(f);
    for (int z = 0; z < 4; ++z)
        for (int i = 0; i < 12; ++i)
            EXPECT_FLOAT_EQ(v[size_t(z * 12 + i)],
                            float(0.5 * (z + 1) * (i * 10 + z * 300 - 1000) - 1000 - z))
                << z << " " << i;
}

// Two time points in one Enhanced file (a perfusion / 4D CT): not one volume; --volume chooses.
TEST(DicomScannerFiles, EnhancedTimePointsNeedVolume) {
    TempDir dir;
    const fs::path p = dir / "4d.dcm";
    pydicom(dir, "enhanced-time " + p.string());
    expectError<FormatError>([&] { DicomSeriesReader(p, {}); }, p, "time 2");
    ReaderOptions o;
    o.volume = 1;
    DicomSeriesReader r(p, o);
    EXPECT_EQ(r.info().dims, (Vec3i{4, 3, 4}));
    EXPECT_EQ(samples<int16_t>(r)[0], 5000 - 1000);
}

// RT Dose from a planning system: frames at Grid Frame Offset Vector 0, -2.5, -5 mm from Image
// Position along the normal: read upside down from the file, spacing 2.5.
TEST(DicomScannerFiles, RtDoseGridFrameOffsets) {
    TempDir dir;
    const fs::path p = dir / "dose.dcm";
    pydicom(dir, "rtdose " + p.string());
    DicomSeriesReader r(p, {});
    EXPECT_EQ(r.info().dims, (Vec3i{4, 3, 3}));
    EXPECT_EQ(r.info().spacing, (std::array<double, 3>{3, 2, 2.5}));
    const auto v = samples<uint16_t>(r);
    EXPECT_EQ(v[0], 200);  // frame 2 (offset -5) first
    EXPECT_EQ(v[24 + 11], 11);
}

// NM tomography: frames in order, Spacing Between Slices for z; two energy windows are two
// volumes (--volume).
TEST(DicomScannerFiles, NuclearMedicineFrames) {
    TempDir dir;
    const fs::path p = dir / "nm.dcm";
    pydicom(dir, "nm " + p.string());
    DicomSeriesReader r(p, {});
    EXPECT_EQ(r.info().dims, (Vec3i{4, 3, 3}));
    EXPECT_EQ(r.info().spacing, (std::array<double, 3>{4, 4, 4.5}));
    EXPECT_EQ(samples<uint16_t>(r)[24], 200);
    const fs::path q = dir / "nm2.dcm";
    pydicom(dir, "nm2 " + q.string());
    expectError<FormatError>([&] { DicomSeriesReader(q, {}); }, q, "2 energy windows");
    ReaderOptions o;
    o.volume = 1;
    DicomSeriesReader w(q, o);
    EXPECT_EQ(w.info().dims.z, 3);
    EXPECT_EQ(samples<uint16_t>(w)[0], 300);
}

// A Spacing Between Slices or Pixel Spacing of 0 is no size: 1 mm, said; a negative one is its
// magnitude, said too (they used to become 1 mm, or stay, without a word).
TEST(DicomScannerFiles, SpacingsThatAreNoSizesAreSaid) {
    TempDir dir;
    std::ostringstream said;
    const auto before = spdlog::default_logger();
    spdlog::set_default_logger(std::make_shared<spdlog::logger>(
        "said", std::make_shared<spdlog::sinks::ostream_sink_st>(said)));
    const fs::path zero = dir / "nm0.dcm", negative = dir / "nm-.dcm";
    pydicom(dir, "nm0 " + zero.string());
    pydicom(dir, "nm- " + negative.string());
    const DicomSeriesReader z(zero, {});
    const DicomSeriesReader n(negative, {});
    spdlog::set_default_logger(before);
    EXPECT_EQ(z.info().spacing, (std::array<double, 3>{1, 1, 1}));
    EXPECT_EQ(n.info().spacing, (std::array<double, 3>{4, 4, 4.5}));
    const std::string log = said.str();
    for (const std::string& line :
         {zero.string() + ": Pixel Spacing 0 is no voxel size: x taken as 1 mm",
          zero.string() + ": Pixel Spacing 0 is no voxel size: y taken as 1 mm",
          zero.string() + ": Spacing Between Slices 0 is no voxel size: z taken as 1 mm",
          negative.string() + ": Spacing Between Slices = -4.5 along z is negative: its size 4.5"})
        EXPECT_NE(log.find(line), std::string::npos) << line << "\n" << log;
}

// US cine loop: frames are time, read in order as z (spacing unknown: 1).
TEST(DicomScannerFiles, UltrasoundCine) {
    TempDir dir;
    const fs::path p = dir / "us.dcm";
    pydicom(dir, "us " + p.string());
    DicomSeriesReader r(p, {});
    EXPECT_EQ(r.info().dims, (Vec3i{4, 3, 5}));
    const auto v = samples<uint8_t>(r);
    for (int f = 0; f < 5; ++f) EXPECT_EQ(v[size_t(f * 12 + 3)], f * 20 + 3);
}

// Secondary Capture (scanned film, screenshots) and CR/DX: the pixel size is in Nominal Scanned
// or Imager Pixel Spacing, not Pixel Spacing.
TEST(DicomScannerFiles, SecondaryCaptureSpacing) {
    TempDir dir;
    for (const char* tag : {"NominalScannedPixelSpacing", "ImagerPixelSpacing", "PixelSpacing"}) {
        const fs::path p = dir / (std::string(tag) + ".dcm");
        pydicom(dir, std::string("sc-") + tag + " " + p.string());
        DicomSeriesReader r(p, {});
        EXPECT_DOUBLE_EQ(r.info().spacing[0], 0.3) << tag;  // "row\column": x is the second
        EXPECT_DOUBLE_EQ(r.info().spacing[1], 0.2) << tag;
    }
}

// CT with Pixel Representation 1 and Bits Stored 13: -2000..1896 as 13-bit two's complement.
// Native, and compressed losslessly (JPEG-LS) by GDCM, whose decoder returns the 13 bits without
// their sign (the window came out [1, 8190]): sign-extended from bit 12.
TEST(DicomScannerFiles, SignedThirteenBitsAreSignExtended) {
    TempDir dir;
    const fs::path p = dir / "native.dcm";
    pydicom(dir, "signed13 " + p.string());
    std::vector<int16_t> want(16);
    for (int i = 0; i < 16; ++i) want[size_t(i)] = int16_t(std::lround(-2000 + i * 3896.0 / 15));
    {
        DicomSeriesReader r(p, {});
        EXPECT_EQ(samples<int16_t>(r), want);
    }
    gdcm::Trace::WarningOff();
    // (JPEG 2000: Debian's GDCM 3.0.21 crashes encoding this file, gdcmconv --j2k too: SIGSEGV.)
    for (const auto& ts : {gdcm::TransferSyntax::JPEGLSLossless}) {
        gdcm::ImageReader in;
        in.SetFileName(p.c_str());
        ASSERT_TRUE(in.Read());
        gdcm::ImageChangeTransferSyntax change;
        change.SetTransferSyntax(ts);
        change.SetInput(in.GetImage());
        ASSERT_TRUE(change.Change()) << ts;
        const fs::path q = dir / fmt::format("c{}.dcm", int(ts));
        gdcm::ImageWriter w;
        w.SetFile(in.GetFile());
        w.SetImage(change.GetOutput());
        w.SetFileName(q.c_str());
        ASSERT_TRUE(w.Write());
        DicomSeriesReader r(q, {});
        EXPECT_EQ(samples<int16_t>(r), want) << gdcm::TransferSyntax::GetTSString(ts);
        auto v = openVolume(q, {});  // the default window: percentiles of the true values
        EXPECT_EQ((*v->info().mapping.window)[0], -2000) << gdcm::TransferSyntax::GetTSString(ts);
        EXPECT_EQ((*v->info().mapping.window)[1], 1896);
    }
}

// RGB Secondary Capture with Planar Configuration 1 (R plane, G plane, B plane; it was read as
// interleaved, channels scrambled) and 0.
TEST(DicomScannerFiles, PlanarConfigurationOneIsDeplanarised) {
    TempDir dir;
    for (const char* kind : {"planar0", "planar1"}) {
        const fs::path p = dir / (std::string(kind) + ".dcm");
        pydicom(dir, std::string(kind) + " " + p.string());
        // Every channel by default, voxel-interleaved: R G B R G B ...
        DicomSeriesReader all(p, {});
        EXPECT_EQ(all.info().interpretation, Interpretation::Rgb);
        EXPECT_EQ(all.info().channelCount(), 3);
        const auto rgb = samples<uint8_t>(all);
        ASSERT_EQ(rgb.size(), 18u);
        for (int i = 0; i < 6; ++i)
            for (int c = 0; c < 3; ++c)
                EXPECT_EQ(rgb[size_t(i * 3 + c)], (c == 0   ? 10
                                                   : c == 1 ? 100
                                                            : 200) +
                                                      i)
                    << kind << " " << i << " " << c;
        // --channel K: that one, grey; --channel 2,0: B and R.
        for (int c = 0; c < 3; ++c) {
            ReaderOptions o;
            o.channels = {c};
            DicomSeriesReader r(p, o);
            const auto v = samples<uint8_t>(r);
            ASSERT_EQ(v.size(), 6u);
            for (int i = 0; i < 6; ++i)
                EXPECT_EQ(v[size_t(i)], (c == 0 ? 10 : c == 1 ? 100 : 200) + i) << kind << c;
        }
        ReaderOptions o;
        o.channels = {2, 0};
        DicomSeriesReader br(p, o);
        EXPECT_EQ(br.info().interpretation, Interpretation::Multichannel);
        EXPECT_EQ(br.info().channels[0].name, "B");
        const auto v = samples<uint8_t>(br);
        ASSERT_EQ(v.size(), 12u);
        EXPECT_EQ(v[0], 200);
        EXPECT_EQ(v[1], 10);
        EXPECT_EQ(v[11], 15);
    }
}

}  // namespace
}  // namespace voxwall::io::test
