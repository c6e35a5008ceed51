// The headless EGL context of the offscreen renderer: the device platform, then Mesa surfaceless.
#include <array>
#include <map>
#include <mutex>
#include <sstream>

#include "egl_gl.hpp"
#include "siftservo/sim/renderer.hpp"

namespace siftservo::sim::gl {

namespace {

/// EGL returns the same display for the same platform and device: several renderers share it, so
/// it is initialised once and terminated when the last user goes.
std::mutex display_mutex;
std::map<EGLDisplay, int> display_users;

bool acquire_display(EGLDisplay display) {
  std::lock_guard<std::mutex> lock(display_mutex);
  int& users = display_users[display];
  if (users == 0) {
    EGLint major = 0;
    EGLint minor = 0;
    if (eglInitialize(display, &major, &minor) != EGL_TRUE) {
      display_users.erase(display);
      return false;
    }
  }
  ++users;
  return true;
}

void release_display(EGLDisplay display) {
  std::lock_guard<std::mutex> lock(display_mutex);
  auto it = display_users.find(display);
  if (it == display_users.end()) return;
  if (--it->second == 0) {
    eglTerminate(display);
    display_users.erase(it);
  }
}

}  // namespace

EglContext::~EglContext() {
  if (display_ == EGL_NO_DISPLAY) return;
  if (context_ != EGL_NO_CONTEXT) {
    if (eglGetCurrentContext() == context_) eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    eglDestroyContext(display_, context_);
  }
  release_display(display_);
}

void EglContext::make_current() const {
  if (eglGetCurrentContext() != context_ &&
      eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_) != EGL_TRUE)
    throw RenderContextError("EGL: eglMakeCurrent failed (" + egl_error_text() + ")");
}

// ---------------------------------------------------------------------------------------------
// Context creation.

std::string egl_error_text() {
  std::ostringstream os;
  os << "EGL error 0x" << std::hex << eglGetError();
  return os.str();
}

namespace {

/// Initialises a display and makes a core-profile context; empty on failure, reason in `why`.
EglContext make_context(EGLDisplay display, std::string& why) {
  if (display == EGL_NO_DISPLAY) {
    why = "no display";
    return {};
  }
  if (!acquire_display(display)) {
    why = "eglInitialize failed (" + egl_error_text() + ")";
    return {};
  }
  if (eglBindAPI(EGL_OPENGL_API) != EGL_TRUE) {
    why = "eglBindAPI(EGL_OPENGL_API) failed (" + egl_error_text() + ")";
    release_display(display);
    return {};
  }
  // Offscreen only: no window or pbuffer surface is needed, the renderer draws into an FBO.
  const EGLint config_attribs[] = {EGL_SURFACE_TYPE, 0, EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
  EGLConfig config = nullptr;
  EGLint count = 0;
  if (eglChooseConfig(display, config_attribs, &config, 1, &count) != EGL_TRUE || count < 1) {
    why = "no EGL config with OpenGL support (" + egl_error_text() + ")";
    release_display(display);
    return {};
  }
  const EGLint context_attribs[] = {
      EGL_CONTEXT_MAJOR_VERSION,           3,       EGL_CONTEXT_MINOR_VERSION, 3, EGL_CONTEXT_OPENGL_PROFILE_MASK,
      EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE};
  EGLContext context = eglCreateContext(display, config, EGL_NO_CONTEXT, context_attribs);
  if (context == EGL_NO_CONTEXT) {
    why = "eglCreateContext (OpenGL 3.3 core) failed (" + egl_error_text() + ")";
    release_display(display);
    return {};
  }
  EglContext owned(display, context);
  if (eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, context) != EGL_TRUE) {
    why = "eglMakeCurrent without surface failed (" + egl_error_text() + ")";
    return {};
  }
  return owned;
}

}  // namespace

EglContext create_headless_context(std::string& platform) {
  std::string report;
  auto get_platform_display =
      reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
  auto query_devices = reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
  if (get_platform_display == nullptr) {
    throw RenderContextError(
        "EGL: eglGetPlatformDisplayEXT is not available (EGL_EXT_platform_base missing); "
        "neither the device nor the surfaceless platform can be used");
  }
  // 1. Device platform.
  if (query_devices != nullptr) {
    std::array<EGLDeviceEXT, 16> devices{};
    EGLint count = 0;
    if (query_devices(static_cast<EGLint>(devices.size()), devices.data(), &count) == EGL_TRUE && count > 0) {
      for (EGLint i = 0; i < count; ++i) {
        std::string why;
        EGLDisplay display = get_platform_display(EGL_PLATFORM_DEVICE_EXT, devices[i], nullptr);
        EglContext context = make_context(display, why);
        if (context.valid()) {
          platform = "EGL device " + std::to_string(i);
          return context;
        }
        report += "device " + std::to_string(i) + ": " + why + "; ";
      }
    } else {
      report += "device platform: no EGL devices (" + egl_error_text() + "); ";
    }
  } else {
    report += "device platform: eglQueryDevicesEXT not available; ";
  }
  // 2. Mesa surfaceless platform.
  {
    std::string why;
    EGLDisplay display = get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    EglContext context = make_context(display, why);
    if (context.valid()) {
      platform = "EGL surfaceless";
      return context;
    }
    report += "surfaceless platform: " + why;
  }
  throw RenderContextError("EGL: no headless OpenGL context could be made: " + report);
}

}  // namespace siftservo::sim::gl
