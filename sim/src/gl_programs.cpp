// The offscreen renderer's shader programs and texture upload.
#include <array>
#include <string>

#include "egl_gl.hpp"
#include "siftservo/sim/renderer.hpp"

namespace siftservo::sim::gl {

// ---------------------------------------------------------------------------------------------
// Shaders.

const char* const kMeshVertexShader = R"(#version 330 core
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec2 a_uv;
uniform mat4 u_clip_from_model;
uniform mat4 u_world_from_model;
uniform mat3 u_normal_to_world;
out vec3 v_position_W;
out vec3 v_normal_W;
out vec2 v_uv;
void main() {
  v_position_W = (u_world_from_model * vec4(a_position, 1.0)).xyz;
  v_normal_W = u_normal_to_world * a_normal;
  v_uv = a_uv;
  gl_Position = u_clip_from_model * vec4(a_position, 1.0);
}
)";

const char* const kMeshFragmentShader = R"(#version 330 core
in vec3 v_position_W;
in vec3 v_normal_W;
in vec2 v_uv;
uniform sampler2D u_texture;
uniform int u_has_texture;
uniform int u_unlit;
uniform vec3 u_diffuse;
uniform vec3 u_specular;
uniform float u_shininess;
uniform vec3 u_ambient;
uniform vec3 u_camera_W;
uniform int u_light_count;
uniform vec3 u_light_direction_W[8];
uniform vec3 u_light_colour[8];
uniform int u_shadows;
uniform mat4 u_light_clip_from_world;
uniform sampler2DShadow u_shadow_map;
out vec4 frag_colour;
// Fraction of light 0 reaching this point: 3x3 percentage-closer filtering of the shadow map.
float light0_visibility() {
  if (u_shadows == 0) return 1.0;
  vec4 p = u_light_clip_from_world * vec4(v_position_W, 1.0);
  vec3 q = p.xyz / p.w * 0.5 + 0.5;
  if (q.x < 0.0 || q.x > 1.0 || q.y < 0.0 || q.y > 1.0 || q.z > 1.0) return 1.0;
  vec2 texel = 1.0 / vec2(textureSize(u_shadow_map, 0));
  float sum = 0.0;
  for (int dx = -1; dx <= 1; ++dx)
    for (int dy = -1; dy <= 1; ++dy)
      sum += texture(u_shadow_map, vec3(q.xy + vec2(dx, dy) * texel, q.z - 0.0008));
  return sum / 9.0;
}
void main() {
  vec3 albedo = u_diffuse;
  if (u_has_texture != 0) albedo *= texture(u_texture, v_uv).rgb;
  if (u_unlit != 0) { frag_colour = vec4(albedo, 1.0); return; }
  vec3 n = normalize(v_normal_W);
  vec3 v = normalize(u_camera_W - v_position_W);
  if (dot(n, v) < 0.0) n = -n;  // two-sided lighting
  vec3 colour = u_ambient * albedo;
  float visibility = light0_visibility();
  for (int i = 0; i < u_light_count; ++i) {
    vec3 l = -normalize(u_light_direction_W[i]);
    float n_dot_l = max(dot(n, l), 0.0);
    vec3 light = u_light_colour[i] * (i == 0 ? visibility : 1.0);
    colour += albedo * light * n_dot_l;
    if (n_dot_l > 0.0) {
      vec3 h = normalize(l + v);
      colour += u_specular * light * pow(max(dot(n, h), 0.0), u_shininess);
    }
  }
  frag_colour = vec4(colour, 1.0);
}
)";

const char* const kShadowVertexShader = R"(#version 330 core
layout(location = 0) in vec3 a_position;
uniform mat4 u_clip_from_model;
void main() { gl_Position = u_clip_from_model * vec4(a_position, 1.0); }
)";

const char* const kShadowFragmentShader = R"(#version 330 core
void main() {}
)";

const char* const kBackgroundVertexShader = R"(#version 330 core
out vec2 v_uv;
void main() {
  // One triangle covering the screen; uv (0,0) at the top-left of the image.
  vec2 p = vec2((gl_VertexID == 1) ? 3.0 : -1.0, (gl_VertexID == 2) ? 3.0 : -1.0);
  v_uv = vec2(0.5 * (p.x + 1.0), 1.0 - 0.5 * (p.y + 1.0));
  gl_Position = vec4(p, 0.0, 1.0);
}
)";

const char* const kBackgroundFragmentShader = R"(#version 330 core
in vec2 v_uv;
uniform sampler2D u_texture;
out vec4 frag_colour;
void main() { frag_colour = vec4(texture(u_texture, v_uv).rgb, 1.0); }
)";

namespace {

GlShader compile_shader(GLenum type, const char* source) {
  GlShader shader(glCreateShader(type));
  glShaderSource(shader.get(), 1, &source, nullptr);
  glCompileShader(shader.get());
  GLint ok = 0;
  glGetShaderiv(shader.get(), GL_COMPILE_STATUS, &ok);
  if (ok == 0) {
    std::array<char, 4096> log{};
    glGetShaderInfoLog(shader.get(), static_cast<GLsizei>(log.size()), nullptr, log.data());
    throw RenderContextError(std::string("GL: shader compilation failed: ") + log.data());
  }
  return shader;
}

}  // namespace

GlProgram link_program(const char* vertex, const char* fragment) {
  GlShader vs = compile_shader(GL_VERTEX_SHADER, vertex);
  GlShader fs = compile_shader(GL_FRAGMENT_SHADER, fragment);
  GlProgram program(glCreateProgram());
  glAttachShader(program.get(), vs.get());
  glAttachShader(program.get(), fs.get());
  glLinkProgram(program.get());
  GLint ok = 0;
  glGetProgramiv(program.get(), GL_LINK_STATUS, &ok);
  if (ok == 0) {
    std::array<char, 4096> log{};
    glGetProgramInfoLog(program.get(), static_cast<GLsizei>(log.size()), nullptr, log.data());
    throw RenderContextError(std::string("GL: program link failed: ") + log.data());
  }
  return program;
}

GlTexture upload_texture(const cv::Mat& image, GLint wrap) {
  cv::Mat bgr = image.isContinuous() ? image : image.clone();
  GlTexture texture(gen_texture());
  glBindTexture(GL_TEXTURE_2D, texture.get());
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, bgr.cols, bgr.rows, 0, GL_BGR, GL_UNSIGNED_BYTE, bgr.data);
  glGenerateMipmap(GL_TEXTURE_2D);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, wrap);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, wrap);
  return texture;
}

}  // namespace siftservo::sim::gl
