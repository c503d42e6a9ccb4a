// EglContext.cpp — headless EGL: device, surfaceless or pbuffer display, GL 4.5 core context.
#include "voxwall/render/gl/EglContext.h"

#include <epoxy/egl.h>
#include <epoxy/gl.h>

#include <cstdlib>
#include <cstring>
#include <map>
#include <mutex>
#include <vector>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "voxwall/core/EnumNames.h"
#include "voxwall/core/Error.h"

namespace voxwall::render {

namespace {
constexpr EnumName<GlPlatform> kPlatforms[] = {{GlPlatform::Auto, "auto"},
                                               {GlPlatform::Device, "device"},
                                               {GlPlatform::Surfaceless, "surfaceless"},
                                               {GlPlatform::Pbuffer, "pbuffer"}};
}  // namespace

std::optional<GlPlatform> parseGlPlatform(std::string_view name) {
    return enumValue(kPlatforms, name);
}

std::string_view glPlatformName(GlPlatform p) {
    return enumName(kPlatforms, p);
}

std::string currentGlRenderer() {
    const auto* s = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
    return s ? s : "?";
}

std::string currentGlVersion() {
    const auto* s = reinterpret_cast<const char*>(glGetString(GL_VERSION));
    return s ? s : "?";
}

namespace {

constexpr EnumName<EGLint> kEglErrors[] = {{EGL_SUCCESS, "EGL_SUCCESS"},
                                           {EGL_NOT_INITIALIZED, "EGL_NOT_INITIALIZED"},
                                           {EGL_BAD_ACCESS, "EGL_BAD_ACCESS"},
                                           {EGL_BAD_ALLOC, "EGL_BAD_ALLOC"},
                                           {EGL_BAD_ATTRIBUTE, "EGL_BAD_ATTRIBUTE"},
                                           {EGL_BAD_CONFIG, "EGL_BAD_CONFIG"},
                                           {EGL_BAD_CONTEXT, "EGL_BAD_CONTEXT"},
                                           {EGL_BAD_CURRENT_SURFACE, "EGL_BAD_CURRENT_SURFACE"},
                                           {EGL_BAD_DISPLAY, "EGL_BAD_DISPLAY"},
                                           {EGL_BAD_MATCH, "EGL_BAD_MATCH"},
                                           {EGL_BAD_NATIVE_PIXMAP, "EGL_BAD_NATIVE_PIXMAP"},
                                           {EGL_BAD_NATIVE_WINDOW, "EGL_BAD_NATIVE_WINDOW"},
                                           {EGL_BAD_PARAMETER, "EGL_BAD_PARAMETER"},
                                           {EGL_BAD_SURFACE, "EGL_BAD_SURFACE"},
                                           {EGL_CONTEXT_LOST, "EGL_CONTEXT_LOST"}};

// EGL hands out one EGLDisplay per platform and native display, and eglTerminate ends every
// context on it: count the contexts of this process on each, terminate with the last.
std::mutex gDisplayMutex;
std::map<EGLDisplay, int> gDisplayUsers;

bool initializeDisplay(EGLDisplay display, EGLint* major, EGLint* minor) {
    std::lock_guard lock(gDisplayMutex);
    if (!eglInitialize(display, major, minor)) return false;
    ++gDisplayUsers[display];
    return true;
}

void terminateDisplay(EGLDisplay display) {
    std::lock_guard lock(gDisplayMutex);
    auto it = gDisplayUsers.find(display);
    if (it != gDisplayUsers.end() && --it->second > 0) return;
    if (it != gDisplayUsers.end()) gDisplayUsers.erase(it);
    eglTerminate(display);
}

struct Attempt {
    std::string failure;  ///< empty on success
};

bool hasClientExtension(const char* name) {
    // Client extensions are queried on EGL_NO_DISPLAY; an EGL 1.4 library returns null.
    const char* ext = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
    if (!ext) return false;
    const size_t n = std::strlen(name);
    for (const char* p = ext; (p = std::strstr(p, name)); p += n)
        if ((p == ext || p[-1] == ' ') && (p[n] == ' ' || p[n] == '\0')) return true;
    return false;
}

}  // namespace

struct EglContext::Impl {
    EGLDisplay display = EGL_NO_DISPLAY;
    EGLContext context = EGL_NO_CONTEXT;
    EGLSurface surface = EGL_NO_SURFACE;
    GlPlatform platform = GlPlatform::Auto;
    std::string deviceName;

