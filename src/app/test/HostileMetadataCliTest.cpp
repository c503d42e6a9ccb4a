// HostileMetadataCliTest.cpp — `voxwall convert` on crafted OME-TIFF, ImageJ and Zarr metadata:
// counts the file cannot back (SizeC, SizeZ, SizeT, chunk shapes), spacings that are no sizes,
// channel names cut inside a UTF-8 character, sparse Zarr arrays with no chunk files, and the
// GDCM module path. Each is either a one-line error naming the file, or it converts; the peak
// resident memory of the voxwall process (wait4's ru_maxrss) is asserted, never a time.
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fmt/format.h>
#include <cstdint>
#include <fstream>

#include <nlohmann/json.hpp>
#include <string>

#include "../../io/test/HostileFiles.h"
#include "CliTestUtil.h"
#include "voxwall/test/TiffWrite.h"

namespace voxwall::test {
namespace {

namespace fs = std::filesystem;

struct Measured {
    int exitCode = -1;
    std::string out;   ///< stdout and stderr together
    long peakKb = -1;  ///< the voxwall process's largest resident size
};

// Runs `voxwall ARGS` as the shell's exec'd child, so wait4's usage is voxwall's own.
Measured runMeasured(const CliTempDir& t, const std::string& args, const std::string& env = "") {
    const fs::path outFile = t / "measured.txt";
    const std::string cmd = env + " exec " + std::string(VOXWALL_EXE) + " " + args + " > '" +
                            outFile.string() + "' 2>&1";
    Measured m;
    const pid_t pid = ::fork();
    if (pid == 0) {
        ::execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
        ::_exit(127);
    }
    int status = 0;
    rusage ru{};
    if (pid < 0 || ::wait4(pid, &status, 0, &ru) != pid) return m;
    m.exitCode = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    m.peakKb = ru.ru_maxrss;
    std::ifstream f(outFile);
    m.out.assign(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
    return m;
}

int lines(const std::string& s) {
    return int(std::count(s.begin(), s.end(), '\n'));
}

// The bound every refused file below stays within: the process itself is about 20 MB.
constexpr long kSmallKb = 96 * 1024;

void expectRefused(const CliTempDir& t, const fs::path& input, const std::string& mention,
                   const std::string& extra = "") {
    SCOPED_TRACE(input.string());
    const auto r = runMeasured(
        t, "convert '" + input.string() + "' '" + (t / "out.store") + "' --no-progress " + extra);
    EXPECT_EQ(r.exitCode, 4) << r.out;
    EXPECT_EQ(lines(r.out), 1) << r.out;
    EXPECT_NE(r.out.find(input.string()), std::string::npos) << r.out;
    EXPECT_NE(r.out.find(mention), std::string::npos) << r.out;
    EXPECT_LT(r.peakKb, kSmallKb) << r.out;
    EXPECT_FALSE(fs::exists(t / "out.store"));
}

// A grey 8-bit TIFF of `pages` pages of w x h, the first with `description`.
void writeTiff(const fs::path& p, int w, int h, int pages, const std::string& description,
               float xres = 0) {
    test::TiffSpec s{w, h, pages};
    s.resolution = xres;
    s.description = description;
    test::writeTiff8(p, s, [](int, int x, int y, int z) { return uint8_t(50 + 10 * z + x + y); });
}

std::string omeXml(const std::string& pixelsAttributes, const std::string& inside = "") {
    return "<?xml version=\"1.0\" encoding=\"UTF-8\"?><OME "
           "xmlns=\"http://www.openmicroscopy.org/Schemas/OME/2016-06\"><Image ID=\"Image:0\">"
           "<Pixels ID=\"Pixels:0\" DimensionOrder=\"XYCZT\" Type=\"uint8\" SizeX=\"4\" "
           "SizeY=\"3\" " +
           pixelsAttributes + ">" + inside + "</Pixels></Image></OME>";
}

std::string euros(int n) {
    std::string s;
    for (int k = 0; k < n; ++k) s += "\xE2\x82\xAC";  // €, 3 bytes
    return s;
}

nlohmann::json manifestOf(const fs::path& store) {
    std::ifstream f(store / "manifest.json");
    return nlohmann::json::parse(f);
}

TEST(HostileMetadataCli, OmeSizeCTheFileCannotHoldIsRefusedBeforeChannelListsAreBuilt) {
    CliTempDir t;
    for (const char* sizeC : {"50000000", "2147483647"}) {
        const fs::path p = t / (std::string("c") + sizeC + ".ome.tif");
        writeTiff(p, 4, 3, 1,
                  omeXml(std::string("SizeC=\"") + sizeC + "\" SizeZ=\"1\" SizeT=\"1\""));
        // Refused from what the file holds, before lists of SizeC channels are built.
        expectRefused(t, p, "but the file has 1");
    }
}

TEST(HostileMetadataCli, OmeTiffDataPlanesTheFileCannotHoldAreRefusedBeforeThePageTable) {
    CliTempDir t;
    const std::string td = "<TiffData IFD=\"0\" PlaneCount=\"1\"/>";
    int k = 0;
    for (const char* sizes : {"SizeC=\"1\" SizeZ=\"100000000\" SizeT=\"1\"",
                              "SizeC=\"1\" SizeZ=\"2147483647\" SizeT=\"1\"",
                              "SizeC=\"1\" SizeZ=\"1\" SizeT=\"2000000000\""}) {
        const fs::path p = t / fmt::format("td{}.ome.tif", k++);
        writeTiff(p, 4, 3, 2, omeXml(sizes, td));
        expectRefused(t, p, "but the file has 2");
    }
    // SizeT beyond 2^31 - 1 is no count at all.
    const fs::path big = t / "bigT.ome.tif";
    writeTiff(big, 4, 3, 1, omeXml("SizeC=\"1\" SizeZ=\"1\" SizeT=\"3000000000\"", td));
    expectRefused(t, big, "SizeT='3000000000'");
}

TEST(HostileMetadataCli, OmePhysicalSizesThatAreNoLengthsAreRefused) {
    CliTempDir t;
    int k = 0;
    for (const auto& [x, mention] : std::vector<std::pair<std::string, std::string>>{
             {"PhysicalSizeX=\"-1\"", "PhysicalSizeX='-1'"},
             {"PhysicalSizeX=\"NaN\"", "PhysicalSizeX='NaN'"},
             {"PhysicalSizeX=\"0\"", "PhysicalSizeX='0'"},
             {"PhysicalSizeX=\"inf\"", "PhysicalSizeX='inf'"},
             {"PhysicalSizeX=\"2\" PhysicalSizeXUnit=\"pixel\"", "PhysicalSizeXUnit='pixel'"},
             {"PhysicalSizeX=\"2\" PhysicalSizeXUnit=\"parsnip\"",
              "PhysicalSizeXUnit='parsnip'"}}) {
        // Y is a valid 0.5 µm: X must not silently be 1 mm beside it (2000:1 voxels).
        const fs::path p = t / fmt::format("s{}.ome.tif", k++);
        writeTiff(p, 4, 3, 1,
                  omeXml("SizeC=\"1\" SizeZ=\"1\" SizeT=\"1\" PhysicalSizeY=\"0.5\" " + x));
        expectRefused(t, p, mention);
    }
    // Units OME allows convert: 2 in and 0.5 µm.
    const fs::path ok = t / "ok.ome.tif";
    writeTiff(
        ok, 4, 3, 1,
        omeXml("SizeC=\"1\" SizeZ=\"1\" SizeT=\"1\" PhysicalSizeX=\"2\" PhysicalSizeXUnit=\"in\" "
               "PhysicalSizeY=\"0.5\""));
    const auto r = runMeasured(t, "-q convert '" + ok.string() + "' '" + (t / "ok.store") + "'");
    ASSERT_EQ(r.exitCode, 0) << r.out;
    const auto m = manifestOf(t / "ok.store");
    EXPECT_DOUBLE_EQ(m["spacing"][0].get<double>(), 50.8);
    EXPECT_DOUBLE_EQ(m["spacing"][1].get<double>(), 0.0005);
}

TEST(HostileMetadataCli, ImageJSpacingWhoseExtentIsNotFiniteInFloatIsRefused) {
    CliTempDir t;
    // 1e308 mm per slice: the extent was infinite, "no tile shows any data", exit 0.
    const fs::path huge = t / "huge.tif";
    writeTiff(huge, 4, 3, 2, "ImageJ=1.54f\nimages=2\nslices=2\nspacing=1e308\nunit=micron\n");
    expectRefused(t, huge, "not finite in float");
    const fs::path neg = t / "neg.tif";
    writeTiff(neg, 4, 3, 2, "ImageJ=1.54f\nimages=2\nslices=2\nspacing=-3\n");
    expectRefused(t, neg, "spacing=-3");
    const fs::path nan = t / "nan.tif";
    writeTiff(nan, 4, 3, 2, "ImageJ=1.54f\nimages=2\nslices=2\nspacing=nan\n");
    expectRefused(t, nan, "spacing=nan");
    // NIfTI-2 pixdim is a double: 1e300 mm is finite there, not in float.
    hostile::Bytes n2 = hostile::nifti2({3, 4, 3, 2, 1, 1, 1, 1}, 2, 8, hostile::Bytes(24, 7));
    hostile::putAt<double>(n2, 112, 1e300);
    const fs::path big = t / "big.nii";
    writeBytes(big, std::vector<unsigned char>(n2.begin(), n2.end()));
    expectRefused(t, big, "along x");
    // NIfTI-1 pixdim[2] = 2e38: the size is a float, the extent (3 voxels) is not.
    hostile::Bytes n1 = hostile::nifti1({3, 4, 3, 2, 1, 1, 1, 1}, 2, 8, hostile::Bytes(24, 7));
    hostile::putAt<float>(n1, 84, 2e38f);
    const fs::path wide = t / "wide.nii";
    writeBytes(wide, std::vector<unsigned char>(n1.begin(), n1.end()));
    expectRefused(t, wide, "along y");
    // pixdim 0 (writers that know no size): the documented default 1 mm, with a warning.
    hostile::putAt<float>(n1, 84, 0.0f);
    writeBytes(wide, std::vector<unsigned char>(n1.begin(), n1.end()));
    const auto r = runMeasured(t, "-q convert '" + wide.string() + "' '" + (t / "w.store") + "'");
    EXPECT_EQ(r.exitCode, 0) << r.out;
    EXPECT_NE(r.out.find(wide.string() + ": pixdim[2] = 0 is no voxel size"), std::string::npos)
        << r.out;
    EXPECT_EQ(manifestOf(t / "w.store")["spacing"][1].get<double>(), 1.0);
}

TEST(HostileMetadataCli, OmeChannelNamesOfManyBytesAreCutAtACharacterBoundary) {
    CliTempDir t;
    // 40 x "€" = 120 bytes: cut at 64 bytes it ended inside a character, and the manifest
    // (JSON) could not be written after the whole convert: exit 1, type_error.316, no file.
    const fs::path p = t / "names.ome.tif";
    writeTiff(p, 4, 3, 2,
              omeXml("SizeC=\"2\" SizeZ=\"1\" SizeT=\"1\"",
                     "<Channel ID=\"Channel:0:0\" Name=\"" + euros(40) +
                         "\"/><Channel ID=\"Channel:0:1\" Name=\"a" + euros(40) + "\"/>"));
    const auto r = runMeasured(t, "-q convert '" + p.string() + "' '" + (t / "n.store") + "'");
    ASSERT_EQ(r.exitCode, 0) << r.out;
    const auto m = manifestOf(t / "n.store");
    ASSERT_EQ(m["channels"].size(), 2u);
    EXPECT_EQ(m["channels"][0]["name"].get<std::string>(), euros(21));        // 63 bytes
    EXPECT_EQ(m["channels"][1]["name"].get<std::string>(), "a" + euros(21));  // 64 bytes
    // The store opens and renders its names back.
    const auto info = runMeasured(t, "info '" + (t / "n.store") + "'");
    EXPECT_EQ(info.exitCode, 0) << info.out;
    EXPECT_NE(info.out.find(euros(21)), std::string::npos) << info.out;
}

TEST(HostileMetadataCli, ABrickUnlikeItsManifestSaysWhichFieldDiffers) {
    CliTempDir t;
    const fs::path p = t / "three.ome.tif";
    writeTiff(p, 4, 3, 3, omeXml("SizeC=\"3\" SizeZ=\"1\" SizeT=\"1\""));
    const fs::path store = t / "three.store";
    ASSERT_EQ(runMeasured(t, "-q convert '" + p.string() + "' '" + store.string() + "'").exitCode,
              0);
    const auto good = manifestOf(store);
    ASSERT_EQ(good["bricks"].size(), 1u);
    const std::string brick = good["bricks"][0]["path"].get<std::string>();
    auto extractWith = [&](const nlohmann::json& m) {
        std::ofstream(store / "manifest.json") << m.dump(1);
        return runMeasured(
            t, "extract '" + store.string() + "' '" + (t / "o.raw") + "' --level 0 --force");
    };
    // One channel claimed over a brick of three: it said "truncated brick header".
    nlohmann::json one = good;
    one["channels"] = nlohmann::json::array({good["channels"][0]});
    one["interpretation"] = "grey";
    one["bricks"][0].erase("channel_min");
    one["bricks"][0].erase("channel_max");
    auto r = extractWith(one);
    EXPECT_EQ(r.exitCode, 4) << r.out;
    EXPECT_EQ(lines(r.out), 1) << r.out;
    EXPECT_NE(r.out.find(brick), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("3 channels, the manifest says 1"), std::string::npos) << r.out;
    // Only the sample type differs: the two field lists must not print alike.
    nlohmann::json wide = good;
    wide["sample_type"] = "uint16";
    r = extractWith(wide);
    EXPECT_EQ(r.exitCode, 4) << r.out;
    EXPECT_NE(r.out.find("1-byte samples, the manifest says uint16"), std::string::npos) << r.out;
    EXPECT_EQ(r.out.find("channels,"), std::string::npos) << r.out;
}

// A Zarr v2 folder of uint8 chunks with no chunk files.
fs::path sparseZarr(const CliTempDir& t, const std::string& name, const std::string& shape,
                    const std::string& chunks, const std::string& attrs = "") {
    const fs::path a = t / name;
    fs::create_directories(a);
    std::ofstream(a / ".zarray") << R"({"zarr_format": 2, "shape": )" << shape << R"(, "chunks": )"
                                 << chunks
                                 << R"(, "dtype": "|u1", "compressor": null, "fill_value": 0,
        "order": "C", "filters": null})";
    if (!attrs.empty()) std::ofstream(a / ".zattrs") << attrs;
    return a;
}

TEST(HostileMetadataCli, SparseZarrOfMissingChunksConvertsToAnEmptyStoreInLittleMemory) {
    CliTempDir t;
    // One 2048^2 slice took 27 s (an index vector and a stat per chunk); the others over 60 s and
    // up to 3 GB: missing chunks were materialised as fill.
    int k = 0;
    for (const auto& [shape, chunks] :
         std::vector<std::pair<std::string, std::string>>{{"[1, 2048, 2048]", "[1, 1, 1]"},
                                                          {"[16, 1, 1024, 1024]", "[1, 1, 1, 1]"},
                                                          {"[64, 2048, 2048]", "[1, 1, 1]"},
                                                          {"[100000, 1000, 1000]", "[1, 1, 1]"}}) {
        SCOPED_TRACE(shape);
        const fs::path a = sparseZarr(t, fmt::format("s{}.zarr", k), shape, chunks);
        const fs::path store = t / fmt::format("s{}.store", k++);
        const auto r =
            runMeasured(t, "convert '" + a.string() + "' '" + store.string() + "' --no-progress");
        ASSERT_EQ(r.exitCode, 0) << r.out;
        EXPECT_NE(r.out.find(": 0 bricks of"), std::string::npos) << r.out;
        EXPECT_LT(r.peakKb, kSmallKb) << r.out;
        EXPECT_EQ(manifestOf(store)["bricks"].size(), 0u);
    }
    // With data in one chunk of the 2048^2 slice: one brick, the rest skipped unscanned.
    const fs::path a = t / "s0.zarr";
    std::ofstream(a / "0.500.700") << char(200);
    const auto r =
        runMeasured(t, "convert '" + a.string() + "' '" + (t / "one.store") + "' --no-progress");
    ASSERT_EQ(r.exitCode, 0) << r.out;
    const auto m = manifestOf(t / "one.store");
    ASSERT_EQ(m["bricks"].size(), 1u);
    EXPECT_EQ(m["bricks"][0]["max"], 200);
    EXPECT_LT(r.peakKb, kSmallKb) << r.out;
}

// A huge layer around one present chunk: the region the plan reads (448 MiB under the default
// --memory-mb) is not filled with background around it; only the bricks the chunk meets are read.
// It took 931 MB (two regions filled) and 39 s / 1.5 GB before regions.
TEST(HostileMetadataCli, ABrickOfMissingChunksInAHugeLayerIsNotMaterialised) {
    CliTempDir t;
    const fs::path a = sparseZarr(t, "huge.zarr", "[64, 16384, 16384]", "[64, 64, 64]");
    std::ofstream(a / "0.100.100", std::ios::binary) << std::string(64 * 64 * 64, char(200));
    const auto r = runMeasured(
        t, "-q convert '" + a.string() + "' '" + (t / "huge.store") + "' --no-progress");
    ASSERT_EQ(r.exitCode, 0) << r.out;
    EXPECT_LT(r.peakKb, 192 * 1024) << r.out;
    const auto m = manifestOf(t / "huge.store");
    EXPECT_EQ(m["layout"]["bricks"], 8) << m["layout"].dump();  // 256x256x8 bricks: one a layer
}

// The bricks read one by one into their places in a sparse region make the same store, byte for
// byte, as the same voxels read whole from a dense raw file (chunks unaligned to the bricks).
TEST(HostileMetadataCli, ASparseRegionReadByBricksIsTheDenseStore) {
    CliTempDir t;
    const int64_t nx = 512, ny = 256, nz = 16, c = 40;
    const fs::path a = sparseZarr(t, "sparse.zarr", "[16, 256, 512]", "[16, 40, 40]");
    std::vector<unsigned char> dense(size_t(nx * ny * nz), 0);
    for (const auto& [cy, cx] : std::vector<std::pair<int64_t, int64_t>>{{1, 3}, {4, 9}}) {
        std::string chunk(size_t(nz * c * c), '\0');
        for (int64_t z = 0; z < nz; ++z)
            for (int64_t y = 0; y < c; ++y)
                for (int64_t x = 0; x < c; ++x) {
                    const auto v = char(1 + (x * 7 + y * 3 + z * 5) % 250);
                    chunk[size_t((z * c + y) * c + x)] = v;
                    dense[size_t((z * ny + cy * c + y) * nx + cx * c + x)] =
                        static_cast<unsigned char>(v);
                }
        std::ofstream(a / fmt::format("0.{}.{}", cy, cx), std::ios::binary) << chunk;
    }
    writeBytes(t / "dense.raw", dense);
    const std::string opts = " --depth 3 --no-progress";
    ASSERT_EQ(
        runMeasured(t, "-q convert '" + a.string() + "' '" + (t / "z.store") + "'" + opts).exitCode,
        0);
    ASSERT_EQ(runMeasured(t, "-q convert '" + (t / "dense.raw") + "' '" + (t / "d.store") +
                                 "' --dims 512,256,16 --type uint8" + opts)
                  .exitCode,
              0);
    auto mz = manifestOf(t / "z.store"), md = manifestOf(t / "d.store");
    mz.erase("source"), md.erase("source");  // the input's name and format
    EXPECT_EQ(mz, md);
    int files = 0;
    for (const auto& e : fs::directory_iterator(t / "d.store/bricks")) {
        const fs::path other = t / "z.store/bricks" / e.path().filename();
        ASSERT_TRUE(fs::exists(other)) << other;
        EXPECT_EQ(readBytes(e.path()), readBytes(other)) << e.path().filename();
        ++files;
    }
    EXPECT_GT(files, 0);
}

TEST(HostileMetadataCli, ZarrChannelLabelsOfManyBytesAreCutAtACharacterBoundary) {
    CliTempDir t;
    const std::string label = "x" + euros(100);  // 301 bytes: the reader keeps 256, then 64
    // An OME-Zarr group: level "0" is the array.
    const fs::path g = t / "l.zarr";
    const fs::path a = sparseZarr(t, "l.zarr/0", "[2, 1, 4, 4]", "[1, 1, 4, 4]");
    std::ofstream(g / ".zgroup") << R"({"zarr_format": 2})";
    std::ofstream(g / ".zattrs")
        << R"({"multiscales": [{"version": "0.4", "axes": [{"name": "c", "type": "channel"},
        {"name": "z", "type": "space"}, {"name": "y", "type": "space"},
        {"name": "x", "type": "space"}], "datasets": [{"path": "0", "coordinateTransformations":
        [{"type": "scale", "scale": [1, 1, 1, 1]}]}]}], "omero": {"channels": [{"label": ")"
        << label << R"("}, {"label": "b"}]}})";
    std::ofstream(a / "0.0.0.0") << std::string(16, char(9));
    const auto r = runMeasured(t, "-q convert '" + g.string() + "' '" + (t / "l.store") + "'");
    ASSERT_EQ(r.exitCode, 0) << r.out;
    const auto m = manifestOf(t / "l.store");
    EXPECT_EQ(m["channels"][0]["name"].get<std::string>(), "x" + euros(21));
    EXPECT_EQ(m["channels"][1]["name"].get<std::string>(), "b");
}

