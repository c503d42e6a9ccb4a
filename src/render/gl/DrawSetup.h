// DrawSetup.h (private) — everything one GL tile draw needs: the Sampling plan that VolumeRenderer
// computes once, shared by TextureSlicer and RayCaster so that both sample the same planes, and
// the textures it is drawn from.
#pragma once

#include <epoxy/gl.h>

#include <vector>

#include <glm/glm.hpp>

#include "voxwall/render/Sampling.h"

namespace voxwall::render {

/// The backend-independent plan (Sampling.h) and the GL objects it is drawn from.
struct DrawSetup : Sampling {
    GLuint volumeTex = 0, lutTex = 0, occupancyTex = 0;
};

/// What the colour ray caster (Shaders.h kRaycastColourFragment) adds to a DrawSetup.
struct ColourSetup {
    int interp = 0;                     ///< 0 rgb, 1 rgba, 2 multichannel
    GLuint groups[4] = {0, 0, 0, 0};    ///< the volume's textures, channels 4g .. 4g + 3
    GLuint channelLuts = 0;             ///< GL_TEXTURE_1D_ARRAY, layer c: channel c
    glm::vec2 colourWindow{1, 0};       ///< rgb / rgba: colour = v * x + y
    std::vector<int> list;              ///< multichannel: the channels drawn
    std::vector<glm::vec2> windows;     ///< per channel: u = v * x + y
    std::vector<float> isos;            ///< per channel, v units
    std::vector<glm::vec3> isoColours;  ///< per channel
    int blend = 0;                      ///< 0 additive, 1 max
};

/// Sets the kCommon uniforms of `program` and binds the textures to units 0..2.
void applyDrawSetup(GLuint program, const DrawSetup& s);

/// Sets the kColourCommon uniforms of `program` and binds the channel textures to units 4..6 and
/// the channel tables to unit 7 (unit 3 is the slicer's scratch pictures); unbindColourSetup()
/// releases them.
void applyColourSetup(GLuint program, const ColourSetup& c);
void unbindColourSetup();

}  // namespace voxwall::render
