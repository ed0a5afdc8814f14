#include "server/render_service.hpp"

#include <algorithm>

#include "render/png.hpp"

namespace usv::server {

RenderService::RenderService(unsigned threads, std::size_t max_queued, unsigned encoders, std::string backend)
    : thread_count_(std::max(1u, threads)), requested_backend_(std::move(backend)), max_queued_(max_queued) {
  if (encoders == 0) {
    const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
    encoders = cores > thread_count_ ? cores - thread_count_ : 1;
  }
  for (unsigned i = 0; i < thread_count_; ++i) threads_.emplace_back([this] { render_loop(); });
  for (unsigned i = 0; i < encoders; ++i) encoders_.emplace_back([this] { encode_loop(); });
  std::unique_lock lock(m_);
  ready_cv_.wait(lock, [this] { return ready_ == thread_count_; });  // contexts are made on their threads
}

RenderService::~RenderService() {
  {
    std::lock_guard lock(m_);
    stopping_ = true;
  }
  render_cv_.notify_all();
  for (auto& t : threads_) t.join();  // render threads hand their last frames on first
  encode_cv_.notify_all();
  for (auto& t : encoders_) t.join();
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

std::string RenderService::backend() const {
  std::lock_guard lock(m_);
  return backend_;
}

std::vector<std::uint8_t> RenderService::frame_png(const render::Scene& scene, int width_px, int height_px,
                                                   std::string& error) {
  std::future<std::pair<std::vector<std::uint8_t>, std::string>> result;
  {
    std::lock_guard lock(m_);
    if (!init_error_.empty()) {
      error = init_error_;
      return {};
    }
    if (in_flight_ >= max_queued_) {
      error = "the renderer is busy; try again";
      return {};
    }
    auto job = std::make_unique<Job>();
    job->scene = scene;
    job->width = width_px;
    job->height = height_px;
    result = job->done.get_future();
    jobs_.push_back(std::move(job));
    ++in_flight_;
  }
  render_cv_.notify_one();
  auto [png, why] = result.get();
  {
    std::lock_guard lock(m_);
    --in_flight_;
  }
  if (!why.empty()) error = why;
  return png;
}

void RenderService::render_loop() {
  std::string error;
  std::unique_ptr<render::Renderer> renderer = render::make_renderer(requested_backend_, error);
  if (renderer) {
    // Compile the shaders and size the buffers now, not on the first request:
    // a scene with translucent parts (error wedge, trail, turn rate) too, as
    // llvmpipe compiles a shader variant per blend state on first use.
    render::Scene warm_scene;
    warm_scene.psi_deg = 10;
    warm_scene.r_deg_s = 3;
    warm_scene.trail_psi_deg = {6, 8, 10};
    render::Image warm;
    renderer->render(warm_scene, 640, 480, warm, error);
    error.clear();
  }
  {
    std::lock_guard lock(m_);
    if (!renderer) init_error_ = "no renderer: " + error;
    if (renderer) gl_renderer_ = renderer->gl_renderer();
    if (renderer) backend_ = renderer->backend();
    ++ready_;
  }
  ready_cv_.notify_all();
  for (;;) {
    std::unique_ptr<Job> job;
    {
      std::unique_lock lock(m_);
      render_cv_.wait(lock, [this] { return stopping_ || !jobs_.empty(); });
      if (jobs_.empty()) return;  // stopping, nothing left
      job = std::move(jobs_.front());
      jobs_.pop_front();
    }
    std::string why;
    if (!renderer) {
      why = "no renderer";
    } else if (!renderer->render(job->scene, job->width, job->height, job->image, why) && why.empty()) {
      why = "rendering failed";
    }
    if (!why.empty()) {
      job->done.set_value({{}, why});
      continue;
    }
    {
      std::lock_guard lock(m_);
      encodes_.push_back(std::move(job));
    }
    encode_cv_.notify_one();
  }
}

void RenderService::encode_loop() {
  for (;;) {
    std::unique_ptr<Job> job;
    {
      std::unique_lock lock(m_);
      // Stop only when no render thread can hand on another frame.
      encode_cv_.wait(lock, [this] { return !encodes_.empty() || (stopping_ && jobs_.empty()); });
      if (encodes_.empty()) return;
      job = std::move(encodes_.front());
      encodes_.pop_front();
    }
    std::vector<std::uint8_t> png = render::encode_png(job->image);
    if (png.empty()) {
      job->done.set_value({{}, "PNG encoding failed"});
    } else {
      job->done.set_value({std::move(png), {}});
    }
  }
}

}  // namespace usv::server
