#include "render/gl_pipeline.hpp"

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

}  // namespace

bool GlApi::load(Lookup lookup, std::string& error) {
#define USV_GL_LOAD(name)                                                  \
  name = reinterpret_cast<decltype(name)>(lookup(#name));                  \
  if (!name) {                                                             \
    error = "the GL library does not provide " #name;                      \
    return false;                                                          \
  }
  USV_GL_FUNCTIONS(USV_GL_LOAD)
#undef USV_GL_LOAD
  return true;
}

GLuint GlPipeline::compile(GLenum type, const char* src, std::string& error) {
  GLuint s = gl_.glCreateShader(type);
  gl_.glShaderSource(s, 1, &src, nullptr);
  gl_.glCompileShader(s);
  GLint ok = 0;
  gl_.glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[1024] = {};
    gl_.glGetShaderInfoLog(s, sizeof log, nullptr, log);
    error = std::string("shader compile failed: ") + log;
    gl_.glDeleteShader(s);
    return 0;
  }
  return s;
}

GLuint GlPipeline::link(const char* vertex_src, const char* fragment_src, std::string& error) {
  GLuint vs = compile(GL_VERTEX_SHADER, vertex_src, error);
  if (!vs) return 0;
  GLuint fs = compile(GL_FRAGMENT_SHADER, fragment_src, error);
  if (!fs) {
    gl_.glDeleteShader(vs);
    return 0;
  }
  GLuint program = gl_.glCreateProgram();
  gl_.glAttachShader(program, vs);
  gl_.glAttachShader(program, fs);
  gl_.glLinkProgram(program);
  gl_.glDeleteShader(vs);
  gl_.glDeleteShader(fs);
  GLint ok = 0;
  gl_.glGetProgramiv(program, GL_LINK_STATUS, &ok);
  if (!ok) {
    error = "shader link failed";
    gl_.glDeleteProgram(program);
    return 0;
  }
  return program;
}

GlPipeline::~GlPipeline() {
  if (!gl_.glDeleteProgram) return;
  if (program_) gl_.glDeleteProgram(program_);
  if (resolve_program_) gl_.glDeleteProgram(resolve_program_);
  if (vbo_) gl_.glDeleteBuffers(1, &vbo_);
  if (vao_) gl_.glDeleteVertexArrays(1, &vao_);
  release_fbo();
}

bool GlPipeline::init(std::string& error) {
  const auto text = [&](GLenum name) {
    const auto* s = reinterpret_cast<const char*>(gl_.glGetString(name));
    return std::string(s ? s : "");
  };
  renderer_ = text(GL_RENDERER);
  version_ = text(GL_VERSION);
  program_ = link(kVertexShader, kFragmentShader, error);
  resolve_program_ = link(kResolveVertexShader, kResolveFragmentShader, error);
  if (!program_ || !resolve_program_) return false;
  size_uniform_ = gl_.glGetUniformLocation(program_, "size_px");
  resolve_size_uniform_ = gl_.glGetUniformLocation(resolve_program_, "size_px");
  gl_.glUseProgram(resolve_program_);
  gl_.glUniform1i(gl_.glGetUniformLocation(resolve_program_, "samples"), 0);
  gl_.glGenVertexArrays(1, &vao_);
  gl_.glGenBuffers(1, &vbo_);
  gl_.glBindVertexArray(vao_);
  gl_.glBindBuffer(GL_ARRAY_BUFFER, vbo_);
  gl_.glVertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, sizeof(Vertex), reinterpret_cast<void*>(0));
  gl_.glVertexAttribPointer(1, 4, GL_FLOAT, GL_FALSE, sizeof(Vertex), reinterpret_cast<void*>(2 * sizeof(float)));
  gl_.glEnableVertexAttribArray(0);
  gl_.glEnableVertexAttribArray(1);
  return true;
}

