// DrawSetup.h (private) — everything one GL tile draw needs: the Sampling plan that VolumeRenderer
// computes once, shared by TextureSlicer and RayCaster so that both sample the same planes, and
// the textures it is drawn from.
#pragma once

#include <epoxy/gl.h>

#include <glm/glm.hpp>

#include "voxwall/render/Sampling.h"

namespace voxwall::render {

/// The backend-independent plan (Sampling.h) and the GL objects it is drawn from.
struct DrawSetup : Sampling {
    GLuint volumeTex = 0, lutTex = 0, occupancyTex = 0;
};

/// Sets the kCommon uniforms of `program` and binds the textures to units 0..2.
void applyDrawSetup(GLuint program, const DrawSetup& s);

}  // namespace voxwall::render
