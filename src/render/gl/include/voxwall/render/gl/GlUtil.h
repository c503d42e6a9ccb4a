// voxwall/render/gl/GlUtil.h — small RAII owners for GL objects, shader program building,
// error checks (the GL backend's, and the display code's that draws pictures in windows).
#pragma once

#include <epoxy/gl.h>

#include <string>
#include <utility>

#include <glm/glm.hpp>

namespace voxwall::render::gl {

/// Owns one GL object name; Delete is called with the name when it is non-zero.
template <void (*Delete)(GLuint)>
class Handle {
  public:
    Handle() = default;
    explicit Handle(GLuint id) : mId(id) {}
    ~Handle() { reset(); }
    Handle(Handle&& o) noexcept : mId(std::exchange(o.mId, 0)) {}
    Handle& operator=(Handle&& o) noexcept {
        if (this != &o) {
            reset();
            mId = std::exchange(o.mId, 0);
        }
        return *this;
    }
    Handle(const Handle&) = delete;
    Handle& operator=(const Handle&) = delete;
    GLuint get() const { return mId; }
    explicit operator bool() const { return mId != 0; }
    void reset() {
        if (mId) Delete(mId);
        mId = 0;
    }

  private:
    GLuint mId = 0;
};

void deleteTexture(GLuint id);
void deleteBuffer(GLuint id);
void deleteFramebuffer(GLuint id);
void deleteVertexArray(GLuint id);
void deleteProgram(GLuint id);

using Texture = Handle<deleteTexture>;
using Buffer = Handle<deleteBuffer>;
using Framebuffer = Handle<deleteFramebuffer>;
using VertexArray = Handle<deleteVertexArray>;
using Program = Handle<deleteProgram>;

Texture createTexture(GLenum target);

/// Compiles and links; RuntimeError with the driver's log (and `name`) on failure.
Program buildProgram(const std::string& name, const std::string& vertex,
                     const std::string& fragment);

/// Throws RuntimeError("what: GL_OUT_OF_MEMORY") if glGetError reports anything.
void check(const char* what);

inline void setUniform(GLuint prog, const char* name, float v) {
    glProgramUniform1f(prog, glGetUniformLocation(prog, name), v);
}
inline void setUniform(GLuint prog, const char* name, int v) {
    glProgramUniform1i(prog, glGetUniformLocation(prog, name), v);
}
inline void setUniform(GLuint prog, const char* name, const glm::vec2& v) {
    glProgramUniform2f(prog, glGetUniformLocation(prog, name), v.x, v.y);
}
inline void setUniform(GLuint prog, const char* name, const glm::vec3& v) {
    glProgramUniform3f(prog, glGetUniformLocation(prog, name), v.x, v.y, v.z);
}
inline void setUniform(GLuint prog, const char* name, const glm::vec4& v) {
    glProgramUniform4f(prog, glGetUniformLocation(prog, name), v.x, v.y, v.z, v.w);
}
inline void setUniform(GLuint prog, const char* name, const glm::ivec3& v) {
    glProgramUniform3i(prog, glGetUniformLocation(prog, name), v.x, v.y, v.z);
}
inline void setUniform(GLuint prog, const char* name, const glm::mat4& m) {
    glProgramUniformMatrix4fv(prog, glGetUniformLocation(prog, name), 1, GL_FALSE, &m[0][0]);
}

}  // namespace voxwall::render::gl
