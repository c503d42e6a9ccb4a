// TestFiles.h — temp folders and small helpers for the io tests (files are made at test time).
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "voxwall/core/Error.h"
#include "voxwall/io/VolumeReader.h"

namespace voxwall::io::test {

namespace fs = std::filesystem;

/// A fresh temporary folder, removed at the end of the test.
class TempDir {
  public:
    TempDir() {
        const auto* t = ::testing::UnitTest::GetInstance()->current_test_info();
        mPath = fs::temp_directory_path() /
                fmt::format("voxwall-io-{}-{}-{}", t ? t->name() : "x", ::getpid(), counter()++);
        fs::remove_all(mPath);
        fs::create_directories(mPath);
    }
    ~TempDir() {
        std::error_code ec;
        fs::remove_all(mPath, ec);
    }
    const fs::path& path() const { return mPath; }
    fs::path operator/(const std::string& name) const { return mPath / name; }

  private:
    static int& counter() {
        static int c = 0;
        return c;
    }
    fs::path mPath;
};

inline void writeBytes(const fs::path& p, const void* data, size_t n) {
    std::ofstream f(p, std::ios::binary);
    f.write(static_cast<const char*>(data), std::streamsize(n));
}
template <class T>
void writeVector(const fs::path& p, const std::vector<T>& v) {
    writeBytes(p, v.data(), v.size() * sizeof(T));
}
inline void writeText(const fs::path& p, const std::string& s) {
    writeBytes(p, s.data(), s.size());
}

inline std::vector<std::byte> readBytes(const fs::path& p) {
    std::ifstream f(p, std::ios::binary);
    std::vector<char> c((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    std::vector<std::byte> b(c.size());
    std::memcpy(b.data(), c.data(), c.size());
    return b;
}

/// Reads a whole volume through the streaming interface (a VolumeReader or a SourceReader), in
/// slabs of `slab` slices.
template <class Reader>
std::vector<std::byte> readAll(Reader& r, int64_t slab = 3) {
    std::vector<std::byte> out(r.info().sliceBytes() * uint64_t(r.info().dims.z));
    for (int64_t z = 0; z < r.info().dims.z; z += slab) {
        const int64_t n = std::min(slab, r.info().dims.z - z);
        r.readSlices(z, n,
                     std::span(out).subspan(size_t(z) * r.info().sliceBytes(),
                                            size_t(n) * r.info().sliceBytes()));
    }
    return out;
}

template <class T>
std::vector<T> readAllAs(VolumeReader& r, int64_t slab = 3) {
    auto b = readAll(r, slab);
    std::vector<T> v(b.size() / sizeof(T));
    std::memcpy(v.data(), b.data(), b.size());
    return v;
}

/// Expects `f` to throw E with a message naming `file`.
template <class E, class F>
void expectError(F&& f, const fs::path& file, const std::string& mentions = "") {
    try {
        f();
        ADD_FAILURE() << "no exception; expected one naming " << file;
    } catch (const E& e) {
        const std::string msg = e.what();
        EXPECT_NE(msg.find(file.string()), std::string::npos) << msg;
        if (!mentions.empty()) {
            EXPECT_NE(msg.find(mentions), std::string::npos) << msg;
        }
        EXPECT_EQ(msg.find('\n'), std::string::npos) << "one line: " << msg;
    } catch (const std::exception& e) {
        ADD_FAILURE() << "wrong exception type: " << e.what();
    }
}

inline bool haveCommand(const std::string& cmd) {
    return std::system(("command -v " + cmd + " > /dev/null 2>&1").c_str()) == 0;
}

}  // namespace voxwall::io::test
