// What convert --force may delete, and the lock on an output being written.
#include "voxwall/store/StoreOutput.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/file.h>
#include <unistd.h>

#include <fstream>

#include "StoreTestUtil.h"
#include "voxwall/core/Error.h"
#include "voxwall/store/Converter.h"
#include "voxwall/store/VolumeStore.h"

using namespace voxwall;
using namespace voxwall::store;
namespace fs = std::filesystem;

namespace {

ConvertOptions opts(bool force) {
    ConvertOptions o;
    o.depth = 1;
    o.levels = 1;
    o.quiet = true;
    o.force = force;
    return o;
}

Manifest convertConstant(const fs::path& out, uint8_t value, bool force) {
    auto reader = test::memoryReader({8, 8, 8}, SampleType::UInt8,
                                     std::vector<std::byte>(512, std::byte{value}));
    return convertVolume(reader, out, opts(force));
}

void touch(const fs::path& p, const std::string& text = "keep") {
    fs::create_directories(p.parent_path());
    std::ofstream(p) << text;
}

std::string errorOf(const std::function<void()>& f) {
    try {
        f();
    } catch (const IoError& e) {
        return e.what();
    } catch (const std::exception& e) {
        return std::string("not an IoError: ") + e.what();
    }
    return "no error";
}

uint8_t firstSample(const fs::path& store) {
    return uint8_t(VolumeStore(store).readLevel(0).data.at(0));
}

}  // namespace

TEST(StoreOutput, ForceNeverDeletesAFolderThatIsNotAStore) {
    // `mkdir -p victim/bricks victim/important; convert ... victim --force` removed everything.
    test::TempDir tmp;
    const fs::path victim = tmp.path / "victim";
    fs::create_directories(victim / "bricks");
    touch(victim / "important/thesis.tex");
    touch(victim / "bricks/notes.txt");
    const std::string e = errorOf([&] { convertConstant(victim, 1, true); });
    EXPECT_NE(e.find("not a voxwall store"), std::string::npos) << e;
    EXPECT_NE(e.find(victim.string()), std::string::npos) << e;
    EXPECT_TRUE(fs::exists(victim / "important/thesis.tex"));
    EXPECT_TRUE(fs::exists(victim / "bricks/notes.txt"));
    EXPECT_FALSE(fs::exists(tmp.path / "victim.partial"));
}

TEST(StoreOutput, ForceRefusesAStoreThatHoldsOtherFiles) {
    test::TempDir tmp;
    const fs::path s = tmp.path / "s";
    convertConstant(s, 1, false);
    for (const auto& [extra, named] : {std::pair{s / "README.txt", s / "README.txt"},
                                       std::pair{s / "bricks/photo.jpg", s / "bricks/photo.jpg"},
                                       std::pair{s / "sub/x.vxb", s / "sub"}}) {
        touch(extra);
        const std::string e = errorOf([&] { convertConstant(s, 2, true); });
        EXPECT_NE(e.find(named.string()), std::string::npos) << e;
        EXPECT_TRUE(fs::exists(extra));
        EXPECT_EQ(firstSample(s), 1);  // the old store is untouched
        fs::remove_all(named);
    }
}

TEST(StoreOutput, ForceReplacesAStoreAndLeavesNothingElse) {
    test::TempDir tmp;
    const fs::path s = tmp.path / "s";
    convertConstant(s, 1, false);
    convertConstant(s, 2, true);
    EXPECT_EQ(firstSample(s), 2);
    EXPECT_FALSE(fs::exists(tmp.path / "s.partial"));
    EXPECT_FALSE(fs::exists(s / kConvertMarker));
    EXPECT_EQ(std::distance(fs::directory_iterator(tmp.path), fs::directory_iterator()), 1);
    // An empty folder may be replaced too (nothing to lose), not without --force.
    fs::create_directories(tmp.path / "empty");
    EXPECT_NE(errorOf([&] { convertConstant(tmp.path / "empty", 3, false); }), "no error");
    convertConstant(tmp.path / "empty", 3, true);
    EXPECT_EQ(firstSample(tmp.path / "empty"), 3);
}

TEST(StoreOutput, ASecondWriterIsRefusedWhileTheFirstHoldsTheLock) {
    // Two converts into one output both succeeded and mixed their bricks.
    test::TempDir tmp;
    const fs::path s = tmp.path / "s";
    convertConstant(s, 1, false);
    {
        StoreOutput first(s, true);  // a convert in progress
        EXPECT_TRUE(fs::exists(first.dir() / kConvertMarker));
        const std::string e = errorOf([&] { convertConstant(s, 2, true); });
        EXPECT_NE(e.find("another convert"), std::string::npos) << e;
        EXPECT_EQ(firstSample(s), 1);  // the store at the path is still the old one
    }
    EXPECT_FALSE(fs::exists(tmp.path / "s.partial"));  // the first one failed: nothing left
    convertConstant(s, 2, true);
    EXPECT_EQ(firstSample(s), 2);
}

