// RenderTestUtil.h — shared pieces of the render tests: one EGL context for the whole test
// binary, in-memory volumes and simple views.
#pragma once

#include <gtest/gtest.h>

#include <cstdlib>
#include <functional>
#include <memory>
#include <vector>

#include <glm/glm.hpp>

#include "voxwall/render/EglContext.h"
#include "voxwall/render/Framebuffer.h"
#include "voxwall/render/VolumeRenderer.h"
#include "voxwall/render/VolumeTexture.h"

namespace voxwall::render::test {

/// The context all tests share (made on first use; llvmpipe threads limited for CI's 2 cores).
inline EglContext& context() {
    static std::unique_ptr<EglContext> ctx = [] {
        setenv("LP_NUM_THREADS", "2", 0);
        return std::make_unique<EglContext>();
    }();
    ctx->makeCurrent();
    return *ctx;
}

/// uint8 volume with value f(x, y, z).
inline std::vector<std::byte> makeVolume(Vec3i d, const std::function<uint8_t(int64_t, int64_t, int64_t)>& f) {
    std::vector<std::byte> v(size_t(d.product()));
    for (int64_t z = 0; z < d.z; ++z)
        for (int64_t y = 0; y < d.y; ++y)
            for (int64_t x = 0; x < d.x; ++x) v[size_t((z * d.y + y) * d.x + x)] = std::byte(f(x, y, z));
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
inline FloatImage renderVolume(const std::vector<std::byte>& samples, Vec3i dims, const TransferFunction& tf,
                               const RenderParams& params, const glm::dmat4& objectToClip, int w, int h) {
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

}  // namespace voxwall::render::test
