// fuzz/manifest.cpp — the manifest parser (src/store Manifest): the input is manifest.json's text.
//
// Through Manifest::load, as a store is opened (the text written to a scratch store folder that
// holds the brick files of SeedStores.h's stores, whose manifests are the seeds).
// A manifest it accepts must then be usable without a signal or an internal error: every
// level's dims and byte counts, every brick's box, the raw size, and a round trip through
// toJson/fromJson that gives the same manifest back.
#include <cstdint>
#include <span>

#include "FuzzSupport.h"
#include "SeedStores.h"
#include "voxwall/store/Manifest.h"

using namespace voxwall;
using namespace voxwall::store;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    static const std::filesystem::path dir = [] {
        const auto d = fuzz::scratchDir() / "store";
        std::filesystem::create_directories(d / "bricks");
        for (const auto& st : fuzz::seedStores())
            for (const auto& [path, bytes] : st.bricks)
                fuzz::writeInput({reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size()},
                                 "store/bricks/" + path + ".vxb");
        return d;
    }();
    fuzz::writeInput({data, size}, "store/manifest.json");
    fuzz::expectOnlyInputErrors([&] {
        const Manifest m = Manifest::load(dir);
        uint64_t sum = m.bytesRaw() + m.bytesStored() + uint64_t(m.bricksTotal());
        for (int level = 0; level <= m.levels; ++level) {
            sum += m.bytesForLevel(level);
            sum += uint64_t(m.levelDims(level).product());
        }
        for (const auto& b : m.bricks) sum += uint64_t(b.box.volume()) + b.fileBytes();
        const auto j = m.toJson();
        const Manifest again = Manifest::fromJson(nlohmann::json::parse(j.dump()), dir);
        if (again.toJson() != j)
            fail<InternalError>(dir, "toJson/fromJson round trip changed the manifest");
        (void)sum;
    });
    return 0;
}
