// VolumeRenderer.cpp — the plane stack, the texture matrix and the dispatch to a method.
#include "voxwall/render/gl/VolumeRenderer.h"

#include <algorithm>
#include <cmath>

#include "DrawSetup.h"
#include "RayCaster.h"
#include "TextureSlicer.h"
#include "voxwall/core/Error.h"
#include "voxwall/render/CellVisibility.h"
#include "voxwall/render/gl/GlUtil.h"

namespace voxwall::render {

struct VolumeRenderer::Impl {
    gl::Texture lut;
    gl::Texture lutCorrected;  ///< alpha corrected for lutStep (orthographic views)
    double lutStep = -1, lutUnit = -1;
    gl::Texture channelLuts;  ///< GL_TEXTURE_1D_ARRAY, one layer per channel (multichannel)
    double channelLutStep = -2, channelLutUnit = -1;  ///< what channelLuts is corrected for
    gl::Texture occupancy;  ///< the empty-space map's visible cells, R8UI, one texel a cell
    /// What `occupancy` was uploaded for: mode + 1, iso, the TF's window, the sample maximum
    /// (all 0: nothing yet).
    using OccupancyKey = std::array<double, 5>;
    OccupancyKey occupancyKey{};
    TextureSlicer slicer;
    RayCaster raycaster;
    int planes = 0;

    /// Has draw `s` leap the cells of `map` that `visible()` (one byte a cell) calls empty;
    /// visible() is asked, and the occupancy uploaded, only when `key` (what decides the cells
    /// besides the map, the TF and the channel settings, whose changes clear occupancyKey) is
    /// not what the occupancy holds.
    template <class Visible>
    void useOccupancy(DrawSetup& s, const EmptySpaceMap& map, const OccupancyKey& key,
                      const Visible& visible) {
        const Vec3i g = map.grid();
        if (!occupancy) {
            occupancy = gl::createTexture(GL_TEXTURE_3D);
            glTextureStorage3D(occupancy.get(), 1, GL_R8UI, GLsizei(g.x), GLsizei(g.y),
                               GLsizei(g.z));
            glTextureParameteri(occupancy.get(), GL_TEXTURE_MIN_FILTER, GL_NEAREST);
            glTextureParameteri(occupancy.get(), GL_TEXTURE_MAG_FILTER, GL_NEAREST);
            occupancyKey = {};
        }
        if (key != occupancyKey) {
            const std::vector<uint8_t> vis = visible();
            glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
            glTextureSubImage3D(occupancy.get(), 0, 0, 0, 0, GLsizei(g.x), GLsizei(g.y),
                                GLsizei(g.z), GL_RED_INTEGER, GL_UNSIGNED_BYTE, vis.data());
            gl::check("uploading the empty-space map");
            occupancyKey = key;
        }
        const Vec3i c = map.cellSize(), d = map.dims();
        s.gridScale = glm::dvec3(double(d.x) / c.x, double(d.y) / c.y, double(d.z) / c.z);
        s.gridSize = glm::ivec3(int(g.x), int(g.y), int(g.z));
        s.occupancyTex = occupancy.get();
        s.skip = true;
    }

