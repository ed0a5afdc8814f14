#include "server/render_service.hpp"

#include <algorithm>

#include "render/png.hpp"

namespace usv::server {

RenderService::RenderService(unsigned threads, std::size_t max_queued)
    : thread_count_(std::max(1u, threads)), max_queued_(max_queued) {
  for (unsigned i = 0; i < thread_count_; ++i) threads_.emplace_back([this] { run(); });
  std::unique_lock lock(m_);
  cv_.wait(lock, [this] { return ready_ == thread_count_; });  // contexts are made on their threads
}

RenderService::~RenderService() {
  {
    std::lock_guard lock(m_);
    stopping_ = true;
  }
  cv_.notify_all();
  for (auto& t : threads_) t.join();
}

bool RenderService::ok(std::string& why) const {
  std::lock_guard lock(m_);
  why = init_error_;
  return init_error_.empty();
}

std::string RenderService::gl_renderer() const {
  std::lock_guard lock(m_);
  return gl_renderer_;
}

std::vector<std::uint8_t> RenderService::frame_png(const render::Scene& scene, int width_px, int height_px,
                                                   std::string& error) {
  std::future<std::pair<render::Image, std::string>> result;
  {
    std::lock_guard lock(m_);
    if (!init_error_.empty()) {
      error = init_error_;
      return {};
    }
    if (jobs_.size() >= max_queued_) {
      error = "the renderer is busy; try again";
      return {};
    }
    auto job = std::make_unique<Job>();
    job->scene = scene;
    job->width = width_px;
    job->height = height_px;
    result = job->done.get_future();
    jobs_.push_back(std::move(job));
  }
  cv_.notify_all();
  auto [image, why] = result.get();
  if (!why.empty()) {
    error = why;
    return {};
  }
  return render::encode_png(image);
}

void RenderService::run() {
  std::string error;
  std::unique_ptr<render::Renderer> renderer = render::make_osmesa_renderer(error);
  if (renderer) {  // compile the shaders now, not on the first request
    render::Image warm;
    renderer->render(render::Scene{}, 64, 64, warm, error);
    error.clear();
  }
  {
    std::lock_guard lock(m_);
    if (!renderer) init_error_ = "no renderer: " + error;
    if (renderer) gl_renderer_ = renderer->gl_renderer();
    ++ready_;
  }
  cv_.notify_all();
  for (;;) {
    std::unique_ptr<Job> job;
    {
      std::unique_lock lock(m_);
      cv_.wait(lock, [this] { return stopping_ || !jobs_.empty(); });
      if (jobs_.empty()) return;  // stopping, nothing left
      job = std::move(jobs_.front());
      jobs_.pop_front();
    }
    std::pair<render::Image, std::string> out;
    if (!renderer) {
      out.second = "no renderer";
    } else if (!renderer->render(job->scene, job->width, job->height, out.first, out.second) && out.second.empty()) {
      out.second = "rendering failed";
    }
    job->done.set_value(std::move(out));
  }
}

}  // namespace usv::server
