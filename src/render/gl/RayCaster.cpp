// RayCaster.cpp — one full-screen triangle; the fragment shader does the marching.
#include "RayCaster.h"

#include "Shaders.h"

namespace voxwall::render {

RayCaster::RayCaster() {
    GLuint vao = 0;
    glCreateVertexArrays(1, &vao);
    mVao = gl::VertexArray(vao);
}

namespace {
/// Binds target for a full-screen ray pass: each ray composites on its own, and the result goes
/// over what the target holds (premultiplied: ONE, ONE_MINUS_SRC_ALPHA).
void bindOver(Framebuffer& target) {
    target.bind();
    glDisable(GL_DEPTH_TEST);
    glDisable(GL_CULL_FACE);
    glEnable(GL_BLEND);
    glBlendEquation(GL_FUNC_ADD);
    glBlendFunc(GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
}
}  // namespace

void RayCaster::draw(const DrawSetup& s, Framebuffer& target) {
    bindOver(target);
    auto& prog = mPrograms[int(s.mode)];
    if (!prog)
        prog = gl::buildProgram(
            "ray caster", shaders::kFullscreenVertex,
            shaders::programSource(int(s.mode), shaders::kRaycastFragment, shaders::kPixelRay));
    glUseProgram(prog.get());
    applyDrawSetup(prog.get(), s);
    gl::setUniform(prog.get(), "uViewport", glm::vec2(float(s.width), float(s.height)));
    glUniform1i(glGetUniformLocation(prog.get(), "uJitter"), s.jitter ? 1 : 0);
    glUniform2i(glGetUniformLocation(prog.get(), "uJitterOrigin"), s.jitterOrigin.x,
                s.jitterOrigin.y);
    glBindVertexArray(mVao.get());
    glDrawArrays(GL_TRIANGLES, 0, 3);
    glBindVertexArray(0);
    glDisable(GL_BLEND);
    gl::check("ray casting");
}

void RayCaster::drawColour(const DrawSetup& s, const ColourSetup& c, Framebuffer& target) {
    bindOver(target);
    auto& prog = mColourPrograms[c.interp][int(s.mode)];
    if (!prog)
        prog = gl::buildProgram(
            "colour ray caster", shaders::kFullscreenVertex,
            shaders::colourProgramSource(int(s.mode), c.interp, shaders::kRaycastColourFragment,
                                         shaders::kPixelRay));
    const GLuint p = prog.get();
    glUseProgram(p);
    applyDrawSetup(p, s);
    gl::setUniform(p, "uViewport", glm::vec2(float(s.width), float(s.height)));
    gl::setUniform(p, "uJitter", s.jitter ? 1 : 0);
    glProgramUniform2i(p, glGetUniformLocation(p, "uJitterOrigin"), s.jitterOrigin.x,
                       s.jitterOrigin.y);
    applyColourSetup(p, c);
    glBindVertexArray(mVao.get());
    glDrawArrays(GL_TRIANGLES, 0, 3);
    glBindVertexArray(0);
    glDisable(GL_BLEND);
    unbindColourSetup();
    gl::check("colour ray casting");
}

}  // namespace voxwall::render
