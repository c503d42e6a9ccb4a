// `convert --memory-mb`: a 32768 x 32768 x 64 raw volume (a sparse file of 64 GiB with three
// patches of data) converts with a peak resident size under the bound, counted by the kernel
// (wait4's ru_maxrss), where whole slabs would take 16 GiB; input that cannot be read in parts
// and does not fit (a gzip NRRD) is one line naming it, exit 2, and no store.
#include <fcntl.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>
#include <zlib.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "CliTestUtil.h"

extern char** environ;

using namespace voxwall::test;
namespace fs = std::filesystem;

namespace {

struct CountedRun {
    int exitCode = -1;
    uint64_t peakBytes = 0;  ///< the child's peak resident set size
};

// voxwall ARGS as a child of this process, output to `log`: its exit code and peak RSS.
CountedRun runCounted(const std::vector<std::string>& args, const fs::path& log) {
    std::vector<std::string> all{VOXWALL_EXE};
    all.insert(all.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (auto& a : all) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&fa, 1, 2);
    pid_t pid = -1;
    CountedRun r;
    const int rc = posix_spawn(&pid, argv[0], &fa, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&fa);
    if (rc != 0) return r;
    int status = 0;
    rusage ru{};
    if (::wait4(pid, &status, 0, &ru) != pid) return r;
    r.exitCode = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    r.peakBytes = uint64_t(ru.ru_maxrss) * 1024;  // kilobytes on Linux
    return r;
}

}  // namespace

TEST(ConvertMemoryCli, A32768SquaredStackStaysUnderTheBound) {
    CliTempDir t;
    const int64_t X = 32768, Y = 32768, Z = 64;
    const fs::path raw = t.path / "big.raw";
    {
        const int fd = ::open(raw.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        ASSERT_GE(fd, 0);
        ASSERT_EQ(::ftruncate(fd, X * Y * Z), 0);
        // Three patches (x, y, z, width, height, depth): 7, 4 and 2 of the 512 x 512 x 8 bricks.
        const int64_t patches[3][6] = {{1000, 2000, 3, 3000, 40, 5},
                                       {20000, 30000, 30, 200, 300, 4},
                                       {32000, 100, 60, 768, 64, 4}};
        for (const auto& p : patches)
            for (int64_t z = p[2]; z < p[2] + p[5]; ++z)
                for (int64_t y = p[1]; y < p[1] + p[4]; ++y) {
                    std::vector<unsigned char> row(static_cast<size_t>(p[3]));
                    for (size_t x = 0; x < row.size(); ++x)
                        row[x] = (unsigned char)(1 + (x + y + z) % 250);
                    ASSERT_EQ(::pwrite(fd, row.data(), row.size(), (z * Y + y) * X + p[0]),
                              ssize_t(row.size()));
                }
        ::close(fd);
    }
    const uint64_t bound = 256;
    const CountedRun r =
        runCounted({"convert", raw.string(), t / "s", "--dims", "32768,32768,64", "--type", "uint8",
                    "--memory-mb", std::to_string(bound), "--no-progress"},
                   t.path / "log.txt");
    const auto bytes = readBytes(t.path / "log.txt");
    const std::string log(bytes.begin(), bytes.end());
    ASSERT_EQ(r.exitCode, 0) << log;
    EXPECT_NE(log.find("13 bricks of 262144 stored"), std::string::npos) << log;
    EXPECT_GT(r.peakBytes, 0u);
    EXPECT_LT(r.peakBytes, bound << 20) << log;
    // What was stored reads back: the second patch's first voxel at level 0.
    const auto e = runVoxwall("extract " + (t / "s") + " " + (t / "p.raw") +
                              " --level 0 --box 20000,30000,30,20001,30001,31");
    ASSERT_EQ(e.exitCode, 0) << e.out;
    EXPECT_EQ(readBytes(t / "p.raw"), std::vector<unsigned char>{(unsigned char)(1 + 30030 % 250)});
}

TEST(ConvertMemoryCli, InputThatCannotBeReadInPartsIsOneLineAndExit2) {
    CliTempDir t;
    // A gzip NRRD (read forward only) of 1024 x 1024 x 16: slabs of 8 slices, 8 MiB each, two of
    // them beside 48 MiB and more do not fit 64 MiB.
    const fs::path nrrd = t.path / "v.nrrd";
    std::ofstream(nrrd) << "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 1024 1024 16\n"
                           "encoding: gzip\n\n";
    gzFile gz = gzopen(nrrd.c_str(), "ab");
    ASSERT_NE(gz, nullptr);
    const std::vector<unsigned char> slice(1024 * 1024, 9);
    for (int z = 0; z < 16; ++z)
        ASSERT_EQ(gzwrite(gz, slice.data(), unsigned(slice.size())), int(slice.size()));
    ASSERT_EQ(gzclose(gz), Z_OK);
    const auto r =
        runVoxwall("convert " + nrrd.string() + " " + (t / "s") + " --memory-mb 64 --no-progress");
    expectOneLineError(r, 2, nrrd.string() + ": nrrd input cannot be read in parts");
    EXPECT_NE(r.out.find("above the memory bound of 64 MiB (--memory-mb)"), std::string::npos)
        << r.out;
    EXPECT_FALSE(fs::exists(t.path / "s"));
    EXPECT_FALSE(fs::exists(t.path / "s.partial"));
    const auto ok =
        runVoxwall("convert " + nrrd.string() + " " + (t / "s") + " --memory-mb 128 --no-progress");
    EXPECT_EQ(ok.exitCode, 0) << ok.out;
}
