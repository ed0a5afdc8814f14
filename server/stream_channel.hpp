// A session's stream channel: what its streams share, apart from the run
// itself. The live run (server/session.hpp) bumps the change version and
// wakes the hub threads attached; the hub keeps here the events it made, so
// that a class following one run costs one encoding a tick; and it counts
// the streams open, so that a followed session is never reclaimed as idle.
// Its own two small locks never wait on the run's.
#pragma once

#include <semaphore.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace usv::server {

using Clock = std::chrono::steady_clock;

class StreamChannel {
 public:
  // What a stream hub thread sleeps on between its events: a semaphore, so
  // that the hub and the pacer never queue on a lock to wake up, and a
  // sleep costs one futex call (a condition variable's lock costs a second
  // one on every wake-up). A change and close() post to every waiter
  // attached (once per attachment).
  struct Waiter {
    Waiter();
    ~Waiter();
    Waiter(const Waiter&) = delete;
    Waiter& operator=(const Waiter&) = delete;
    void post();
    void sleep_until(Clock::time_point deadline);  // returns early after a post
    // Whether a post came since the last call (a change, a close, a new stream).
    bool take_posted() { return posted.exchange(false); }
    sem_t sem;
    std::atomic<bool> posted{false};
  };
  void attach(Waiter& w);
  void detach(Waiter& w);

  // Something a stream should notice changed: the version bumps, the
  // waiters wake.
  void changed();
  std::uint64_t change_version() const { return change_version_.load(); }
  // The session was removed (deleted or reclaimed): its streams end.
  void close();
  bool closed() const { return closed_.load(); }

  // The streams open on the session.
  void stream_opened() { ++streams_open_; }
  void stream_closed() { --streams_open_; }
  int streams_open() const { return streams_open_.load(); }

  // The stream events made last, shared by every stream of the session of
  // the same kind (a rate and a size) that is due at the same tick from the
  // same cursor. A change between two ticks splits a class in two (those
  // sent before it, those after); each half shares its own event.
  struct SharedEvent {
    std::int64_t period_ns = 0;
    std::size_t max_rows = 0;
    long long tick = 0;           // which tick of the period it was made for
    std::uint64_t change = 0;     // the change version it was made at
    long long after_k = -1, last_k = -1;  // it carries the rows (after_k, last_k]
    std::string text;             // "data: ...\n\n"
  };
  // The event for (period, max_rows) made at `tick` and `change` from
  // `after_k`; failing that, the one of that tick and change that reaches
  // furthest (a stream joins it with rows up to its end); else null.
  std::shared_ptr<const SharedEvent> shared_event(std::int64_t period_ns, std::size_t max_rows, long long tick,
                                                  std::uint64_t change, long long after_k) const;
  void store_shared_event(std::shared_ptr<const SharedEvent> e);

 private:
  void wake_all();

  std::atomic<std::uint64_t> change_version_{0};
  std::atomic<bool> closed_{false};
  std::atomic<int> streams_open_{0};

  std::mutex waiters_m_;
  std::vector<Waiter*> waiters_;

  mutable std::mutex events_m_;
  static constexpr std::size_t kSharedEvents = 8;  // kinds of stream and cursors of one tick are few
  std::vector<std::shared_ptr<const SharedEvent>> shared_events_;
  std::size_t next_shared_ = 0;
};

}  // namespace usv::server
