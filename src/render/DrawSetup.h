// DrawSetup.h (private) — everything one tile draw needs, computed once by VolumeRenderer and
// shared by TextureSlicer and RayCaster so that both sample the same planes.
#pragma once

#include <epoxy/gl.h>

#include <glm/glm.hpp>

#include "voxwall/render/RenderParams.h"

namespace voxwall::render {

struct DrawSetup {
    glm::dmat4 objectToClip{1.0}, clipToObject{1.0};
    glm::dvec3 texScale{1.0}, texOffset{0.0}, texelSize{0.0};
    glm::dvec3 boxMin{0.0}, boxMax{1.0};
    glm::dvec3 worldScale{1.0};
    glm::dvec3 planeNormal{0, 0, 1};
    double planeC0 = 0, planeDc = 1;
    glm::dvec4 eye{0, 0, 1, 0};
    glm::dvec2 window{1, 0};
    double opacityUnit = 1.0 / 256;
    Mode mode = Mode::Composite;
    double iso = 0.5;
    glm::dvec3 isoColor{1.0};
    glm::dvec3 gridScale{1.0};
    glm::ivec3 gridSize{1};
    bool skip = false;
    double opaque = 2.0;
    double lutStep = 0;  ///< > 0: lutTex holds alpha corrected for this step (orthographic)
    GLuint volumeTex = 0, lutTex = 0, occupancyTex = 0;
    int width = 1, height = 1;
};

/// Sets the kCommon uniforms of `program` and binds the textures to units 0..2.
void applyDrawSetup(GLuint program, const DrawSetup& s);

}  // namespace voxwall::render
