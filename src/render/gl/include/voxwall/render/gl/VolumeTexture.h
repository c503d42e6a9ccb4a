// voxwall/render/gl/VolumeTexture.h — one subvolume at one wavelet level as a 3D texture (R8 or
// R16), placed in object space by a scale and translation (the paper's section 6.2).
//
// A volume of C > 1 interleaved channels (Channels.h) is held as ceil(C / 4) textures of up to
// four channels each (R, RG, RGB, RGBA; 8 or 16 bits): group g holds channels 4g .. 4g + 3, so
// an RGB or RGBA volume is one texture, uploaded as it is, and a shader reads channel c as
// component c % 4 of texture c / 4 with one filtered fetch per four channels.
//
// The texture holds the level-k voxel box [lo, hi) (level-k voxels). Level-k voxel i covers
// level-0 voxels [i*2^k, (i+1)*2^k), so the texture spans the normalized corners
//   p = lo * 2^k / dims,  q = hi * 2^k / dims        (dims: level-0 volume size)
// of object space [0,1]^3; q may exceed 1 where the far edge is padded. The texture matrix maps
// object to texture coordinates: tex = (obj - p) / (q - p) = obj * scale + translation.
#pragma once

#include <cstdint>
#include <memory>
#include <span>

#include <glm/glm.hpp>

#include "voxwall/core/SampleType.h"
#include "voxwall/core/Vec3.h"
#include "voxwall/render/RenderParams.h"

namespace voxwall::render {

class VolumeTexture {
  public:
    /// Uploads the samples (x fastest) of the level-`level` box `box` of a volume whose level-0
    /// size is volumeDims. RuntimeError if the driver refuses the size (GL_MAX_3D_TEXTURE_SIZE,
    /// out of memory).
    /// `channels` interleaved samples per voxel (1 to 16).
    VolumeTexture(SampleType type, int level, const Box3i& box, Vec3i volumeDims,
                  std::span<const std::byte> samples, int channels = 1);
    ~VolumeTexture();
    VolumeTexture(VolumeTexture&&) noexcept;
    VolumeTexture& operator=(VolumeTexture&&) noexcept;

    SampleType sampleType() const { return mType; }
    int level() const { return mLevel; }
    const Box3i& box() const { return mBox; }  ///< level-k voxels
    Vec3i dims() const { return mBox.size(); }
    Vec3i volumeDims() const { return mVolumeDims; }
    int channels() const { return mChannels; }
    /// Textures held: ceil(channels / 4).
    int groups() const { return (mChannels + 3) / 4; }
    uint64_t bytes() const {
        return uint64_t(mBox.volume()) * sampleBytes(mType) * uint64_t(mChannels);
    }
    glm::dvec3 p() const { return mP; }  ///< normalized low corner
    glm::dvec3 q() const { return mQ; }  ///< normalized high corner
    glm::dvec3 texScale() const { return 1.0 / (mQ - mP); }
    glm::dvec3 texTranslation() const { return -mP / (mQ - mP); }
    /// Edge of one texel in object space.
    glm::dvec3 texelSize() const { return (mQ - mP) / glm::dvec3(dims().x, dims().y, dims().z); }

    void setInterpolation(Interpolation i) const;
    /// The texture of channel group `group` (channels 4 * group ...).
    uint32_t id(int group = 0) const;

    /// Largest 3D texture edge the current context accepts.
    static int maxSize();

  private:
    SampleType mType;
    int mChannels = 1;
    int mLevel;
    Box3i mBox;
    Vec3i mVolumeDims;
    glm::dvec3 mP, mQ;
    struct Gl;
    std::unique_ptr<Gl> mGl;
};

}  // namespace voxwall::render