    /// The draw's sampling plan with the volume's first texture and the TF's table (corrected
    /// for the step where every ray has the same one).
    DrawSetup setup(const VolumeInfo& volume, const TransferFunction& tf,
                    const VolumeTexture& texture, const glm::dmat4& objectToClip,
                    const RenderParams& params, const Framebuffer& target) {
        const LevelPlacement level{texture.sampleType(), texture.dims(), texture.p(), texture.q()};
        DrawSetup s;
        static_cast<Sampling&>(s) =
            planSampling(volume, tf, level, objectToClip, params, target.width(), target.height());
        s.volumeTex = texture.id(0);
        s.lutTex = lut.get();
        if (s.lutStep > 0) {
            if (s.lutStep != lutStep || params.opacityUnit != lutUnit) {
                const auto corrected = correctedLut(tf, s.lutStep, params.opacityUnit);
                glTextureSubImage1D(lutCorrected.get(), 0, 0, TransferFunction::kLutSize, GL_RGBA,
                                    GL_FLOAT, corrected.data());
                lutStep = s.lutStep;
                lutUnit = params.opacityUnit;
            }
            s.lutTex = lutCorrected.get();
        }
        texture.setInterpolation(params.interpolation);
        return s;
    }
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
    mImpl->occupancyKey = {};
    mImpl->lutStep = -1;
}

std::array<double, 2> VolumeRenderer::window() const {
    return windowOf(mVolume, mTf);
}

glm::dvec3 VolumeRenderer::worldScale() const {
    return worldScaleOf(mVolume);
}

double VolumeRenderer::isoValue(const RenderParams& params) const {
    return isoValueOf(mVolume, mTf, params);
}

int VolumeRenderer::lastPlaneCount() const {
    return mImpl->planes;
}

void VolumeRenderer::setChannels(const ChannelSettings& settings) {
    mChannels = settings;
    mImpl->occupancyKey = {};  // the colour cells follow the channel settings
    mImpl->channelLuts = {};
    mImpl->channelLutStep = -2;
    if (settings.interpretation != Interpretation::Multichannel || settings.channels.empty())
        return;
    mImpl->channelLuts = gl::createTexture(GL_TEXTURE_1D_ARRAY);
    const GLuint t = mImpl->channelLuts.get();
    glTextureStorage2D(t, 1, GL_RGBA32F, TransferFunction::kLutSize,
                       GLsizei(settings.channels.size()));
    glTextureParameteri(t, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTextureParameteri(t, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTextureParameteri(t, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    gl::check("creating the channel tables");
}

bool VolumeRenderer::leapsEmptySpace(const RenderParams& params) const {
    return mEmptySpace && params.emptySpaceSkipping && params.method == Method::Raycast &&
           params.mode != Mode::Mip;
}

void VolumeRenderer::renderColour(const VolumeTexture& texture, const glm::dmat4& objectToClip,
                                  const RenderParams& params, Framebuffer& target) {
    const ChannelSettings& cs = mChannels;
    VOXWALL_CHECK(texture.channels() == mVolume.channels);
    const LevelPlacement level{texture.sampleType(), texture.dims(), texture.p(), texture.q()};
    DrawSetup s = mImpl->setup(mVolume, mTf, texture, objectToClip, params, target);
    const double vmax = sampleMax(texture.sampleType());
    ColourSetup c;
    c.interp = cs.interpretation == Interpretation::Rgb    ? 0
               : cs.interpretation == Interpretation::Rgba ? 1
                                                           : 2;
    for (int g = 0; g < texture.groups(); ++g) c.groups[g] = texture.id(g);
    const double w0 = cs.window[0], w1 = cs.window[1];
    c.colourWindow = glm::vec2(float(vmax / (w1 - w0)), float(-w0 / (w1 - w0)));
    c.blend = cs.blend == ChannelBlend::Max ? 1 : 0;
    // What the empty-space leaping classifies: the luminance through the TF, or the drawn
    // channels through theirs.
    std::vector<ColourCells::Drawn> drawn;
    if (c.interp != 2) drawn.push_back(ColourCells::drawnOf(s, level.sampleType, mTf));
    if (c.interp == 2) {
        VOXWALL_CHECK(int(cs.channels.size()) == texture.channels() && mImpl->channelLuts);
        // The tables, corrected for this step where every ray has it (orthographic composite).
        if (s.lutStep != mImpl->channelLutStep || params.opacityUnit != mImpl->channelLutUnit) {
            for (size_t ch = 0; ch < cs.channels.size(); ++ch) {
                const auto& tf = cs.channels[ch].tf;
                const auto lut =
                    s.lutStep > 0 ? correctedLut(tf, s.lutStep, params.opacityUnit) : tf.lut();
                glTextureSubImage2D(mImpl->channelLuts.get(), 0, 0, GLint(ch),
                                    TransferFunction::kLutSize, 1, GL_RGBA, GL_FLOAT, lut.data());
            }
            mImpl->channelLutStep = s.lutStep;
            mImpl->channelLutUnit = params.opacityUnit;
        }
        c.channelLuts = mImpl->channelLuts.get();
        for (size_t ch = 0; ch < cs.channels.size(); ++ch) {
            const Sampling sc = planSampling(mVolume, cs.channels[ch].tf, level, objectToClip,
                                             params, target.width(), target.height());
            if (cs.channels[ch].visible) {
                c.list.push_back(int(ch));
                drawn.push_back(
                    ColourCells::drawnOf(sc, level.sampleType, cs.channels[ch].tf, int(ch)));
            }
            c.windows.emplace_back(glm::vec2(sc.window));
            c.isos.push_back(float(sc.iso));
            c.isoColours.emplace_back(glm::vec3(sc.isoColor));
        }
        if (c.list.empty()) return;  // every channel hidden: nothing to draw
    }
    if (leapsEmptySpace(params) && mEmptySpace->channels() == texture.channels()) {
        const auto w = window();
        const ColourCells cells(cs, params.mode, drawn);
        mImpl->useOccupancy(s, *mEmptySpace, {double(params.mode) + 1, s.iso, w[0], w[1], vmax},
                            [&] { return mEmptySpace->visibility(std::cref(cells)); });
    }
    if (params.method == Method::Slice) {
        mImpl->slicer.drawColour(s, c, target);
        mImpl->planes = mImpl->slicer.lastPlaneCount();
    } else {
        mImpl->raycaster.drawColour(s, c, target);
        mImpl->planes = 0;
    }
}

void VolumeRenderer::setEmptySpaceMap(std::shared_ptr<EmptySpaceMap> map) {
    // A map of another grid needs a texture of its size.
    if (map && mEmptySpace && map->grid() != mEmptySpace->grid()) mImpl->occupancy = {};
    mEmptySpace = std::move(map);
    mImpl->occupancyKey = {};
}

void VolumeRenderer::render(const VolumeTexture& texture, const glm::dmat4& objectToClip,
                            const RenderParams& params, Framebuffer& target) {
    if (mChannels.interpretation != Interpretation::Grey)
        return renderColour(texture, objectToClip, params, target);
    DrawSetup s = mImpl->setup(mVolume, mTf, texture, objectToClip, params, target);
    const auto w = window();
    const double vmax = sampleMax(texture.sampleType());

    if (leapsEmptySpace(params) && mEmptySpace->channels() == 1) {
        mImpl->useOccupancy(
            s, *mEmptySpace, {double(params.mode) + 1, s.iso, w[0], w[1], vmax},
            [&] { return mEmptySpace->visibility(mTf, w[0], w[1], params.mode, s.iso * vmax); });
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
