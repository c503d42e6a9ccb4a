// VolumeTexture.cpp — 3D texture upload and placement.
#include "voxwall/render/gl/VolumeTexture.h"

#include <algorithm>
#include <cstring>
#include <vector>

#include <fmt/format.h>

#include "voxwall/core/Error.h"
#include "voxwall/render/gl/GlUtil.h"

namespace voxwall::render {

struct VolumeTexture::Gl {
    gl::Texture tex;
    std::vector<gl::Texture> more;  ///< channel groups 1, 2, 3
};

int VolumeTexture::maxSize() {
    GLint n = 0;
    glGetIntegerv(GL_MAX_3D_TEXTURE_SIZE, &n);
    return n;
}

VolumeTexture::VolumeTexture(SampleType type, int level, const Box3i& box, Vec3i volumeDims,
                             std::span<const std::byte> samples, int channels)
    : mType(type),
      mChannels(channels),
      mLevel(level),
      mBox(box),
      mVolumeDims(volumeDims),
      mGl(std::make_unique<Gl>()) {
    VOXWALL_CHECK(!box.empty() && level >= 0 && channels >= 1 && channels <= 16);
    VOXWALL_CHECK(samples.size() ==
                  uint64_t(box.volume()) * sampleBytes(type) * uint64_t(channels));
    const Vec3i d = box.size();
    const int limit = maxSize();
    if (d.x > limit || d.y > limit || d.z > limit)
        throw RuntimeError(
            fmt::format("a {} texture exceeds GL_MAX_3D_TEXTURE_SIZE {}", toString(d), limit));
    const double s = double(int64_t{1} << level);
    for (int a = 0; a < 3; ++a) {
        mP[a] = double(box.lo[a]) * s / double(volumeDims[a]);
        mQ[a] = double(box.hi[a]) * s / double(volumeDims[a]);
    }
    const bool is8 = type == SampleType::UInt8;
    const size_t sb = sampleBytes(type), voxels = size_t(box.volume());
    std::vector<std::byte> part;  // one group's channels, where there are several groups
    for (int g = 0; g < groups(); ++g) {
        const int first = 4 * g, n = std::min(4, channels - first);
        static constexpr GLenum kFormat[] = {GL_RED, GL_RG, GL_RGB, GL_RGBA};
        static constexpr GLenum kInternal8[] = {GL_R8, GL_RG8, GL_RGB8, GL_RGBA8};
        static constexpr GLenum kInternal16[] = {GL_R16, GL_RG16, GL_RGB16, GL_RGBA16};
        const std::byte* data = samples.data();
        if (groups() > 1) {
            part.resize(voxels * size_t(n) * sb);
            const size_t in = size_t(channels) * sb, out = size_t(n) * sb;
            for (size_t i = 0; i < voxels; ++i)
                std::memcpy(&part[i * out], &samples[i * in + size_t(first) * sb], out);
            data = part.data();
        }
        gl::Texture tex = gl::createTexture(GL_TEXTURE_3D);
        const GLuint t = tex.get();
        glTextureStorage3D(t, 1, is8 ? kInternal8[n - 1] : kInternal16[n - 1], GLsizei(d.x),
                           GLsizei(d.y), GLsizei(d.z));
        glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
        glTextureSubImage3D(t, 0, 0, 0, 0, GLsizei(d.x), GLsizei(d.y), GLsizei(d.z), kFormat[n - 1],
                            is8 ? GL_UNSIGNED_BYTE : GL_UNSIGNED_SHORT, data);
        // Clamp: outside the volume the ray is clipped anyway; at the volume's faces the edge
        // voxel extends to the face instead of fading into a border colour.
        for (GLenum w : {GL_TEXTURE_WRAP_S, GL_TEXTURE_WRAP_T, GL_TEXTURE_WRAP_R})
            glTextureParameteri(t, w, GL_CLAMP_TO_EDGE);
        if (g == 0)
            mGl->tex = std::move(tex);
        else
            mGl->more.push_back(std::move(tex));
    }
    setInterpolation(Interpolation::Linear);
    gl::check(fmt::format("uploading a {} {} texture{}", toString(d), sampleTypeName(type),
                          channels > 1 ? fmt::format(" of {} channels", channels) : "")
                  .c_str());
}

VolumeTexture::~VolumeTexture() = default;
VolumeTexture::VolumeTexture(VolumeTexture&&) noexcept = default;
VolumeTexture& VolumeTexture::operator=(VolumeTexture&&) noexcept = default;

uint32_t VolumeTexture::id(int group) const {
    VOXWALL_CHECK(group >= 0 && group < groups());
    return group == 0 ? mGl->tex.get() : mGl->more[size_t(group - 1)].get();
}

void VolumeTexture::setInterpolation(Interpolation i) const {
    const GLint f = i == Interpolation::Linear ? GL_LINEAR : GL_NEAREST;
    for (int g = 0; g < groups(); ++g) {
        glTextureParameteri(id(g), GL_TEXTURE_MIN_FILTER, f);
        glTextureParameteri(id(g), GL_TEXTURE_MAG_FILTER, f);
    }
}

}  // namespace voxwall::render
