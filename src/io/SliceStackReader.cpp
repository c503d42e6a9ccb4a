// SliceStackReader.cpp — natural sort, numbered-sequence check, and the slice stack reader.
#include "voxwall/io/SliceStackReader.h"

#include <algorithm>
#include <cctype>
#include <map>

#include "voxwall/core/Error.h"
#include "voxwall/io/Regions.h"

namespace voxwall::io {

namespace fs = std::filesystem;

namespace {

bool isDigit(char c) {
    return c >= '0' && c <= '9';
}

// Splits "slice0042.tif" into ("slice", 42, ".tif") at its last digit run.
struct Numbered {
    std::string prefix, suffix;
    uint64_t number = 0;
    size_t digits = 0;
};
std::optional<Numbered> lastNumber(const std::string& name) {
    size_t end = name.size();
    while (end > 0 && !isDigit(name[end - 1])) --end;
    if (end == 0) return std::nullopt;
    size_t begin = end;
    while (begin > 0 && isDigit(name[begin - 1])) --begin;
    if (end - begin > 18) return std::nullopt;
    Numbered n;
    n.prefix = name.substr(0, begin);
    n.suffix = name.substr(end);
    n.number = std::stoull(name.substr(begin, end - begin));
    n.digits = end - begin;
    return n;
}

}  // namespace

bool naturalLess(const std::string& a, const std::string& b) {
    size_t i = 0, j = 0;
    while (i < a.size() && j < b.size()) {
        if (isDigit(a[i]) && isDigit(b[j])) {
            size_t i2 = i, j2 = j;
            while (i2 < a.size() && a[i2] == '0') ++i2;  // leading zeros do not change the number
            while (j2 < b.size() && b[j2] == '0') ++j2;
            size_t ie = i2, je = j2;
            while (ie < a.size() && isDigit(a[ie])) ++ie;
            while (je < b.size() && isDigit(b[je])) ++je;
            if (ie - i2 != je - j2) return ie - i2 < je - j2;
            const int c = a.compare(i2, ie - i2, b, j2, je - j2);
            if (c != 0) return c < 0;
            if (ie - i != je - j) return ie - i < je - j;  // "01" before "001": stable, arbitrary
            i = ie;
            j = je;
        } else {
            if (a[i] != b[j]) return a[i] < b[j];
            ++i;
            ++j;
        }
    }
    return a.size() - i < b.size() - j;
}

std::vector<fs::path> listSlices(const fs::path& folder,
                                 const std::function<bool(const fs::path&)>& accept,
                                 const std::string& what, bool numberedSequence) {
    std::vector<fs::path> files;
    std::error_code ec;
    fs::directory_iterator it(folder, ec);
    if (ec) fail<IoError>(folder, "cannot list folder: {}", ec.message());
    for (const auto& e : it) {
        const std::string name = e.path().filename().string();
        if (name.empty() || name[0] == '.') continue;
        if (!e.is_regular_file(ec)) continue;
        if (accept(e.path())) files.push_back(e.path());
    }
    if (files.empty()) fail<FormatError>(folder, "empty folder: no {} slice files", what);
    std::sort(files.begin(), files.end(), [](const fs::path& a, const fs::path& b) {
        return naturalLess(a.filename().string(), b.filename().string());
    });
    if (!numberedSequence) return files;
    // A numbered sequence (same prefix and suffix around a number) must have no gaps.
    std::vector<Numbered> nums;
    for (const auto& f : files) {
        auto n = lastNumber(f.filename().string());
        if (!n) return files;
        if (!nums.empty() && (n->prefix != nums[0].prefix || n->suffix != nums[0].suffix))
            return files;
        nums.push_back(*n);
    }
    std::sort(nums.begin(), nums.end(),
              [](const Numbered& a, const Numbered& b) { return a.number < b.number; });
    for (size_t i = 1; i < nums.size(); ++i) {
        if (nums[i].number == nums[i - 1].number)
            fail<FormatError>(folder, "slice number {} appears twice", nums[i].number);
        if (nums[i].number != nums[i - 1].number + 1) {
            const auto& p = nums[i - 1];
            const std::string missing =
                p.prefix + fmt::format("{:0{}}", p.number + 1, p.digits) + p.suffix;
            fail<FormatError>(folder / missing,
                              "missing slice in the numbered sequence {}..{} ({} files)",
                              nums.front().number, nums.back().number, nums.size());
        }
    }
    return files;
}

SliceStackReader::SliceStackReader(fs::path folder, std::vector<fs::path> files,
                                   std::unique_ptr<SliceCodec> codec, bool checkAll)
    : mFolder(std::move(folder)), mFiles(std::move(files)), mCodec(std::move(codec)) {
    VOXWALL_CHECK(!mFiles.empty());
    mLayout = mCodec->probe(mFiles[0]);
    if (checkAll) {
        for (size_t i = 1; i < mFiles.size(); ++i) {
            const SliceLayout l = mCodec->probe(mFiles[i]);
            if (!(l == mLayout))
                fail<FormatError>(mFiles[i],
                                  "slice is {}x{} {} ({} {}), but {} is {}x{} {} ({} {})", l.width,
                                  l.height, scalarTypeName(l.type), l.channels.size(),
                                  toString(l.interpretation), mFiles[0].filename().string(),
                                  mLayout.width, mLayout.height, scalarTypeName(mLayout.type),
                                  mLayout.channels.size(), toString(mLayout.interpretation));
        }
    }
    mInfo.dims = {mLayout.width, mLayout.height, int64_t(mFiles.size())};
    mInfo.type = mLayout.type;
    mInfo.channels = mLayout.channels;
    mInfo.interpretation = mLayout.interpretation;
    mInfo.format = mCodec->name();
    if (mLayout.spacing) mInfo.spacing = *mLayout.spacing;
}

void SliceStackReader::readSlices(int64_t z0, int64_t count, std::span<std::byte> dst) {
    VOXWALL_CHECK(z0 >= 0 && count >= 0 && z0 + count <= mInfo.dims.z);
    VOXWALL_CHECK(dst.size() == uint64_t(count) * mInfo.sliceBytes());
    for (int64_t i = 0; i < count; ++i)
        mCodec->decode(mFiles[size_t(z0 + i)], mLayout,
                       dst.subspan(size_t(i) * mInfo.sliceBytes(), mInfo.sliceBytes()));
}

void SliceCodec::decodeRegion(const fs::path& file, const SliceLayout&, const Box3i&,
                              std::span<std::byte>) {
    fail<InternalError>(file, "the {} codec does not decode regions", name());
}

void SliceStackReader::readRegion(const Box3i& box, std::span<std::byte> dst) {
    if (!readsRegions() || spansSlices(box, mInfo.dims)) return SourceReader::readRegion(box, dst);
    VOXWALL_CHECK(box.lo.z >= 0 && box.hi.z <= mInfo.dims.z);
    const uint64_t slice = uint64_t(box.size().x * box.size().y) * uint64_t(mInfo.channelCount()) *
                           scalarBytes(mInfo.type);
    VOXWALL_CHECK(dst.size() == slice * uint64_t(box.size().z));
    for (int64_t z = box.lo.z; z < box.hi.z; ++z)
        mCodec->decodeRegion(mFiles[size_t(z)], mLayout, box,
                             dst.subspan(size_t(uint64_t(z - box.lo.z) * slice), size_t(slice)));
}

}  // namespace voxwall::io
