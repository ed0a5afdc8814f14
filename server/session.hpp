// Live sessions: one Simulation each, advanced in real time by a pacer thread,
// with a ring of recent samples that stream clients read at their own pace.
// No HTTP here; server/http_server.cpp composes this with cpp-httplib.
#pragma once

#include <array>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "sim/simulation.hpp"

namespace usv::server {

using Clock = std::chrono::steady_clock;
using nlohmann::json;

enum class SessionStatus { kRunning, kPaused, kDiverged };
const char* status_name(SessionStatus s);

// The sample columns a stream carries, in order.
inline constexpr std::array<const char*, 15> kStreamFields = {
    "t", "psi", "r", "psi_d", "r_d", "q_psi", "q_r", "alpha", "tau", "q_tau", "u", "tau_bar",
    "sigma_hat", "f", "omega"};
using StreamRow = std::array<double, kStreamFields.size()>;
// The index of a column in a StreamRow.
constexpr std::size_t stream_column(std::string_view name) {
  std::size_t i = 0;
  while (i < kStreamFields.size() && name != kStreamFields[i]) ++i;
  return i;
}
StreamRow stream_row(const Sample& s);

// A fixed-capacity ring of the latest rows, indexed by sample number k.
class SampleRing {
 public:
  explicit SampleRing(std::size_t capacity) : rows_(capacity) {}
  void push(long long k, const StreamRow& row);
  void clear() { count_ = 0; }
  // Oldest and newest k held; empty() when nothing is.
  bool empty() const { return count_ == 0; }
  long long first_k() const { return last_k_ - static_cast<long long>(count_) + 1; }
  long long last_k() const { return last_k_; }
  const StreamRow& at(long long k) const { return rows_[static_cast<std::size_t>(k) % rows_.size()]; }
  std::size_t capacity() const { return rows_.size(); }

 private:
  std::vector<StreamRow> rows_;
  std::size_t count_ = 0;
  long long last_k_ = -1;
};

// What a stream client sends in one event.
struct StreamEvent {
  json body;           // the JSON object to send
  long long last_k;    // the newest sample included
  bool changed;        // false: nothing new since the client's cursor (heartbeat)
};

struct ControlResult {
  int http_status = 200;
  std::string error;
  std::string key;  // the field at fault, with an error
};

class Session {
 public:
  Session(std::string id, std::string token, std::string label, const Params& params);

  const std::string& id() const { return id_; }
  const std::string& label() const { return label_; }
  bool token_matches(const std::string& token) const;
  const std::string& token() const { return token_; }  // for the creator's answer only
  std::chrono::system_clock::time_point created() const { return created_; }

  // Pacer: advances to where wall-clock time says the run should be, at most
  // `max_steps` steps; resyncs instead of bursting when it falls behind.
  void advance(Clock::time_point now, long long max_steps);

  // Validated partial change (a JSON object). On success answers the params
  // in force, the on-reset keys still pending, and the new params version.
  std::vector<ParamError> patch_params(const json& change, json& answer);
  ControlResult control(const std::string& action, std::optional<double> time_scale, json& answer);

  json summary() const;  // for GET /api/sessions
  json detail() const;   // for GET /api/sessions/{id}
  // The event for a client whose cursor is `after_k` and that wants at most
  // `max_rows` rows (decimated evenly, always ending with the newest).
  StreamEvent stream_event(long long after_k, std::size_t max_rows) const;

  // Blocks until the session changes or `deadline`; true if it changed.
  bool wait_change(std::uint64_t seen_version, Clock::time_point deadline) const;
  std::uint64_t change_version() const;
  void wake_all() const { cv_.notify_all(); }

  // The current state, for the frame renderer.
  Sample latest_sample() const;
  Params params_in_force() const;
  // Headings every `spacing_s` of sim time back from now, oldest first, at most `count`.
  std::vector<double> trail(double spacing_s, std::size_t count) const;

  void touch(Clock::time_point now);  // a client used the session
  Clock::time_point last_used() const;
  int& streams_open() { return streams_open_; }  // guarded by the manager

 private:
  void reanchor(Clock::time_point now);
  void record_latest();
  json status_json_locked() const;  // what every stream event starts from
  json state_json_locked() const;   // status plus params in force and pending

  const std::string id_, token_, label_;
  const std::chrono::system_clock::time_point created_;

  mutable std::mutex m_;
  mutable std::condition_variable cv_;
  Params requested_;            // includes on-reset values not yet in force
  std::unique_ptr<Simulation> sim_;
  SessionStatus status_ = SessionStatus::kRunning;
  double time_scale_ = 1.0;
  std::uint64_t params_version_ = 1;
  std::uint64_t change_version_ = 0;  // bumps on any change a stream should notice
  SampleRing ring_;
  Clock::time_point anchor_wall_{};
  long long anchor_k_ = 0;
  long long resyncs_ = 0;
  double lag_s_ = 0;
  Clock::time_point last_used_;
  int streams_open_ = 0;
};

struct ManagerOptions {
  std::size_t max_sessions = 256;
  std::chrono::seconds idle_timeout{300};
  std::chrono::milliseconds tick{4};
  long long max_steps_per_tick = 200000;
};

// Owns the sessions and the pacer thread.
class SessionManager {
 public:
  explicit SessionManager(ManagerOptions options);
  ~SessionManager();
  SessionManager(const SessionManager&) = delete;
  SessionManager& operator=(const SessionManager&) = delete;

  // nullptr when max_sessions are open.
  std::shared_ptr<Session> create(const Params& params, const std::string& label);
  std::shared_ptr<Session> find(const std::string& id) const;
  bool remove(const std::string& id);
  std::vector<std::shared_ptr<Session>> list() const;
  std::size_t size() const;

  // Stream accounting, for the stream cap and idle reclaim.
  void stream_opened(Session& s);
  void stream_closed(Session& s);

  void stop();  // stops the pacer and wakes every waiting stream

 private:
  void run();
  void reclaim_idle(Clock::time_point now);

  const ManagerOptions options_;
  mutable std::mutex m_;
  std::map<std::string, std::shared_ptr<Session>> sessions_;
  std::atomic<bool> stopping_{false};
  std::thread pacer_;
};

// 128 random bits or more, hex-encoded, from the OS's generator.
std::string random_hex(std::size_t bytes);

}  // namespace usv::server
