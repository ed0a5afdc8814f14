// The stream hub: a few threads that write every open SSE stream's events
// straight to its socket, never blocking on one. A thread a stream, each
// waking 30 times a second to write its own event, spent most of the
// server's time in wake-ups (docs/BENCHMARKS.md, "A lecture hall"); here a
// hub thread wakes once for every stream due within a couple of
// milliseconds, and a class that follows one run costs one encoding a tick.
//
// The transport hands a stream's socket over once the answer's head is out
// (server/http_transport.hpp); from then on the hub owns it: it writes the
// HTTP/1.1 chunks, non-blocking, and closes it at the end. A client that cannot keep up
// has its events skipped (its next event carries the rows since, decimated,
// and says how many samples it missed once the ring dropped them) and is
// dropped when its socket has not taken a byte for kSlowReaderTimeout.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "server/session.hpp"
#include "server/views.hpp"

namespace usv::server {

inline constexpr auto kHeartbeat = std::chrono::seconds(1);  // a stream with nothing new says so this often
inline constexpr auto kSlowReaderTimeout = std::chrono::seconds(2);
inline constexpr auto kHubSlack = std::chrono::milliseconds(2);  // streams due this soon go out in one wake-up

// What a polled stream (StreamHub::add_polled) says when asked: an event's
// text, or none when nothing changed; whether it was the last (the answer
// then ends cleanly); or that its subject is gone.
struct Poll {
  std::string text;
  bool last = false;
  bool gone = false;
};
using PollFunction = std::function<Poll()>;

// One stream the hub writes.
class HubStream {
 public:
  // kGone: the session was removed (end the answer cleanly, saying so);
  // kDone: a polled stream's last event is out (end the answer cleanly).
  enum class End { kOpen, kGone, kDone, kCut };

 private:
  friend class StreamHub;
  int fd = -1;
  std::shared_ptr<Session> session;  // null for a polled stream
  PollFunction poll;                 // a polled stream's events
  std::chrono::nanoseconds period{}, phase{};
  std::size_t max_rows = 1;
  long long cursor = -1;  // newest sample sent (a stream position)
  // A stream that resumes (Last-Event-ID): its first event's rows, so that
  // the backlog since the cursor keeps the stream's density (2 s of it).
  std::size_t catch_up_rows = 0;
  std::uint64_t seen_change = ~0ull;
  Clock::time_point next_event{}, last_write{}, last_progress{};
  bool first = true;
  std::string pending;  // the part of a chunk the socket did not take yet
  StreamEventWriter writer;
  std::atomic<End> end{End::kOpen};
  std::function<void()> on_end;  // called once the socket is closed
};

class StreamHub {
 public:
  explicit StreamHub(std::size_t threads = 2);
  ~StreamHub();
  StreamHub(const StreamHub&) = delete;
  StreamHub& operator=(const StreamHub&) = delete;

  // Takes over `fd`, a connected socket at the start of a chunked SSE body,
  // for events of `session` at `period` with at most `max_rows` rows each;
  // closes it when the stream ends (the client left, was too slow, the
  // session ended, or the hub stopped), then calls `on_end`.
  // `after_k`: the sample the client already has (its Last-Event-ID; -1:
  // none): the stream continues with the samples after it.
  void add(int fd, std::shared_ptr<Session> session, std::chrono::nanoseconds period, std::size_t max_rows,
           std::function<void()> on_end, long long after_k = -1);
  // Takes over `fd` likewise for events that `poll` makes, asked at most
  // once every `period` (a sweep's progress): it ends after the event poll
  // calls the last, or when poll says its subject is gone.
  void add_polled(int fd, std::chrono::nanoseconds period, PollFunction poll, std::function<void()> on_end);
  // Ends every stream as cut and joins the threads; safe to call twice.
  void stop();

  struct Counters {
    std::uint64_t events_sent = 0;     // data events written (each shared one once per stream)
    std::uint64_t events_encoded = 0;  // documents encoded
    std::uint64_t events_skipped = 0;  // events not sent to a stream whose socket was full
    std::uint64_t dropped_slow = 0;    // streams cut for not reading
  };
  Counters counters() const;

 private:
  struct Thread;
  void start(std::shared_ptr<HubStream> s, std::size_t hash);
  std::vector<std::unique_ptr<Thread>> threads_;
  std::atomic<bool> stopping_{false};
};

}  // namespace usv::server
