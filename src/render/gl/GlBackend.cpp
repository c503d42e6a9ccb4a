// GlBackend.cpp — the GL TileBackend (GlBackend.h).
#include "voxwall/render/gl/GlBackend.h"

#include <epoxy/gl.h>

#include <optional>

#include "voxwall/core/Error.h"
#include "voxwall/core/Stopwatch.h"
#include "voxwall/render/gl/Framebuffer.h"
#include "voxwall/render/gl/GlUtil.h"
#include "voxwall/render/gl/PictureDrawer.h"
#include "voxwall/render/gl/VolumeRenderer.h"
#include "voxwall/render/gl/VolumeTexture.h"

namespace voxwall::render {

namespace {

class GlVolume final : public TileVolume {
  public:
    GlVolume(const LevelData& d, Vec3i volumeDims)
        : TileVolume(d.level, d.box, d.sampleType, d.channels),
          texture(d.sampleType, d.level, d.box, volumeDims, d.samples, d.channels) {}
    VolumeTexture texture;
};

/// What reads a GL backend's pictures back: in its context, into an RGBA8 target of the size
/// asked (only that many pixels leave the GPU).
struct GlReader {
    GlContext* context = nullptr;  ///< the backend's
    bool sharedWithWindows = false;
    std::optional<PictureDrawer> drawer;
    gl::Texture texture;
    gl::Framebuffer fbo;
    int width = 0, height = 0;

    Image read(const Framebuffer& src, std::array<float, 3> background, int w, int h) {
        VOXWALL_CHECK(w > 0 && h > 0);
        context->makeCurrent();
        if (!drawer) drawer.emplace();
        if (!fbo) {
            GLuint id = 0;
            glCreateFramebuffers(1, &id);
            fbo = gl::Framebuffer(id);
        }
        if (w != width || h != height) {
            texture = gl::createTexture(GL_TEXTURE_2D);
            glTextureStorage2D(texture.get(), 1, GL_RGBA8, w, h);
            glNamedFramebufferTexture(fbo.get(), GL_COLOR_ATTACHMENT0, texture.get(), 0);
            width = w;
            height = h;
        }
        glBindFramebuffer(GL_DRAW_FRAMEBUFFER, fbo.get());
        // The target's row 0 is the picture's top row: the pixels come back as an Image's.
        drawer->draw(src.colorTexture(), src.width(), src.height(), background, w, h, true);
        glBindFramebuffer(GL_DRAW_FRAMEBUFFER, 0);
        Image out(w, h);
        glPixelStorei(GL_PACK_ALIGNMENT, 1);
        glGetTextureImage(texture.get(), 0, GL_RGBA, GL_UNSIGNED_BYTE, GLsizei(out.rgba.size()),
                          out.rgba.data());
        gl::check("reading a tile picture back");
        countReadback(out.rgba.size());
        return out;
    }
};

class GlPicture final : public GlTilePicture {
  public:
    GlPicture(std::shared_ptr<const Framebuffer> target, GlReader* reader)
        : GlTilePicture(target->width(), target->height()),
          mTarget(std::move(target)),
          mReader(reader) {}
    FloatImage read() const override {
        mReader->context->makeCurrent();
        return mTarget->read();
    }
    Image image(std::array<float, 3> background, int w, int h) const override {
        // A wall at rest sends the same picture every frame: read it once.
        if (!mLast || mLastBackground != background || mLast->width != w || mLast->height != h) {
            mLast = mReader->read(*mTarget, background, w, h);
            mLastBackground = background;
        }
        return *mLast;
    }
    GLuint texture() const override { return mTarget->colorTexture(); }
    bool sharedWithWindows() const override { return mReader->sharedWithWindows; }

