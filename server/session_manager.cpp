#include "server/session_manager.hpp"

#include "server/ids.hpp"

namespace usv::server {

std::shared_ptr<Session> SessionManager::add(
    const std::function<std::shared_ptr<Session>(std::string id, std::string token)>& make) {
  std::lock_guard lock(m_);
  if (sessions_.size() >= options_.max_sessions) return nullptr;
  std::string id;
  do {
    id = random_id(options_.id_prefix);
  } while (sessions_.count(id) != 0);
  auto s = make(id, random_hex(32));
  sessions_[id] = s;
  return s;
}

std::shared_ptr<Session> SessionManager::create(const Params& params, const std::string& label,
                                                Clock::time_point now, const std::optional<Overrides>& comparison) {
  return add([&](std::string id, std::string token) {
    return std::make_shared<Session>(std::move(id), std::move(token), label, params, now, comparison, options_.sink);
  });
}

std::shared_ptr<Session> SessionManager::create(const Experiment& x, const std::string& label, Clock::time_point now) {
  return add([&](std::string id, std::string token) {
    return std::make_shared<Session>(std::move(id), std::move(token), label, x, now, options_.sink);
  });
}

bool SessionManager::adopt(std::shared_ptr<Session> s) {
  std::lock_guard lock(m_);
  if (sessions_.size() >= options_.max_sessions || sessions_.count(s->id()) != 0) return false;
  sessions_[s->id()] = std::move(s);
  return true;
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
  s->close();
  if (options_.on_removed) options_.on_removed(id);
  return true;
}

std::vector<std::shared_ptr<Session>> SessionManager::list() const {
  std::lock_guard lock(m_);
  std::vector<std::shared_ptr<Session>> out;
  out.reserve(sessions_.size());
  for (const auto& [id, s] : sessions_) out.push_back(s);
  return out;
}

std::size_t SessionManager::size() const {
  std::lock_guard lock(m_);
  return sessions_.size();
}

void SessionManager::stream_opened(Session& s) {
  std::lock_guard lock(m_);
  s.channel().stream_opened();
}

void SessionManager::stream_closed(Session& s, Clock::time_point now) {
  {
    std::lock_guard lock(m_);
    s.channel().stream_closed();
  }
  s.touch(now);
}

void SessionManager::tick(Clock::time_point now) {
  for (const auto& s : list()) s->advance(now, options_.max_steps_per_tick);
  if (now >= next_reclaim_) {
    reclaim_idle(now);
    next_reclaim_ = now + std::chrono::seconds(1);
  }
}

void SessionManager::reclaim_idle(Clock::time_point now) {
  std::vector<std::shared_ptr<Session>> gone;
  {
    std::lock_guard lock(m_);
    for (auto it = sessions_.begin(); it != sessions_.end();) {
      Session& s = *it->second;
      if (s.channel().streams_open() == 0 && now - s.last_used() > options_.idle_timeout) {
        gone.push_back(it->second);
        it = sessions_.erase(it);
      } else {
        ++it;
      }
    }
  }
  for (auto& s : gone) {
    s->close();
    if (options_.on_removed) options_.on_removed(s->id());
  }
}

}  // namespace usv::server