    void release() {
        if (display == EGL_NO_DISPLAY) return;
        eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
        if (surface != EGL_NO_SURFACE) eglDestroySurface(display, surface);
        if (context != EGL_NO_CONTEXT) eglDestroyContext(display, context);
        terminateDisplay(display);
        display = EGL_NO_DISPLAY;
        context = EGL_NO_CONTEXT;
        surface = EGL_NO_SURFACE;
    }

    std::string eglFailure(const char* what) const {
        return fmt::format("{} failed ({})", what,
                           enumName(kEglErrors, eglGetError(), "unknown EGL error"));
    }

    /// Initializes `display` and creates a current 4.5 core context; a message on failure.
    std::string finish(bool needPbuffer) {
        EGLint major = 0, minor = 0;
        if (!initializeDisplay(display, &major, &minor)) {
            std::string f = eglFailure("eglInitialize");
            display = EGL_NO_DISPLAY;
            return f;
        }
        if (!eglBindAPI(EGL_OPENGL_API)) {
            std::string f = eglFailure("eglBindAPI(EGL_OPENGL_API)");
            release();
            return f;
        }
        const EGLint configAttribs[] = {EGL_SURFACE_TYPE,
                                        needPbuffer ? EGL_PBUFFER_BIT : 0,
                                        EGL_RENDERABLE_TYPE,
                                        EGL_OPENGL_BIT,
                                        EGL_RED_SIZE,
                                        8,
                                        EGL_GREEN_SIZE,
                                        8,
                                        EGL_BLUE_SIZE,
                                        8,
                                        EGL_NONE};
        EGLConfig config = nullptr;
        EGLint count = 0;
        if (!eglChooseConfig(display, configAttribs, &config, 1, &count) || count < 1) {
            std::string f = count < 1 && eglGetError() == EGL_SUCCESS
                                ? std::string("no EGL config with OpenGL and 8-bit RGB")
                                : eglFailure("eglChooseConfig");
            release();
            return f;
        }
        const EGLint contextAttribs[] = {EGL_CONTEXT_MAJOR_VERSION,
                                         4,
                                         EGL_CONTEXT_MINOR_VERSION,
                                         5,
                                         EGL_CONTEXT_OPENGL_PROFILE_MASK,
                                         EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                                         EGL_NONE};
        context = eglCreateContext(display, config, EGL_NO_CONTEXT, contextAttribs);
        if (context == EGL_NO_CONTEXT) {
            std::string f = eglFailure("eglCreateContext(OpenGL 4.5 core)");
            release();
            return f;
        }
        if (needPbuffer) {
            const EGLint pbufferAttribs[] = {EGL_WIDTH, 1, EGL_HEIGHT, 1, EGL_NONE};
            surface = eglCreatePbufferSurface(display, config, pbufferAttribs);
            if (surface == EGL_NO_SURFACE) {
                std::string f = eglFailure("eglCreatePbufferSurface");
                release();
                return f;
            }
        }
        if (!eglMakeCurrent(display, surface, surface, context)) {
            std::string f = eglFailure("eglMakeCurrent");
            release();
            return f;
        }
        if (epoxy_gl_version() < 45) {
            std::string f = fmt::format("context is OpenGL {}.{}, not 4.5", epoxy_gl_version() / 10,
                                        epoxy_gl_version() % 10);
            release();
            return f;
        }
        return {};
    }

