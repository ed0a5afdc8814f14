// OSMesa backend: a core-profile context (llvmpipe on the CPU) drawing into
// OSMesa's own buffer, which is the default framebuffer, rows top-down.
//
// The multisample resolve is most of a frame's cost on the CPU (a
// full-frame glBlitFramebuffer of 640x480 takes 3.5 ms of llvmpipe's 4.5),
// and most of the picture is open sea: render/gl_pipeline.cpp resolves only
// the tiles the triangles touch.
// gl_pipeline.hpp first: it asks GL/gl.h for every prototype, which
// GL/osmesa.h would otherwise include without.
#include "render/gl_pipeline.hpp"

#include <GL/osmesa.h>

#include "render/renderer.hpp"

namespace usv::render {
namespace {

class OsmesaRenderer final : public Renderer {
 public:
  ~OsmesaRenderer() override {
    if (ctx_) {
      pipeline_.reset();  // its GL objects, with the context current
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
    if (!gl_.load(reinterpret_cast<GlApi::Lookup>(&OSMesaGetProcAddress), error)) return false;
    pipeline_ = std::make_unique<GlPipeline>(gl_);
    return pipeline_->init(error);
  }

  bool render(const Scene& scene, int w, int h, Image& out, std::string& error) override {
    if (!size_ok(w, h, error)) return false;
    if (!make_current(w, h, error) || !pipeline_->draw(scene, w, h, 0, error)) return false;
    out.width = w;
    out.height = h;
    out.rgba = buffer_;  // alpha stays 1: cleared to 1, blended with (1, 1 - src alpha)
    return true;
  }

  std::string gl_renderer() const override { return pipeline_->renderer(); }
  std::string gl_version() const override { return pipeline_->version(); }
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

  OSMesaContext ctx_ = nullptr;
  GlApi gl_;
  std::unique_ptr<GlPipeline> pipeline_;
  std::vector<std::uint8_t> buffer_;
};

}  // namespace

std::unique_ptr<Renderer> make_osmesa_renderer(std::string& error) {
  auto r = std::make_unique<OsmesaRenderer>();
  if (!r->init(error)) return nullptr;
  return r;
}

}  // namespace usv::render
