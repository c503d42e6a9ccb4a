// voxwall/wavelet/HaarPyramid.h — the 3D non-standard integer Haar pyramid of one brick.
//
// Convention (docs/ARCHITECTURE.md, "Levels"): level 0 is full resolution; one step transforms x,
// then y, then z of the current low-pass block and the next step recurses into the low-low-low
// octant only (the non-standard decomposition). Each 1D step is the integer S-transform with a
// rounding offset c, exactly reversible:
//
//     h = a - b            l = floor((a + b + c) / 2)        (a at even, b at odd position)
//
// c alternates with the parity of the output position (the sum of the step's output-grid
// coordinates), so that the pairs that are averaged again by the next 1D step, and the eight
// children averaged by the next level, carry opposite offsets: rounding errors cancel instead of
// accumulating, and coarse levels are not darker than fine ones (plain floor((a+b)/2) loses about
// 0.75 grey values per level).
//
// Bands: band 0 is the coarsest low-pass (dims / 2^levels); band j (1..levels) holds the detail
// coefficients that refine level (levels - j + 1) to level (levels - j): its seven octants
// (ox,oy,oz) != (0,0,0) in order 1..7 (bit 0 = x high-pass), each (dims / 2^(levels-j+1)), x
// fastest. Reading bands 0..j reconstructs level (levels - j): the coarse-first file layout of a
// brick.
#pragma once

#include <algorithm>
#include <cstdint>
#include <span>
#include <vector>

#include "voxwall/core/Vec3.h"

namespace voxwall::wavelet {

/// C is the coefficient type: int16_t suffices for 8-bit samples (|c| <= 4 * 255 at every level,
/// because the low-pass stays in the sample range), int32_t for 16-bit ones. The narrow type
/// halves the memory traffic of the transform, which is what bounds its speed.
template <class C>
class HaarPyramid {
  public:
    /// Forward transform of `data` (dims, each a multiple of 2^levels, x fastest). Returns
    /// levels + 1 bands as described above. `data` is used as scratch.
    static std::vector<std::vector<C>> forward(std::vector<C>& data, Vec3i dims, int levels);
    /// The same on dims.product() values at `data` (one channel of a multi-channel brick), into
    /// `bands` (resized; a caller that reuses it across bricks allocates nothing per brick).
    static void forwardInto(C* data, Vec3i dims, int levels, std::vector<std::vector<C>>& bands);

    /// One inverse step: from the low-pass `low` (dims lowDims) and the seven detail octants
    /// `details` (7 * lowDims.product() values) to the low-pass of the next finer level
    /// (2 * lowDims), written to `out`.
    static void inverseStep(std::span<const C> low, Vec3i lowDims, std::span<const C> details,
                            std::vector<C>& out);

    /// inverseStep into `out` (8 * lowDims.product() values, x fastest), which must not overlap
    /// the inputs: for callers that keep their own scratch.
    static void inverseStepTo(std::span<const C> low, Vec3i lowDims, std::span<const C> details,
                              C* out);

    /// inverseStep whose values go straight to samples: value v of voxel (x, y, z) of the finer
    /// block becomes T(clamp(v, 0, maxValue)) at out[x + y * rowStride + z * planeStride] (a box
    /// inside a larger volume). Instantiated for <int16_t>: uint8_t, <int32_t>: uint16_t.
    template <class T>
    static void inverseStepToSamples(std::span<const C> low, Vec3i lowDims,
                                     std::span<const C> details, T* out, int64_t rowStride,
                                     int64_t planeStride, C maxValue);

    /// Number of coefficients in band j of a brick of `dims` with `levels` steps.
    static size_t bandSize(Vec3i dims, int levels, int band);
};

/// The low-pass of one forward step beyond a brick, for a whole level plane by plane: output
/// plane k (ceil(nx/2) x ceil(ny/2) voxels, `nch` interleaved samples each) from input planes 2k
/// (`a`) and 2k+1 (`b`; `a` again where the level's last plane is odd). The arithmetic and the
/// offsets of forward()'s low-pass octant, with the output's own coordinates (i, j, k) in place
/// of a brick's:
///     x: (v[2i] + v[2i+1] + ((i + dy + dz) & 1)) >> 1      for the rows 2j+dy of planes 2k+dz
///     y: (x[dy=0] + x[dy=1] + ((i + j + dz) & 1)) >> 1
///     z: (y[dz=0] + y[dz=1] + ((i + j + k) & 1)) >> 1
/// An odd last column or row pairs with itself (edge replication). T: uint8_t or uint16_t.
template <class T>
void lowPassPlane(const T* a, const T* b, int64_t nx, int64_t ny, int64_t k, int nch, T* out) {
    const int64_t ox = (nx + 1) / 2, oy = (ny + 1) / 2;
    for (int64_t j = 0; j < oy; ++j) {
        const int64_t y0 = 2 * j, y1 = std::min(2 * j + 1, ny - 1);
        for (int64_t i = 0; i < ox; ++i) {
            const int64_t x0 = 2 * i, x1 = std::min(2 * i + 1, nx - 1);
            for (int c = 0; c < nch; ++c) {
                auto at = [&](const T* p, int64_t x, int64_t y) {
                    return int32_t(p[(y * nx + x) * nch + c]);
                };
                auto lx = [&](const T* p, int64_t y, int64_t dy, int64_t dz) {
                    return (at(p, x0, y) + at(p, x1, y) + int32_t((i + dy + dz) & 1)) >> 1;
                };
                const int32_t z0 = (lx(a, y0, 0, 0) + lx(a, y1, 1, 0) + int32_t((i + j) & 1)) >> 1;
                const int32_t z1 =
                    (lx(b, y0, 0, 1) + lx(b, y1, 1, 1) + int32_t((i + j + 1) & 1)) >> 1;
                out[(j * ox + i) * nch + c] = T((z0 + z1 + int32_t((i + j + k) & 1)) >> 1);
            }
        }
    }
}

extern template class HaarPyramid<int16_t>;
extern template class HaarPyramid<int32_t>;
extern template void HaarPyramid<int16_t>::inverseStepToSamples<uint8_t>(
    std::span<const int16_t>, Vec3i, std::span<const int16_t>, uint8_t*, int64_t, int64_t, int16_t);
extern template void HaarPyramid<int32_t>::inverseStepToSamples<uint16_t>(std::span<const int32_t>,
                                                                          Vec3i,
                                                                          std::span<const int32_t>,
                                                                          uint16_t*, int64_t,
                                                                          int64_t, int32_t);

}  // namespace voxwall::wavelet
