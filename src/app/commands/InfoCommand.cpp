// voxwall info STORE [--json] — what a store holds.
#include "Command.h"
#include "voxwall/store/Manifest.h"
#include "voxwall/store/StoreSummary.h"

namespace voxwall::app {
namespace {

struct InfoCli {
    std::string store;
    bool json = false;
};

int runInfo(const InfoCli& c) {
    const auto m = store::Manifest::load(c.store);
    const auto j = store::summaryJson(m);
    if (c.json) {
        fmt::print("{}\n", j.dump(2));
        return 0;
    }
    fmt::print("store        {}\n", c.store);
    fmt::print("volume       {} {}, spacing {} x {} x {}\n", toString(m.dims),
               sampleTypeName(m.sampleType), m.spacing[0], m.spacing[1], m.spacing[2]);
    fmt::print("channels     {} ({}{})\n", m.channelCount(), io::toString(m.interpretation),
               m.rct ? ", stored colour transformed (rct)" : "");
    if (m.channelCount() > 1)
        for (int k = 0; k < m.channelCount(); ++k)
            fmt::print("channel {:<4} {} {}\n", k, store::colourText(m.channels[size_t(k)].colour),
                       m.channels[size_t(k)].name);
    if (!m.mapping.originalType.empty()) {
        fmt::print("value map    original {} = {} * stored + {}", m.mapping.originalType,
                   m.mapping.slope, m.mapping.intercept);
        if (m.mapping.window)
            fmt::print(", window [{}, {}]", (*m.mapping.window)[0], (*m.mapping.window)[1]);
        fmt::print("\n");
    }
    fmt::print("octree       depth {}, bricks of {}, {} of {} stored\n", m.depth,
               toString(m.brickSize), m.storedBricks(), m.bricksTotal());
    if (m.layout == store::BrickLayout::Shards) {
        const int64_t side = int64_t{1} << m.shardDepth();
        fmt::print(
            "layout       shards: {} shard files of up to {}^3 bricks, binary index {} B "
            "(bricks/index.vxi, each shard's and each level's above the bricks records)\n",
            m.sharded.shards, side, m.indexBytes());
    } else {
        fmt::print("layout       files: one file a brick, listed in the manifest\n");
    }
    fmt::print("size         {:.2f} MB raw, {:.2f} MB stored ({:.1f}%), {}\n",
               double(m.bytesRaw()) / 1e6, double(m.bytesStored()) / 1e6,
               100.0 * double(m.bytesStored()) / double(m.bytesRaw()),
               m.maxError == 0
                   ? std::string("lossless")
                   : fmt::format("lossy (threshold {}, max error {})", m.threshold, m.maxError));
    fmt::print("levels       0..{}: 0..{} inside the bricks, {} above them; {} {}\n", m.maxLevel(),
               m.levels, m.upperLevels.size(), m.filesStored(),
               m.layout == store::BrickLayout::Shards ? "files" : "brick files");
    for (int k = 0; k <= m.maxLevel(); ++k)
        fmt::print("level {:<2}     {:>14} voxels, {:10.3f} MB to read{}\n", k,
                   toString(m.levelDims(k)), double(m.bytesForLevel(k)) / 1e6,
                   m.isUpperLevel(k)
                       ? fmt::format(" ({} brick(s) of its own)", m.upperLevel(k).stored)
                       : "");
    return 0;
}

CommandRegistration reg("info", [](CLI::App& parent) -> CommandRun {
    auto* sub = parent.add_subcommand("info", "Summarise a store");
    auto c = std::make_shared<InfoCli>();
    sub->add_option("STORE", c->store, "Store folder")->required();
    sub->add_flag("--json", c->json, "Machine-readable output");
    return [c] { return runInfo(*c); };
});

}  // namespace
}  // namespace voxwall::app
