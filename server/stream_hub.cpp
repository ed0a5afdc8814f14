#include "server/stream_hub.hpp"

#include <sys/socket.h>
#include <sys/uio.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <functional>

#include "server/http_message.hpp"

namespace usv::server {

// One hub thread and the streams it writes. A session's streams all go to
// the same thread (by its id), so that its followers share one encoding.
struct StreamHub::Thread {
  explicit Thread(std::atomic<bool>& stopping) : stopping(stopping), thread([this] { run(); }) {}
  ~Thread() {
    if (thread.joinable()) thread.join();
  }

  void add(std::shared_ptr<HubStream> s) {
    {
      std::lock_guard lock(m);
      incoming.push_back(std::move(s));
    }
    wake.post();
  }

  void run();
  void take_incoming();
  // One event (or heartbeat) for `s` if it is due or its session changed.
  void step(HubStream& s, Clock::time_point now);
  // A polled stream: asked for its event when due.
  void step_polled(HubStream& s, Clock::time_point now);
  std::shared_ptr<const StreamChannel::SharedEvent> make_event(HubStream& s, long long tick, std::uint64_t change);
  // Writes what it can of `text` as one chunk without blocking, keeping the
  // rest in `pending`; false when the socket failed.
  bool send_chunk(HubStream& s, std::string_view text, Clock::time_point now);
  bool flush(HubStream& s, Clock::time_point now);
  void finish(HubStream& s, HubStream::End how);
  static void close_stream(HubStream& s, HubStream::End how);

