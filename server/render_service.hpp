// The server's render threads: each owns an OSMesa context (contexts belong
// to one thread) and takes frames from one queue; callers encode the PNG on
// their own thread, so encoding runs in parallel too.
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
  explicit RenderService(unsigned threads = 1, std::size_t max_queued = 32);
  ~RenderService();
  RenderService(const RenderService&) = delete;
  RenderService& operator=(const RenderService&) = delete;

  // False (with why) when no renderer could be made on the render thread.
  bool ok(std::string& why) const;
  std::string gl_renderer() const;

  // PNG bytes of `scene`, or empty with the reason (busy, bad size, GL error).
  std::vector<std::uint8_t> frame_png(const render::Scene& scene, int width_px, int height_px,
                                      std::string& error);

 private:
  struct Job {
    render::Scene scene;
    int width, height;
    std::promise<std::pair<render::Image, std::string>> done;
  };
  void run();

  const unsigned thread_count_;
  const std::size_t max_queued_;
  mutable std::mutex m_;
  std::condition_variable cv_;
  std::deque<std::unique_ptr<Job>> jobs_;
  bool stopping_ = false;
  unsigned ready_ = 0;  // render threads that made (or failed to make) their context
  std::string init_error_, gl_renderer_;
  std::vector<std::thread> threads_;
};

}  // namespace usv::server
