// EglRenderer: headless OpenGL through EGL (the context: egl_context.cpp; the shader programs:
// gl_programs.cpp).
#include <array>
#include <map>
#include <opencv2/core.hpp>
#include <sstream>
#include <unordered_map>
#include <utility>

#include "egl_gl.hpp"
#include "siftservo/sim/renderer.hpp"

namespace siftservo::sim {

namespace {

using namespace gl;  // the EGL and GL owners, the context and the programs (egl_gl.hpp)

Eigen::Matrix4f to_float(const Eigen::Matrix4d& m) { return m.cast<float>(); }

}  // namespace

// -----------------------------------------------------------------------------------------------

struct EglRenderer::Impl {
  cv::Mat readback_;  ///< glReadPixels' buffer, reused from frame to frame
  struct GpuMesh {
    GlVertexArray vao;
    GlBuffer vertices;
    GlBuffer indices;
    GLsizei index_count = 0;
    int material = 0;
    bool has_uvs = false;
  };
  struct GpuModel {
    std::weak_ptr<const Model> model;
    std::vector<GpuMesh> meshes;
    std::vector<GlTexture> textures;  ///< one per material, 0 for none
  };
  struct MeshUniforms {
    GLint clip_from_model, world_from_model, normal_to_world, texture, has_texture, unlit, diffuse, specular, shininess,
        ambient, camera_W, light_count, light_direction_W, light_colour, shadows, light_clip_from_world, shadow_map;
  };
  static constexpr int kShadowMapSize = 1024;

  // Declared first: destroyed last, after every GL object below.
  EglContext context;
  std::string platform;
  std::string gl_description;
  GlProgram mesh_program;
  GlProgram background_program;
  GlProgram shadow_program;
  GLint shadow_clip_uniform = -1;
  GlTexture shadow_map;
  GlFramebuffer shadow_framebuffer;
  GlVertexArray empty_vao;
  MeshUniforms u{};
  GLint background_texture_uniform = -1;
  GlFramebuffer framebuffer;
  GlRenderbuffer colour_buffer;
  GlRenderbuffer depth_buffer;
  int fbo_width = 0;
  int fbo_height = 0;
  std::unordered_map<std::uint64_t, GpuModel> models;

  Impl() {
    context = create_headless_context(platform);
    const auto* renderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
    const auto* version = reinterpret_cast<const char*>(glGetString(GL_VERSION));
    gl_description = platform + ", " + (renderer ? renderer : "?") + ", " + (version ? version : "?");
    mesh_program = link_program(kMeshVertexShader, kMeshFragmentShader);
    background_program = link_program(kBackgroundVertexShader, kBackgroundFragmentShader);
    const GLuint p = mesh_program.get();
    u = MeshUniforms{glGetUniformLocation(p, "u_clip_from_model"),   glGetUniformLocation(p, "u_world_from_model"),
                     glGetUniformLocation(p, "u_normal_to_world"),   glGetUniformLocation(p, "u_texture"),
                     glGetUniformLocation(p, "u_has_texture"),       glGetUniformLocation(p, "u_unlit"),
                     glGetUniformLocation(p, "u_diffuse"),           glGetUniformLocation(p, "u_specular"),
                     glGetUniformLocation(p, "u_shininess"),         glGetUniformLocation(p, "u_ambient"),
                     glGetUniformLocation(p, "u_camera_W"),          glGetUniformLocation(p, "u_light_count"),
                     glGetUniformLocation(p, "u_light_direction_W"), glGetUniformLocation(p, "u_light_colour"),
                     glGetUniformLocation(p, "u_shadows"),           glGetUniformLocation(p, "u_light_clip_from_world"),
                     glGetUniformLocation(p, "u_shadow_map")};
    shadow_program = link_program(kShadowVertexShader, kShadowFragmentShader);
    shadow_clip_uniform = glGetUniformLocation(shadow_program.get(), "u_clip_from_model");
    background_texture_uniform = glGetUniformLocation(background_program.get(), "u_texture");
    empty_vao = GlVertexArray(gen_vertex_array());
  }

  ~Impl() {
    // GL objects are deleted by their owners; the context must be current for that.
    try {
      context.make_current();
    } catch (...) {
    }
    models.clear();
  }

