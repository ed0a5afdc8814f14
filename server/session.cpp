#include "server/session.hpp"

#include <algorithm>
#include <cmath>
#include <random>

#include "scene/scene_builder.hpp"

namespace usv::server {

const char* status_name(SessionStatus s) {
  switch (s) {
    case SessionStatus::kRunning: return "running";
    case SessionStatus::kPaused: return "paused";
    case SessionStatus::kDiverged: return "diverged";
  }
  return "unknown";
}

std::optional<Action> parse_action(const std::string& text) {
  if (text == "pause") return Action::kPause;
  if (text == "resume") return Action::kResume;
  if (text == "reset") return Action::kReset;
  if (text == "step") return Action::kStep;
  return std::nullopt;
}

std::string random_hex(std::size_t bytes) {
  std::random_device rd;  // libstdc++: the OS's generator (getrandom/urandom)
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out;
  for (std::size_t i = 0; i < bytes; i += 4) {
    const unsigned v = rd();
    for (std::size_t b = 0; b < 4 && i + b < bytes; ++b) {
      const unsigned byte = (v >> (8 * b)) & 0xffu;
      out += kHex[byte >> 4];
      out += kHex[byte & 0xf];
    }
  }
  return out;
}

Session::Session(std::string id, std::string token, std::string label, const Params& params,
                 Clock::time_point now)
    : id_(std::move(id)),
      token_(std::move(token)),
      label_(std::move(label)),
      created_(std::chrono::system_clock::now()),
      requested_(params),
      sim_(std::make_unique<Simulation>(params)),
      ring_(kRingCapacity),
      last_used_(now) {
  record_latest();
  reanchor(now);
}

bool Session::token_matches(const std::string& token) const {
  // Constant-time comparison: the time taken says nothing about the token.
  if (token.size() != token_.size()) return false;
  unsigned diff = 0;
  for (std::size_t i = 0; i < token.size(); ++i) diff |= static_cast<unsigned>(token[i] ^ token_[i]);
  return diff == 0;
}

void Session::reanchor(Clock::time_point now) {
  anchor_wall_ = now;
  anchor_k_ = sim_->sample().k;
  lag_s_ = 0;
}

void Session::record_latest() { ring_.push(sim_->sample().k, stream_row(sim_->sample(), sim_->params())); }

void Session::changed() {
  ++change_version_;
  cv_.notify_all();
}

void Session::advance(Clock::time_point now, long long max_steps) {
  std::lock_guard lock(m_);
  if (status_ != SessionStatus::kRunning) return;
  const double dt = sim_->params().dt;
  const double elapsed_s = std::chrono::duration<double>(now - anchor_wall_).count();
  // A sample is due once its time has come; the millionth of a sample keeps
  // float rounding (1.0 / 0.001 = 999.99...) from holding it back a tick.
  const long long target_k = anchor_k_ + static_cast<long long>(elapsed_s * time_scale_ / dt + 1e-6);
  for (long long budget = std::min(target_k - sim_->sample().k, max_steps); budget > 0; --budget) {
    sim_->step();
    if (sim_->status() == RunStatus::kDiverged) {
      status_ = SessionStatus::kDiverged;
      changed();
      return;
    }
    record_latest();
  }
  lag_s_ = std::max(0.0, static_cast<double>(target_k - sim_->sample().k) * dt / time_scale_);
  if (lag_s_ > kResyncLag_s) {  // fell behind: resync rather than burst
    ++resyncs_;
    reanchor(now);
  }
}

std::vector<ParamError> Session::patch_params(const std::function<std::vector<ParamError>(Params&)>& edit) {
  std::lock_guard lock(m_);
  Params next = requested_;
  std::vector<ParamError> errors = edit(next);
  if (!errors.empty()) return errors;
  requested_ = next;
  sim_->apply_live(requested_);  // between two steps: the pacer holds this lock while stepping
  ++params_version_;
  changed();
  return {};
}

ControlResult Session::control(Action action, std::optional<double> time_scale, Clock::time_point now) {
  std::lock_guard lock(m_);
  if (time_scale && (!std::isfinite(*time_scale) || *time_scale < kMinTimeScale || *time_scale > kMaxTimeScale)) {
    return {400, "time_scale must be a number from " + format_number(kMinTimeScale) + " to " + format_number(kMaxTimeScale) + ".",
            "time_scale"};
  }
  if (time_scale) {
    time_scale_ = *time_scale;
    reanchor(now);
  }
  switch (action) {
    case Action::kNone: break;
    case Action::kPause:
      if (status_ == SessionStatus::kRunning) status_ = SessionStatus::kPaused;
      break;
    case Action::kResume:
      if (status_ == SessionStatus::kPaused) {
        status_ = SessionStatus::kRunning;
        reanchor(now);
      }
      break;
    case Action::kReset: {
      const bool pending = requested_ != sim_->params();
      sim_ = std::make_unique<Simulation>(requested_);
      if (pending) ++params_version_;
      ring_.clear();
      record_latest();
      status_ = SessionStatus::kRunning;
      resyncs_ = 0;
      reanchor(now);
      break;
    }
    case Action::kStep:
      if (status_ == SessionStatus::kDiverged) break;
      status_ = SessionStatus::kPaused;
      sim_->step();
      if (sim_->status() == RunStatus::kDiverged) {
        status_ = SessionStatus::kDiverged;
      } else {
        record_latest();
      }
      break;
  }
  changed();
  return {};
}

void Session::copy_status_locked(SessionStatusView& v) const {
  v.status = status_;
  if (status_ == SessionStatus::kDiverged) v.reason = sim_->divergence_reason();
  v.params_version = params_version_;
  v.time_scale = time_scale_;
  v.t = sim_->sample().t;
  v.metrics = sim_->metrics();
  v.lag_s = lag_s_;
  v.resyncs = resyncs_;
}

SessionView Session::view() const {
  std::lock_guard lock(m_);
  SessionView v;
  copy_status_locked(v);
  v.id = id_;
  v.label = label_;
  v.created = created_;
  v.in_force = sim_->params();
  v.requested = requested_;
  v.sample = sim_->sample();
  return v;
}

StreamBatch Session::stream_batch(long long after_k, std::size_t max_rows) const {
  std::lock_guard lock(m_);
  StreamBatch b;
  copy_status_locked(b);
  const long long first = std::max(after_k + 1, ring_.first_k());
  const long long last = ring_.last_k();
  b.skipped = ring_.first_k() > after_k + 1 && after_k >= 0 ? ring_.first_k() - after_k - 1 : 0;
  // Newest first, evenly spaced, then back to time order.
  if (last >= first && max_rows > 0) {
    const long long n = last - first + 1;
    const long long rows = static_cast<long long>(max_rows);
    const long long stride = std::max<long long>(1, (n + rows - 1) / rows);
    for (long long k = last; k >= first && b.ks.size() < max_rows; k -= stride) b.ks.push_back(k);
    std::reverse(b.ks.begin(), b.ks.end());
    b.rows.reserve(b.ks.size());
    for (long long k : b.ks) b.rows.push_back(ring_.at(k));
  }
  // Nothing new means the client is at the newest sample, or ahead of it after
  // a reset: either way its cursor becomes the newest sample.
  b.last_k = b.ks.empty() ? last : b.ks.back();
  b.changed = !b.ks.empty();
  return b;
}

bool Session::wait_change(std::uint64_t seen_version, Clock::time_point deadline) const {
  std::unique_lock lock(m_);
  return cv_.wait_until(lock, deadline, [&] { return change_version_ != seen_version; });
}

std::uint64_t Session::change_version() const {
  std::lock_guard lock(m_);
  return change_version_;
}

Session::FrameState Session::frame_state() const {
  std::lock_guard lock(m_);
  FrameState f{sim_->sample(), sim_->params(), {}};
  if (ring_.empty()) return f;
  static constexpr std::size_t kPsi = stream_column("psi");
  static_assert(kPsi < kStreamColumnCount);
  for (long long k : scene::trail_samples(ring_.first_k(), ring_.last_k(), sim_->params().dt)) {
    f.trail_psi.push_back(ring_.at(k)[kPsi]);
  }
  return f;
}

void Session::touch(Clock::time_point now) {
  std::lock_guard lock(m_);
  last_used_ = now;
}

Clock::time_point Session::last_used() const {
  std::lock_guard lock(m_);
  return last_used_;
}

}  // namespace usv::server
