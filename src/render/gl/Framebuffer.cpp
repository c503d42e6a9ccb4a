// Framebuffer.cpp — RGBA32F colour texture attached to an FBO.
#include "voxwall/render/gl/Framebuffer.h"

#include <algorithm>

#include <fmt/format.h>

#include "voxwall/core/Error.h"
#include "voxwall/render/gl/GlUtil.h"
#include "voxwall/render/gl/PictureDrawer.h"

namespace voxwall::render {

struct Framebuffer::Impl {
    int width = 0, height = 0;
    gl::Texture color;
    gl::Framebuffer fbo;
};

Framebuffer::Framebuffer(int width, int height) : mImpl(std::make_unique<Impl>()) {
    GLint maxSize = 0;
    glGetIntegerv(GL_MAX_TEXTURE_SIZE, &maxSize);
    if (width < 1 || height < 1 || width > maxSize || height > maxSize)
        throw RuntimeError(fmt::format("render target {}x{} is outside 1..{} (GL_MAX_TEXTURE_SIZE)",
                                       width, height, maxSize));
    mImpl->width = width;
    mImpl->height = height;
    mImpl->color = gl::createTexture(GL_TEXTURE_2D);
    glTextureStorage2D(mImpl->color.get(), 1, GL_RGBA32F, width, height);
    glTextureParameteri(mImpl->color.get(), GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTextureParameteri(mImpl->color.get(), GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    GLuint fbo = 0;
    glCreateFramebuffers(1, &fbo);
    mImpl->fbo = gl::Framebuffer(fbo);
    glNamedFramebufferTexture(fbo, GL_COLOR_ATTACHMENT0, mImpl->color.get(), 0);
    gl::check("creating the render target");
    const GLenum status = glCheckNamedFramebufferStatus(fbo, GL_FRAMEBUFFER);
    if (status != GL_FRAMEBUFFER_COMPLETE)
        throw RuntimeError(fmt::format("render target {}x{} RGBA32F is incomplete (status 0x{:x})",
                                       width, height, status));
}

Framebuffer::~Framebuffer() = default;
Framebuffer::Framebuffer(Framebuffer&&) noexcept = default;
Framebuffer& Framebuffer::operator=(Framebuffer&&) noexcept = default;

int Framebuffer::width() const {
    return mImpl->width;
}
int Framebuffer::height() const {
    return mImpl->height;
}
uint32_t Framebuffer::colorTexture() const {
    return mImpl->color.get();
}

void Framebuffer::bind() const {
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, mImpl->fbo.get());
    glViewport(0, 0, mImpl->width, mImpl->height);
}

void Framebuffer::clear() const {
    const float zero[4] = {0, 0, 0, 0};
    glClearNamedFramebufferfv(mImpl->fbo.get(), GL_COLOR, 0, zero);
}

FloatImage Framebuffer::read() const {
    FloatImage img;
    img.width = mImpl->width;
    img.height = mImpl->height;
    img.rgba.resize(size_t(img.width) * size_t(img.height) * 4);
    std::vector<float> raw(img.rgba.size());
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glGetTextureImage(mImpl->color.get(), 0, GL_RGBA, GL_FLOAT, GLsizei(raw.size() * sizeof(float)),
                      raw.data());
    gl::check("reading the render target");
    countReadback(raw.size() * sizeof(float));
    // GL rows go bottom-up; images go top-down.
    const size_t row = size_t(img.width) * 4;
    for (int y = 0; y < img.height; ++y)
        std::copy_n(&raw[size_t(img.height - 1 - y) * row], row, &img.rgba[size_t(y) * row]);
    return img;
}

void Framebuffer::blitToDefault(int w, int h) const {
    glBlitNamedFramebuffer(mImpl->fbo.get(), 0, 0, 0, mImpl->width, mImpl->height, 0, 0, w, h,
                           GL_COLOR_BUFFER_BIT, GL_LINEAR);
}

}  // namespace voxwall::render
