// OSMesa backend: a core-profile context (llvmpipe on the CPU), a 4x
// multisampled FBO resolved into OSMesa's buffer, one shader, one VBO.
#define GL_GLEXT_PROTOTYPES 1
#include <GL/osmesa.h>
#include <GL/gl.h>
#include <GL/glext.h>

#include <cstdlib>
#include <cstring>

#include "render/renderer.hpp"

namespace usv::render {
namespace {

constexpr const char* kVertexShader = R"(#version 330 core
layout(location = 0) in vec2 pos;
layout(location = 1) in vec4 col;
uniform vec2 size_px;
out vec4 v_col;
void main() {
  v_col = col;
  gl_Position = vec4(pos.x / size_px.x * 2.0 - 1.0, 1.0 - pos.y / size_px.y * 2.0, 0.0, 1.0);
}
)";

constexpr const char* kFragmentShader = R"(#version 330 core
in vec4 v_col;
out vec4 color;
void main() { color = v_col; }
)";

constexpr int kSamples = 4;
constexpr int kMaxSide = 4096;

GLuint compile(GLenum type, const char* src, std::string& error) {
  GLuint s = glCreateShader(type);
  glShaderSource(s, 1, &src, nullptr);
  glCompileShader(s);
  GLint ok = 0;
  glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[1024] = {};
    glGetShaderInfoLog(s, sizeof log, nullptr, log);
    error = std::string("shader compile failed: ") + log;
    glDeleteShader(s);
    return 0;
  }
  return s;
}

class OsmesaRenderer final : public Renderer {
 public:
  ~OsmesaRenderer() override {
    if (ctx_) {
      if (program_) glDeleteProgram(program_);
      if (vbo_) glDeleteBuffers(1, &vbo_);
      if (vao_) glDeleteVertexArrays(1, &vao_);
      release_fbo();
      OSMesaDestroyContext(ctx_);
    }
  }

