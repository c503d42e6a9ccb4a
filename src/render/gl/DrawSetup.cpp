// DrawSetup.cpp — uniforms shared by both methods.
#include "DrawSetup.h"

#include "voxwall/render/gl/GlUtil.h"

namespace voxwall::render {

void applyDrawSetup(GLuint p, const DrawSetup& s) {
    using gl::setUniform;
    setUniform(p, "uObjectToClip", glm::mat4(s.objectToClip));
    setUniform(p, "uClipToObject", glm::mat4(s.clipToObject));
    setUniform(p, "uTexScale", glm::vec3(s.texScale));
    setUniform(p, "uTexOffset", glm::vec3(s.texOffset));
    setUniform(p, "uTexelSize", glm::vec3(s.texelSize));
    setUniform(p, "uBoxMin", glm::vec3(s.boxMin));
    setUniform(p, "uBoxMax", glm::vec3(s.boxMax));
    setUniform(p, "uWorldScale", glm::vec3(s.worldScale));
    setUniform(p, "uPlaneNormal", glm::vec3(s.planeNormal));
    setUniform(p, "uPlaneC0", float(s.planeC0));
    setUniform(p, "uPlaneDc", float(s.planeDc));
    setUniform(p, "uEye", glm::vec4(s.eye));
    setUniform(p, "uWindow", glm::vec2(s.window));
    setUniform(p, "uOpacityUnit", float(s.opacityUnit));
    setUniform(p, "uLutStep", float(s.lutStep));
    setUniform(p, "uIso", float(s.iso));
    setUniform(p, "uIsoColor", glm::vec3(s.isoColor));
    setUniform(p, "uGridScale", glm::vec3(s.gridScale));
    setUniform(p, "uGridSize", s.gridSize);
    setUniform(p, "uSkip", s.skip ? 1 : 0);
    setUniform(p, "uOpaque", float(s.opaque));
    setUniform(p, "uVolume", 0);
    setUniform(p, "uLut", 1);
    setUniform(p, "uOccupancy", 2);
    glBindTextureUnit(0, s.volumeTex);
    glBindTextureUnit(1, s.lutTex);
    glBindTextureUnit(2, s.occupancyTex);
}

void applyColourSetup(GLuint p, const ColourSetup& c) {
    using gl::setUniform;
    setUniform(p, "uColourWindow", c.colourWindow);
    setUniform(p, "uBlend", c.blend);
    setUniform(p, "uChCount", int(c.list.size()));
    const char* names[] = {"uVolume1", "uVolume2", "uVolume3"};
    for (int g = 1; g < 4; ++g) {
        setUniform(p, names[g - 1], 3 + g);
        glBindTextureUnit(GLuint(3 + g), c.groups[g]);
    }
    setUniform(p, "uChLut", 7);
    glBindTextureUnit(7, c.channelLuts);
    if (!c.list.empty())
        glProgramUniform1iv(p, glGetUniformLocation(p, "uChList"), GLsizei(c.list.size()),
                            c.list.data());
    if (!c.windows.empty()) {
        const auto n = GLsizei(c.windows.size());
        glProgramUniform2fv(p, glGetUniformLocation(p, "uChWindow"), n, &c.windows[0].x);
        glProgramUniform1fv(p, glGetUniformLocation(p, "uChIso"), n, c.isos.data());
        glProgramUniform3fv(p, glGetUniformLocation(p, "uChIsoColor"), n, &c.isoColours[0].x);
    }
}

void unbindColourSetup() {
    for (int g = 1; g < 4; ++g) glBindTextureUnit(GLuint(3 + g), 0);
    glBindTextureUnit(7, 0);
}

}  // namespace voxwall::render
