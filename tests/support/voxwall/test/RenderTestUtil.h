// RenderTestUtil.h — shared pieces of the render tests: one EGL context for the whole test
// binary, in-memory volumes and simple views.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <functional>
#include <memory>
#include <vector>

#include <glm/glm.hpp>

#include "voxwall/render/cpu/CpuRayCaster.h"
#include "voxwall/render/gl/EglContext.h"
#include "voxwall/render/gl/Framebuffer.h"
#include "voxwall/render/gl/VolumeRenderer.h"
#include "voxwall/render/gl/VolumeTexture.h"
#include "voxwall/test/TempDir.h"

namespace voxwall::render::test {

using voxwall::test::TempDir;

/// The context all tests share (made on first use; llvmpipe threads limited for CI's 2 cores).
/// Never destroyed: terminating EGL at exit unloads the driver before LeakSanitizer looks, and
/// its process-lifetime allocations then show up as leaks of an unknown module.
inline EglContext& context() {
    static EglContext* ctx = [] {
        setenv("LP_NUM_THREADS", "2", 0);
        return new EglContext();
    }();
    ctx->makeCurrent();
    return *ctx;
}

/// uint8 volume with value f(x, y, z).
inline std::vector<std::byte> makeVolume(
    Vec3i d, const std::function<uint8_t(int64_t, int64_t, int64_t)>& f) {
    std::vector<std::byte> v(size_t(d.product()));
    for (int64_t z = 0; z < d.z; ++z)
        for (int64_t y = 0; y < d.y; ++y)
            for (int64_t x = 0; x < d.x; ++x)
                v[size_t((z * d.y + y) * d.x + x)] = std::byte(f(x, y, z));
    return v;
}

/// Orthographic, face-on along -z: object x, y in [0,1] fill the viewport, z = 1 is nearest.
inline glm::dmat4 faceOn() {
    glm::dmat4 m(1.0);
    m[0][0] = 2;
    m[1][1] = 2;
    m[2][2] = -2;
    m[3] = glm::dvec4(-1, -1, 1, 1);
    return m;
}

/// A transfer function with constant colour (1,1,1) and alpha a over the whole window.
inline TransferFunction constantTf(float a) {
    return TransferFunction("constant", {{0.0, 1, 1, 1, a}, {1.0, 1, 1, 1, a}});
}

/// Renders a whole in-memory volume at level 0 into a w x h image.
inline FloatImage renderVolume(const std::vector<std::byte>& samples, Vec3i dims,
                               const TransferFunction& tf, const RenderParams& params,
                               const glm::dmat4& objectToClip, int w, int h) {
    context();
    VolumeInfo info{dims, glm::dvec3(1.0), SampleType::UInt8, {0, 255}};
    VolumeRenderer renderer(info);
    renderer.setTransferFunction(tf);
    renderer.setEmptySpaceMap(std::make_shared<EmptySpaceMap>(
        EmptySpaceMap::fromSamples(dims, SampleType::UInt8, samples, 8)));
    VolumeTexture tex(SampleType::UInt8, 0, {{0, 0, 0}, dims}, dims, samples);
    Framebuffer fb(w, h);
    fb.clear();
    renderer.render(tex, objectToClip, params, fb);
    return fb.read();
}

/// renderVolume (RenderTestUtil.h) on the CPU backend: no GL context is made (empty space
/// leapt over with the CellMap render() makes from the samples, as p says).
inline FloatImage renderCpu(const std::vector<std::byte>& samples, Vec3i dims,
                            const TransferFunction& tf, const RenderParams& p,
                            const glm::dmat4& objectToClip, int w, int h,
                            SampleType type = SampleType::UInt8) {
    const double vmax = sampleMax(type);
    VolumeInfo info{dims, glm::dvec3(1.0), type, {0, vmax}};
    CpuRayCaster caster(info);
    caster.setTransferFunction(tf);
    FloatImage img{w, h, std::vector<float>(size_t(w) * size_t(h) * 4, 0.0f)};
    caster.render(placeLevel(type, 0, {{0, 0, 0}, dims}, dims), samples, objectToClip, p, img);
    return img;
}

}  // namespace voxwall::render::test

#include <unistd.h>

#include <filesystem>

#include "voxwall/io/MemoryReader.h"
#include "voxwall/test/TestData.h"

namespace voxwall::render::test {

using voxwall::test::gridWall;
using voxwall::test::maxDiff;
using voxwall::test::syntheticStore;

/// A store of in-memory uint8 samples (x fastest) in dir/name.
inline std::filesystem::path memoryStore(const TempDir& dir, Vec3i dims,
                                         std::vector<std::byte> samples, int levels = 2,
                                         int depth = 2) {
    io::VolumeInfo info;
    info.dims = dims;
    info.sampleType = SampleType::UInt8;
    info.format = "memory";
    io::MemoryReader reader(info, std::move(samples));
    return voxwall::test::convertForTest(reader, dir.path / "memory.store", levels, depth);
}

/// Smooth blobs (a few Gaussians) on an empty background: content a coarser level keeps.
inline std::vector<std::byte> smoothBlobs(Vec3i d) {
    return makeVolume(d, [d](int64_t x, int64_t y, int64_t z) {
        const double u = (x + 0.5) / d.x, v = (y + 0.5) / d.y, w = (z + 0.5) / d.z;
        auto g = [&](double cx, double cy, double cz, double r) {
            const double q =
                ((u - cx) * (u - cx) + (v - cy) * (v - cy) + (w - cz) * (w - cz)) / (r * r);
            return std::exp(-q);
        };
        const double f = 0.9 * g(0.4, 0.5, 0.5, 0.22) + 0.7 * g(0.68, 0.35, 0.6, 0.12) +
                         0.8 * g(0.55, 0.72, 0.35, 0.1);
        return uint8_t(std::lround(std::min(f, 1.0) * 255.0));
    });
}

}  // namespace voxwall::render::test
