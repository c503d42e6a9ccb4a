// TilePicture.cpp — the process's readback counter.
#include "voxwall/render/TilePicture.h"

#include <atomic>

namespace voxwall::render {

namespace {
std::atomic<uint64_t> gReadbacks{0}, gReadbackBytes{0};
}  // namespace

Readbacks readbacks() {
    return {gReadbacks.load(), gReadbackBytes.load()};
}

void countReadback(uint64_t bytes) {
    ++gReadbacks;
    gReadbackBytes += bytes;
}

}  // namespace voxwall::render