  bool init(std::string& error) {
    const int attribs[] = {OSMESA_FORMAT, OSMESA_RGBA, OSMESA_DEPTH_BITS, 0, OSMESA_STENCIL_BITS, 0,
                           OSMESA_ACCUM_BITS, 0, OSMESA_PROFILE, OSMESA_CORE_PROFILE,
                           OSMESA_CONTEXT_MAJOR_VERSION, 3, OSMESA_CONTEXT_MINOR_VERSION, 3, 0};
    ctx_ = OSMesaCreateContextAttribs(attribs, nullptr);
    if (!ctx_) {
      error = "OSMesaCreateContextAttribs failed (no core-profile OSMesa?)";
      return false;
    }
    if (!make_current(64, 64, error)) return false;
    renderer_ = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
    version_ = reinterpret_cast<const char*>(glGetString(GL_VERSION));
    GLuint vs = compile(GL_VERTEX_SHADER, kVertexShader, error);
    if (!vs) return false;
    GLuint fs = compile(GL_FRAGMENT_SHADER, kFragmentShader, error);
    if (!fs) return false;
    program_ = glCreateProgram();
    glAttachShader(program_, vs);
    glAttachShader(program_, fs);
    glLinkProgram(program_);
    glDeleteShader(vs);
    glDeleteShader(fs);
    GLint ok = 0;
    glGetProgramiv(program_, GL_LINK_STATUS, &ok);
    if (!ok) {
      error = "shader link failed";
      return false;
    }
    size_uniform_ = glGetUniformLocation(program_, "size_px");
    glGenVertexArrays(1, &vao_);
    glGenBuffers(1, &vbo_);
    glBindVertexArray(vao_);
    glBindBuffer(GL_ARRAY_BUFFER, vbo_);
    glVertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, sizeof(Vertex), reinterpret_cast<void*>(0));
    glVertexAttribPointer(1, 4, GL_FLOAT, GL_FALSE, sizeof(Vertex), reinterpret_cast<void*>(2 * sizeof(float)));
    glEnableVertexAttribArray(0);
    glEnableVertexAttribArray(1);
    return true;
  }

  bool render(const Scene& scene, int w, int h, Image& out, std::string& error) override {
    if (w < 16 || h < 16 || w > kMaxSide || h > kMaxSide) {
      error = "image size must be 16..4096 pixels a side";
      return false;
    }
    if (!make_current(w, h, error) || !ensure_fbo(w, h, error)) return false;
    const std::vector<Vertex> tris = scene_triangles(scene, w, h);

    glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
    glViewport(0, 0, w, h);
    glDisable(GL_DEPTH_TEST);
    glEnable(GL_BLEND);
    glBlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
    glClearColor(kBackground[0], kBackground[1], kBackground[2], kBackground[3]);
    glClear(GL_COLOR_BUFFER_BIT);
    glUseProgram(program_);
    glUniform2f(size_uniform_, static_cast<float>(w), static_cast<float>(h));
    glBindVertexArray(vao_);
    glBindBuffer(GL_ARRAY_BUFFER, vbo_);
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(tris.size() * sizeof(Vertex)), tris.data(), GL_STREAM_DRAW);
    glDrawArrays(GL_TRIANGLES, 0, static_cast<GLsizei>(tris.size()));

    // Resolve the samples into OSMesa's buffer, which then holds the picture.
    glBindFramebuffer(GL_READ_FRAMEBUFFER, fbo_);
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, 0);
    glBlitFramebuffer(0, 0, w, h, 0, 0, w, h, GL_COLOR_BUFFER_BIT, GL_NEAREST);
    glFinish();
    if (GLenum e = glGetError(); e != GL_NO_ERROR) {
      error = "OpenGL error " + std::to_string(e);
      return false;
    }
    out.width = w;
    out.height = h;
    out.rgba = buffer_;  // alpha stays 1: cleared to 1, blended with (1, 1 - src alpha)
    return true;
  }

  std::string gl_renderer() const override { return renderer_; }
  std::string gl_version() const override { return version_; }
  std::string backend() const override { return "osmesa"; }

 private:
  bool make_current(int w, int h, std::string& error) {
    buffer_.resize(static_cast<std::size_t>(w) * h * 4);
    if (!OSMesaMakeCurrent(ctx_, buffer_.data(), GL_UNSIGNED_BYTE, w, h)) {
      error = "OSMesaMakeCurrent failed";
      return false;
    }
    OSMesaPixelStore(OSMESA_Y_UP, 0);  // row 0 at the top, as PNG wants
    return true;
  }

  bool ensure_fbo(int w, int h, std::string& error) {
    if (fbo_ && w == fbo_w_ && h == fbo_h_) return true;
    release_fbo();
    glGenFramebuffers(1, &fbo_);
    glGenRenderbuffers(1, &color_);
    glBindRenderbuffer(GL_RENDERBUFFER, color_);
    glRenderbufferStorageMultisample(GL_RENDERBUFFER, kSamples, GL_RGBA8, w, h);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, color_);
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
      error = "multisampled framebuffer is incomplete";
      release_fbo();
      return false;
    }
    fbo_w_ = w;
    fbo_h_ = h;
    return true;
  }

  void release_fbo() {
    if (color_) glDeleteRenderbuffers(1, &color_);
    if (fbo_) glDeleteFramebuffers(1, &fbo_);
    color_ = fbo_ = 0;
    fbo_w_ = fbo_h_ = 0;
  }

  OSMesaContext ctx_ = nullptr;
  std::vector<std::uint8_t> buffer_;
  GLuint program_ = 0, vao_ = 0, vbo_ = 0, fbo_ = 0, color_ = 0;
  GLint size_uniform_ = -1;
  int fbo_w_ = 0, fbo_h_ = 0;
  std::string renderer_, version_;
};

}  // namespace

std::unique_ptr<Renderer> make_osmesa_renderer(std::string& error) {
  // Pin the CPU driver unless the caller chose one (outputs are only
  // reproducible per driver: softpipe differs from llvmpipe on edges).
  setenv("GALLIUM_DRIVER", "llvmpipe", /*overwrite=*/0);
  auto r = std::make_unique<OsmesaRenderer>();
  if (!r->init(error)) return nullptr;
  return r;
}

}  // namespace usv::render
