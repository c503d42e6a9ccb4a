// TextureSlicer.cpp — plane/box polygons on the CPU, one blended draw on the GPU.
#include "TextureSlicer.h"

#include <algorithm>
#include <cmath>

#include "Shaders.h"
#include "voxwall/core/Error.h"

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
        int order[12];
        for (int i = 0; i < count; ++i) order[i] = i;
        std::sort(order, order + count, [&](int a, int b) { return angle[a] < angle[b]; });
        for (int i = 1; i + 1 < count; ++i) {
            tris.emplace_back(pts[order[0]]);
            tris.emplace_back(pts[order[i]]);
            tris.emplace_back(pts[order[i + 1]]);
        }
    }
    return tris;
}

void TextureSlicer::draw(const DrawSetup& s, Framebuffer& target) {
    const auto tris = slicePolygons(s);
    mPlanes = 0;
    if (tris.empty()) return;
    const size_t bytes = tris.size() * sizeof(glm::vec3);
    if (bytes > mVboBytes) {
        glNamedBufferData(mVbo.get(), GLsizeiptr(bytes), nullptr, GL_STREAM_DRAW);
        mVboBytes = bytes;
    }
    glNamedBufferSubData(mVbo.get(), 0, GLsizeiptr(bytes), tris.data());
    glVertexArrayVertexBuffer(mVao.get(), 0, mVbo.get(), 0, sizeof(glm::vec3));
    mPlanes = int(tris.size() / 3);

    const bool mip = s.mode == Mode::Mip;
    if (mip) {
        if (!mScratch || mScratch->width() != target.width() ||
            mScratch->height() != target.height())
            mScratch = std::make_unique<Framebuffer>(target.width(), target.height());
        mScratch->bind();
        mScratch->clear();
    } else {
        target.bind();
    }
    glDisable(GL_DEPTH_TEST);
    glDisable(GL_CULL_FACE);
    glEnable(GL_BLEND);
    if (mip) {
        glBlendEquation(GL_MAX);
    } else {
        glBlendEquation(GL_FUNC_ADD);
        glBlendFunc(GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
    }
    auto& slice = mSlice[int(s.mode)];
    if (!slice)
        slice = gl::buildProgram("slicer", shaders::kSliceVertex,
                                 shaders::programSource(int(s.mode), shaders::kSliceFragment));
    glUseProgram(slice.get());
    applyDrawSetup(slice.get(), s);
    glBindVertexArray(mVao.get());
    glDrawArrays(GL_TRIANGLES, 0, GLsizei(tris.size()));
    glBlendEquation(GL_FUNC_ADD);
    if (mip) {
        // Classify the largest value; composited over what the target already holds.
        target.bind();
        glBlendFunc(GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
        if (!mResolve)
            mResolve = gl::buildProgram(
                "MIP resolve", shaders::kFullscreenVertex,
                shaders::programSource(int(Mode::Mip), shaders::kMipResolveFragment));
        glUseProgram(mResolve.get());
        applyDrawSetup(mResolve.get(), s);
        gl::setUniform(mResolve.get(), "uMip", 3);
        glBindTextureUnit(3, mScratch->colorTexture());
        glBindVertexArray(mEmptyVao.get());
        glDrawArrays(GL_TRIANGLES, 0, 3);
    }
    glDisable(GL_BLEND);
    glBindVertexArray(0);
    gl::check("slicing");
}

}  // namespace voxwall::render