TEST(StoreOutput, TheLockIsHeldAcrossProcesses) {
    test::TempDir tmp;
    const fs::path s = tmp.path / "s";
    fs::create_directories(tmp.path / "s.partial");
    const int fd =
        ::open((tmp.path / "s.partial" / kConvertMarker).c_str(), O_RDWR | O_CREAT, 0644);
    ASSERT_GE(fd, 0);
    const pid_t child = ::fork();
    if (child == 0) {  // another process holds the lock for a while
        ::flock(fd, LOCK_EX);
        ::sleep(3);
        ::_exit(0);
    }
    ::close(fd);
    ::usleep(300000);
    const std::string e = errorOf([&] { convertConstant(s, 1, false); });
    EXPECT_NE(e.find("another convert"), std::string::npos) << e;
    EXPECT_FALSE(fs::exists(s));
    int status = 0;
    ::waitpid(child, &status, 0);
    convertConstant(s, 1, false);  // the lock is gone with its holder: a stale marker is taken over
    EXPECT_EQ(firstSample(s), 1);
}

TEST(StoreOutput, AKilledConvertsFolderIsTakenOver) {
    // What kill -9 leaves: STORE.partial with an unlocked marker, bricks, maybe a manifest.
    test::TempDir tmp;
    const fs::path s = tmp.path / "s";
    convertConstant(tmp.path / "old", 5, false);
    fs::rename(tmp.path / "old", tmp.path / "s.partial");
    touch(tmp.path / "s.partial" / kConvertMarker, "voxwall convert, pid 1\n");
    touch(tmp.path / "s.partial/bricks/0.vxb.tmp-123");
    EXPECT_FALSE(fs::exists(s));  // it never read as a store at the output's path
    convertConstant(s, 1, false);
    EXPECT_EQ(firstSample(s), 1);
    EXPECT_FALSE(fs::exists(tmp.path / "s.partial"));
}

TEST(StoreOutput, APartialFolderThatIsNotAConvertsIsLeftAlone) {
    test::TempDir tmp;
    const fs::path s = tmp.path / "s";
    touch(tmp.path / "s.partial/mine.txt");  // no marker: not a convert's
    EXPECT_NE(errorOf([&] { convertConstant(s, 1, false); }).find("s.partial"), std::string::npos);
    EXPECT_TRUE(fs::exists(tmp.path / "s.partial/mine.txt"));
    touch(tmp.path / "s.partial" / kConvertMarker);  // a marker, but a foreign file beside it
    EXPECT_NE(errorOf([&] { convertConstant(s, 1, false); }).find("mine.txt"), std::string::npos);
    EXPECT_TRUE(fs::exists(tmp.path / "s.partial/mine.txt"));
    EXPECT_FALSE(fs::exists(s));
}

TEST(StoreOutput, ForeignEntriesAreFound) {
    test::TempDir tmp;
    const fs::path s = tmp.path / "s";
    convertConstant(s, 1, false);
    EXPECT_FALSE(firstForeignEntry(s));
    EXPECT_TRUE(hasStoreManifest(s));
    touch(s / "manifest.json.tmp-42");
    touch(s / "bricks/1.vxb.tmp-42");
    EXPECT_FALSE(firstForeignEntry(s));
    fs::create_symlink("/etc/passwd", s / "bricks/9.vxb");  // a brick's name, but a link
    EXPECT_EQ(firstForeignEntry(s), s / "bricks/9.vxb");
    fs::remove(s / "bricks/9.vxb");
    touch(s / "bricks/.vxb");
    EXPECT_EQ(firstForeignEntry(s), s / "bricks/.vxb");
}

TEST(StoreOutput, AReaderOfTheReplacedStoreSeesItOrAnErrorNeverTheNewBricks) {
    // Both stores have bricks of the same names and sizes (constant volumes): read by path, the
    // old reader would decode the new bricks against the old manifest without noticing.
    test::TempDir tmp;
    const fs::path s = tmp.path / "s";
    convertConstant(s, 1, false);
    const VolumeStore old(s);
    convertConstant(s, 2, true);
    try {
        const auto v = old.readLevel(0);
        for (std::byte b : v.data) ASSERT_EQ(uint8_t(b), 1);
    } catch (const IoError&) {
        // The old store's bricks are gone: an error, not a mix.
    }
    EXPECT_EQ(firstSample(s), 2);
}
