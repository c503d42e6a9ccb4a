// TextureSlicer.cpp — plane/box polygons on the CPU, one blended draw on the GPU.
#include "TextureSlicer.h"

#include <algorithm>
#include <cmath>

#include "Shaders.h"
#include "voxwall/core/Error.h"

#include <fmt/format.h>

namespace voxwall::render {

TextureSlicer::TextureSlicer() {
    GLuint vao = 0, empty = 0, vbo = 0;
    glCreateVertexArrays(1, &vao);
    glCreateVertexArrays(1, &empty);
    glCreateBuffers(1, &vbo);
    mVao = gl::VertexArray(vao);
    mEmptyVao = gl::VertexArray(empty);
    mVbo = gl::Buffer(vbo);
    glEnableVertexArrayAttrib(vao, 0);
    glVertexArrayAttribFormat(vao, 0, 3, GL_FLOAT, GL_FALSE, 0);
    glVertexArrayAttribBinding(vao, 0, 0);
    GLint buffers = 1, attachments = 1;
    glGetIntegerv(GL_MAX_DRAW_BUFFERS, &buffers);
    glGetIntegerv(GL_MAX_COLOR_ATTACHMENTS, &attachments);
    mMaxBuffers = std::clamp(std::min(buffers, attachments), 1, 8);
    gl::check("creating the slicer");
}

std::vector<glm::vec3> TextureSlicer::slicePolygons(const DrawSetup& s) {
    std::vector<glm::vec3> tris;
    const glm::dvec3 lo = s.boxMin, hi = s.boxMax;
    if (!(lo.x < hi.x && lo.y < hi.y && lo.z < hi.z)) return tris;
    glm::dvec3 corners[8];
    double smin = INFINITY, smax = -INFINITY;
    for (int i = 0; i < 8; ++i) {
        corners[i] = {i & 1 ? hi.x : lo.x, i & 2 ? hi.y : lo.y, i & 4 ? hi.z : lo.z};
        const double sv = glm::dot(s.planeNormal, corners[i]);
        smin = std::min(smin, sv);
        smax = std::max(smax, sv);
    }
    static constexpr int kEdges[12][2] = {{0, 1}, {2, 3}, {4, 5}, {6, 7}, {0, 2}, {1, 3},
                                          {4, 6}, {5, 7}, {0, 4}, {1, 5}, {2, 6}, {3, 7}};
    const glm::dvec3 n = glm::normalize(s.planeNormal);
    const glm::dvec3 ref = std::abs(n.x) < 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
    const glm::dvec3 u = glm::normalize(glm::cross(n, ref)), v = glm::cross(n, u);
    const int64_t k0 = int64_t(std::ceil((smin - s.planeC0) / s.planeDc));
    const int64_t k1 = int64_t(std::floor((smax - s.planeC0) / s.planeDc));
    for (int64_t k = k1; k >= k0; --k) {  // far to near
        const double c = s.planeC0 + double(k) * s.planeDc;
        glm::dvec3 pts[12];
        int count = 0;
        for (const auto& e : kEdges) {
            const double da = glm::dot(s.planeNormal, corners[e[0]]) - c;
            const double db = glm::dot(s.planeNormal, corners[e[1]]) - c;
            if ((da < 0) == (db < 0) || da == db) continue;
            pts[count++] = corners[e[0]] + (corners[e[1]] - corners[e[0]]) * (da / (da - db));
        }
        if (count < 3) continue;
        glm::dvec3 centre(0.0);
        for (int i = 0; i < count; ++i) centre += pts[i];
        centre /= double(count);
        double angle[12];
        for (int i = 0; i < count; ++i)
            angle[i] = std::atan2(glm::dot(pts[i] - centre, v), glm::dot(pts[i] - centre, u));
        // By angle around the centre: an insertion sort of the 3..6 points (std::sort over the
        // fixed array made GCC 12 warn of its 16-element insertion pass at -O2).
        int order[12];
        for (int i = 0; i < count; ++i) order[i] = i;
        for (int i = 1; i < count; ++i)
            for (int j = i; j > 0 && angle[order[j]] < angle[order[j - 1]]; --j)
                std::swap(order[j], order[j - 1]);
        for (int i = 1; i + 1 < count; ++i) {
            tris.emplace_back(pts[order[0]]);
            tris.emplace_back(pts[order[i]]);
            tris.emplace_back(pts[order[i + 1]]);
        }
    }
    return tris;
}

bool TextureSlicer::uploadPlanes(const DrawSetup& s) {
    const auto tris = slicePolygons(s);
    mPlanes = 0;
    mVertices = tris.size();
    if (tris.empty()) return false;
    const size_t bytes = tris.size() * sizeof(glm::vec3);
    if (bytes > mVboBytes) {
        glNamedBufferData(mVbo.get(), GLsizeiptr(bytes), nullptr, GL_STREAM_DRAW);
        mVboBytes = bytes;
    }
    glNamedBufferSubData(mVbo.get(), 0, GLsizeiptr(bytes), tris.data());
    glVertexArrayVertexBuffer(mVao.get(), 0, mVbo.get(), 0, sizeof(glm::vec3));
    mPlanes = int(tris.size() / 3);
    return true;
}

void TextureSlicer::drawPlanes() const {
    glBindVertexArray(mVao.get());
    glDrawArrays(GL_TRIANGLES, 0, GLsizei(mVertices));
}

void TextureSlicer::clearPictures(const Framebuffer& target, int layers) {
    const int w = target.width(), h = target.height();
    if (w != mPictureWidth || h != mPictureHeight || layers > mPictureLayers) {
        mPictures = gl::createTexture(GL_TEXTURE_2D_ARRAY);
        glTextureStorage3D(mPictures.get(), 1, GL_RGBA32F, w, h, layers);
        mDepth = gl::createTexture(GL_TEXTURE_2D);
        glTextureStorage2D(mDepth.get(), 1, GL_DEPTH_COMPONENT32F, w, h);
        for (GLuint t : {mPictures.get(), mDepth.get()}) {
            glTextureParameteri(t, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
            glTextureParameteri(t, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
        }
        GLuint fbo = 0;
        glCreateFramebuffers(1, &fbo);
        mScratch = gl::Framebuffer(fbo);
        glNamedFramebufferTexture(fbo, GL_DEPTH_ATTACHMENT, mDepth.get(), 0);
        mPictureWidth = w;
        mPictureHeight = h;
        mPictureLayers = layers;
        gl::check("creating the slicer's scratch pictures");
    }
    glClearTexImage(mPictures.get(), 0, GL_RGBA, GL_FLOAT, nullptr);
    const float one = 1.0f;
    glClearTexImage(mDepth.get(), 0, GL_DEPTH_COMPONENT, GL_FLOAT, &one);
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, mScratch.get());
    glViewport(0, 0, w, h);
}

void TextureSlicer::attachLayers(int first, int n) const {
    GLenum buffers[8];
    for (int i = 0; i < n; ++i) {
        glNamedFramebufferTextureLayer(mScratch.get(), GLenum(GL_COLOR_ATTACHMENT0 + i),
                                       mPictures.get(), 0, first + i);
        buffers[i] = GLenum(GL_COLOR_ATTACHMENT0 + i);
    }
    glNamedFramebufferDrawBuffers(mScratch.get(), n, buffers);
    const GLenum status = glCheckNamedFramebufferStatus(mScratch.get(), GL_DRAW_FRAMEBUFFER);
    if (status != GL_FRAMEBUFFER_COMPLETE)
        throw RuntimeError(
            fmt::format("the slicer's scratch pictures are incomplete (0x{:x})", status));
}

void TextureSlicer::resolve(GLuint program, Framebuffer& target) const {
    target.bind();
    glEnable(GL_BLEND);
    glBlendEquation(GL_FUNC_ADD);
    glBlendFunc(GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
    gl::setUniform(program, "uPictures", 3);
    glBindTextureUnit(3, mPictures.get());
    glBindVertexArray(mEmptyVao.get());
    glDrawArrays(GL_TRIANGLES, 0, 3);
    glBindTextureUnit(3, 0);
}

namespace {
/// Fixed-function state of a slice pass: premultiplied "over" back to front, or GL_MAX (MIP).
void blendPlanes(bool max) {
    glDisable(GL_DEPTH_TEST);
    glDisable(GL_CULL_FACE);
    glEnable(GL_BLEND);
    if (max) {
        glBlendEquation(GL_MAX);
    } else {
        glBlendEquation(GL_FUNC_ADD);
        glBlendFunc(GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
    }
}
}  // namespace

void TextureSlicer::draw(const DrawSetup& s, Framebuffer& target) {
    if (!uploadPlanes(s)) return;
    const bool mip = s.mode == Mode::Mip;
    if (mip) {
        clearPictures(target, 1);
        attachLayers(0, 1);
    } else {
        target.bind();
    }
    blendPlanes(mip);
    auto& slice = mSlice[int(s.mode)];
    if (!slice)
        slice = gl::buildProgram("slicer", shaders::kSliceVertex,
                                 shaders::programSource(int(s.mode), shaders::kSliceFragment));
    glUseProgram(slice.get());
    applyDrawSetup(slice.get(), s);
    drawPlanes();
    if (mip) {
        // Classify the largest value; composited over what the target already holds.
        if (!mResolve)
            mResolve = gl::buildProgram(
                "MIP resolve", shaders::kFullscreenVertex,
                shaders::programSource(int(Mode::Mip), shaders::kMipResolveFragment));
        glUseProgram(mResolve.get());
        applyDrawSetup(mResolve.get(), s);
        resolve(mResolve.get(), target);
    }
    glBlendEquation(GL_FUNC_ADD);
    glDisable(GL_BLEND);
    glBindVertexArray(0);
    gl::check("slicing");
}

void TextureSlicer::drawColour(const DrawSetup& s, const ColourSetup& c, Framebuffer& target) {
    if (!uploadPlanes(s)) return;
    const bool multi = c.interp == 2, mip = s.mode == Mode::Mip;
    const int m = int(s.mode);
    auto& slice = mColourSlice[c.interp][m];
    if (!slice)
        slice = gl::buildProgram(
            "colour slicer", shaders::kSliceVertex,
            shaders::colourProgramSource(m, c.interp, shaders::kSliceColourFragment));
    const GLuint p = slice.get();
    glUseProgram(p);
    applyDrawSetup(p, s);
    applyColourSetup(p, c);
    blendPlanes(mip);
    if (!multi && !mip) {  // straight into the target, as grey
        target.bind();
        drawPlanes();
    } else {
        const int layers = multi ? int(c.list.size()) : 1;
        clearPictures(target, layers);
        if (!multi) {  // the brightest sample of each pixel: depth 1 - luminance
            attachLayers(0, 1);
            glDisable(GL_BLEND);
            glEnable(GL_DEPTH_TEST);
            glDepthFunc(GL_LEQUAL);
            drawPlanes();
            glDisable(GL_DEPTH_TEST);
        } else {
            for (int first = 0; first < layers; first += mMaxBuffers) {
                const int n = std::min(mMaxBuffers, layers - first);
                attachLayers(first, n);
                gl::setUniform(p, "uChFirst", first);
                gl::setUniform(p, "uChPass", n);
                drawPlanes();
            }
        }
        auto& res = mColourResolve[c.interp][m];
        if (!res)
            res = gl::buildProgram(
                "colour slicer resolve", shaders::kFullscreenVertex,
                shaders::colourProgramSource(m, c.interp, shaders::kSliceResolveFragment));
        glUseProgram(res.get());
        applyDrawSetup(res.get(), s);
        applyColourSetup(res.get(), c);
        resolve(res.get(), target);
    }
    glBlendEquation(GL_FUNC_ADD);
    glDisable(GL_BLEND);
    glBindVertexArray(0);
    unbindColourSetup();
    gl::check("slicing a colour volume");
}

}  // namespace voxwall::render