  private:
    std::shared_ptr<const Framebuffer> mTarget;
    GlReader* mReader;
    mutable std::optional<Image> mLast;
    mutable std::array<float, 3> mLastBackground{};
};

class GlBackend final : public TileBackend {
  public:
    GlBackend(std::unique_ptr<GlContext> context, bool sharedWithWindows, const VolumeInfo& volume)
        : mContext(std::move(context)),
          mVolumeDims(volume.dims),
          mChannelCount(volume.channels),
          mRenderer(volume),
          mReader(std::make_unique<GlReader>()) {
        mReader->context = mContext.get();
        mReader->sharedWithWindows = sharedWithWindows;
    }
    ~GlBackend() override {
        // The textures and framebuffers go in this context (a window's may have been current).
        mContext->makeCurrent();
    }

    Renderer kind() const override { return Renderer::Gl; }
    std::string description() const override { return mContext->description(); }
    void makeCurrent() override { mContext->makeCurrent(); }
    void setTransferFunction(const TransferFunction& tf) override {
        mRenderer.setTransferFunction(tf);
    }
    const TransferFunction& transferFunction() const override {
        return mRenderer.transferFunction();
    }
    std::array<double, 2> window() const override { return mRenderer.window(); }
    void setEmptySpaceMap(std::shared_ptr<EmptySpaceMap> map) override {
        mRenderer.setEmptySpaceMap(std::move(map));
    }
    void setChannels(const ChannelSettings& settings) override {
        mChannels = checkedChannels(settings, mChannelCount);
        mRenderer.setChannels(mChannels);
    }
    const ChannelSettings& channels() const override { return mChannels; }
    int maxVolumeEdge() const override { return VolumeTexture::maxSize(); }
    std::unique_ptr<TileVolume> upload(LevelData data, double* uploadMs) override {
        VOXWALL_CHECK(data.channels == mChannelCount);
        const Stopwatch watch;
        auto v = std::make_unique<GlVolume>(data, mVolumeDims);
        glFinish();  // the upload time includes the driver's copy, not only the call
        if (uploadMs) *uploadMs = watch.ms();
        return v;
    }
    void begin(int width, int height) override {
        mTarget.reset();
        mTarget = takeTarget(mTargets, width, height,
                             [&] { return std::make_shared<SizedFramebuffer>(width, height); });
        mTarget->fb.clear();
    }
    void draw(const TileVolume& volume, const glm::dmat4& objectToClip,
              const RenderParams& params) override {
        VOXWALL_CHECK(mTarget);
        checkDrawable(volume, mChannels);
        mRenderer.render(static_cast<const GlVolume&>(volume).texture, objectToClip, params,
                         mTarget->fb);
        glFinish();  // also what lets a window's context (or a reader) use the target now
    }
    FloatImage read() override {
        VOXWALL_CHECK(mTarget);
        return mTarget->fb.read();
    }
    std::shared_ptr<const TilePicture> picture() override {
        VOXWALL_CHECK(mTarget);
        // The picture holds the target (aliasing the pool's entry) until it is dropped.
        return std::make_shared<GlPicture>(
            std::shared_ptr<const Framebuffer>(mTarget, &mTarget->fb), mReader.get());
    }

  private:
    struct SizedFramebuffer {
        SizedFramebuffer(int w, int h) : width(w), height(h), fb(w, h) {}
        int width, height;
        Framebuffer fb;
    };
    std::unique_ptr<GlContext> mContext;  // before everything that needs GL, destroyed after
    Vec3i mVolumeDims;
    int mChannelCount;
    ChannelSettings mChannels;
    VolumeRenderer mRenderer;
    std::unique_ptr<GlReader> mReader;  // pictures point at it
    std::vector<std::shared_ptr<SizedFramebuffer>> mTargets;
    std::shared_ptr<SizedFramebuffer> mTarget;
};

}  // namespace

std::unique_ptr<TileBackend> makeGlBackend(std::unique_ptr<GlContext> context,
                                           bool sharedWithWindows, const VolumeInfo& volume) {
    VOXWALL_CHECK(context);
    return std::make_unique<GlBackend>(std::move(context), sharedWithWindows, volume);
}

}  // namespace voxwall::render
