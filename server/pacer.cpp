#include "server/pacer.hpp"

namespace usv::server {

Pacer::Pacer(SessionManager& manager, std::chrono::milliseconds tick)
    : manager_(manager), tick_(tick), thread_([this] {
        auto next = Clock::now();
        while (!stopping_.load()) {
          next += tick_;
          const auto now = Clock::now();
          if (next < now) next = now;  // never try to catch up on missed ticks
          manager_.tick(now);
          std::this_thread::sleep_until(next);
        }
      }) {}

Pacer::~Pacer() { stop(); }

void Pacer::stop() {
  stopping_ = true;
  if (thread_.joinable()) thread_.join();
}

}  // namespace usv::server
