#include "voxwall/wavelet/CoefficientCodec.h"

#include <zstd.h>

#include <memory>
#include <type_traits>

#include "voxwall/core/Error.h"

namespace voxwall::wavelet {
namespace {

struct CCtxDeleter {
    void operator()(ZSTD_CCtx* c) const { ZSTD_freeCCtx(c); }
};
struct DCtxDeleter {
    void operator()(ZSTD_DCtx* d) const { ZSTD_freeDCtx(d); }
};

// One context per thread: creating them per brick costs more than compressing a small band.
ZSTD_CCtx* threadCCtx() {
    thread_local std::unique_ptr<ZSTD_CCtx, CCtxDeleter> ctx(ZSTD_createCCtx());
    return ctx.get();
}
ZSTD_DCtx* threadDCtx() {
    thread_local std::unique_ptr<ZSTD_DCtx, DCtxDeleter> ctx(ZSTD_createDCtx());
    return ctx.get();
}

inline uint32_t zigzag(int32_t v) {
    return (uint32_t(v) << 1) ^ uint32_t(v >> 31);
}

// Byte planes back to values and zig-zag undone in one pass, branch-free per element: a plain
// loop over contiguous arrays that the compiler vectorises. 16-bit coefficients from at most two
// planes are merged in 16-bit lanes (the result is the same: the value fits), everything else in
// 32-bit ones.
template <class C, int P, bool Detail>
void mergePlanesAs(const uint8_t* __restrict p, size_t n, C* __restrict out) {
    using U = std::conditional_t<(sizeof(C) == 2 && P <= 2), uint16_t, uint32_t>;
    using S = std::make_signed_t<U>;
    const uint8_t* __restrict p0 = p;
    const uint8_t* __restrict p1 = p + (P > 1 ? n : 0);
    const uint8_t* __restrict p2 = p + (P > 2 ? 2 * n : 0);
    const uint8_t* __restrict p3 = p + (P > 3 ? 3 * n : 0);
    for (size_t i = 0; i < n; ++i) {
        U u = U(p0[i]);
        if constexpr (P > 1) u = U(u | U(U(p1[i]) << 8));
        if constexpr (P > 2) u = U(u | U(U(p2[i]) << 16));
        if constexpr (P > 3) u = U(u | U(U(p3[i]) << 24));
        if constexpr (Detail)
            out[i] = C(S(U(u >> 1) ^ U(-U(u & 1))));  // unzigzag
        else
            out[i] = C(u);
    }
}

template <class C, int P>
void mergePlanes(const uint8_t* p, size_t n, bool detail, C* out) {
    if (detail)
        mergePlanesAs<C, P, true>(p, n, out);
    else
        mergePlanesAs<C, P, false>(p, n, out);
}

}  // namespace

template <class C>
size_t encodeBand(std::span<const C> values, BandKind kind, int planes, int zstdLevel,
                  std::vector<std::byte>& out) {
    VOXWALL_CHECK(planes >= 1 && planes <= 4);
    const size_t n = values.size();
    thread_local std::vector<uint8_t> shuffled;
    shuffled.resize(n * size_t(planes));
    uint8_t* p = shuffled.data();
    const bool signedValues = kind == BandKind::Detail;
    // One pass per plane, so each loop is a plain vectorisable map.
    for (int b = 0; b < planes; ++b) {
        uint8_t* dst = p + size_t(b) * n;
        const int shift = 8 * b;
        if (signedValues)
            for (size_t i = 0; i < n; ++i) dst[i] = uint8_t(zigzag(int32_t(values[i])) >> shift);
        else
            for (size_t i = 0; i < n; ++i) dst[i] = uint8_t(uint32_t(values[i]) >> shift);
    }
    // Compress into reused scratch, then append only what was written: growing `out` by the
    // bound would zero-fill megabytes per band.
    thread_local std::vector<std::byte> scratch;
    const size_t bound = ZSTD_compressBound(shuffled.size());
    if (scratch.size() < bound) scratch.resize(bound);
    ZSTD_CCtx* cctx = threadCCtx();
    ZSTD_CCtx_reset(cctx, ZSTD_reset_session_and_parameters);
    ZSTD_CCtx_setParameter(cctx, ZSTD_c_compressionLevel, zstdLevel);
    ZSTD_CCtx_setParameter(cctx, ZSTD_c_checksumFlag, 1);
    const size_t written =
        ZSTD_compress2(cctx, scratch.data(), bound, shuffled.data(), shuffled.size());
    if (ZSTD_isError(written))
        throw InternalError(std::string("zstd compression failed: ") + ZSTD_getErrorName(written));
    out.insert(out.end(), scratch.begin(), scratch.begin() + std::ptrdiff_t(written));
    return written;
}

template <class C>
void decodeBand(std::span<const std::byte> coded, BandKind kind, int planes, std::span<C> out) {
    const size_t n = out.size();
    const size_t expected = n * size_t(planes);
    const unsigned long long frame = ZSTD_getFrameContentSize(coded.data(), coded.size());
    if (frame == ZSTD_CONTENTSIZE_ERROR || frame == ZSTD_CONTENTSIZE_UNKNOWN)
        throw FormatError("corrupt coefficient chunk (not a zstd frame)");
    if (frame != expected)
        throw FormatError(
            fmt::format("coefficient chunk holds {} bytes, expected {}", frame, expected));
    // Grown only, never shrunk: bands alternate between small and large, and regrowing a vector
    // zero-fills the new tail (half a megabyte per 64^3 brick).
    thread_local std::vector<uint8_t> shuffled;
    if (shuffled.size() < expected) shuffled.resize(expected);
    const size_t got =
        ZSTD_decompressDCtx(threadDCtx(), shuffled.data(), expected, coded.data(), coded.size());
    if (ZSTD_isError(got))
        throw FormatError(std::string("corrupt coefficient chunk: ") + ZSTD_getErrorName(got));
    if (got != expected) throw FormatError("coefficient chunk is short");
    const uint8_t* p = shuffled.data();
    const bool detail = kind == BandKind::Detail;
    // The plane count is a template argument of the merge: one unrolled loop for each.
    constexpr void (*kMerge[])(const uint8_t*, size_t, bool, C*) = {
        &mergePlanes<C, 1>, &mergePlanes<C, 2>, &mergePlanes<C, 3>, &mergePlanes<C, 4>};
    VOXWALL_CHECK(planes >= 1 && planes <= 4);
    kMerge[planes - 1](p, n, detail, out.data());
}

template size_t encodeBand<int16_t>(std::span<const int16_t>, BandKind, int, int,
                                    std::vector<std::byte>&);
template size_t encodeBand<int32_t>(std::span<const int32_t>, BandKind, int, int,
                                    std::vector<std::byte>&);
template void decodeBand<int16_t>(std::span<const std::byte>, BandKind, int, std::span<int16_t>);
template void decodeBand<int32_t>(std::span<const std::byte>, BandKind, int, std::span<int32_t>);

}  // namespace voxwall::wavelet
