// Turns a Scene into pixels. Two backends, both Mesa's llvmpipe on the CPU:
// OSMesa (where the build found libOSMesa; Mesa 25.1 removed it) and EGL
// without a display (EGL_MESA_platform_surfaceless). They draw the same
// triangles with the same shaders (render/gl_pipeline.hpp).
// A Renderer and its GL context belong to the thread that made it.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "render/scene.hpp"

namespace usv::render {

class Renderer {
 public:
  virtual ~Renderer() = default;
  // Draws `scene` at width x height (16..4096); false with a reason on failure.
  virtual bool render(const Scene& scene, int width_px, int height_px, Image& out,
                      std::string& error) = 0;
  virtual std::string gl_renderer() const = 0;  // glGetString(GL_RENDERER)
  virtual std::string gl_version() const = 0;   // glGetString(GL_VERSION)
  virtual std::string backend() const = 0;      // "osmesa" or "egl"
};

// Pins Mesa's CPU driver llvmpipe unless the environment already names one
// (outputs are only reproducible per driver: softpipe differs on edges).
// It sets an environment variable: call it before any thread is started.
void pin_default_driver();

// The backends this build has, in order of preference: "osmesa" where the
// build found it, then "egl" where the build found it.
std::vector<std::string> renderer_backends();
// A core-profile context of `backend` ("osmesa" or "egl") with a 4x
// multisampled framebuffer, current on the calling thread; with "" the first
// of renderer_backends() that starts. nullptr with a reason on failure.
std::unique_ptr<Renderer> make_renderer(const std::string& backend, std::string& error);

// The ship picture (render/picture.hpp) of a scene as coloured triangles in
// pixel coordinates (x right, y down), drawn in order over the picture's
// background: what every backend draws.
struct Vertex {
  float x, y;
  float r, g, b, a;
};
std::vector<Vertex> scene_triangles(const Scene& scene, int width_px, int height_px);

// A rectangle of pixels [x0, x1) x [y0, y1), y down.
struct PixelRect {
  int x0, y0, x1, y1;
};
// The tiles (tile x tile pixels, clipped to the image) that any of the
// triangles can touch, merged into runs along each row of tiles: outside them
// every pixel is the background. Conservative: each triangle's bounding box
// grown by a pixel.
std::vector<PixelRect> touched_tiles(const std::vector<Vertex>& triangles, int width_px,
                                     int height_px, int tile_px);

}  // namespace usv::render
