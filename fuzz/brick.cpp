// fuzz/brick.cpp — the brick decoder (src/store BrickFile): the input is a brick file's bytes.
//
// Like VolumeStore::readPrefixInto and decodeSamplesAt: parse the header, then for every level
// from the coarsest to the finest hand the decoder exactly the prefix the header says that level
// needs (a hostile manifest's prefix_bytes agree with a hostile header), both ways the store
// decodes: decodeBrick (the whole brick, clamped and unclamped) and decodeBrickSamples (straight
// into a volume's samples). The manifest-like setup is a small store: a brick of at most 64^3
// voxels (a real store compares the header's dims with the manifest's brick_size first).
#include <sys/mman.h>
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <span>
#include <vector>

#include "FuzzSupport.h"
#include "voxwall/core/Checked.h"
#include "voxwall/store/BrickFile.h"

using namespace voxwall;
using namespace voxwall::store;

namespace {

// Each prefix is copied to the end of a buffer that an inaccessible page follows: libzstd is
// not instrumented, so ASan sees none of its reads, but one past the prefix faults here (SEGV).
class GuardedCopy {
  public:
    static constexpr size_t kCapacity = size_t{1} << 20;
    GuardedCopy() : mPage(size_t(::sysconf(_SC_PAGESIZE))) {
        void* p = ::mmap(nullptr, kCapacity + mPage, PROT_READ | PROT_WRITE,
                         MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
        if (p == MAP_FAILED || ::mprotect(static_cast<std::byte*>(p) + kCapacity, mPage, PROT_NONE))
            std::abort();
        mBase = static_cast<std::byte*>(p);
    }
    std::span<const std::byte> place(std::span<const std::byte> s) {
        if (s.size() > kCapacity) return s;
        std::byte* at = mBase + kCapacity - s.size();
        if (!s.empty()) std::memcpy(at, s.data(), s.size());
        return {at, s.size()};
    }

  private:
    size_t mPage;
    std::byte* mBase = nullptr;
};

template <class T, class C>
void decodeAll(std::span<const std::byte> bytes, const BrickHeader& h, SampleType type) {
    const std::filesystem::path file = "fuzz.vxb";
    for (int level = h.levels; level >= 0; --level) {
        const uint64_t want = h.prefixBytes(level);
        if (want > bytes.size()) continue;  // the store fails this level, may read others
        static GuardedCopy guarded;
        const auto prefix = guarded.place(bytes.first(size_t(want)));
        fuzz::expectOnlyInputErrors([&] {
            const Vec3i d = ceilDiv(h.dims, int64_t{1} << level);
            const size_t n = size_t(d.x * d.y * d.z), nch = size_t(h.channels);
            std::vector<T> out(n * nch);
            decodeBrickSamples<T>(prefix, h, level, type, file, out.data(), d.x, d.x * d.y);
            for (int c = 0; c < h.channels; ++c) {
                const std::vector<C> a = decodeBrick<C>(prefix, h, level, type, file, true, c);
                const std::vector<C> b = decodeBrick<C>(prefix, h, level, type, file, false, c);
                if (a.size() != n || b.size() != n)
                    fail<InternalError>(file, "decodeBrick gave {} values for level {} dims {}",
                                        a.size(), level, toString(d));
                if (h.rct && c < 3) continue;  // Y, Cb, Cr: the samples are R, G, B
                for (size_t i = 0; i < n; ++i)
                    if (int64_t(out[i * nch + size_t(c)]) != int64_t(a[i]))
                        fail<InternalError>(file, "decodeBrickSamples disagrees with decodeBrick");
            }
        });
    }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::span<const std::byte> bytes(reinterpret_cast<const std::byte*>(data), size);
    fuzz::expectOnlyInputErrors([&] {
        const BrickHeader h = parseBrickHeader(bytes, "fuzz.vxb");
        const auto voxels = productChecked(h.dims);
        if (!voxels || *voxels > 64 * 64 * 64) return;  // not this small store's brick_size
        if (h.sampleBytes == 1)
            decodeAll<uint8_t, int16_t>(bytes, h, SampleType::UInt8);
        else
            decodeAll<uint16_t, int32_t>(bytes, h, SampleType::UInt16);
    });
    return 0;
}
