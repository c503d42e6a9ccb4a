// VolumeRenderer.cpp — the plane stack, the texture matrix and the dispatch to a method.
#include "voxwall/render/VolumeRenderer.h"

#include <algorithm>
#include <cmath>

#include "DrawSetup.h"
#include "GlUtil.h"
#include "RayCaster.h"
#include "TextureSlicer.h"
#include "voxwall/core/Error.h"

namespace voxwall::render {

struct VolumeRenderer::Impl {
    gl::Texture lut;
    gl::Texture lutCorrected;  ///< alpha corrected for lutStep (orthographic views)
    double lutStep = -1, lutUnit = -1;
    TextureSlicer slicer;
    RayCaster raycaster;
    int planes = 0;
};

VolumeRenderer::VolumeRenderer(VolumeInfo volume)
    : mImpl(std::make_unique<Impl>()), mVolume(volume) {
    VOXWALL_CHECK(volume.dims.x > 0 && volume.dims.y > 0 && volume.dims.z > 0);
    mImpl->lut = gl::createTexture(GL_TEXTURE_1D);
    glTextureStorage1D(mImpl->lut.get(), 1, GL_RGBA32F, TransferFunction::kLutSize);
    mImpl->lutCorrected = gl::createTexture(GL_TEXTURE_1D);
    glTextureStorage1D(mImpl->lutCorrected.get(), 1, GL_RGBA32F, TransferFunction::kLutSize);
    for (GLuint t : {mImpl->lut.get(), mImpl->lutCorrected.get()}) {
        glTextureParameteri(t, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
        glTextureParameteri(t, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
        glTextureParameteri(t, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    }
    setTransferFunction(mTf);
}

VolumeRenderer::~VolumeRenderer() = default;

void VolumeRenderer::setTransferFunction(const TransferFunction& tf) {
    mTf = tf;
    glTextureSubImage1D(mImpl->lut.get(), 0, 0, TransferFunction::kLutSize, GL_RGBA, GL_FLOAT,
                        mTf.lut().data());
    gl::check("uploading the transfer function");
    mEmptyKey = {};
    mImpl->lutStep = -1;
}

std::array<double, 2> VolumeRenderer::window() const {
    if (mTf.window()) return *mTf.window();
    auto r = mVolume.valueRange;
    if (!(r[1] > r[0])) r = {r[0], r[0] + 1};
    return r;
}

glm::dvec3 VolumeRenderer::worldScale() const {
    const glm::dvec3 extent =
        glm::dvec3(mVolume.dims.x, mVolume.dims.y, mVolume.dims.z) * mVolume.spacing;
    return extent / std::max({extent.x, extent.y, extent.z});
}

double VolumeRenderer::isoValue(const RenderParams& params) const {
    if (params.iso) return *params.iso;
    const auto w = window();
    return (w[0] + mTf.halfOpacityPoint() * (w[1] - w[0])) / double(sampleMax(mVolume.sampleType));
}

int VolumeRenderer::lastPlaneCount() const {
    return mImpl->planes;
}

void VolumeRenderer::render(const VolumeTexture& texture, const glm::dmat4& objectToClip,
                            const RenderParams& params, Framebuffer& target) {
    VOXWALL_CHECK(params.samplesPerVoxel > 0 && params.opacityUnit > 0);
    DrawSetup s;
    s.objectToClip = objectToClip;
    s.clipToObject = glm::inverse(objectToClip);
    s.texScale = texture.texScale();
    s.texOffset = texture.texTranslation();
    s.texelSize = 1.0 / glm::dvec3(texture.dims().x, texture.dims().y, texture.dims().z);
    s.boxMin = glm::max(texture.p(), glm::dvec3(0.0));
    s.boxMax = glm::min(texture.q(), glm::dvec3(1.0));
    s.worldScale = worldScale();

    // Eye: the object-space point (perspective) or direction (orthographic) that clip space
    // sends to infinity along z; the same for every tile of a wall.
    s.eye = s.clipToObject * glm::dvec4(0, 0, 1, 0);
    const glm::dvec4 row2(objectToClip[0][2], objectToClip[1][2], objectToClip[2][2],
                          objectToClip[3][2]);
    const glm::dvec4 row3(objectToClip[0][3], objectToClip[1][3], objectToClip[2][3],
                          objectToClip[3][3]);
    const bool perspective = glm::length(glm::dvec3(row3)) > 1e-12 * glm::length(glm::dvec3(row2));
    if (perspective) {
        // Planes of constant eye depth: clip w grows with depth.
        s.planeNormal = glm::dvec3(row3);
    } else {
        s.eye.w = 0;
        s.planeNormal = glm::dvec3(row2);  // NDC z grows with depth
        if (glm::dot(s.planeNormal, glm::dvec3(s.eye)) < 0) s.eye = -s.eye;
    }
    // Plane spacing: 1/samplesPerVoxel of this level's smallest voxel edge, in volume units.
    const glm::dvec3 texelWorld = texture.texelSize() * s.worldScale;
    const double step =
        std::min({texelWorld.x, texelWorld.y, texelWorld.z}) / params.samplesPerVoxel;
    s.planeDc = step * glm::length(s.planeNormal / s.worldScale);
    // Anchored at the volume centre, half a step off it, so a stack is symmetric about it.
    s.planeC0 = glm::dot(s.planeNormal, glm::dvec3(0.5)) + 0.5 * s.planeDc;

    const auto w = window();
    const double vmax = sampleMax(texture.sampleType());
    s.window = {vmax / (w[1] - w[0]), -w[0] / (w[1] - w[0])};
    s.opacityUnit = params.opacityUnit;
    s.mode = params.mode;
    s.iso = isoValue(params);
    {
        const double u = (s.iso * vmax - w[0]) / (w[1] - w[0]);
        const auto c = mTf.sample(u);
        s.isoColor = {c[0], c[1], c[2]};
        if (c[0] + c[1] + c[2] < 0.05f) s.isoColor = glm::dvec3(0.9);  // a black TF would hide it
    }
    s.opaque = params.earlyTermination ? RenderParams::kOpaque : 2.0;
    s.volumeTex = texture.id();
    s.lutTex = mImpl->lut.get();
    if (!perspective && params.mode == Mode::Composite) {
        // Every ray has the same step: correct the table once instead of every sample.
        const glm::dvec3 fwd(s.eye);
        const double len =
            s.planeDc * glm::length(fwd * s.worldScale) / glm::dot(s.planeNormal, fwd);
        if (len != mImpl->lutStep || params.opacityUnit != mImpl->lutUnit) {
            std::vector<std::array<float, 4>> lut = mTf.lut();
            for (auto& e : lut)
                e[3] = float(1.0 - std::pow(std::max(1.0 - e[3], 0.0), len / params.opacityUnit));
            glTextureSubImage1D(mImpl->lutCorrected.get(), 0, 0, TransferFunction::kLutSize,
                                GL_RGBA, GL_FLOAT, lut.data());
            mImpl->lutStep = len;
            mImpl->lutUnit = params.opacityUnit;
        }
        s.lutTex = mImpl->lutCorrected.get();
        s.lutStep = len;
    }
    s.width = target.width();
    s.height = target.height();
    texture.setInterpolation(params.interpolation);

    if (mEmptySpace && params.emptySpaceSkipping && params.method == Method::Raycast &&
        params.mode != Mode::Mip) {
        const std::array<double, 4> key{double(params.mode) + 1, s.iso, w[0], w[1]};
        if (key != mEmptyKey) {
            mEmptySpace->upload(mTf, w[0], w[1], params.mode, s.iso * vmax);
            mEmptyKey = key;
        }
        const Vec3i g = mEmptySpace->grid(), c = mEmptySpace->cellSize(), d = mEmptySpace->dims();
        s.gridScale = glm::dvec3(double(d.x) / c.x, double(d.y) / c.y, double(d.z) / c.z);
        s.gridSize = glm::ivec3(int(g.x), int(g.y), int(g.z));
        s.occupancyTex = mEmptySpace->texture();
        s.skip = true;
    }

    if (params.method == Method::Slice) {
        mImpl->slicer.draw(s, target);
        mImpl->planes = mImpl->slicer.lastPlaneCount();
    } else {
        mImpl->raycaster.draw(s, target);
        mImpl->planes = 0;
    }
}

}  // namespace voxwall::render