bool size_ok(int w, int h, std::string& error) {
  constexpr int kMinSide = 16, kMaxSide = 4096;
  if (w >= kMinSide && h >= kMinSide && w <= kMaxSide && h <= kMaxSide) return true;
  error = "image size must be 16..4096 pixels a side";
  return false;
}

bool GlPipeline::draw(const Scene& scene, int w, int h, GLuint target, std::string& error) {
  if (!size_ok(w, h, error) || !ensure_fbo(w, h, error)) return false;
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

  gl_.glBindVertexArray(vao_);
  gl_.glBindBuffer(GL_ARRAY_BUFFER, vbo_);
  gl_.glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(verts.size() * sizeof(Vertex)), verts.data(),
                   GL_STREAM_DRAW);
  gl_.glViewport(0, 0, w, h);
  gl_.glDisable(GL_DEPTH_TEST);
  const Rgba bg = ship_picture().background;
  gl_.glClearColor(bg.r, bg.g, bg.b, bg.a);

  // The scene, into the multisampled buffer.
  gl_.glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
  gl_.glBlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
  gl_.glClear(GL_COLOR_BUFFER_BIT);
  gl_.glUseProgram(program_);
  gl_.glUniform2f(size_uniform_, wf, hf);
  // In order, in runs of opaque and of translucent triangles: blending an
  // opaque colour gives that colour, so only the translucent runs pay for it.
  for (std::size_t i = 0; i < scene_count;) {
    const bool opaque = verts[i].a >= 1.f;
    std::size_t j = i;
    while (j < scene_count && (verts[j].a >= 1.f) == opaque) j += 3;
    if (opaque) gl_.glDisable(GL_BLEND);
    else gl_.glEnable(GL_BLEND);
    gl_.glDrawArrays(GL_TRIANGLES, size(i), size(j - i));
    i = j;
  }

  // Resolve into the target, which then holds the picture: the
  // background everywhere, then the touched tiles averaged from their samples.
  gl_.glBindFramebuffer(GL_FRAMEBUFFER, target);
  gl_.glDisable(GL_BLEND);
  gl_.glClear(GL_COLOR_BUFFER_BIT);
  if (verts.size() > scene_count) {
    gl_.glUseProgram(resolve_program_);
    gl_.glUniform2f(resolve_size_uniform_, wf, hf);
    gl_.glActiveTexture(GL_TEXTURE0);
    gl_.glBindTexture(GL_TEXTURE_2D_MULTISAMPLE, color_);
    gl_.glDrawArrays(GL_TRIANGLES, size(scene_count), size(verts.size() - scene_count));
  }
  gl_.glFinish();
  if (GLenum e = gl_.glGetError(); e != GL_NO_ERROR) {
    error = "OpenGL error " + std::to_string(e);
    return false;
  }
  return true;
}

bool GlPipeline::ensure_fbo(int w, int h, std::string& error) {
  if (fbo_ && w == fbo_w_ && h == fbo_h_) return true;
  release_fbo();
  gl_.glGenFramebuffers(1, &fbo_);
  gl_.glGenTextures(1, &color_);
  gl_.glBindTexture(GL_TEXTURE_2D_MULTISAMPLE, color_);
  gl_.glTexImage2DMultisample(GL_TEXTURE_2D_MULTISAMPLE, kSamples, GL_RGBA8, w, h, GL_TRUE);
  gl_.glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
  gl_.glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D_MULTISAMPLE, color_, 0);
  if (gl_.glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
    error = "multisampled framebuffer is incomplete";
    release_fbo();
    return false;
  }
  fbo_w_ = w;
  fbo_h_ = h;
  return true;
}

void GlPipeline::release_fbo() {
  if (color_) gl_.glDeleteTextures(1, &color_);
  if (fbo_) gl_.glDeleteFramebuffers(1, &fbo_);
  color_ = fbo_ = 0;
  fbo_w_ = fbo_h_ = 0;
}

}  // namespace usv::render
