#include "server/session.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <random>

#include "tools/usv_io.hpp"

namespace usv::server {
namespace {

constexpr std::size_t kRingCapacity = 4096;  // 4 s at 1x and dt = 1 ms; 80 ms at 50x
constexpr double kResyncLag_s = 0.2;         // behind more than this: drop the backlog
constexpr double kMinTimeScale = 0.1, kMaxTimeScale = 50.0;

}  // namespace

const char* status_name(SessionStatus s) {
  switch (s) {
    case SessionStatus::kRunning: return "running";
    case SessionStatus::kPaused: return "paused";
    case SessionStatus::kDiverged: return "diverged";
  }
  return "unknown";
}

StreamRow stream_row(const Sample& s) {
  return {s.t, s.psi, s.r, s.psi_d, s.r_d, s.q_psi, s.q_r, s.alpha, s.tau, s.q_tau, s.u,
          s.tau_bar, s.sigma_hat, s.f, s.omega};
}

void SampleRing::push(long long k, const StreamRow& row) {
  if (count_ > 0 && k != last_k_ + 1) count_ = 0;  // a gap (reset): start over
  rows_[static_cast<std::size_t>(k) % rows_.size()] = row;
  last_k_ = k;
  count_ = std::min(count_ + 1, rows_.size());
}

std::string random_hex(std::size_t bytes) {
  std::random_device rd;  // libstdc++: the OS's generator (getrandom/urandom)
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out;
  for (std::size_t i = 0; i < bytes; i += 4) {
    const unsigned v = rd();
    for (int b = 0; b < 4 && i + b < bytes; ++b) {
      const unsigned byte = (v >> (8 * b)) & 0xffu;
      out += kHex[byte >> 4];
      out += kHex[byte & 0xf];
    }
  }
  return out;
}

Session::Session(std::string id, std::string token, std::string label, const Params& params)
    : id_(std::move(id)),
      token_(std::move(token)),
      label_(std::move(label)),
      created_(std::chrono::system_clock::now()),
      requested_(params),
      sim_(std::make_unique<Simulation>(params)),
      ring_(kRingCapacity),
      last_used_(Clock::now()) {
  record_latest();
  reanchor(Clock::now());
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

void Session::record_latest() { ring_.push(sim_->sample().k, stream_row(sim_->sample())); }

void Session::advance(Clock::time_point now, long long max_steps) {
  std::lock_guard lock(m_);
  if (status_ != SessionStatus::kRunning) return;
  const double dt = sim_->params().dt;
  const double elapsed_s = std::chrono::duration<double>(now - anchor_wall_).count();
  const long long target_k = anchor_k_ + static_cast<long long>(elapsed_s * time_scale_ / dt);
  long long budget = std::min(target_k - sim_->sample().k, max_steps);
  for (; budget > 0; --budget) {
    sim_->step();
    if (sim_->status() == RunStatus::kDiverged) {
      status_ = SessionStatus::kDiverged;
      ++change_version_;
      cv_.notify_all();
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

std::vector<ParamError> Session::patch_params(const json& change, json& answer) {
  std::lock_guard lock(m_);
  Params next = requested_;
  std::vector<ParamError> errors = io::apply_json(change, next);
  if (!errors.empty()) return errors;
  requested_ = next;
  sim_->apply_live(requested_);  // between two steps: the pacer holds this lock while stepping
  ++params_version_;
  ++change_version_;
  cv_.notify_all();
  answer = state_json_locked();
  return {};
}

ControlResult Session::control(const std::string& action, std::optional<double> time_scale,
                               json& answer) {
  std::lock_guard lock(m_);
  const auto now = Clock::now();
  if (time_scale) {
    if (!std::isfinite(*time_scale) || *time_scale < kMinTimeScale || *time_scale > kMaxTimeScale) {
      return {400, "time_scale must be a number from 0.1 to 50.", "time_scale"};
    }
  }
  if (!action.empty() && action != "pause" && action != "resume" && action != "reset" &&
      action != "step") {
    return {400, "action must be one of pause, resume, reset, step.", "action"};
  }
  if (time_scale) {
    time_scale_ = *time_scale;
    reanchor(now);
  }
  if (action == "pause" && status_ == SessionStatus::kRunning) {
    status_ = SessionStatus::kPaused;
  } else if (action == "resume" && status_ == SessionStatus::kPaused) {
    status_ = SessionStatus::kRunning;
    reanchor(now);
  } else if (action == "reset") {
    const bool pending = io::params_to_json(requested_) != io::params_to_json(sim_->params());
    sim_ = std::make_unique<Simulation>(requested_);
    if (pending) ++params_version_;
    ring_.clear();
    record_latest();
    status_ = SessionStatus::kRunning;
    resyncs_ = 0;
    reanchor(now);
  } else if (action == "step" && status_ != SessionStatus::kDiverged) {
    status_ = SessionStatus::kPaused;
    sim_->step();
    if (sim_->status() == RunStatus::kDiverged) {
      status_ = SessionStatus::kDiverged;
    } else {
      record_latest();
    }
  }
  ++change_version_;
  cv_.notify_all();
  answer = state_json_locked();
  return {};
}

json Session::status_json_locked() const {
  json j = {{"id", id_},
            {"label", label_},
            {"status", status_name(status_)},
            {"params_version", params_version_},
            {"time_scale", time_scale_},
            {"t", sim_->sample().t}};
  if (status_ == SessionStatus::kDiverged) j["reason"] = sim_->divergence_reason();
  return j;
}

json Session::state_json_locked() const {
  json pending = json::object();
  const json in_force = io::params_to_json(sim_->params()), wanted = io::params_to_json(requested_);
  for (const auto& [key, value] : wanted.items()) {
    if (in_force[key] != value) pending[key] = value;
  }
  json j = status_json_locked();
  j["params"] = in_force;
  j["pending_on_reset"] = pending;
  return j;
}

json Session::summary() const {
  std::lock_guard lock(m_);
  const auto created_s =
      std::chrono::duration_cast<std::chrono::seconds>(created_.time_since_epoch()).count();
  json j = {{"id", id_},
            {"label", label_},
            {"created", created_s},
            {"status", status_name(status_)},
            {"params", io::params_to_json(sim_->params())},
            {"t", sim_->sample().t}};
  return j;
}

json Session::detail() const {
  std::lock_guard lock(m_);
  json j = state_json_locked();
  json sample = json::object();
  const Sample& s = sim_->sample();
  for (const auto& f : io::sample_fields()) sample[std::string(f.name)] = s.*f.member;
  sample["k"] = s.k;
  j["sample"] = sample;
  j["metrics"] = io::metrics_to_json(sim_->metrics());
  j["lag_s"] = lag_s_;
  j["resyncs"] = resyncs_;
  j["created"] = std::chrono::duration_cast<std::chrono::seconds>(created_.time_since_epoch()).count();
  return j;
}

StreamEvent Session::stream_event(long long after_k, std::size_t max_rows) const {
  std::lock_guard lock(m_);
  StreamEvent ev;
  const long long first = std::max(after_k + 1, ring_.first_k());
  const long long last = ring_.last_k();
  const long long skipped = ring_.first_k() > after_k + 1 && after_k >= 0 ? ring_.first_k() - after_k - 1 : 0;
  // Newest first, evenly spaced, then back to time order.
  std::vector<long long> ks;
  if (last >= first && max_rows > 0) {
    const long long n = last - first + 1;
    const long long stride =
        std::max<long long>(1, (n + static_cast<long long>(max_rows) - 1) / static_cast<long long>(max_rows));
    for (long long k = last; k >= first && ks.size() < max_rows; k -= stride) ks.push_back(k);
    std::reverse(ks.begin(), ks.end());
  }
  json samples = json::object();
  samples["k"] = ks;
  for (std::size_t c = 0; c < kStreamFields.size(); ++c) {
    json col = json::array();
    for (long long k : ks) col.push_back(ring_.at(k)[c]);
    samples[kStreamFields[c]] = std::move(col);
  }
  ev.body = status_json_locked();
  ev.body["samples"] = std::move(samples);
  ev.body["metrics"] = io::metrics_to_json(sim_->metrics());
  ev.body["lag_s"] = lag_s_;
  ev.body["resyncs"] = resyncs_;
  if (skipped > 0) ev.body["skipped"] = skipped;
  // Nothing new means the client is at the newest sample, or ahead of it after
  // a reset: either way its cursor becomes the newest sample.
  ev.last_k = ks.empty() ? last : ks.back();
  ev.changed = !ks.empty();
  return ev;
}

bool Session::wait_change(std::uint64_t seen_version, Clock::time_point deadline) const {
  std::unique_lock lock(m_);
  return cv_.wait_until(lock, deadline, [&] { return change_version_ != seen_version; });
}

std::uint64_t Session::change_version() const {
  std::lock_guard lock(m_);
  return change_version_;
}

Sample Session::latest_sample() const {
  std::lock_guard lock(m_);
  return sim_->sample();
}

Params Session::params_in_force() const {
  std::lock_guard lock(m_);
  return sim_->params();
}

std::vector<double> Session::trail(double spacing_s, std::size_t count) const {
  std::lock_guard lock(m_);
  std::vector<double> out;
  if (ring_.empty()) return out;
  static constexpr std::size_t kPsiColumn = stream_column("psi");
  static_assert(kPsiColumn < kStreamFields.size());
  const long long step = std::max<long long>(1, std::llround(spacing_s / sim_->params().dt));
  for (long long k = ring_.last_k(); k >= ring_.first_k() && out.size() < count; k -= step) {
    out.push_back(ring_.at(k)[kPsiColumn]);
  }
  std::reverse(out.begin(), out.end());
  return out;
}

void Session::touch(Clock::time_point now) {
  std::lock_guard lock(m_);
  last_used_ = now;
}

Clock::time_point Session::last_used() const {
  std::lock_guard lock(m_);
  return last_used_;
}

SessionManager::SessionManager(ManagerOptions options)
    : options_(options), pacer_([this] { run(); }) {}

SessionManager::~SessionManager() { stop(); }

void SessionManager::stop() {
  if (stopping_.exchange(true)) return;
  if (pacer_.joinable()) pacer_.join();
  for (const auto& s : list()) s->wake_all();
}

std::shared_ptr<Session> SessionManager::create(const Params& params, const std::string& label) {
  std::lock_guard lock(m_);
  if (sessions_.size() >= options_.max_sessions) return nullptr;
  std::string id;
  do {
    id = random_hex(8);
  } while (sessions_.count(id) != 0);
  auto s = std::make_shared<Session>(id, random_hex(32), label, params);
  sessions_[id] = s;
  return s;
}

std::shared_ptr<Session> SessionManager::find(const std::string& id) const {
  std::lock_guard lock(m_);
  auto it = sessions_.find(id);
  return it == sessions_.end() ? nullptr : it->second;
}

bool SessionManager::remove(const std::string& id) {
  std::shared_ptr<Session> s;
  {
    std::lock_guard lock(m_);
    auto it = sessions_.find(id);
    if (it == sessions_.end()) return false;
    s = it->second;
    sessions_.erase(it);
  }
  s->wake_all();
  return true;
}

std::vector<std::shared_ptr<Session>> SessionManager::list() const {
  std::lock_guard lock(m_);
  std::vector<std::shared_ptr<Session>> out;
  for (const auto& [id, s] : sessions_) out.push_back(s);
  return out;
}

std::size_t SessionManager::size() const {
  std::lock_guard lock(m_);
  return sessions_.size();
}

void SessionManager::stream_opened(Session& s) {
  std::lock_guard lock(m_);
  ++s.streams_open();
}

void SessionManager::stream_closed(Session& s) {
  {
    std::lock_guard lock(m_);
    --s.streams_open();
  }
  s.touch(Clock::now());
}

void SessionManager::reclaim_idle(Clock::time_point now) {
  std::vector<std::shared_ptr<Session>> gone;
  {
    std::lock_guard lock(m_);
    for (auto it = sessions_.begin(); it != sessions_.end();) {
      Session& s = *it->second;
      if (s.streams_open() == 0 && now - s.last_used() > options_.idle_timeout) {
        gone.push_back(it->second);
        it = sessions_.erase(it);
      } else {
        ++it;
      }
    }
  }
  for (auto& s : gone) s->wake_all();
}

void SessionManager::run() {
  auto next = Clock::now();
  auto next_reclaim = next + std::chrono::seconds(1);
  while (!stopping_.load()) {
    next += options_.tick;
    const auto now = Clock::now();
    if (next < now) next = now;  // never try to catch up on missed ticks
    for (const auto& s : list()) s->advance(now, options_.max_steps_per_tick);
    if (now >= next_reclaim) {
      reclaim_idle(now);
      next_reclaim = now + std::chrono::seconds(1);
    }
    std::this_thread::sleep_until(next);
  }
}

}  // namespace usv::server
