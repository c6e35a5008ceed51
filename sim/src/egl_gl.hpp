// The EGL and OpenGL pieces of the offscreen renderer (egl_renderer.cpp): RAII owners of the EGL
// display and context and of GL names, the headless context (the EGL device platform, then Mesa
// surfaceless), and the renderer's shader programs. Private to the sim library.
#pragma once

#define GL_GLEXT_PROTOTYPES
#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GL/glcorearb.h>

#include <opencv2/core.hpp>
#include <string>
#include <utility>

namespace siftservo::sim::gl {

std::string egl_error_text();

/// An initialised EGL display and a current-able context on it.
class EglContext {
 public:
  EglContext() = default;
  EglContext(EGLDisplay display, EGLContext context) : display_(display), context_(context) {}
  EglContext(const EglContext&) = delete;
  EglContext& operator=(const EglContext&) = delete;
  EglContext(EglContext&& other) noexcept { *this = std::move(other); }
  EglContext& operator=(EglContext&& other) noexcept {
    std::swap(display_, other.display_);
    std::swap(context_, other.context_);
    return *this;
  }
  ~EglContext();
  /// Throws RenderContextError when the context cannot be made current.
  void make_current() const;
  [[nodiscard]] bool valid() const { return context_ != EGL_NO_CONTEXT; }

 private:
  EGLDisplay display_ = EGL_NO_DISPLAY;
  EGLContext context_ = EGL_NO_CONTEXT;
};

/// A GL name with its delete function.
template <void (*Delete)(GLuint)>
class GlName {
 public:
  GlName() = default;
  explicit GlName(GLuint name) : name_(name) {}
  GlName(const GlName&) = delete;
  GlName& operator=(const GlName&) = delete;
  GlName(GlName&& other) noexcept : name_(std::exchange(other.name_, 0)) {}
  GlName& operator=(GlName&& other) noexcept {
    std::swap(name_, other.name_);
    return *this;
  }
  ~GlName() {
    if (name_ != 0) Delete(name_);
  }
  [[nodiscard]] GLuint get() const { return name_; }

 private:
  GLuint name_ = 0;
};

inline void delete_buffer(GLuint n) { glDeleteBuffers(1, &n); }
inline void delete_vertex_array(GLuint n) { glDeleteVertexArrays(1, &n); }
inline void delete_texture(GLuint n) { glDeleteTextures(1, &n); }
inline void delete_framebuffer(GLuint n) { glDeleteFramebuffers(1, &n); }
inline void delete_renderbuffer(GLuint n) { glDeleteRenderbuffers(1, &n); }
inline void delete_program(GLuint n) { glDeleteProgram(n); }
inline void delete_shader(GLuint n) { glDeleteShader(n); }

using GlBuffer = GlName<delete_buffer>;
using GlVertexArray = GlName<delete_vertex_array>;
using GlTexture = GlName<delete_texture>;
using GlFramebuffer = GlName<delete_framebuffer>;
using GlRenderbuffer = GlName<delete_renderbuffer>;
using GlProgram = GlName<delete_program>;
using GlShader = GlName<delete_shader>;

inline GLuint gen_buffer() {
  GLuint n = 0;
  glGenBuffers(1, &n);
  return n;
}
inline GLuint gen_vertex_array() {
  GLuint n = 0;
  glGenVertexArrays(1, &n);
  return n;
}
inline GLuint gen_texture() {
  GLuint n = 0;
  glGenTextures(1, &n);
  return n;
}

/// EGL device platform first (a GPU, or Mesa's software device), Mesa surfaceless second; the
/// platform used in `platform`. Throws RenderContextError naming what each platform said.
EglContext create_headless_context(std::string& platform);

/// The renderer's shaders: textured, lit meshes with light 0's shadow map; the shadow pass; the
/// background image.
extern const char* const kMeshVertexShader;
extern const char* const kMeshFragmentShader;
extern const char* const kShadowVertexShader;
extern const char* const kShadowFragmentShader;
extern const char* const kBackgroundVertexShader;
extern const char* const kBackgroundFragmentShader;

/// Compiles and links a program; throws RenderContextError with the driver's log.
GlProgram link_program(const char* vertex, const char* fragment);

/// Uploads an 8-bit BGR image as a mipmapped texture (row 0 at t = 0). Stored as RGBA8, the
/// native texel layout of llvmpipe and GPUs.
GlTexture upload_texture(const cv::Mat& image, GLint wrap);

}  // namespace siftservo::sim::gl
