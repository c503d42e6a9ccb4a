// voxwall/render/gl/VolumeRenderer.h — draws one tile: a VolumeTexture seen through a tile's
// objectToClip, by 3D texture slicing or ray casting, into a Framebuffer.
//
// Needs a current GL context (EglContext or GlfwWindow) for its whole life. The transfer
// function and the empty-space map are set once and serve every tile; each render() call
// composites over what the target holds (clear it first for a fresh tile).
#pragma once

#include <memory>

#include <glm/glm.hpp>

#include "voxwall/render/Channels.h"
#include "voxwall/render/EmptySpaceMap.h"
#include "voxwall/render/RenderParams.h"
#include "voxwall/render/Sampling.h"
#include "voxwall/render/TransferFunction.h"
#include "voxwall/render/gl/Framebuffer.h"
#include "voxwall/render/gl/VolumeTexture.h"

namespace voxwall::render {

class VolumeRenderer {
  public:
    explicit VolumeRenderer(VolumeInfo volume);
    ~VolumeRenderer();

    const VolumeInfo& volume() const { return mVolume; }
    /// Uploads the LUT; its window (or the volume's value range) maps stored values to u.
    void setTransferFunction(const TransferFunction& tf);
    const TransferFunction& transferFunction() const { return mTf; }
    std::array<double, 2> window() const;
    /// Cell value ranges for empty-space skipping (ray casting); none: no skipping.
    void setEmptySpaceMap(std::shared_ptr<EmptySpaceMap> map);

    /// How a colour / multi-channel volume is shown (Channels.h); Grey by default. Not
    /// validated here (TileBackend::setChannels does). Rgb, Rgba and Multichannel are sliced
    /// or ray cast (kSliceColourFragment, kRaycastColourFragment) without empty-space skipping.
    void setChannels(const ChannelSettings& settings);
    const ChannelSettings& channels() const { return mChannels; }

    /// Draws `texture` (placed in object space by its p, q) seen through objectToClip.
    void render(const VolumeTexture& texture, const glm::dmat4& objectToClip,
                const RenderParams& params, Framebuffer& target);

    /// Iso value (fraction of the sample maximum) that render() uses for these params.
    double isoValue(const RenderParams& params) const;
    /// Volume units per object unit: dims * spacing over its largest component.
    glm::dvec3 worldScale() const;
    /// Planes the slicer drew in the last render (0 for ray casting).
    int lastPlaneCount() const;

  private:
    /// Whether this draw leaps empty space (ray casting, not MIP, with a map).
    bool leapsEmptySpace(const RenderParams& params) const;
    void renderColour(const VolumeTexture& texture, const glm::dmat4& objectToClip,
                      const RenderParams& params, Framebuffer& target);

    struct Impl;
    std::unique_ptr<Impl> mImpl;
    VolumeInfo mVolume;
    TransferFunction mTf;
    ChannelSettings mChannels;
    std::shared_ptr<EmptySpaceMap> mEmptySpace;
};

}  // namespace voxwall::render
