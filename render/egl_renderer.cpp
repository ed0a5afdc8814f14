// EGL backend: a core-profile context on EGL without any display (Mesa's
// surfaceless platform, the llvmpipe rasterizer on the CPU), drawing into a
// framebuffer object of its own and read back with rows turned top-down.
// Mesa's replacement for OSMesa, which Mesa 25.1 removed.
#include <EGL/egl.h>
#include <EGL/eglext.h>

#include <cstring>

#include "render/gl_pipeline.hpp"
#include "render/renderer.hpp"

namespace usv::render {
namespace {

#ifndef EGL_PLATFORM_SURFACELESS_MESA
#define EGL_PLATFORM_SURFACELESS_MESA 0x31DD
#endif

class EglRenderer final : public Renderer {
 public:
  ~EglRenderer() override {
    if (ctx_ != EGL_NO_CONTEXT) {
      eglMakeCurrent(dpy_, EGL_NO_SURFACE, EGL_NO_SURFACE, ctx_);
      pipeline_.reset();
      release_target();
      eglMakeCurrent(dpy_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
      eglDestroyContext(dpy_, ctx_);
    }
    // The display is not terminated: Mesa unloads its driver in eglTerminate,
    // and what the driver keeps for its own life becomes unreachable then
    // (LeakSanitizer reports it from an unloaded module). The surfaceless
    // display is one per process: the next renderer gets the same handle back
    // from eglGetPlatformDisplayEXT and eglInitialize on it is a no-op, so
    // renderers made one after another do not add up.
    eglReleaseThread();
  }

  bool init(std::string& error) {
    const char* extensions = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
    if (!extensions || !std::strstr(extensions, "EGL_MESA_platform_surfaceless")) {
      error = "EGL has no EGL_MESA_platform_surfaceless (install Mesa's EGL: libegl-mesa0)";
      return false;
    }
    const auto get_display = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
    if (!get_display) {
      error = "EGL has no eglGetPlatformDisplayEXT";
      return false;
    }
    dpy_ = get_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    EGLint major = 0, minor = 0;
    if (dpy_ == EGL_NO_DISPLAY || !eglInitialize(dpy_, &major, &minor)) {
      error = "eglInitialize failed on the surfaceless platform";
      return false;
    }
    if (!eglBindAPI(EGL_OPENGL_API)) {
      error = "eglBindAPI(EGL_OPENGL_API) failed";
      return false;
    }
    const EGLint config_attribs[] = {EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT,
                                     EGL_RED_SIZE, 8, EGL_GREEN_SIZE, 8, EGL_BLUE_SIZE, 8, EGL_ALPHA_SIZE, 8,
                                     EGL_NONE};
    EGLConfig config = nullptr;
    EGLint count = 0;
    if (!eglChooseConfig(dpy_, config_attribs, &config, 1, &count) || count < 1) {
      error = "no EGL config for desktop OpenGL";
      return false;
    }
    const EGLint context_attribs[] = {EGL_CONTEXT_MAJOR_VERSION, 3, EGL_CONTEXT_MINOR_VERSION, 3,
                                      EGL_CONTEXT_OPENGL_PROFILE_MASK, EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE};
    ctx_ = eglCreateContext(dpy_, config, EGL_NO_CONTEXT, context_attribs);
    if (ctx_ == EGL_NO_CONTEXT) {
      error = "eglCreateContext failed (no OpenGL 3.3 core profile?)";
      return false;
    }
    if (!eglMakeCurrent(dpy_, EGL_NO_SURFACE, EGL_NO_SURFACE, ctx_)) {
      error = "eglMakeCurrent without a surface failed";
      return false;
    }
    if (!gl_.load(&eglGetProcAddress, error)) return false;
    pipeline_ = std::make_unique<GlPipeline>(gl_);
    return pipeline_->init(error);
  }

  bool render(const Scene& scene, int w, int h, Image& out, std::string& error) override {
    if (!size_ok(w, h, error)) return false;
    if (!eglMakeCurrent(dpy_, EGL_NO_SURFACE, EGL_NO_SURFACE, ctx_)) {
      error = "eglMakeCurrent failed";
      return false;
    }
    if (!ensure_target(w, h, error) || !pipeline_->draw(scene, w, h, fbo_, error)) return false;
    // GL's rows run bottom-up; the picture's (and PNG's) top-down.
    rows_.resize(static_cast<std::size_t>(w) * h * 4);
    gl_.glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
    gl_.glPixelStorei(GL_PACK_ALIGNMENT, 1);
    gl_.glReadPixels(0, 0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, rows_.data());
    if (GLenum e = gl_.glGetError(); e != GL_NO_ERROR) {
      error = "OpenGL error " + std::to_string(e) + " reading the picture";
      return false;
    }
    out.width = w;
    out.height = h;
    out.rgba.resize(rows_.size());
    const std::size_t stride = static_cast<std::size_t>(w) * 4;
    for (int y = 0; y < h; ++y) {
      std::memcpy(&out.rgba[static_cast<std::size_t>(y) * stride], &rows_[static_cast<std::size_t>(h - 1 - y) * stride], stride);
    }
    return true;
  }

  std::string gl_renderer() const override { return pipeline_->renderer(); }
  std::string gl_version() const override { return pipeline_->version(); }
  std::string backend() const override { return "egl"; }

 private:
  // The single-sample framebuffer the picture is resolved into.
  bool ensure_target(int w, int h, std::string& error) {
    if (fbo_ && w == w_ && h == h_) return true;
    release_target();
    gl_.glGenFramebuffers(1, &fbo_);
    gl_.glGenRenderbuffers(1, &color_);
    gl_.glBindRenderbuffer(GL_RENDERBUFFER, color_);
    gl_.glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, w, h);
    gl_.glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
    gl_.glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, color_);
    if (gl_.glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
      error = "the picture's framebuffer is incomplete";
      release_target();
      return false;
    }
    w_ = w;
    h_ = h;
    return true;
  }

  void release_target() {
    if (!gl_.glDeleteFramebuffers) return;
    if (color_) gl_.glDeleteRenderbuffers(1, &color_);
    if (fbo_) gl_.glDeleteFramebuffers(1, &fbo_);
    color_ = fbo_ = 0;
    w_ = h_ = 0;
  }

  EGLDisplay dpy_ = EGL_NO_DISPLAY;
  EGLContext ctx_ = EGL_NO_CONTEXT;
  GlApi gl_;
  std::unique_ptr<GlPipeline> pipeline_;
  GLuint fbo_ = 0, color_ = 0;
  int w_ = 0, h_ = 0;
  std::vector<std::uint8_t> rows_;
};

}  // namespace

std::unique_ptr<Renderer> make_egl_renderer(std::string& error) {
  auto r = std::make_unique<EglRenderer>();
  if (!r->init(error)) return nullptr;
  return r;
}

}  // namespace usv::render
