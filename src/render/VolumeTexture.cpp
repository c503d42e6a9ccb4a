// VolumeTexture.cpp — 3D texture upload and placement.
#include "voxwall/render/VolumeTexture.h"

#include <fmt/format.h>

#include "GlUtil.h"
#include "voxwall/core/Error.h"

namespace voxwall::render {

struct VolumeTexture::Gl {
    gl::Texture tex;
};

int VolumeTexture::maxSize() {
    GLint n = 0;
    glGetIntegerv(GL_MAX_3D_TEXTURE_SIZE, &n);
    return n;
}

VolumeTexture::VolumeTexture(SampleType type, int level, const Box3i& box, Vec3i volumeDims,
                             std::span<const std::byte> samples)
    : mType(type), mLevel(level), mBox(box), mVolumeDims(volumeDims), mGl(std::make_unique<Gl>()) {
    VOXWALL_CHECK(!box.empty() && level >= 0);
    VOXWALL_CHECK(samples.size() == uint64_t(box.volume()) * sampleBytes(type));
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
    mGl->tex = gl::createTexture(GL_TEXTURE_3D);
    const GLuint t = mGl->tex.get();
    const bool is8 = type == SampleType::UInt8;
    glTextureStorage3D(t, 1, is8 ? GL_R8 : GL_R16, GLsizei(d.x), GLsizei(d.y), GLsizei(d.z));
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    glTextureSubImage3D(t, 0, 0, 0, 0, GLsizei(d.x), GLsizei(d.y), GLsizei(d.z), GL_RED,
                        is8 ? GL_UNSIGNED_BYTE : GL_UNSIGNED_SHORT, samples.data());
    // Clamp: outside the volume the ray is clipped anyway; at the volume's faces the edge voxel
    // extends to the face instead of fading into a border colour.
    for (GLenum w : {GL_TEXTURE_WRAP_S, GL_TEXTURE_WRAP_T, GL_TEXTURE_WRAP_R})
        glTextureParameteri(t, w, GL_CLAMP_TO_EDGE);
    setInterpolation(Interpolation::Linear);
    gl::check(fmt::format("uploading a {} {} texture", toString(d), sampleTypeName(type)).c_str());
}

VolumeTexture::~VolumeTexture() = default;
VolumeTexture::VolumeTexture(VolumeTexture&&) noexcept = default;
VolumeTexture& VolumeTexture::operator=(VolumeTexture&&) noexcept = default;

uint32_t VolumeTexture::id() const {
    return mGl->tex.get();
}

void VolumeTexture::setInterpolation(Interpolation i) const {
    const GLint f = i == Interpolation::Linear ? GL_LINEAR : GL_NEAREST;
    glTextureParameteri(mGl->tex.get(), GL_TEXTURE_MIN_FILTER, f);
    glTextureParameteri(mGl->tex.get(), GL_TEXTURE_MAG_FILTER, f);
}

}  // namespace voxwall::render