  std::atomic<bool>& stopping;
  std::mutex m;
  std::vector<std::shared_ptr<HubStream>> incoming;  // guarded by m
  std::vector<std::shared_ptr<HubStream>> streams;   // this thread's own
  StreamChannel::Waiter wake;  // posted by add(), stop() and every change of a session with a stream here
  std::atomic<std::uint64_t> sent{0}, encoded{0}, skipped{0}, dropped{0};
  std::thread thread;  // last: starts once the rest exists
};

void StreamHub::Thread::run() {
  while (true) {
    take_incoming();
    if (stopping.load()) {
      for (auto& s : streams) finish(*s, HubStream::End::kCut);
      streams.clear();
      return;
    }
    // Without a post since the last pass (no change, close or new stream), a
    // stream that is not due has nothing to do: it is not even looked at
    // (its session's counters live in 1,000 other cache lines).
    const bool posted = wake.take_posted();
    const auto now = Clock::now();
    auto earliest = now + std::chrono::milliseconds(50);
    for (std::size_t i = 0; i < streams.size();) {
      HubStream& s = *streams[i];
      if (!posted && now + kHubSlack < s.next_event) {
        earliest = std::min(earliest, s.next_event);
        ++i;
        continue;
      }
      step(s, now);
      if (s.end.load() != HubStream::End::kOpen) {
        streams[i] = std::move(streams.back());
        streams.pop_back();
        continue;
      }
      earliest = std::min(earliest, s.next_event);
      ++i;
    }
    wake.sleep_until(earliest);
  }
}

void StreamHub::Thread::take_incoming() {
  std::vector<std::shared_ptr<HubStream>> fresh;
  {
    std::lock_guard lock(m);
    fresh.swap(incoming);
  }
  for (auto& s : fresh) {
    if (s->session) s->session->channel().attach(wake);
    streams.push_back(std::move(s));
  }
}

// A stream's end: a session that is gone says so and ends the chunked
// answer cleanly (best effort: the socket may be full); then the socket closes.
void StreamHub::Thread::close_stream(HubStream& s, HubStream::End how) {
  if (how == HubStream::End::kGone && s.session) {
    const std::string bye = http::chunk("event: gone\ndata: {\"status\":\"gone\"}\n\n") + http::chunk("");
    [[maybe_unused]] const ssize_t put = ::send(s.fd, bye.data(), bye.size(), MSG_DONTWAIT | MSG_NOSIGNAL);
  } else if (how == HubStream::End::kGone || how == HubStream::End::kDone) {
    const std::string end = http::chunk("");  // the chunked answer's end
    [[maybe_unused]] const ssize_t put = ::send(s.fd, end.data(), end.size(), MSG_DONTWAIT | MSG_NOSIGNAL);
  }
  s.end = how;
  ::shutdown(s.fd, SHUT_RDWR);
  ::close(s.fd);
  if (s.on_end) s.on_end();
}

void StreamHub::Thread::finish(HubStream& s, HubStream::End how) {
  if (s.session) s.session->channel().detach(wake);
  close_stream(s, how);
}

void StreamHub::Thread::step_polled(HubStream& s, Clock::time_point now) {
  if (now + kHubSlack < s.next_event) return;
  s.next_event = now + s.period;
  if (!flush(s, now)) return finish(s, HubStream::End::kCut);
  if (!s.pending.empty()) {  // still full from before: ask again next time, or give up on it
    if (now - s.last_progress > kSlowReaderTimeout) {
      ++dropped;
      finish(s, HubStream::End::kCut);
    }
    return;
  }
  const Poll p = s.poll();
  if (p.gone) return finish(s, HubStream::End::kGone);
  if (p.text.empty()) return;
  ++sent;
  ++encoded;
  s.last_write = now;
  if (!send_chunk(s, p.text, now)) return finish(s, HubStream::End::kCut);
  if (p.last) finish(s, flush(s, now) && s.pending.empty() ? HubStream::End::kDone : HubStream::End::kCut);
}

void StreamHub::Thread::step(HubStream& s, Clock::time_point now) {
  if (!s.session) return step_polled(s, now);
  Session& session = *s.session;
  if (session.channel().closed()) {  // deleted or reclaimed: the connection's thread ends the answer
    finish(s, flush(s, now) && s.pending.empty() ? HubStream::End::kGone : HubStream::End::kCut);
    return;
  }
  const std::uint64_t change = session.channel().change_version();
  const bool due = now + kHubSlack >= s.next_event;
  if (!due && (change == s.seen_change || s.first)) return;  // a change is sent at once
  const long long tick = (now.time_since_epoch() - s.phase) / s.period;
  s.next_event = Clock::time_point((tick + 1) * s.period + s.phase);
  if (!flush(s, now)) return finish(s, HubStream::End::kCut);
  if (!s.pending.empty()) {  // the socket is still full from before: skip, or give up on it
    if (now - s.last_progress > kSlowReaderTimeout) {
      ++dropped;
      return finish(s, HubStream::End::kCut);
    }
    ++skipped;
    return;
  }
  const auto event = make_event(s, tick, change);
  std::string_view text = event->text;
  std::string first;
  if (s.first) {
    first = "retry: 1000\n" + event->text;
    text = first;
  } else if (text.empty() && now - s.last_write >= kHeartbeat) {
    text = ": heartbeat\n\n";  // paused or diverged: nothing new to say
  }
  s.first = false;
  s.seen_change = change;
  s.cursor = event->last_k;
  if (text.empty()) return;
  if (!event->text.empty()) ++sent;
  s.last_write = now;
  if (!send_chunk(s, text, now)) finish(s, HubStream::End::kCut);
}

// The event `s` sends at `tick`: the one its session's other streams of the
// same kind share when it comes from the same cursor (made here if no stream
// of that tick made it yet), else its own, with rows up to where the shared
// one ends so that it joins them at the next tick.
std::shared_ptr<const StreamChannel::SharedEvent> StreamHub::Thread::make_event(HubStream& s, long long tick,
                                                                          std::uint64_t change) {
  Session& session = *s.session;
  const std::int64_t period = s.period.count();
  auto encode = [&](const StreamBatch& b) {
    auto e = std::make_shared<StreamChannel::SharedEvent>();
    e->period_ns = period;
    e->max_rows = s.max_rows;
    e->tick = tick;
    e->change = change;
    e->after_k = s.cursor;
    e->last_k = b.last_k;
    if (b.changed || change != s.seen_change) {
      s.writer.write(e->text, session.id(), session.label(), b);
      ++encoded;
    }
    return e;
  };
  auto shared = session.channel().shared_event(period, s.max_rows, tick, change, s.cursor);
  if (shared && shared->after_k == s.cursor) return shared;
  // None from this cursor: make it (to the end of this tick's furthest one,
  // if there is one, so that this stream joins the others from the next
  // tick), and share it with the streams at the same cursor.
  const long long up_to = shared && shared->last_k >= s.cursor ? shared->last_k : -1;
  const StreamBatch b = session.stream_batch(s.cursor, std::max(s.max_rows, s.catch_up_rows), s.catch_up_rows > 0 ? -1 : up_to);
  // Until the resumed stream's first rows have gone out (a client ahead of a
  // restored session waits for it, and the run may then come in a burst).
  if (b.changed) s.catch_up_rows = 0;
  auto made = encode(b);
  if (b.changed) session.channel().store_shared_event(made);  // rows to share; a bare change is this stream's
  return made;
}

bool StreamHub::Thread::send_chunk(HubStream& s, std::string_view text, Clock::time_point now) {
  char head[24];
  const int n = std::snprintf(head, sizeof head, "%zx\r\n", text.size());
  static constexpr char kTail[] = "\r\n";
  iovec parts[3] = {{head, static_cast<std::size_t>(n)},
                    {const_cast<char*>(text.data()), text.size()},
                    {const_cast<char*>(kTail), 2}};
  const std::size_t total = static_cast<std::size_t>(n) + text.size() + 2;
  msghdr msg{};
  msg.msg_iov = parts;
  msg.msg_iovlen = 3;
  ssize_t put = ::sendmsg(s.fd, &msg, MSG_DONTWAIT | MSG_NOSIGNAL);
  if (put < 0) {
    if (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) return false;
    put = 0;
  }
  if (put > 0) s.last_progress = now;
  if (static_cast<std::size_t>(put) < total) {  // keep the rest for later, in order
    s.pending.assign(head, static_cast<std::size_t>(n)).append(text).append(kTail, 2);
    s.pending.erase(0, static_cast<std::size_t>(put));
  }
  return true;
}

bool StreamHub::Thread::flush(HubStream& s, Clock::time_point now) {
  while (!s.pending.empty()) {
    const ssize_t put = ::send(s.fd, s.pending.data(), s.pending.size(), MSG_DONTWAIT | MSG_NOSIGNAL);
    if (put < 0) return errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR;
    s.pending.erase(0, static_cast<std::size_t>(put));
    s.last_progress = now;
  }
  return true;
}

StreamHub::StreamHub(std::size_t threads) {
  for (std::size_t i = 0; i < std::max<std::size_t>(1, threads); ++i) threads_.push_back(std::make_unique<Thread>(stopping_));
}

StreamHub::~StreamHub() { stop(); }

void StreamHub::add(int fd, std::shared_ptr<Session> session, std::chrono::nanoseconds period, std::size_t max_rows,
                    std::function<void()> on_end, long long after_k) {
  auto s = std::make_shared<HubStream>();
  s->fd = fd;
  s->cursor = after_k;
  if (after_k >= 0) {
    const auto events_per_s = std::chrono::seconds(1) / std::max(period, std::chrono::nanoseconds(1));
    s->catch_up_rows = std::min<std::size_t>(kRingCapacity, max_rows * static_cast<std::size_t>(std::max<long long>(1, 2 * events_per_s)));
  }
  s->on_end = std::move(on_end);
  s->period = period;
  const std::size_t h = std::hash<std::string>{}(session->id());
  // The session's phase within the period: its streams are due together,
  // different sessions' spread over the period.
  s->phase = std::chrono::nanoseconds(static_cast<std::int64_t>(h % static_cast<std::size_t>(period.count())));
  s->max_rows = max_rows;
  s->session = std::move(session);
  start(std::move(s), h);
}

void StreamHub::add_polled(int fd, std::chrono::nanoseconds period, PollFunction poll, std::function<void()> on_end) {
  auto s = std::make_shared<HubStream>();
  s->fd = fd;
  s->on_end = std::move(on_end);
  s->period = period;
  s->poll = std::move(poll);
  start(std::move(s), static_cast<std::size_t>(fd) * 7);
}

void StreamHub::start(std::shared_ptr<HubStream> s, std::size_t hash) {
  s->last_progress = Clock::now();
  // A fixed send buffer (no autotuning): a reader that stops reading fills
  // it within about a second of events, instead of after megabytes.
  const int sndbuf = 128 * 1024;
  ::setsockopt(s->fd, SOL_SOCKET, SO_SNDBUF, &sndbuf, sizeof sndbuf);
  if (stopping_.load()) return Thread::close_stream(*s, HubStream::End::kCut);
  threads_[(hash / 7) % threads_.size()]->add(std::move(s));
}

void StreamHub::stop() {
  if (stopping_.exchange(true)) return;
  for (auto& t : threads_) t->wake.post();
  for (auto& t : threads_) {
    if (t->thread.joinable()) t->thread.join();
  }
  for (auto& t : threads_) {  // streams added while it stopped
    std::lock_guard lock(t->m);
    for (auto& s : t->incoming) Thread::close_stream(*s, HubStream::End::kCut);
    t->incoming.clear();
  }
}

StreamHub::Counters StreamHub::counters() const {
  Counters c;
  for (const auto& t : threads_) {
    c.events_sent += t->sent.load();
    c.events_encoded += t->encoded.load();
    c.events_skipped += t->skipped.load();
    c.dropped_slow += t->dropped.load();
  }
  return c;
}

}  // namespace usv::server
