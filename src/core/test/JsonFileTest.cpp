// Tests for voxwall/core/JsonFile.h: the same DOM as nlohmann's parser, and every limit refused
// with one error naming the file, before memory or the stack run out.
#include "voxwall/core/JsonFile.h"

#include <gtest/gtest.h>
#include <malloc.h>
#include <sys/stat.h>
#include <unistd.h>

#include <fstream>

#include "voxwall/core/Error.h"
#include "voxwall/core/FileUtil.h"
#include "voxwall/test/TempDir.h"

using namespace voxwall;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

/// The FormatError's text for parsing `text` as `where` under `limits` ("" if accepted).
std::string refusal(const std::string& text, const JsonLimits& limits = kJsonSmall,
                    const std::string& where = "f.json") {
    try {
        parseJson(text, where, limits);
    } catch (const FormatError& e) {
        return e.what();
    }
    return "";
}

std::string repeat(const std::string& s, size_t n) {
    std::string out;
    out.reserve(s.size() * n);
    for (size_t i = 0; i < n; ++i) out += s;
    return out;
}

/// Bytes the heap holds now (glibc: arena plus mmapped blocks).
size_t heapInUse() {
    const struct mallinfo2 m = ::mallinfo2();
    return m.uordblks + m.hblkhd;
}

}  // namespace

TEST(JsonFile, BuildsTheSameValueAsNlohmann) {
    const std::string text = R"({"a": [1, -2, 3.5, 18446744073709551615, true, null, "x\u00e9"],
        "b": {"c": {}, "d": [[], [{}]]}, "a2": "last", "a2": "wins", "e": 1e-300})";
    EXPECT_EQ(parseJson(text, "f.json"), json::parse(text));
    EXPECT_EQ(parseJson(text, "f.json")["a2"], "wins");
    EXPECT_EQ(parseJson("  42 ", "f.json"), json(42));
    EXPECT_EQ(parseJson("[]", "f.json"), json::array());
}

TEST(JsonFile, SyntaxErrorsNameTheFileWithoutTheLibrarysTag) {
    for (const std::string bad : {"", "{", "[1,]", "{\"a\" 1}", "[1] [2]", "[1e400]", "\"\xff\""}) {
        const std::string e = refusal(bad, kJsonSmall, "dir/tf.json");
        EXPECT_TRUE(e.starts_with("dir/tf.json: not valid JSON: ")) << bad << ": " << e;
        EXPECT_EQ(e.find("[json.exception"), std::string::npos) << e;
        EXPECT_EQ(e.find('\n'), std::string::npos) << e;
    }
    EXPECT_NE(refusal("[1,\n 2,\n x]").find("line 3"), std::string::npos);
}

TEST(JsonFile, CommentsOnlyWhereAllowed) {
    const std::string text = "// a wall\n{\"a\": /* one */ 1}";
    EXPECT_NE(refusal(text), "");
    JsonLimits hand = kJsonSmall;
    hand.comments = true;
    EXPECT_EQ(parseJson(text, "w.json", hand), json({{"a", 1}}));
}

TEST(JsonFile, DepthIsBoundedBeforeTheStackIs) {
    // Exactly the limit is accepted; one more level is refused, in arrays and objects alike.
    EXPECT_EQ(refusal(repeat("[", 64) + repeat("]", 64)), "");
    EXPECT_EQ(refusal(repeat("[", 65) + repeat("]", 65)),
              "f.json: JSON nested deeper than 64 levels");
    EXPECT_EQ(refusal(repeat("{\"k\":", 65) + "1" + repeat("}", 65)),
              "f.json: JSON nested deeper than 64 levels");
    // 10^6 open brackets (2 MB): refused at level 65, nothing deeper is built.
    EXPECT_EQ(refusal(repeat("[", 1000000)), "f.json: JSON nested deeper than 64 levels");
}

TEST(JsonFile, ValueCountIsBounded) {
    JsonLimits small = kJsonSmall;
    small.maxValues = 1000;
    // The array itself is a value: 999 elements fit, 1000 do not.
    const auto list = [](size_t n, const char* item) {
        std::string s = "[";
        for (size_t i = 0; i < n; ++i) {
            if (i) s += ',';
            s += item;
        }
        return s + "]";
    };
    EXPECT_EQ(refusal(list(999, "{}"), small), "");
    EXPECT_EQ(refusal(list(1000, "{}"), small), "f.json: JSON holds more than 1000 values");
    EXPECT_EQ(refusal(list(1000, "0"), small), "f.json: JSON holds more than 1000 values");
    EXPECT_EQ(refusal("{" + std::string("\"a\":[0,0,0],\"b\":1") + "}", small), "");
}

TEST(JsonFile, ALongListOfEmptyObjectsCostsItsLimitAtMost) {
    // 2M empty objects in 6 MB, under the 16 MiB size limit: the parse stops at the 2^18th value
    // and what it built is freed (an empty object in a list: its 16-byte slot and a 48-byte map,
    // 80 bytes with malloc's headers).
    const std::string text = "[" + repeat("{},", 2000000) + "{}]";
    ASSERT_LT(text.size(), kJsonSmall.maxBytes);
    const size_t before = heapInUse();
    EXPECT_EQ(refusal(text, kJsonSmall, "a/.zarray"),
              "a/.zarray: JSON holds more than 262144 values");
    EXPECT_LE(heapInUse(), before + (1u << 20));  // nothing kept
    // Under the count, the DOM of N empty objects is linear in N: 200k of them in less than 100
    // bytes each.
    const std::string fits = "[" + repeat("{},", 199999) + "{}]";
    const size_t start = heapInUse();
    const json j = parseJson(fits, "a/.zarray");
    EXPECT_EQ(j.size(), 200000u);
    EXPECT_LE(int64_t(heapInUse()) - int64_t(start), int64_t{200000} * 100);
}

TEST(JsonFile, SizeIsCheckedBeforeReading) {
    test::TempDir t;
    const fs::path big = t / "big.json";
    {
        std::ofstream f(big);
        f << "[0]";
    }
    // A sparse 17 MiB file: refused from its size, its bytes never read.
    fs::resize_file(big, (uint64_t{17} << 20));
    try {
        readJsonFile(big);
        FAIL() << "accepted";
    } catch (const FormatError& e) {
        EXPECT_EQ(std::string(e.what()),
                  big.string() +
                      ": JSON of 17825792 bytes is larger than the 16 MiB such a file "
                      "may be");
    }
    JsonLimits tiny = kJsonSmall;
    tiny.maxBytes = 2;
    fs::resize_file(big, 3);
    EXPECT_THROW(readJsonFile(big, tiny), FormatError);
    EXPECT_EQ(readJsonFile(big), json::array({0}));
}

TEST(JsonFile, AFifoOrAFolderIsAnIoErrorWithoutBlocking) {
    test::TempDir t;
    ASSERT_EQ(::mkfifo((t / "pipe.json").c_str(), 0600), 0);
    EXPECT_THROW(readJsonFile(t / "pipe.json"), IoError);
    EXPECT_THROW(readJsonFile(t.path), IoError);
    EXPECT_THROW(readJsonFile(t / "missing.json"), IoError);
}
