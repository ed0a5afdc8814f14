// The server's frames: render threads, each owning a GL context
// (contexts belong to one thread), take frames from one queue, and encoder
// threads turn the pictures into PNG bytes. Rendering is the serial part, so
// the encoders are bounded to the cores left beside the render threads: more
// encoders than that would only take CPU from the render thread, and every
// frame queued behind it would wait longer (docs/BENCHMARKS.md).
#pragma once

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <future>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "render/renderer.hpp"

namespace usv::server {

class RenderService {
 public:
  // encoders = 0: one per core beyond the render threads, at least one.
  // backend: as render::make_renderer ("" the first of the build's that starts).
  explicit RenderService(unsigned threads = 1, std::size_t max_queued = 32, unsigned encoders = 0,
                         std::string backend = {});
  ~RenderService();
  RenderService(const RenderService&) = delete;
  RenderService& operator=(const RenderService&) = delete;

  // False (with why) when no renderer could be made on the render thread.
  bool ok(std::string& why) const;
  std::string gl_renderer() const;
  std::string backend() const;  // the backend the render threads use

  // PNG bytes of `scene`, or empty with the reason (busy, bad size, GL error).
  std::vector<std::uint8_t> frame_png(const render::Scene& scene, int width_px, int height_px,
                                      std::string& error);

 private:
  struct Job {
    render::Scene scene;
    int width, height;
    render::Image image;  // rendered, waiting for an encoder
    std::promise<std::pair<std::vector<std::uint8_t>, std::string>> done;
  };
  void render_loop();
  void encode_loop();

  const unsigned thread_count_;
  const std::string requested_backend_;
  const std::size_t max_queued_;
  mutable std::mutex m_;
  std::condition_variable render_cv_, encode_cv_, ready_cv_;
  std::deque<std::unique_ptr<Job>> jobs_;     // waiting for a render thread
  std::deque<std::unique_ptr<Job>> encodes_;  // waiting for an encoder
  std::size_t in_flight_ = 0;                 // accepted and not yet answered
  bool stopping_ = false;
  unsigned ready_ = 0;  // render threads that made (or failed to make) their context
  std::string init_error_, gl_renderer_, backend_;
  std::vector<std::thread> threads_, encoders_;
};

}  // namespace usv::server
