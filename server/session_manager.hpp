// The sessions of a server: create, find, remove, list, stream accounting,
// and tick(now), one step of the pacer: every running session advanced to
// `now`, idle ones reclaimed. No thread of its own (server/pacer.hpp runs
// tick on the wall clock), so a test drives it with any clock it likes.
#pragma once

#include <chrono>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "server/session.hpp"

namespace usv::server {

struct ManagerOptions {
  std::size_t max_sessions = 256;
  std::chrono::seconds idle_timeout{300};
  long long max_steps_per_tick = 200000;
  std::string id_prefix;  // of every session id: the server's id (random_id)
  EventSink sink;         // every new session's changes go there first (the journal); none: not kept
  std::function<void(const std::string& id)> on_removed;  // a session deleted or reclaimed (the journal forgets it)
};

class SessionManager {
 public:
  explicit SessionManager(ManagerOptions options) : options_(options) {}
  SessionManager(const SessionManager&) = delete;
  SessionManager& operator=(const SessionManager&) = delete;

  // nullptr when max_sessions are open.
  std::shared_ptr<Session> create(const Params& params, const std::string& label, Clock::time_point now,
                                  const std::optional<Overrides>& comparison = std::nullopt);
  // A session that replays the experiment `x` (validated), then carries on.
  std::shared_ptr<Session> create(const Experiment& x, const std::string& label, Clock::time_point now);
  // A session made again after a restart (Session::restore); false when
  // max_sessions are open or its id is taken.
  bool adopt(std::shared_ptr<Session> s);
  std::shared_ptr<Session> find(const std::string& id) const;
  bool remove(const std::string& id);
  std::vector<std::shared_ptr<Session>> list() const;
  std::size_t size() const;

  // Stream accounting, for idle reclaim: a session with a stream open is never idle.
  void stream_opened(Session& s);
  void stream_closed(Session& s, Clock::time_point now);

  // One pacer step at `now`: advances every session, and once a second of
  // `now` reclaims the sessions idle for longer than idle_timeout.
  void tick(Clock::time_point now);


 private:
  void reclaim_idle(Clock::time_point now);
  std::shared_ptr<Session> add(const std::function<std::shared_ptr<Session>(std::string id, std::string token)>& make);

  const ManagerOptions options_;
  mutable std::mutex m_;
  std::map<std::string, std::shared_ptr<Session>> sessions_;
  Clock::time_point next_reclaim_{};
};

}  // namespace usv::server
