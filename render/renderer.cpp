#include "render/renderer.hpp"

#include <cstdlib>

namespace usv::render {

// Each defined by its backend's file, where the build has it.
std::unique_ptr<Renderer> make_osmesa_renderer(std::string& error);
std::unique_ptr<Renderer> make_egl_renderer(std::string& error);

void pin_default_driver() { setenv("GALLIUM_DRIVER", "llvmpipe", /*overwrite=*/0); }

std::vector<std::string> renderer_backends() {
  std::vector<std::string> out;
#if USV_HAVE_OSMESA
  out.push_back("osmesa");
#endif
#if USV_HAVE_EGL
  out.push_back("egl");
#endif
  return out;
}

std::unique_ptr<Renderer> make_renderer(const std::string& backend, std::string& error) {
  const std::vector<std::string> built = renderer_backends();
  if (backend.empty()) {
    std::string reasons;
    for (const std::string& b : built) {
      std::string why;
      if (auto r = make_renderer(b, why)) return r;
      reasons += (reasons.empty() ? "" : "; ") + b + ": " + why;
    }
    error = built.empty() ? "this build has no renderer" : reasons;
    return nullptr;
  }
#if USV_HAVE_OSMESA
  if (backend == "osmesa") return make_osmesa_renderer(error);
#endif
#if USV_HAVE_EGL
  if (backend == "egl") return make_egl_renderer(error);
#endif
  std::string names;
  for (const std::string& b : built) names += (names.empty() ? "" : ", ") + b;
  error = "no renderer '" + backend + "' in this build (it has: " + (names.empty() ? "none" : names) + ")";
  return nullptr;
}

}  // namespace usv::render
