// The drawing every GL backend shares (render/renderer.hpp): shaders, the
// scene's triangles into a 4x multisampled framebuffer, and the resolve of
// the touched tiles into the backend's target framebuffer. GL functions are
// called through a table loaded from the backend's own GetProcAddress
// (OSMesa's or EGL's), so a program may link both backends: nothing links
// libGL or libOpenGL, whose gl* symbols would take the place of OSMesa's.
// Internal to render/.
#pragma once

#define GL_GLEXT_PROTOTYPES 1
#include <GL/gl.h>
#include <GL/glext.h>

#include <string>
#include <vector>

#include "render/scene.hpp"

namespace usv::render {

// Every GL function the backends call.
#define USV_GL_FUNCTIONS(X)                                                                                     \
  X(glGetString) X(glGetError) X(glCreateShader) X(glShaderSource) X(glCompileShader) X(glGetShaderiv)         \
  X(glGetShaderInfoLog) X(glDeleteShader) X(glCreateProgram) X(glAttachShader) X(glLinkProgram)               \
  X(glGetProgramiv) X(glDeleteProgram) X(glGetUniformLocation) X(glUseProgram) X(glUniform1i) X(glUniform2f)  \
  X(glGenVertexArrays) X(glDeleteVertexArrays) X(glBindVertexArray) X(glGenBuffers) X(glDeleteBuffers)        \
  X(glBindBuffer) X(glBufferData) X(glVertexAttribPointer) X(glEnableVertexAttribArray) X(glViewport)         \
  X(glEnable) X(glDisable) X(glClearColor) X(glClear) X(glBlendFuncSeparate) X(glDrawArrays) X(glFinish)      \
  X(glActiveTexture) X(glGenTextures) X(glDeleteTextures) X(glBindTexture) X(glTexImage2DMultisample)        \
  X(glGenFramebuffers) X(glDeleteFramebuffers) X(glBindFramebuffer) X(glFramebufferTexture2D)                \
  X(glCheckFramebufferStatus) X(glGenRenderbuffers) X(glDeleteRenderbuffers) X(glBindRenderbuffer)           \
  X(glRenderbufferStorage) X(glFramebufferRenderbuffer) X(glReadPixels) X(glPixelStorei)

struct GlApi {
#define USV_GL_MEMBER(name) decltype(&::name) name = nullptr;
  USV_GL_FUNCTIONS(USV_GL_MEMBER)
#undef USV_GL_MEMBER
  // Loads every function with `lookup` (a backend's GetProcAddress); false
  // naming the first one missing.
  using Lookup = void (*(*)(const char*))();
  bool load(Lookup lookup, std::string& error);
};

class GlPipeline {
 public:
  explicit GlPipeline(const GlApi& gl) : gl_(gl) {}
  ~GlPipeline();  // with the context current
  GlPipeline(const GlPipeline&) = delete;
  GlPipeline& operator=(const GlPipeline&) = delete;

  // Compiles the shaders and makes the buffers (the context current).
  bool init(std::string& error);
  // Draws `scene` at w x h and resolves it into framebuffer `target` (0:
  // the default one), which then holds the picture; 16..4096 a side.
  bool draw(const Scene& scene, int w, int h, GLuint target, std::string& error);
  std::string renderer() const { return renderer_; }
  std::string version() const { return version_; }

 private:
  bool ensure_fbo(int w, int h, std::string& error);
  void release_fbo();
  GLuint compile(GLenum type, const char* src, std::string& error);
  GLuint link(const char* vertex_src, const char* fragment_src, std::string& error);

  const GlApi& gl_;
  GLuint program_ = 0, resolve_program_ = 0, vao_ = 0, vbo_ = 0, fbo_ = 0;
  GLuint color_ = 0;  // the multisampled colour texture
  GLint size_uniform_ = -1, resolve_size_uniform_ = -1;
  int fbo_w_ = 0, fbo_h_ = 0;
  std::string renderer_, version_;
};

// The size rule of every backend: 16..4096 a side, else false with why.
bool size_ok(int w, int h, std::string& error);

}  // namespace usv::render
