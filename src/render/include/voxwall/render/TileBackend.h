// voxwall/render/TileBackend.h — the interface of what draws a node's tiles, whatever draws
// them: the GL backend (render/gl: a headless EGL context or a hidden window, the slicer and the
// GL ray caster) or the CPU backend (render/cpu: the SIMD ray caster). The node engine uploads
// its level volumes and draws its tiles through it and never asks which one it is; it picks one
// per node (node/TileBackends.h: `cpu`, `gl` or `auto`).
#pragma once

#include <array>
#include <cstddef>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <glm/glm.hpp>

#include "voxwall/core/EnumNames.h"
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
inline constexpr EnumName<Renderer> kRendererNames[] = {
    {Renderer::Auto, "auto"}, {Renderer::Cpu, "cpu"}, {Renderer::Gl, "gl"}};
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

/// `settings`, checked against a volume of `count` channels (Channels.h): the interpretation's
/// channel count, 1 to kMaxDrawnChannels channels, a colour window lo < hi. ValueError if not.
/// What every backend's setChannels() does first.
ChannelSettings checkedChannels(const ChannelSettings& settings, int count);

/// A C > 1 volume is drawn only under settings for C channels (never as grey: that would show
/// channel 0 alone, or read past it). ValueError if not; what every backend's draw() does first.
void checkDrawable(const TileVolume& volume, const ChannelSettings& settings);

/// Render targets that pictures may still hold: takeTarget() takes one nobody holds
/// (use_count 1), so a picture is never drawn over, and frees the free ones of other sizes.
/// Target has `width` and `height`; make() builds a new one of the size asked.
template <class Target, class Make>
std::shared_ptr<Target> takeTarget(std::vector<std::shared_ptr<Target>>& pool, int w, int h,
                                   Make make) {
    std::erase_if(pool, [&](const auto& t) {
        return t.use_count() == 1 && (t->width != w || t->height != h);
    });
    for (auto& t : pool)
        if (t.use_count() == 1) return t;
    pool.push_back(make());
    return pool.back();
}

/// Whether a GL renderer (GL_RENDERER, EGL vendor) is a software rasterizer: llvmpipe,
/// softpipe, swrast.
bool isSoftwareGl(std::string_view description);

}  // namespace voxwall::render