    std::string tryDevice() {
        if (!hasClientExtension("EGL_EXT_platform_device") ||
            !hasClientExtension("EGL_EXT_device_enumeration"))
            return "EGL_EXT_platform_device / EGL_EXT_device_enumeration not supported";
        EGLint count = 0;
        if (!eglQueryDevicesEXT(0, nullptr, &count) || count == 0) return "no EGL devices";
        std::vector<EGLDeviceEXT> devices(static_cast<size_t>(count));
        eglQueryDevicesEXT(count, devices.data(), &count);
        std::string failures;
        // Hardware devices first: Mesa also lists a software device, which the surfaceless
        // platform reaches just as well.
        for (int pass = 0; pass < 2; ++pass) {
            for (EGLDeviceEXT dev : devices) {
                const char* ext = eglQueryDeviceStringEXT(dev, EGL_EXTENSIONS);
                const bool software = ext && std::strstr(ext, "EGL_MESA_device_software");
                if (software != (pass == 1)) continue;
                if (software && platform == GlPlatform::Auto) continue;
                display = eglGetPlatformDisplayEXT(EGL_PLATFORM_DEVICE_EXT, dev, nullptr);
                if (display == EGL_NO_DISPLAY) {
                    failures += eglFailure("eglGetPlatformDisplayEXT(device)") + "; ";
                    continue;
                }
                std::string f = finish(false);
                if (f.empty()) {
                    const char* drm = ext && std::strstr(ext, "EGL_EXT_device_drm")
                                          ? eglQueryDeviceStringEXT(dev, EGL_DRM_DEVICE_FILE_EXT)
                                          : nullptr;
                    deviceName = drm ? drm : (software ? "software" : "device");
                    return {};
                }
                failures += f + "; ";
            }
        }
        return failures.empty() ? "no hardware EGL device"
                                : failures.substr(0, failures.size() - 2);
    }

    std::string trySurfaceless() {
        if (!hasClientExtension("EGL_MESA_platform_surfaceless"))
            return "EGL_MESA_platform_surfaceless not supported";
        display =
            eglGetPlatformDisplayEXT(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
        if (display == EGL_NO_DISPLAY) return eglFailure("eglGetPlatformDisplayEXT(surfaceless)");
        return finish(false);
    }

    std::string tryPbuffer() {
        display = eglGetDisplay(EGL_DEFAULT_DISPLAY);
        if (display == EGL_NO_DISPLAY) return eglFailure("eglGetDisplay(EGL_DEFAULT_DISPLAY)");
        return finish(true);
    }
};

EglContext::EglContext(GlPlatform platform) : mImpl(std::make_unique<Impl>()) {
    if (platform == GlPlatform::Auto) {
        if (const char* env = std::getenv("VOXWALL_GL_PLATFORM"); env && *env) {
            auto p = parseGlPlatform(env);
            if (!p)
                throw ValueError(fmt::format(
                    "VOXWALL_GL_PLATFORM='{}': expected auto, device, surfaceless or pbuffer",
                    env));
            platform = *p;
        }
    }
    mImpl->platform = platform;
    std::vector<GlPlatform> order;
    if (platform == GlPlatform::Auto)
        order = {GlPlatform::Device, GlPlatform::Surfaceless, GlPlatform::Pbuffer};
    else
        order = {platform};
    std::string failures;
    for (GlPlatform p : order) {
        std::string f = p == GlPlatform::Device        ? mImpl->tryDevice()
                        : p == GlPlatform::Surfaceless ? mImpl->trySurfaceless()
                                                       : mImpl->tryPbuffer();
        if (f.empty()) {
            mImpl->platform = p;
            spdlog::debug("EGL context: {}", description());
            return;
        }
        spdlog::debug("EGL {}: {}", glPlatformName(p), f);
        failures += fmt::format("{}{}: {}", failures.empty() ? "" : "; ", glPlatformName(p), f);
    }
    throw RuntimeError(
        fmt::format("cannot create an OpenGL 4.5 core context through EGL ({})", failures));
}

EglContext::~EglContext() {
    mImpl->release();
}

void EglContext::makeCurrent() {
    if (!eglMakeCurrent(mImpl->display, mImpl->surface, mImpl->surface, mImpl->context))
        throw RuntimeError(mImpl->eglFailure("eglMakeCurrent"));
}

GlPlatform EglContext::platform() const {
    return mImpl->platform;
}

std::string EglContext::description() const {
    std::string where(glPlatformName(mImpl->platform));
    if (!mImpl->deviceName.empty()) where += " " + mImpl->deviceName;
    return fmt::format("EGL {}: {}, {}", where, currentGlRenderer(), currentGlVersion());
}

}  // namespace voxwall::render
