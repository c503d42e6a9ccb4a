#include "ShardWriter.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include "voxwall/core/Error.h"
#include "voxwall/core/FileUtil.h"

namespace voxwall::store {

namespace fs = std::filesystem;

int createNewFile(const fs::path& file) {
    const int fd = ::open(file.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
    if (fd < 0) fail<IoError>(file, "cannot create: {}", std::strerror(errno));
    return fd;
}

void writeAll(int fd, std::span<const std::byte> data, const fs::path& file) {
    size_t done = 0;
    while (done < data.size()) {
        const ssize_t n = ::write(fd, data.data() + done, data.size() - done);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) fail<IoError>(file, "cannot write: {}", std::strerror(errno));
        done += size_t(n);
    }
}

void closeFile(int fd, const fs::path& file) {
    if (::close(fd) != 0) fail<IoError>(file, "cannot close: {}", std::strerror(errno));
}

ShardWriter::ShardWriter(const Manifest& m, fs::path workDir) : mWorkDir(std::move(workDir)) {
    mTotals.levelBytes.assign(size_t(m.levels + 1), 0);
    mManifest = m;
    mManifest.bricks.clear();
    mManifest.upperLevels.clear();
    fs::create_directories(mWorkDir / "bricks");
}

ShardWriter::~ShardWriter() {
    for (auto& [cell, open] : mOpen)
        if (open.fd >= 0) ::close(open.fd);
}

void ShardWriter::add(BrickRecord record, std::span<const std::byte> bytes) {
    const int sd = mManifest.shardDepth();
    const int64_t grid = mManifest.shardGrid();
    const Vec3i cell{record.index.x >> sd, record.index.y >> sd, record.index.z >> sd};
    const int64_t linear = (cell.z * grid + cell.y) * grid + cell.x;
    Open& open = mOpen[linear];
    if (open.fd < 0) {
        open.file = mWorkDir / shardFileName(cell);
        open.fd = createNewFile(open.file);
    }
    writeAll(open.fd, bytes, open.file);
    record.offset = open.bytes;
    open.bytes += bytes.size();
    open.minValue = std::min(open.minValue, record.minValue);
    open.maxValue = std::max(open.maxValue, record.maxValue);
    for (size_t k = 0; k < mTotals.levelBytes.size(); ++k)
        mTotals.levelBytes[k] += record.prefixBytes[k];
    mTotals.minValue = std::min(mTotals.minValue, record.minValue);
    mTotals.maxValue = std::max(mTotals.maxValue, record.maxValue);
    record.path.clear();  // the index names bricks by cell
    open.records.push_back(std::move(record));
}

void ShardWriter::closeShard(int64_t linear, Open& open) {
    const std::vector<std::byte> index = encodeShardIndex(open.records, open.bytes, mManifest);
    writeAll(open.fd, index, open.file);
    const int fd = open.fd;
    open.fd = -1;
    closeFile(fd, open.file);
    const int64_t grid = mManifest.shardGrid();
    ShardEntry e;
    e.cell = {linear % grid, (linear / grid) % grid, linear / (grid * grid)};
    e.bricks = uint32_t(open.records.size());
    e.minValue = open.minValue;
    e.maxValue = open.maxValue;
    e.fileBytes = open.bytes + index.size();
    mTotals.entries.push_back(e);
}

void ShardWriter::finishLayer(int64_t gz, bool last) {
    const int64_t side = int64_t{1} << mManifest.shardDepth();
    if (!last && (gz + 1) % side != 0) return;
    for (auto& [linear, open] : mOpen) closeShard(linear, open);
    mOpen.clear();
}

ShardWriter::Totals ShardWriter::close() {
    finishLayer(0, true);
    return mTotals;
}

void ShardWriter::finish(Manifest& m) {
    writeShardTable(m, mWorkDir, close());
}

void writeShardTable(Manifest& m, const fs::path& workDir, ShardWriter::Totals totals) {
    const int64_t grid = m.shardGrid();
    auto linear = [&](const ShardEntry& e) {
        return (e.cell.z * grid + e.cell.y) * grid + e.cell.x;
    };
    auto& entries = totals.entries;
    std::sort(entries.begin(), entries.end(),
              [&](const ShardEntry& a, const ShardEntry& b) { return linear(a) < linear(b); });
    writeFileAtomic(workDir / shardTableFileName(),
                    encodeShardTable(m.sharded.shardDepth, grid, entries));
    m.layout = BrickLayout::Shards;
    m.bricks.clear();
    m.sharded.shards = entries.size();
    m.sharded.bricks = 0;
    for (const auto& e : entries) m.sharded.bricks += e.bricks;
    m.sharded.levelBytes = totals.levelBytes;
    m.sharded.minValue = entries.empty() ? 0 : totals.minValue;
    m.sharded.maxValue = totals.maxValue;
    m.formatVersion = kFormatVersionUpperIndex;
}

}  // namespace voxwall::store
