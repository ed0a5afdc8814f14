#include "server/stream_channel.hpp"

#include <cerrno>

#include <algorithm>

namespace usv::server {

StreamChannel::Waiter::Waiter() { sem_init(&sem, 0, 0); }
StreamChannel::Waiter::~Waiter() { sem_destroy(&sem); }

void StreamChannel::Waiter::post() {
  posted = true;
  int v = 0;
  if (sem_getvalue(&sem, &v) == 0 && v > 0) return;  // already awake; a wake-up more is harmless anyway
  sem_post(&sem);
}

void StreamChannel::Waiter::sleep_until(Clock::time_point deadline) {
  // steady_clock is CLOCK_MONOTONIC.
  const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(deadline.time_since_epoch()).count();
  const timespec ts{static_cast<time_t>(ns / 1'000'000'000), static_cast<long>(ns % 1'000'000'000)};
  while (sem_clockwait(&sem, CLOCK_MONOTONIC, &ts) != 0 && errno == EINTR) {
  }
}

void StreamChannel::attach(Waiter& w) {
  std::lock_guard lock(waiters_m_);
  waiters_.push_back(&w);
}

void StreamChannel::detach(Waiter& w) {
  std::lock_guard lock(waiters_m_);
  const auto it = std::find(waiters_.begin(), waiters_.end(), &w);  // one attachment: a hub thread holds one a stream
  if (it != waiters_.end()) waiters_.erase(it);
}

void StreamChannel::wake_all() {
  std::lock_guard lock(waiters_m_);
  for (Waiter* w : waiters_) w->post();  // a waiter between its check and its sleep returns at once
}

void StreamChannel::changed() {
  ++change_version_;
  wake_all();
}

void StreamChannel::close() {
  closed_ = true;
  wake_all();
}

std::shared_ptr<const StreamChannel::SharedEvent> StreamChannel::shared_event(std::int64_t period_ns,
                                                                              std::size_t max_rows, long long tick,
                                                                              std::uint64_t change,
                                                                              long long after_k) const {
  std::lock_guard lock(events_m_);
  std::shared_ptr<const SharedEvent> same_tick;
  for (const auto& e : shared_events_) {
    if (e->period_ns != period_ns || e->max_rows != max_rows || e->tick != tick || e->change != change) continue;
    if (e->after_k == after_k) return e;
    if (!same_tick || e->last_k > same_tick->last_k) same_tick = e;
  }
  return same_tick;
}

void StreamChannel::store_shared_event(std::shared_ptr<const SharedEvent> e) {
  std::lock_guard lock(events_m_);
  if (shared_events_.size() < kSharedEvents) {
    shared_events_.push_back(std::move(e));
    return;
  }
  shared_events_[next_shared_++ % kSharedEvents] = std::move(e);  // the oldest goes
}

}  // namespace usv::server
