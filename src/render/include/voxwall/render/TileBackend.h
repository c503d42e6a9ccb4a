// voxwall/render/TileBackend.h — what draws a node's tiles: OpenGL (a headless EGL context, the
// slicer and the GL ray caster) or the CPU ray caster. Chosen once per node (`--renderer
// cpu|gl|auto`); the node engine uploads its level volumes and draws its tiles through it and
// never asks which one it is.
//
// auto: GL on a hardware GL device; the CPU where the only GL is a software rasterizer (the
// renderer or EGL vendor names llvmpipe, softpipe or swrast) or where no GL context can be made.
#pragma once

#include <array>
#include <cstddef>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <glm/glm.hpp>

#include "voxwall/core/SampleType.h"
#include "voxwall/core/Vec3.h"
#include "voxwall/render/Channels.h"
#include "voxwall/render/EmptySpaceMap.h"
#include "voxwall/render/GlContext.h"
#include "voxwall/render/Image.h"
#include "voxwall/render/RenderParams.h"
#include "voxwall/render/Sampling.h"
#include "voxwall/render/TilePicture.h"
#include "voxwall/render/TransferFunction.h"

namespace voxwall::render {

enum class Renderer { Auto, Cpu, Gl };
std::string_view rendererName(Renderer r);  ///< "auto", "cpu", "gl"

/// A level volume as a reader hands it over: the level-`level` voxel box `box` (half-open) of a
/// volume, its voxels x fastest, each `channels` interleaved samples (Channels.h).
struct LevelData {
    int level = 0;
    Box3i box;
    SampleType sampleType = SampleType::UInt8;
    int channels = 1;
    std::vector<std::byte> samples;  ///< box.volume() * channels samples
    Vec3i dims() const { return box.size(); }
};

/// A level volume held by a backend (a GL texture, or the samples in memory).
class TileVolume {
  public:
    virtual ~TileVolume() = default;
    int level() const { return mLevel; }
    const Box3i& box() const { return mBox; }  ///< level-k voxels
    Vec3i dims() const { return mBox.size(); }
    SampleType sampleType() const { return mType; }
    int channels() const { return mChannels; }

  protected:
    TileVolume(int level, const Box3i& box, SampleType type, int channels = 1)
        : mLevel(level), mBox(box), mType(type), mChannels(channels) {}

  private:
    int mLevel;
    Box3i mBox;
    SampleType mType;
    int mChannels;
};

class TileBackend {
  public:
    virtual ~TileBackend() = default;
    /// Cpu or Gl (never Auto).
    virtual Renderer kind() const = 0;
    /// e.g. "cpu: 2 threads" or "EGL device: NVIDIA H100 ..., 4.5 (Core Profile) ...".
    virtual std::string description() const = 0;
    /// Makes the backend's GL context current (a no-op on the CPU).
    virtual void makeCurrent() = 0;

    virtual void setTransferFunction(const TransferFunction& tf) = 0;
    virtual const TransferFunction& transferFunction() const = 0;
    /// The TF's window, or the volume's value range (windowOf).
    virtual std::array<double, 2> window() const = 0;
    virtual void setEmptySpaceMap(std::shared_ptr<EmptySpaceMap> map) = 0;
    /// How a colour / multi-channel volume is shown (Channels.h); Grey by default. ValueError
    /// unless it matches the volume's channel count (VolumeInfo::channels).
    virtual void setChannels(const ChannelSettings& settings) = 0;
    virtual const ChannelSettings& channels() const = 0;

    /// The largest volume edge upload() takes (GL_MAX_3D_TEXTURE_SIZE on GL): readers pick a
    /// coarser level for a box that is larger.
    virtual int maxVolumeEdge() const = 0;
    /// Takes the samples (a texture upload on GL, kept in memory on the CPU); uploadMs: the
    /// time until the copy is done. RuntimeError if the driver refuses it.
    virtual std::unique_ptr<TileVolume> upload(LevelData data, double* uploadMs = nullptr) = 0;

    /// A fresh, transparent width x height target (tile pixels); not one a held picture() shows.
    virtual void begin(int width, int height) = 0;
    /// Composites `volume` seen through objectToClip over the target; returns when it is drawn.
    virtual void draw(const TileVolume& volume, const glm::dmat4& objectToClip,
                      const RenderParams& params) = 0;
    /// The target's pixels (premultiplied RGBA, rows top-down).
    virtual FloatImage read() = 0;
    /// The target as drawn, left where it is (TilePicture.h): read back only what is needed.
    virtual std::shared_ptr<const TilePicture> picture() = 0;
};

/// The backend for `renderer` on this node. volume: dims, spacing, sample type, value range of
/// what it will draw. Gl: RuntimeError naming each EGL platform tried when there is no context.
/// windows: the node shows its tiles in windows of its own (sharing GlfwWindows): a GL context
/// is then a hidden sharing GlfwWindow, so that they draw its pictures without a readback (a
/// headless EGL context, with a warning, where no window can be made).
std::unique_ptr<TileBackend> makeTileBackend(Renderer renderer, const VolumeInfo& volume,
                                             GlPlatform platform = GlPlatform::Auto,
                                             bool windows = false);

/// Whether a GL renderer (GL_RENDERER, EGL vendor) is a software rasterizer: llvmpipe,
/// softpipe, swrast.
bool isSoftwareGl(std::string_view description);

}  // namespace voxwall::render