  void ensure_framebuffer(int width, int height) {
    if (framebuffer.get() != 0 && width == fbo_width && height == fbo_height) return;
    GLuint names[3] = {0, 0, 0};
    glGenFramebuffers(1, &names[0]);
    glGenRenderbuffers(2, &names[1]);
    framebuffer = GlFramebuffer(names[0]);
    colour_buffer = GlRenderbuffer(names[1]);
    depth_buffer = GlRenderbuffer(names[2]);
    glBindRenderbuffer(GL_RENDERBUFFER, colour_buffer.get());
    glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, width, height);
    glBindRenderbuffer(GL_RENDERBUFFER, depth_buffer.get());
    glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, width, height);
    glBindFramebuffer(GL_FRAMEBUFFER, framebuffer.get());
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, colour_buffer.get());
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth_buffer.get());
    const GLenum status = glCheckFramebufferStatus(GL_FRAMEBUFFER);
    if (status != GL_FRAMEBUFFER_COMPLETE)
      throw RenderContextError("GL: framebuffer incomplete (status " + std::to_string(status) + ")");
    fbo_width = width;
    fbo_height = height;
  }

  const GpuModel& upload(const std::shared_ptr<const Model>& model) {
    auto it = models.find(model->id);
    if (it != models.end()) return it->second;
    GpuModel gpu;
    gpu.model = model;
    for (const Material& material : model->materials)
      gpu.textures.push_back(material.texture.empty() ? GlTexture() : upload_texture(material.texture, GL_REPEAT));
    for (const SubMesh& mesh : model->meshes) {
      GpuMesh g;
      const std::size_t n = mesh.vertex_count();
      std::vector<float> interleaved(8 * n, 0.0F);
      for (std::size_t v = 0; v < n; ++v) {
        for (int k = 0; k < 3; ++k) {
          interleaved[8 * v + k] = mesh.positions[3 * v + k];
          interleaved[8 * v + 3 + k] = mesh.normals[3 * v + k];
        }
        if (!mesh.uvs.empty()) {
          interleaved[8 * v + 6] = mesh.uvs[2 * v];
          interleaved[8 * v + 7] = mesh.uvs[2 * v + 1];
        }
      }
      g.vao = GlVertexArray(gen_vertex_array());
      g.vertices = GlBuffer(gen_buffer());
      g.indices = GlBuffer(gen_buffer());
      glBindVertexArray(g.vao.get());
      glBindBuffer(GL_ARRAY_BUFFER, g.vertices.get());
      glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(interleaved.size() * sizeof(float)), interleaved.data(),
                   GL_STATIC_DRAW);
      glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, g.indices.get());
      glBufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(mesh.indices.size() * sizeof(std::uint32_t)),
                   mesh.indices.data(), GL_STATIC_DRAW);
      const auto stride = static_cast<GLsizei>(8 * sizeof(float));
      glEnableVertexAttribArray(0);
      glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, stride, nullptr);
      glEnableVertexAttribArray(1);
      glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, stride, reinterpret_cast<const void*>(3 * sizeof(float)));
      glEnableVertexAttribArray(2);
      glVertexAttribPointer(2, 2, GL_FLOAT, GL_FALSE, stride, reinterpret_cast<const void*>(6 * sizeof(float)));
      glBindVertexArray(0);
      g.index_count = static_cast<GLsizei>(mesh.indices.size());
      g.material = mesh.material;
      g.has_uvs = !mesh.uvs.empty();
      gpu.meshes.push_back(std::move(g));
    }
    return models.emplace(model->id, std::move(gpu)).first->second;
  }

  void ensure_shadow_map() {
    if (shadow_map.get() != 0) return;
    shadow_map = GlTexture(gen_texture());
    glBindTexture(GL_TEXTURE_2D, shadow_map.get());
    glTexImage2D(GL_TEXTURE_2D, 0, GL_DEPTH_COMPONENT24, kShadowMapSize, kShadowMapSize, 0, GL_DEPTH_COMPONENT,
                 GL_UNSIGNED_INT, nullptr);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_COMPARE_MODE, GL_COMPARE_REF_TO_TEXTURE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_COMPARE_FUNC, GL_LEQUAL);
    GLuint fbo = 0;
    glGenFramebuffers(1, &fbo);
    shadow_framebuffer = GlFramebuffer(fbo);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_TEXTURE_2D, shadow_map.get(), 0);
    glDrawBuffer(GL_NONE);
    glReadBuffer(GL_NONE);
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
      throw RenderContextError("GL: shadow-map framebuffer incomplete");
  }

  /// Orthographic clip-from-world of a directional light, fitted to the bounds of all items.
  static Eigen::Matrix4d light_clip_from_world(const SceneView& view) {
    const Eigen::Vector3d d = view.lights.front().direction_W.normalized();
    const Eigen::Vector3d helper = std::abs(d.z()) < 0.9 ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d::UnitX();
    Eigen::Matrix3d R_WL;  // light frame: z along the light's travel
    R_WL.col(2) = d;
    R_WL.col(0) = helper.cross(d).normalized();
    R_WL.col(1) = d.cross(R_WL.col(0));
    Eigen::AlignedBox3d box;
    for (const DrawItem& item : view.items) {
      if (!item.model) continue;
      const Eigen::AlignedBox3d& b = item.model->bounds;
      for (int c = 0; c < 8; ++c)
        box.extend(R_WL.transpose() * (item.X_WO * b.corner(static_cast<Eigen::AlignedBox3d::CornerType>(c))));
    }
    const Eigen::Vector3d lo = box.min() - Eigen::Vector3d::Constant(0.01);
    const Eigen::Vector3d hi = box.max() + Eigen::Vector3d::Constant(0.01);
    Eigen::Matrix4d ortho = Eigen::Matrix4d::Identity();
    for (int k = 0; k < 3; ++k) {
      ortho(k, k) = 2.0 / (hi[k] - lo[k]);
      ortho(k, 3) = -(hi[k] + lo[k]) / (hi[k] - lo[k]);
    }
    Eigen::Matrix4d L_from_W = Eigen::Matrix4d::Identity();
    L_from_W.topLeftCorner<3, 3>() = R_WL.transpose();
    return ortho * L_from_W;
  }

  void render_shadow_map(const SceneView& view, const Eigen::Matrix4d& light_clip) {
    ensure_shadow_map();
    glBindFramebuffer(GL_FRAMEBUFFER, shadow_framebuffer.get());
    glViewport(0, 0, kShadowMapSize, kShadowMapSize);
    glClearDepth(1.0);
    glClear(GL_DEPTH_BUFFER_BIT);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glEnable(GL_POLYGON_OFFSET_FILL);
    glPolygonOffset(1.5F, 2.0F);
    glUseProgram(shadow_program.get());
    for (const DrawItem& item : view.items) {
      if (!item.model) continue;
      const GpuModel& gpu = upload(item.model);
      const Eigen::Matrix4f clip = to_float(light_clip * item.X_WO.matrix());
      glUniformMatrix4fv(shadow_clip_uniform, 1, GL_FALSE, clip.data());
      for (const GpuMesh& mesh : gpu.meshes) {
        if (item.model->materials[static_cast<std::size_t>(mesh.material)].unlit) continue;
        glBindVertexArray(mesh.vao.get());
        glDrawElements(GL_TRIANGLES, mesh.index_count, GL_UNSIGNED_INT, nullptr);
      }
    }
    glDisable(GL_POLYGON_OFFSET_FILL);
    glBindVertexArray(0);
  }

  void drop_expired_models() {
    for (auto it = models.begin(); it != models.end();) {
      if (it->second.model.expired())
        it = models.erase(it);
      else
        ++it;
    }
  }

  cv::Mat render(const SceneView& view) {
    view.camera.validate();
    context.make_current();
    drop_expired_models();
    // Pixel-area sampling: k x k samples per pixel, rendered as a k-times finer image of the same
    // view (sample centres on a regular grid inside each pixel) and box-averaged (sensor_image).
    const int k = checked_pixel_samples(view);
    const PinholeCamera camera = sampling_camera(view.camera, k);
    const int W = camera.width;
    const int H = camera.height;
    const bool shadows = view.shadows && !view.lights.empty();
    Eigen::Matrix4d light_clip = Eigen::Matrix4d::Identity();
    if (shadows) {
      light_clip = light_clip_from_world(view);
      render_shadow_map(view, light_clip);
    }
    ensure_framebuffer(W, H);
    glBindFramebuffer(GL_FRAMEBUFFER, framebuffer.get());
    glViewport(0, 0, W, H);
    glDisable(GL_CULL_FACE);
    glDisable(GL_BLEND);
    glDisable(GL_MULTISAMPLE);
    const cv::Vec3b bg = view.background_colour;
    glClearColor(bg[2] / 255.0F, bg[1] / 255.0F, bg[0] / 255.0F, 1.0F);
    glClearDepth(1.0);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);

    // Background texture, stretched over the image, behind everything.
    GlTexture background;
    if (!view.background_texture.empty()) {
      if (view.background_texture.type() != CV_8UC3)
        throw SimError("SceneView: background_texture must be 8-bit BGR (CV_8UC3)");
      background = upload_texture(view.background_texture, GL_CLAMP_TO_EDGE);
      glDisable(GL_DEPTH_TEST);
      glUseProgram(background_program.get());
      glActiveTexture(GL_TEXTURE0);
      glBindTexture(GL_TEXTURE_2D, background.get());
      glUniform1i(background_texture_uniform, 0);
      glBindVertexArray(empty_vao.get());
      glDrawArrays(GL_TRIANGLES, 0, 3);
    }

    // Meshes.
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glUseProgram(mesh_program.get());
    const Eigen::Matrix4d P = gl_projection_from_pinhole(camera);
    const Eigen::Matrix4d X_CW = view.X_WC.inverse().matrix();
    const Eigen::Vector3f camera_W = view.X_WC.translation().cast<float>();
    glUniform3fv(u.camera_W, 1, camera_W.data());
    const Eigen::Vector3f ambient = view.ambient.cast<float>();
    glUniform3fv(u.ambient, 1, ambient.data());
    const int light_count = std::min<int>(static_cast<int>(view.lights.size()), 8);
    std::array<float, 24> directions{};
    std::array<float, 24> colours{};
    for (int i = 0; i < light_count; ++i) {
      const Light& light = view.lights[static_cast<std::size_t>(i)];
      for (int k = 0; k < 3; ++k) {
        directions[static_cast<std::size_t>(3 * i + k)] = static_cast<float>(light.direction_W[k]);
        colours[static_cast<std::size_t>(3 * i + k)] = static_cast<float>(light.colour[k] * light.intensity);
      }
    }
    glUniform1i(u.light_count, light_count);
    glUniform3fv(u.light_direction_W, 8, directions.data());
    glUniform3fv(u.light_colour, 8, colours.data());
    glUniform1i(u.shadows, shadows ? 1 : 0);
    const Eigen::Matrix4f light_clip_f = to_float(light_clip);
    glUniformMatrix4fv(u.light_clip_from_world, 1, GL_FALSE, light_clip_f.data());
    glUniform1i(u.shadow_map, 1);
    glActiveTexture(GL_TEXTURE1);
    glBindTexture(GL_TEXTURE_2D, shadows ? shadow_map.get() : 0);
    glUniform1i(u.texture, 0);
    glActiveTexture(GL_TEXTURE0);
    for (const DrawItem& item : view.items) {
      if (!item.model) continue;
      const GpuModel& gpu = upload(item.model);
      const Eigen::Matrix4f clip_from_model = to_float(P * X_CW * item.X_WO.matrix());
      const Eigen::Matrix4f world_from_model = to_float(item.X_WO.matrix());
      const Eigen::Matrix3f normal_to_world = item.X_WO.linear().inverse().transpose().cast<float>();
      glUniformMatrix4fv(u.clip_from_model, 1, GL_FALSE, clip_from_model.data());
      glUniformMatrix4fv(u.world_from_model, 1, GL_FALSE, world_from_model.data());
      glUniformMatrix3fv(u.normal_to_world, 1, GL_FALSE, normal_to_world.data());
      for (const GpuMesh& mesh : gpu.meshes) {
        const Material& material = item.model->materials[static_cast<std::size_t>(mesh.material)];
        const GLuint texture = gpu.textures[static_cast<std::size_t>(mesh.material)].get();
        const bool textured = texture != 0 && mesh.has_uvs;
        glBindTexture(GL_TEXTURE_2D, textured ? texture : 0);
        glUniform1i(u.has_texture, textured ? 1 : 0);
        glUniform1i(u.unlit, material.unlit ? 1 : 0);
        glUniform3fv(u.diffuse, 1, material.diffuse.data());
        glUniform3fv(u.specular, 1, material.specular.data());
        glUniform1f(u.shininess, material.shininess);
        glBindVertexArray(mesh.vao.get());
        glDrawElements(GL_TRIANGLES, mesh.index_count, GL_UNSIGNED_INT, nullptr);
      }
    }
    glBindVertexArray(0);

    // Readback: GL rows are bottom-up, the image's top-down.
    // The readback buffer is kept between frames; the returned image is the caller's own.
    readback_.create(H, W, CV_8UC3);
    cv::Mat& bottom_up = readback_;
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadPixels(0, 0, W, H, GL_BGR, GL_UNSIGNED_BYTE, bottom_up.data);
    const GLenum error = glGetError();
    if (error != GL_NO_ERROR) throw SimError("GL: error " + std::to_string(error) + " while rendering a frame");
    cv::Mat image;
    cv::flip(bottom_up, image, 0);
    if (k > 1) image = sensor_image(image, view.camera, k);
    add_gaussian_noise(image, view.noise_sigma, view.noise_seed);
    return image;
  }
};

EglRenderer::EglRenderer() : impl_(std::make_unique<Impl>()) {}
EglRenderer::~EglRenderer() = default;
cv::Mat EglRenderer::render(const SceneView& view) { return impl_->render(view); }
std::string EglRenderer::description() const { return impl_->gl_description; }

}  // namespace siftservo::sim
