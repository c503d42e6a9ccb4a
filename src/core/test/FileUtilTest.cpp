// Tests for voxwall/core/FileUtil.h: only regular files are opened (a FIFO never blocks).
#include "voxwall/core/FileUtil.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <future>

#include "voxwall/core/Error.h"

using namespace voxwall;
namespace fs = std::filesystem;

namespace {
fs::path scratch(const char* name) {
    const fs::path dir = fs::temp_directory_path() / fmt::format("voxwall-fileutil-{}", ::getpid());
    fs::create_directories(dir);
    const fs::path p = dir / name;
    fs::remove(p);
    return p;
}
}  // namespace

TEST(FileUtil, AFifoIsRefusedWithoutBlocking) {
    const fs::path fifo = scratch("brick.vxb");
    ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
    // Run the opens on another thread so that a regression shows as a failed wait, not a hang.
    auto opened = std::async(std::launch::async, [&] {
        int refused = 0;
        try {
            InputFile f(fifo);
        } catch (const IoError& e) {
            refused += std::string(e.what()).find("not a regular file") != std::string::npos;
        }
        try {
            checkRegularFile(fifo);
        } catch (const IoError& e) {
            refused += std::string(e.what()).find(fifo.string()) == 0;
        }
        return refused;
    });
    ASSERT_EQ(opened.wait_for(std::chrono::seconds(20)), std::future_status::ready);
    EXPECT_EQ(opened.get(), 2);
    fs::remove(fifo);
}

TEST(FileUtil, RegularFilesAndFoldersAreTold) {
    const fs::path file = scratch("data.raw");
    writeFileAtomic(file, std::string("abcd"));
    EXPECT_NO_THROW(checkRegularFile(file));
    EXPECT_EQ(readTextFile(file), "abcd");
    EXPECT_THROW(checkRegularFile(file.parent_path()), IoError);
    EXPECT_THROW(InputFile{file.parent_path()}, IoError);
    EXPECT_THROW(checkRegularFile(file.parent_path() / "missing"), IoError);
    fs::remove_all(file.parent_path());
}

TEST(FileUtil, FilesOpenedThroughADirectoryStayInIt) {
    // A reader that opened a folder keeps reading that folder after another one takes its path.
    const fs::path file = scratch("a/data.raw");
    const fs::path dir = file.parent_path();
    fs::remove_all(dir.string() + "-moved");
    fs::create_directories(dir);
    writeFileAtomic(file, std::string("old"));
    const Directory opened(dir);
    fs::rename(dir, dir.string() + "-moved");
    fs::create_directories(dir);
    writeFileAtomic(file, std::string("new!"));
    const InputFile f(opened, "data.raw");
    EXPECT_EQ(f.size(), 3u);
    EXPECT_EQ(f.path(), dir / "data.raw");
    EXPECT_THROW(InputFile(opened, "missing"), IoError);
    EXPECT_THROW(Directory{file}, IoError);
    fs::remove_all(dir);
    fs::remove_all(dir.string() + "-moved");
}
