// The pacer thread: every `tick` of the wall clock it runs
// SessionManager::tick(now). It never tries to catch up on missed ticks.
#pragma once

#include <atomic>
#include <chrono>
#include <thread>

#include "server/session_manager.hpp"

namespace usv::server {

class Pacer {
 public:
  Pacer(SessionManager& manager, std::chrono::milliseconds tick = std::chrono::milliseconds(10));
  ~Pacer();
  Pacer(const Pacer&) = delete;
  Pacer& operator=(const Pacer&) = delete;
  void stop();  // joins the thread; safe to call twice

 private:
  SessionManager& manager_;
  const std::chrono::milliseconds tick_;
  std::atomic<bool> stopping_{false};
  std::thread thread_;
};

}  // namespace usv::server
