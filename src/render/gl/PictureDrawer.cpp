// PictureDrawer.cpp — one full-screen triangle; the fragment shader area-averages the picture's
// texels that cover each target pixel, each composited and quantised as on the CPU.
#include "voxwall/render/gl/PictureDrawer.h"

namespace voxwall::render {

namespace {

constexpr const char* kVertex = R"glsl(#version 450 core
void main() {
    // (-1,-1), (3,-1), (-1,3): one triangle over the whole target.
    vec2 p = vec2(float((gl_VertexID & 1) << 2), float((gl_VertexID & 2) << 1));
    gl_Position = vec4(p - 1.0, 0.0, 1.0);
}
)glsl";

// Image::resized over FloatImage::toImage, in the same order: each texel composited over the
// background and rounded to 8 bits, then the area-weighted mean of the texels each pixel covers,
// rounded. Rows are counted top-down as in an Image; the texture's rows go bottom-up.
constexpr const char* kFragment = R"glsl(#version 450 core
uniform sampler2D uPicture;
uniform vec3 uBackground;
uniform ivec2 uSrc;
uniform ivec2 uDst;
uniform int uTopDown;
out vec4 oColor;

vec3 quantised(vec4 p) {
    float a = clamp(p.a, 0.0, 1.0);
    return floor(clamp(p.rgb + (1.0 - a) * uBackground, 0.0, 1.0) * 255.0 + 0.5);
}

void main() {
    int i = int(gl_FragCoord.x);
    int j = uTopDown != 0 ? int(gl_FragCoord.y) : uDst.y - 1 - int(gl_FragCoord.y);
    float sx = float(uSrc.x) / float(uDst.x), sy = float(uSrc.y) / float(uDst.y);
    float xa = float(i) * sx, xb = float(i + 1) * sx;
    float ya = float(j) * sy, yb = float(j + 1) * sy;
    int x1 = min(int(ceil(xb)), uSrc.x), y1 = min(int(ceil(yb)), uSrc.y);
    vec3 acc = vec3(0.0);
    float wsum = 0.0;
    for (int y = int(ya); y < y1; ++y) {
        float wy = min(yb, float(y) + 1.0) - max(ya, float(y));
        for (int x = int(xa); x < x1; ++x) {
            float w = wy * (min(xb, float(x) + 1.0) - max(xa, float(x)));
            acc += w * quantised(texelFetch(uPicture, ivec2(x, uSrc.y - 1 - y), 0));
            wsum += w;
        }
    }
    oColor = vec4(floor(acc / max(wsum, 1e-12) + 0.5) / 255.0, 1.0);
}
)glsl";

}  // namespace

PictureDrawer::PictureDrawer() : mProgram(gl::buildProgram("tile picture", kVertex, kFragment)) {
    GLuint vao = 0;
    glCreateVertexArrays(1, &vao);
    mVao = gl::VertexArray(vao);
}

void PictureDrawer::draw(GLuint texture, int texW, int texH, std::array<float, 3> background, int w,
                         int h, bool topDown) const {
    const GLuint p = mProgram.get();
    gl::setUniform(p, "uBackground", glm::vec3(background[0], background[1], background[2]));
    glProgramUniform2i(p, glGetUniformLocation(p, "uSrc"), texW, texH);
    glProgramUniform2i(p, glGetUniformLocation(p, "uDst"), w, h);
    gl::setUniform(p, "uTopDown", topDown ? 1 : 0);
    gl::setUniform(p, "uPicture", 0);
    glDisable(GL_BLEND);
    glDisable(GL_DEPTH_TEST);
    glDisable(GL_SCISSOR_TEST);
    glDisable(GL_CULL_FACE);
    glViewport(0, 0, w, h);
    glBindTextureUnit(0, texture);
    glUseProgram(p);
    glBindVertexArray(mVao.get());
    glDrawArrays(GL_TRIANGLES, 0, 3);
    glBindVertexArray(0);
    glUseProgram(0);
    glBindTextureUnit(0, 0);
    gl::check("drawing a tile picture");
}

}  // namespace voxwall::render
