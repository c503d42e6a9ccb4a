// ImagePresenter.cpp — an RGBA8 texture in an FBO, blitted (y flipped) to the default framebuffer.
#include "voxwall/display/ImagePresenter.h"
#include "voxwall/display/GlfwWindow.h"

#include <epoxy/gl.h>  // before GLFW, which would include GL/gl.h itself

#include <GLFW/glfw3.h>

#include <optional>

#include "voxwall/render/gl/GlUtil.h"
#include "voxwall/render/gl/PictureDrawer.h"

namespace voxwall::display {

using namespace voxwall::render;

struct ImagePresenter::Impl {
    gl::Texture texture;
    gl::Framebuffer fbo;
    int width = 0, height = 0;
    std::optional<PictureDrawer> drawer;  // made on the first GL picture, in this context
    gl::Framebuffer pictureFbo;           // this context's view of a shared picture texture
};

ImagePresenter::ImagePresenter() : mImpl(std::make_unique<Impl>()) {
    GLuint fbo = 0;
    glCreateFramebuffers(1, &fbo);
    mImpl->fbo = gl::Framebuffer(fbo);
}

ImagePresenter::~ImagePresenter() = default;

void ImagePresenter::present(const Image& image, int w, int h) {
    if (image.width < 1 || image.height < 1 || w < 1 || h < 1) return;
    auto& m = *mImpl;
    if (m.width != image.width || m.height != image.height) {
        // Immutable storage: a new size needs a new texture.
        m.texture = gl::createTexture(GL_TEXTURE_2D);
        glTextureStorage2D(m.texture.get(), 1, GL_RGBA8, image.width, image.height);
        glNamedFramebufferTexture(m.fbo.get(), GL_COLOR_ATTACHMENT0, m.texture.get(), 0);
        m.width = image.width;
        m.height = image.height;
    }
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    glTextureSubImage2D(m.texture.get(), 0, 0, 0, image.width, image.height, GL_RGBA,
                        GL_UNSIGNED_BYTE, image.rgba.data());
    // Image rows go top-down, GL rows bottom-up: flip in the blit.
    glBlitNamedFramebuffer(m.fbo.get(), 0, 0, 0, m.width, m.height, 0, h, w, 0, GL_COLOR_BUFFER_BIT,
                           m.width == w && m.height == h ? GL_NEAREST : GL_LINEAR);
    gl::check("presenting an image");
}

}  // namespace voxwall::display

namespace voxwall::display {

void ImagePresenter::present(const TilePicture& picture, std::array<float, 3> background, int w,
                             int h) {
    if (w < 1 || h < 1) return;
    const auto* gl = dynamic_cast<const GlTilePicture*>(&picture);
    if (gl && gl->sharedWithWindows() && currentContextIsSharingWindow()) {
        auto& m = *mImpl;
        if (background == std::array<float, 3>{0, 0, 0} && picture.width() == w &&
            picture.height() == h) {
            // Over black the composite is the premultiplied colour itself: a blit (the
            // conversion to the window's 8 bits clamps and rounds as toImage does).
            if (!m.pictureFbo) {
                GLuint fbo = 0;
                glCreateFramebuffers(1, &fbo);
                m.pictureFbo = gl::Framebuffer(fbo);
            }
            glNamedFramebufferTexture(m.pictureFbo.get(), GL_COLOR_ATTACHMENT0, gl->texture(), 0);
            glBlitNamedFramebuffer(m.pictureFbo.get(), 0, 0, 0, w, h, 0, 0, w, h,
                                   GL_COLOR_BUFFER_BIT, GL_NEAREST);
            gl::check("presenting a tile picture");
            return;
        }
        if (!m.drawer) m.drawer.emplace();
        glBindFramebuffer(GL_DRAW_FRAMEBUFFER, 0);
        m.drawer->draw(gl->texture(), picture.width(), picture.height(), background, w, h, false);
        return;
    }
    if (const auto* cpu = dynamic_cast<const CpuTilePicture*>(&picture))
        present(cpu->composited(background), w, h);  // the pixels as they are: one upload
    else {
        // A GL picture this context cannot see: read back in its backend's context, then
        // uploaded here.
        GLFWwindow* here = glfwGetCurrentContext();
        const Image image = picture.image(background);
        glfwMakeContextCurrent(here);
        present(image, w, h);
    }
}

}  // namespace voxwall::display
