#include "voxwall/io/Phantom.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>
#include <vector>

#include "voxwall/io/MemoryReader.h"

namespace voxwall::io {
namespace {

struct Ellipsoid {
    double value, a, b, c, x0, y0, z0, phiDeg;
};

// Kak & Slaney's 3D head, with the higher-contrast values of the "modified" 2D phantom.
constexpr Ellipsoid kShepp[] = {
    {1.0, .6900, .920, .810, 0, 0, 0, 0},      {-0.8, .6624, .874, .780, 0, -.0184, 0, 0},
    {-0.2, .1100, .310, .220, .22, 0, 0, -18}, {-0.2, .1600, .410, .280, -.22, 0, 0, 18},
    {0.1, .2100, .250, .410, 0, .35, -.15, 0}, {0.1, .0460, .046, .050, 0, .1, .25, 0},
    {0.1, .0460, .046, .050, 0, -.1, .25, 0},  {0.1, .0460, .023, .050, -.08, -.605, 0, 0},
    {0.1, .0230, .023, .020, 0, -.606, 0, 0},  {0.1, .0230, .046, .020, .06, -.605, 0, 0},
};

template <class T>
void store(std::span<std::byte> slice, size_t i, double v01, SampleType type) {
    const double m = sampleMax(type);
    const T s = T(std::lround(std::clamp(v01, 0.0, 1.0) * m));
    std::memcpy(slice.data() + i * sizeof(T), &s, sizeof(T));
}

void put(std::span<std::byte> slice, size_t i, double v01, SampleType type) {
    if (type == SampleType::UInt8)
        store<uint8_t>(slice, i, v01, type);
    else
        store<uint16_t>(slice, i, v01, type);
}

// Normalised coordinate in [-1, 1] of voxel centre i along an axis of n voxels.
double norm(int64_t i, int64_t n) {
    return n <= 1 ? 0.0 : (2.0 * (double(i) + 0.5) / double(n)) - 1.0;
}

uint32_t hash3(uint32_t x, uint32_t y, uint32_t z, uint32_t seed) {
    uint32_t h = x * 0x8da6b343u ^ y * 0xd8163841u ^ z * 0xcb1ab31fu ^ seed * 0x9e3779b9u;
    h ^= h >> 13;
    h *= 0x5bd1e995u;
    h ^= h >> 15;
    return h;
}

VolumeInfo makeInfo(Vec3i dims, SampleType type, const char* format) {
    VolumeInfo info;
    info.dims = dims;
    info.sampleType = type;
    info.format = format;
    return info;
}

}  // namespace

std::unique_ptr<VolumeReader> sheppLogan3D(Vec3i dims, SampleType type) {
    auto fill = [dims, type](int64_t z, std::span<std::byte> slice) {
        const double zn = norm(z, dims.z);
        for (int64_t y = 0; y < dims.y; ++y) {
            const double yn = -norm(y, dims.y);  // y up in the phantom's frame
            for (int64_t x = 0; x < dims.x; ++x) {
                const double xn = norm(x, dims.x);
                double v = 0;
                for (const auto& e : kShepp) {
                    const double phi = e.phiDeg * std::numbers::pi / 180.0;
                    const double dx = xn - e.x0, dy = yn - e.y0, dz = zn - e.z0;
                    const double u = dx * std::cos(phi) + dy * std::sin(phi);
                    const double w = -dx * std::sin(phi) + dy * std::cos(phi);
                    if ((u * u) / (e.a * e.a) + (w * w) / (e.b * e.b) + (dz * dz) / (e.c * e.c) <=
                        1.0)
                        v += e.value;
                }
                put(slice, size_t(y * dims.x + x), v, type);
            }
        }
    };
    return std::make_unique<GeneratedReader>(makeInfo(dims, type, "shepp-logan"), fill,
                                             "<shepp-logan " + toString(dims) + ">");
}

std::unique_ptr<VolumeReader> synthetic(Vec3i dims, SampleType type, uint32_t seed) {
    auto fill = [dims, type, seed](int64_t z, std::span<std::byte> slice) {
        const double zn = norm(z, dims.z);
        // Separable parts per row and column: the generator must keep up with the converter.
        std::vector<double> xs(size_t(dims.x)), sx(size_t(dims.x));
        for (int64_t x = 0; x < dims.x; ++x) {
            xs[size_t(x)] = norm(x, dims.x);
            sx[size_t(x)] = std::sin(xs[size_t(x)] * 40.0);
        }
        for (int64_t y = 0; y < dims.y; ++y) {
            const double yn = norm(y, dims.y);
            const double syz = 0.1 * std::sin(yn * 33.0 + zn * 21.0);
            const double ryz = yn * yn / 0.64 + zn * zn / 0.72;
            for (int64_t x = 0; x < dims.x; ++x) {
                const double xn = xs[size_t(x)];
                // Radius in the outer ellipsoid's frame: 0 at the centre, 1 on its surface.
                const double r2 = xn * xn / 0.81 + ryz;
                double v = 0;
                if (r2 <= 1.0) {
                    const double r = std::sqrt(r2);
                    const double shells = 0.35 + 0.25 * std::cos(r * 18.0);  // nested layers
                    const double texture = sx[size_t(x)] * syz;
                    const double noise =
                        (double(hash3(uint32_t(x), uint32_t(y), uint32_t(z), seed) & 0xff) / 255.0 -
                         0.5) *
                        0.08;
                    const double core = r < 0.25 ? 0.3 : 0.0;  // a bright centre
                    v = std::clamp(shells + texture + noise + core, 0.02, 1.0);
                }
                put(slice, size_t(y * dims.x + x), v, type);
            }
        }
    };
    return std::make_unique<GeneratedReader>(makeInfo(dims, type, "synthetic"), fill,
                                             "<synthetic " + toString(dims) + ">");
}

std::unique_ptr<VolumeReader> histology(Vec3i dims, uint32_t seed) {
    // Cells on a jittered grid: a nucleus in one grid cell of four, at most 0.3 of a cell from its
    // centre and of radius at most 0.2 cells, so that a voxel only looks at its own cell's nucleus.
    const int64_t cell = std::max<int64_t>(4, std::max({dims.x, dims.y, dims.z}) / 32);
    auto fill = [dims, seed, cell](int64_t z, std::span<std::byte> slice) {
        const double zn = norm(z, dims.z);
        const int64_t cz = z / cell;
        std::vector<double> xs(size_t(dims.x)), sx(size_t(dims.x));
        for (int64_t x = 0; x < dims.x; ++x) {
            xs[size_t(x)] = norm(x, dims.x);
            sx[size_t(x)] = std::sin(xs[size_t(x)] * 29.0);
        }
        auto* out = reinterpret_cast<uint8_t*>(slice.data());
        for (int64_t y = 0; y < dims.y; ++y) {
            const double yn = norm(y, dims.y);
            const double ryz = yn * yn / 0.64 + zn * zn / 0.72;
            const double fibre = std::sin(yn * 47.0 + zn * 13.0);
            const int64_t cy = y / cell;
            for (int64_t x = 0; x < dims.x; ++x) {
                uint8_t* px = out + 4 * size_t(y * dims.x + x);
                const double xn = xs[size_t(x)];
                const double r2 = xn * xn / 0.81 + ryz;
                if (r2 > 1.0) {  // mounting medium: clear
                    px[0] = px[1] = px[2] = px[3] = 0;
                    continue;
                }
                const uint32_t n = hash3(uint32_t(x), uint32_t(y), uint32_t(z), seed);
                const double noise = (double(n & 0xff) / 255.0 - 0.5) * 0.1;
                // Stroma: eosin pink, faint, fibres across it; lumens (clear holes) where the fibre
                // pattern and the shells leave gaps.
                const double r = std::sqrt(r2);
                const double shell = std::cos(r * 14.0);
                const double f = 0.5 + 0.5 * fibre * sx[size_t(x)];
                double red = 0.86 + 0.08 * f, green = 0.42 + 0.2 * f, blue = 0.62 + 0.1 * f;
                double alpha = 0.012 + 0.02 * f;
                if (shell > 0.93 && f < 0.55) {  // a lumen: white, clear
                    red = green = blue = 0.95;
                    alpha = 0.0;
                }
                // The nucleus of this voxel's grid cell: haematoxylin purple, dense.
                const int64_t cx = x / cell;
                const uint32_t h = hash3(uint32_t(cx), uint32_t(cy), uint32_t(cz), seed ^ 0x51u);
                const double c = double(cell);
                const double ox = (double(cx) + 0.5 + 0.3 * (double(h & 0xff) / 255.0 - 0.5)) * c,
                             oy = (double(cy) + 0.5 +
                                   0.3 * (double((h >> 8) & 0xff) / 255.0 - 0.5)) *
                                  c,
                             oz = (double(cz) + 0.5 +
                                   0.3 * (double((h >> 16) & 0xff) / 255.0 - 0.5)) *
                                  c;
                const double rad = (0.12 + 0.08 * double(h >> 24) / 255.0) * c;
                const double dx = double(x) + 0.5 - ox, dy = double(y) + 0.5 - oy,
                             dz = double(z) + 0.5 - oz;
                const double d2 = (dx * dx + dy * dy + dz * dz) / (rad * rad);
                if (d2 < 1.0 &&
                    (hash3(uint32_t(cx), uint32_t(cy), uint32_t(cz), seed ^ 0xa7u) & 3) == 0) {
                    const double k = 1.0 - 0.4 * d2;  // darker towards the nucleus' centre
                    red = 0.36 * k + 0.1;
                    green = 0.18 * k + 0.06;
                    blue = 0.55 * k + 0.2;
                    alpha = 0.3;
                }
                px[0] = uint8_t(std::lround(std::clamp(red + noise, 0.0, 1.0) * 255.0));
                px[1] = uint8_t(std::lround(std::clamp(green + noise, 0.0, 1.0) * 255.0));
                px[2] = uint8_t(std::lround(std::clamp(blue + noise, 0.0, 1.0) * 255.0));
                px[3] = uint8_t(std::lround(std::clamp(alpha + 0.05 * noise, 0.0, 1.0) * 255.0));
            }
        }
    };
    VolumeInfo info = makeInfo(dims, SampleType::UInt8, "histology");
    info.interpretation = Interpretation::Rgba;
    info.channels = defaultChannels(4, Interpretation::Rgba);
    return std::make_unique<GeneratedReader>(info, fill, "<histology " + toString(dims) + ">");
}

}  // namespace voxwall::io