// The one rule of every reader's stated voxel size (io/Spacing.h): 0, NaN or an infinity is an
// error naming the file; a negative size is its magnitude and a size the format calls unknown
// (NRRD nan, NIfTI pixdim 0, a TIFF resolution of 0) is 1 mm, each with a warning line naming
// the file. NRRD used to turn a spacing of 0 or a zero space direction into 1 mm silently.
TEST(HostileMetadataCli, StatedSpacingsAreAnErrorOrADefaultThatIsSaid) {
    CliTempDir t;
    auto nrrd = [&](const std::string& name, const std::string& fields) {
        const fs::path p = t / name;
        std::ofstream(p, std::ios::binary)
            << "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 4 3 2\nencoding: raw\n"
            << fields << "\n\n"
            << std::string(24, char(50));
        return p;
    };
    int k = 0;
    for (const auto& [fields, mention] : std::vector<std::pair<std::string, std::string>>{
             {"spacings: 0 1 1", "spacings = 0 along x is not a voxel size"},
             {"spacings: 1 inf 1", "spacings = inf along y is not a voxel size"},
             {"spacings: 1 1 x", "'spacings' value 'x' is not a number"},
             {"space dimension: 3\nspace directions: (0,0,0) (0,1,0) (0,0,1)",
              "space directions = 0 along x is not a voxel size"},
             {"space dimension: 3\nspace directions: (1,0,0) (0,nan,0) (0,0,1)",
              "'nan' is not a number"}})
        expectRefused(t, nrrd(fmt::format("r{}.nrrd", k++), fields), mention);
    struct Said {
        fs::path input;
        std::string warning;
        int axis;
        double spacing;
    };
    std::vector<Said> said{
        {nrrd("neg.nrrd", "spacings: -2 1 1"), "spacings = -2 along x is negative: its size 2", 0,
         2.0},
        {nrrd("nan.nrrd", "spacings: 1 nan 1"), "spacings nan is no voxel size: y taken as 1 mm", 1,
         1.0},
        {nrrd("none.nrrd", "space dimension: 3\nspace directions: (3,0,0) (0,1,0) none"),
         "space directions none is no voxel size: z taken as 1 mm", 2, 1.0}};
    hostile::Bytes n1 = hostile::nifti1({3, 4, 3, 2, 1, 1, 1, 1}, 2, 8, hostile::Bytes(24, 7));
    hostile::putAt<float>(n1, 80, -0.5f);  // pixdim[1]
    writeBytes(t / "neg.nii", std::vector<unsigned char>(n1.begin(), n1.end()));
    said.push_back({t / "neg.nii", "pixdim[1] = -0.5 along x is negative: its size 0.5", 0, 0.5});
    writeTiff(t / "res0.tif", 4, 3, 1, "", -1);
    said.push_back({t / "res0.tif", "X/YResolution 0/0 is no voxel size: x taken as 1 mm", 0, 1});
    const fs::path g = t / "neg.zarr";
    const fs::path a = sparseZarr(t, "neg.zarr/0", "[2, 4, 4]", "[2, 4, 4]");
    std::ofstream(g / ".zgroup") << R"({"zarr_format": 2})";
    std::ofstream(g / ".zattrs")
        << R"({"multiscales": [{"version": "0.4", "axes": [{"name": "z", "type": "space"},
        {"name": "y", "type": "space", "unit": "micrometer"}, {"name": "x", "type": "space"}],
        "datasets": [{"path": "0", "coordinateTransformations":
        [{"type": "scale", "scale": [1, -4, 1]}]}]}]})";
    std::ofstream(a / "0.0.0") << std::string(32, char(9));
    said.push_back({g, "scale = -4 along y is negative: its size 4", 1, 0.004});
    for (const Said& s : said) {
        SCOPED_TRACE(s.input.string());
        fs::remove_all(t / "said.store");
        const auto r =
            runMeasured(t, "-q convert '" + s.input.string() + "' '" + (t / "said.store") + "'");
        ASSERT_EQ(r.exitCode, 0) << r.out;
        const fs::path named = fs::is_directory(s.input) ? s.input / ".zattrs" : s.input;
        EXPECT_NE(r.out.find("warning: " + named.string() + ": " + s.warning), std::string::npos)
            << r.out;
        size_t warnings = 0;
        for (size_t at = r.out.find("warning:"); at != std::string::npos;
             at = r.out.find("warning:", at + 1))
            ++warnings;
        EXPECT_EQ(warnings, 1u) << r.out;
        EXPECT_DOUBLE_EQ(manifestOf(t / "said.store")["spacing"][s.axis].get<double>(), s.spacing);
    }
}

