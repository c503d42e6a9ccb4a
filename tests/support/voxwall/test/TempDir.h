// voxwall/test/TempDir.h — a fresh temporary folder per test, removed afterwards (test support,
// header-only).
#pragma once

#include <unistd.h>

#include <filesystem>
#include <string>

namespace voxwall::test {

struct TempDir {
    std::filesystem::path path;
    TempDir() {
        path = std::filesystem::temp_directory_path() /
               ("voxwall-test-" + std::to_string(::getpid()) + "-" + std::to_string(next()));
        std::filesystem::remove_all(path);
        std::filesystem::create_directories(path);
    }
    ~TempDir() { std::filesystem::remove_all(path); }
    TempDir(const TempDir&) = delete;
    TempDir& operator=(const TempDir&) = delete;
    /// The path of `name` in the folder, as a string (for command lines).
    std::string operator/(const std::string& name) const { return (path / name).string(); }

  private:
    static int next() {
        static int counter = 0;
        return counter++;
    }
};

}  // namespace voxwall::test
