// voxwall/render/VolumeTexture.h — one subvolume at one wavelet level as a 3D texture (R8 or
// R16), placed in object space by a scale and translation (the paper's section 6.2).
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
    VolumeTexture(SampleType type, int level, const Box3i& box, Vec3i volumeDims,
                  std::span<const std::byte> samples);
    ~VolumeTexture();
    VolumeTexture(VolumeTexture&&) noexcept;
    VolumeTexture& operator=(VolumeTexture&&) noexcept;

    SampleType sampleType() const { return mType; }
    int level() const { return mLevel; }
    const Box3i& box() const { return mBox; }  ///< level-k voxels
    Vec3i dims() const { return mBox.size(); }
    Vec3i volumeDims() const { return mVolumeDims; }
    uint64_t bytes() const { return uint64_t(mBox.volume()) * sampleBytes(mType); }
    glm::dvec3 p() const { return mP; }  ///< normalized low corner
    glm::dvec3 q() const { return mQ; }  ///< normalized high corner
    glm::dvec3 texScale() const { return 1.0 / (mQ - mP); }
    glm::dvec3 texTranslation() const { return -mP / (mQ - mP); }
    /// Edge of one texel in object space.
    glm::dvec3 texelSize() const { return (mQ - mP) / glm::dvec3(dims().x, dims().y, dims().z); }

    void setInterpolation(Interpolation i) const;
    uint32_t id() const;

    /// Largest 3D texture edge the current context accepts.
    static int maxSize();

  private:
    SampleType mType;
    int mLevel;
    Box3i mBox;
    Vec3i mVolumeDims;
    glm::dvec3 mP, mQ;
    struct Gl;
    std::unique_ptr<Gl> mGl;
};

}  // namespace voxwall::render
