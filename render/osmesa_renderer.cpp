// OSMesa backend: a core-profile context (llvmpipe on the CPU), a 4x
// multisampled FBO resolved into OSMesa's buffer, one VBO.
//
// The resolve is most of a frame's cost on the CPU (a full-frame
// glBlitFramebuffer of 640x480 takes 3.5 ms of llvmpipe's 4.5), and most of
// the picture is open sea. So the window buffer is cleared to the background
// and only the tiles the triangles touch are resolved, by one draw of those
// tiles with a shader that averages the four samples: outside them every
// sample is the clear colour, whose average is the clear colour again.
#define GL_GLEXT_PROTOTYPES 1
#include <GL/osmesa.h>
#include <GL/gl.h>
#include <GL/glext.h>

#include <cstdlib>
#include <cstring>

#include "render/picture.hpp"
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

// Resolve: the mean of the pixel's samples of the multisampled colour buffer.
constexpr const char* kResolveVertexShader = R"(#version 330 core
layout(location = 0) in vec2 pos;
uniform vec2 size_px;
void main() {
  gl_Position = vec4(pos.x / size_px.x * 2.0 - 1.0, 1.0 - pos.y / size_px.y * 2.0, 0.0, 1.0);
}
)";

constexpr const char* kResolveFragmentShader = R"(#version 330 core
uniform sampler2DMS samples;
out vec4 color;
void main() {
  ivec2 p = ivec2(gl_FragCoord.xy);
  color = (texelFetch(samples, p, 0) + texelFetch(samples, p, 1) + texelFetch(samples, p, 2) +
           texelFetch(samples, p, 3)) * 0.25;
}
)";

constexpr int kSamples = 4;  // the resolve shader above reads exactly this many
constexpr int kTilePx = 16;  // resolve granularity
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

GLuint link(const char* vertex_src, const char* fragment_src, std::string& error) {
  GLuint vs = compile(GL_VERTEX_SHADER, vertex_src, error);
  if (!vs) return 0;
  GLuint fs = compile(GL_FRAGMENT_SHADER, fragment_src, error);
  if (!fs) {
    glDeleteShader(vs);
    return 0;
  }
  GLuint program = glCreateProgram();
  glAttachShader(program, vs);
  glAttachShader(program, fs);
  glLinkProgram(program);
  glDeleteShader(vs);
  glDeleteShader(fs);
  GLint ok = 0;
  glGetProgramiv(program, GL_LINK_STATUS, &ok);
  if (!ok) {
    error = "shader link failed";
    glDeleteProgram(program);
    return 0;
  }
  return program;
}

class OsmesaRenderer final : public Renderer {
 public:
  ~OsmesaRenderer() override {
    if (ctx_) {
      if (program_) glDeleteProgram(program_);
      if (resolve_program_) glDeleteProgram(resolve_program_);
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
    program_ = link(kVertexShader, kFragmentShader, error);
    resolve_program_ = link(kResolveVertexShader, kResolveFragmentShader, error);
    if (!program_ || !resolve_program_) return false;
    size_uniform_ = glGetUniformLocation(program_, "size_px");
    resolve_size_uniform_ = glGetUniformLocation(resolve_program_, "size_px");
    glUseProgram(resolve_program_);
    glUniform1i(glGetUniformLocation(resolve_program_, "samples"), 0);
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
    // One upload: the scene's triangles, then the tiles to resolve as quads.
    std::vector<Vertex> verts = scene_triangles(scene, w, h);
    const std::size_t scene_count = verts.size();
    for (const PixelRect& t : touched_tiles(verts, w, h, kTilePx)) {
      const float x0 = static_cast<float>(t.x0), x1 = static_cast<float>(t.x1);
      const float y0 = static_cast<float>(t.y0), y1 = static_cast<float>(t.y1);
      for (auto [x, y] : {std::pair{x0, y0}, {x1, y0}, {x1, y1}, {x0, y0}, {x1, y1}, {x0, y1}}) {
        verts.push_back({x, y, 0, 0, 0, 0});
      }
    }
    const auto size = [&](std::size_t n) { return static_cast<GLsizei>(n); };
    const float wf = static_cast<float>(w), hf = static_cast<float>(h);

    glBindVertexArray(vao_);
    glBindBuffer(GL_ARRAY_BUFFER, vbo_);
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(verts.size() * sizeof(Vertex)), verts.data(),
                 GL_STREAM_DRAW);
    glViewport(0, 0, w, h);
    glDisable(GL_DEPTH_TEST);
    const Rgba bg = ship_picture().background;
    glClearColor(bg.r, bg.g, bg.b, bg.a);

    // The scene, into the multisampled buffer.
    glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
    glBlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
    glClear(GL_COLOR_BUFFER_BIT);
    glUseProgram(program_);
    glUniform2f(size_uniform_, wf, hf);
    // In order, in runs of opaque and of translucent triangles: blending an
    // opaque colour gives that colour, so only the translucent runs pay for it.
    for (std::size_t i = 0; i < scene_count;) {
      const bool opaque = verts[i].a >= 1.f;
      std::size_t j = i;
      while (j < scene_count && (verts[j].a >= 1.f) == opaque) j += 3;
      if (opaque) glDisable(GL_BLEND);
      else glEnable(GL_BLEND);
      glDrawArrays(GL_TRIANGLES, size(i), size(j - i));
      i = j;
    }

    // Resolve into OSMesa's buffer, which then holds the picture: the
    // background everywhere, then the touched tiles averaged from their samples.
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    glDisable(GL_BLEND);
    glClear(GL_COLOR_BUFFER_BIT);
    if (verts.size() > scene_count) {
      glUseProgram(resolve_program_);
      glUniform2f(resolve_size_uniform_, wf, hf);
      glActiveTexture(GL_TEXTURE0);
      glBindTexture(GL_TEXTURE_2D_MULTISAMPLE, color_);
      glDrawArrays(GL_TRIANGLES, size(scene_count), size(verts.size() - scene_count));
    }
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
    glGenTextures(1, &color_);
    glBindTexture(GL_TEXTURE_2D_MULTISAMPLE, color_);
    glTexImage2DMultisample(GL_TEXTURE_2D_MULTISAMPLE, kSamples, GL_RGBA8, w, h, GL_TRUE);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D_MULTISAMPLE, color_, 0);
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
    if (color_) glDeleteTextures(1, &color_);
    if (fbo_) glDeleteFramebuffers(1, &fbo_);
    color_ = fbo_ = 0;
    fbo_w_ = fbo_h_ = 0;
  }

  OSMesaContext ctx_ = nullptr;
  std::vector<std::uint8_t> buffer_;
  GLuint program_ = 0, resolve_program_ = 0, vao_ = 0, vbo_ = 0, fbo_ = 0;
  GLuint color_ = 0;  // the multisampled colour texture
  GLint size_uniform_ = -1, resolve_size_uniform_ = -1;
  int fbo_w_ = 0, fbo_h_ = 0;
  std::string renderer_, version_;
};

}  // namespace

void pin_default_driver() { setenv("GALLIUM_DRIVER", "llvmpipe", /*overwrite=*/0); }

std::unique_ptr<Renderer> make_osmesa_renderer(std::string& error) {
  auto r = std::make_unique<OsmesaRenderer>();
  if (!r->init(error)) return nullptr;
  return r;
}

}  // namespace usv::render