TEST(HostileMetadataCli, ZarrChunksFarLargerThanTheArrayAreRefused) {
    CliTempDir t;
    const fs::path a = sparseZarr(t, "big.zarr", "[1, 1, 1]", "[1, 32768, 65536]");
    std::ofstream(a / "0.0.0") << "x";
    expectRefused(t, a / ".zarray", "larger than the array's shape");
}

TEST(HostileMetadataCli, TheGdcmModuleIsTheOneNamedOrAnErrorNamingTheVariable) {
    CliTempDir t;
    const hostile::Bytes dose = hostile::rtDoseWithoutNumberOfFrames(true);
    writeBytes(t / "dose.dcm", std::vector<unsigned char>(dose.begin(), dose.end()));
    const fs::path built = fs::path(VOXWALL_EXE).parent_path() / "libvoxwall_gdcm.so";
    ASSERT_TRUE(fs::is_regular_file(built));
    fs::create_directories(t / "mod");
    fs::copy_file(built, t / "mod/libvoxwall_gdcm.so");
    auto convertWith = [&](const std::string& module, const std::string& store) {
        return runMeasured(t, "-q convert '" + (t / "dose.dcm") + "' '" + (t / store) + "'",
                           "cd '" + (t / "mod") + "' && VOXWALL_GDCM_MODULE='" + module + "'");
    };
    // Relative to the current folder, as the user meant: it was "cannot open shared object
    // file" (dlopen searched the library path instead).
    auto r = runMeasured(t, "-q convert '" + (t / "dose.dcm") + "' '" + (t / "rel.store") + "'",
                         "cd '" + (t / "mod") + "' && VOXWALL_GDCM_MODULE=libvoxwall_gdcm.so");
    EXPECT_EQ(r.exitCode, 0) << r.out;
    EXPECT_TRUE(fs::exists(t / "rel.store/manifest.json"));
    // Anything else is one line naming the variable and the path: they were silently ignored.
    ASSERT_EQ(::mkfifo((t / "mod/fifo").c_str(), 0644), 0);
    fs::create_directories(t / "mod/folder");
    for (const std::string& bad : {std::string("/dev/zero"), (t / "mod/fifo"), (t / "mod/folder"),
                                   std::string("missing.so")}) {
        SCOPED_TRACE(bad);
        r = convertWith(bad, "bad.store");
        EXPECT_EQ(r.exitCode, 3) << r.out;
        EXPECT_EQ(lines(r.out), 1) << r.out;
        EXPECT_NE(r.out.find("VOXWALL_GDCM_MODULE=" + bad), std::string::npos) << r.out;
        EXPECT_FALSE(fs::exists(t / "bad.store"));
    }
    // A file that is no library: the loader's reason, naming it.
    std::ofstream(t / "mod/text.so") << "not a library";
    r = convertWith("text.so", "bad.store");
    EXPECT_EQ(r.exitCode, 5) << r.out;
    EXPECT_NE(r.out.find((t / "mod/text.so")), std::string::npos) << r.out;
}

}  // namespace
}  // namespace voxwall::test
