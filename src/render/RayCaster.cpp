// RayCaster.cpp — one full-screen triangle; the fragment shader does the marching.
#include "RayCaster.h"

#include "Shaders.h"

namespace voxwall::render {

RayCaster::RayCaster() {
    GLuint vao = 0;
    glCreateVertexArrays(1, &vao);
    mVao = gl::VertexArray(vao);
}

void RayCaster::draw(const DrawSetup& s, Framebuffer& target) {
    target.bind();
    glDisable(GL_DEPTH_TEST);
    glDisable(GL_CULL_FACE);
    // The ray composites on its own; the result goes over what the target holds.
    glEnable(GL_BLEND);
    glBlendEquation(GL_FUNC_ADD);
    glBlendFunc(GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
    auto& prog = mPrograms[int(s.mode)];
    if (!prog)
        prog = gl::buildProgram("ray caster", shaders::kFullscreenVertex,
                                shaders::programSource(int(s.mode), shaders::kRaycastFragment));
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

}  // namespace voxwall::render
