// GlUtil.cpp — GL object deleters, program building and error checks.
#include "voxwall/render/gl/GlUtil.h"

#include <fmt/format.h>

#include "voxwall/core/EnumNames.h"
#include "voxwall/core/Error.h"

namespace voxwall::render::gl {

void deleteTexture(GLuint id) {
    glDeleteTextures(1, &id);
}
void deleteBuffer(GLuint id) {
    glDeleteBuffers(1, &id);
}
void deleteFramebuffer(GLuint id) {
    glDeleteFramebuffers(1, &id);
}
void deleteVertexArray(GLuint id) {
    glDeleteVertexArrays(1, &id);
}
void deleteProgram(GLuint id) {
    glDeleteProgram(id);
}

Texture createTexture(GLenum target) {
    GLuint id = 0;
    glCreateTextures(target, 1, &id);
    return Texture(id);
}

namespace {

constexpr EnumName<GLenum> kGlErrors[] = {
    {GL_INVALID_ENUM, "GL_INVALID_ENUM"},
    {GL_INVALID_VALUE, "GL_INVALID_VALUE"},
    {GL_INVALID_OPERATION, "GL_INVALID_OPERATION"},
    {GL_INVALID_FRAMEBUFFER_OPERATION, "GL_INVALID_FRAMEBUFFER_OPERATION"},
    {GL_OUT_OF_MEMORY, "GL_OUT_OF_MEMORY"}};

GLuint compile(const std::string& name, GLenum type, const std::string& source) {
    GLuint s = glCreateShader(type);
    const char* src = source.c_str();
    glShaderSource(s, 1, &src, nullptr);
    glCompileShader(s);
    GLint ok = 0;
    glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
    if (!ok) {
        GLint len = 0;
        glGetShaderiv(s, GL_INFO_LOG_LENGTH, &len);
        std::string log(size_t(std::max(len, 1)), '\0');
        glGetShaderInfoLog(s, len, nullptr, log.data());
        glDeleteShader(s);
        throw RuntimeError(fmt::format("{} {} shader does not compile: {}", name,
                                       type == GL_VERTEX_SHADER ? "vertex" : "fragment", log));
    }
    return s;
}

}  // namespace

Program buildProgram(const std::string& name, const std::string& vertex,
                     const std::string& fragment) {
    GLuint vs = compile(name, GL_VERTEX_SHADER, vertex);
    GLuint fs = 0;
    try {
        fs = compile(name, GL_FRAGMENT_SHADER, fragment);
    } catch (...) {
        glDeleteShader(vs);
        throw;
    }
    Program prog(glCreateProgram());
    glAttachShader(prog.get(), vs);
    glAttachShader(prog.get(), fs);
    glLinkProgram(prog.get());
    glDeleteShader(vs);
    glDeleteShader(fs);
    GLint ok = 0;
    glGetProgramiv(prog.get(), GL_LINK_STATUS, &ok);
    if (!ok) {
        GLint len = 0;
        glGetProgramiv(prog.get(), GL_INFO_LOG_LENGTH, &len);
        std::string log(size_t(std::max(len, 1)), '\0');
        glGetProgramInfoLog(prog.get(), len, nullptr, log.data());
        throw RuntimeError(fmt::format("{} program does not link: {}", name, log));
    }
    return prog;
}

void check(const char* what) {
    GLenum e = glGetError();
    if (e == GL_NO_ERROR) return;
    while (glGetError() != GL_NO_ERROR) {
    }
    throw RuntimeError(
        fmt::format("OpenGL error in {}: {}", what, enumName(kGlErrors, e, "unknown GL error")));
}

}  // namespace voxwall::render::gl
