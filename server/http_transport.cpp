// GCC 12 to 14 warn -Wmaybe-uninitialized inside libstdc++'s own regex
// compiler wherever a std::regex is built with optimization (GCC bug 105616,
// a false positive): off for this file, the only one that builds regexes.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include "server/http_transport.hpp"

#include "server/sockets.hpp"

#include <netinet/in.h>
#include <netinet/tcp.h>
#include <sys/epoll.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <thread>
#include <unordered_set>

namespace usv::server::http {
namespace {

using Clock = std::chrono::steady_clock;

constexpr std::size_t kReadChunk = 16 * 1024;

// One connection. While it is armed in epoll only the loop thread touches
// it; while a worker has it (`busy`), only that worker does, and hands it
// back through the transport's lock (`returned`, `finished`, `released`):
// the loop thread alone arms, closes and frees it.
struct Conn {
  int fd = -1;
  std::string in;  // bytes received and not yet parsed
  std::string remote_addr;
  int remote_port = 0;
  bool peer_closed = false;    // the client half-closed (or closed) its side
  bool sent_continue = false;  // "100 Continue" went out for the request being read
  Clock::time_point started{};   // the first byte of the request being read came
  Clock::time_point deadline{};  // closed then unless a request is whole
  bool busy = false;  // the loop thread's own: a worker has it
};

}  // namespace

struct Transport::Impl {
  explicit Impl(TransportOptions o) : options(std::move(o)) {}

  struct Route {
    std::string method;
    std::regex pattern;
    Handler handler;
  };
  // A parsed request (or the error that stands for one) for a worker.
  struct Job {
    Conn* conn;
    ParseResult parse;
    Request request;
  };

  TransportOptions options;
  std::vector<Route> routes;
  Handler after;
  std::function<void(Response&, int, const std::string&)> render_error = [](Response& res, int status, const std::string& m) {
    res.status = status;
    res.set_content(m, "text/plain");
  };

  int listen_fd = -1, epoll_fd = -1, wake_fd = -1;
  std::atomic<bool> stopping{false};
  std::unordered_set<Conn*> conns;  // the loop thread's

  std::mutex m;  // guards jobs, finished, released, returned
  std::condition_variable job_ready;
  std::deque<Job> jobs;
  std::vector<Conn*> finished;  // to close (the loop thread closes and frees)
  std::vector<Conn*> released;  // handed over: to free without closing
  // Given back by a worker, with the time its next request may take: armed
  // again by the loop thread, which alone arms and closes the connections
  // it keeps (a worker's epoll_ctl raced with the loop's close of the same
  // descriptor: ThreadSanitizer, g++ 14).
  std::vector<std::pair<Conn*, std::chrono::milliseconds>> returned;
  std::vector<std::thread> workers;

  // --- the loop thread ---
  void loop();
  void accept_all();
  void on_readable(Conn* c);
  void parse_next(Conn* c);  // with c's bytes: a job, or re-arm, or close
  void rearm(Conn* c, std::chrono::milliseconds within);
  void close_conn(Conn* c);
  void take_finished();
  void close_idle(Clock::time_point now);

  // --- workers ---
  void work();
  void answer(Job& job);
  void give_back(Conn* c);  // from a worker: the connection waits for its next request
  void finish(Conn* c);     // from a worker: close it
  void wake() const {
    const std::uint64_t one = 1;
    [[maybe_unused]] const ssize_t n = ::write(wake_fd, &one, sizeof one);
  }
  void dispatch(Route*, Request& req, Response& res);
};

void Transport::Impl::rearm(Conn* c, std::chrono::milliseconds within) {
  c->deadline = Clock::now() + within;
  epoll_event ev{};
  ev.events = EPOLLIN | EPOLLONESHOT;
  ev.data.ptr = c;
  c->busy = false;
  ::epoll_ctl(epoll_fd, EPOLL_CTL_MOD, c->fd, &ev);
}

void Transport::Impl::close_conn(Conn* c) {
  ::close(c->fd);
  conns.erase(c);
  delete c;
}

void Transport::Impl::take_finished() {
  std::vector<Conn*> done, gone;
  std::vector<std::pair<Conn*, std::chrono::milliseconds>> back;
  {
    std::lock_guard lock(m);
    done.swap(finished);
    gone.swap(released);
    back.swap(returned);
  }
  for (auto [c, within] : back) rearm(c, within);
  for (Conn* c : done) close_conn(c);
  for (Conn* c : gone) {
    conns.erase(c);
    delete c;
  }
}

void Transport::Impl::close_idle(Clock::time_point now) {
  std::vector<Conn*> late;
  for (Conn* c : conns) {
    if (!c->busy && now >= c->deadline) late.push_back(c);
  }
  for (Conn* c : late) {
    if (!c->in.empty()) {  // a request begun and not finished in time
      const std::string bytes = [&] {
        Response res;
        render_error(res, 408, "The request did not arrive in time.");
        for (const auto& h : options.default_headers) res.set_header(h.first, h.second);
        return write_response(res, false, false);
      }();
      [[maybe_unused]] const ssize_t n = ::send(c->fd, bytes.data(), bytes.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
    }
    close_conn(c);
  }
}

void Transport::Impl::loop() {
  epoll_event events[256];
  auto next_scan = Clock::now();
  while (!stopping.load()) {
    const int n = ::epoll_wait(epoll_fd, events, 256, 100);
    for (int i = 0; i < n; ++i) {
      void* p = events[i].data.ptr;
      if (p == &listen_fd) {
        accept_all();
      } else if (p == &wake_fd) {
        std::uint64_t v;
        [[maybe_unused]] const ssize_t r = ::read(wake_fd, &v, sizeof v);
      } else {
        on_readable(static_cast<Conn*>(p));
      }
    }
    take_finished();
    if (const auto now = Clock::now(); now >= next_scan) {
      close_idle(now);
      next_scan = now + std::chrono::milliseconds(100);
    }
  }
}

void Transport::Impl::accept_all() {
  while (true) {
    const int fd = ::accept4(listen_fd, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
    if (fd < 0) {
      if (errno == EINTR || errno == ECONNABORTED) continue;
      // Out of descriptors: the listener stays readable, so wait a little
      // rather than spin on it (the next event tries again).
      if (errno == EMFILE || errno == ENFILE) std::this_thread::sleep_for(std::chrono::milliseconds(10));
      return;  // EAGAIN
    }
    if (conns.size() >= options.max_connections) {
      ::close(fd);
      continue;
    }
    const int yes = 1;
    // Without it, an answer written in pieces meets the peer's delayed ACK
    // and waits ~40 ms.
    ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &yes, sizeof yes);
    auto* c = new Conn;
    c->fd = fd;
    peer_address(fd, c->remote_addr, c->remote_port);
    c->deadline = Clock::now() + options.keep_alive;
    conns.insert(c);
    epoll_event ev{};
    ev.events = EPOLLIN | EPOLLONESHOT;
    ev.data.ptr = c;
    if (::epoll_ctl(epoll_fd, EPOLL_CTL_ADD, fd, &ev) != 0) close_conn(c);
  }
}

void Transport::Impl::on_readable(Conn* c) {
  if (c->busy) return;  // a worker holds it
  const std::size_t cap = options.limits.max_head + options.limits.max_body + kReadChunk;
  char buf[kReadChunk];
  if (c->in.empty()) c->started = Clock::now();
  while (c->in.size() < cap) {
    const ssize_t n = ::recv(c->fd, buf, sizeof buf, 0);
    if (n > 0) {
      c->in.append(buf, static_cast<std::size_t>(n));
      continue;
    }
    if (n == 0) {
      c->peer_closed = true;
      break;
    }
    if (errno == EINTR) continue;
    if (errno == EAGAIN || errno == EWOULDBLOCK) break;
    return close_conn(c);  // reset
  }
  parse_next(c);
}

void Transport::Impl::parse_next(Conn* c) {
  Job job{c, {}, {}};
  job.parse = parse_request(c->in, options.limits, job.request);
  using State = ParseResult::State;
  if (job.parse.state == State::kIncomplete) {
    if (c->peer_closed) return close_conn(c);  // it will never be whole
    if (job.parse.expects_continue && !c->sent_continue) {
      c->sent_continue = true;
      static constexpr std::string_view kContinue = "HTTP/1.1 100 Continue\r\n\r\n";
      [[maybe_unused]] const ssize_t n = ::send(c->fd, kContinue.data(), kContinue.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
    }
    // An idle connection may wait the keep-alive time; a begun request must
    // be whole within the read timeout of its first byte.
    if (c->in.empty()) return rearm(c, options.keep_alive);
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(c->started + options.read_timeout - Clock::now());
    return rearm(c, std::max(left, std::chrono::milliseconds(0)));
  }
  c->busy = true;
  {
    std::lock_guard lock(m);
    jobs.push_back(std::move(job));
  }
  job_ready.notify_one();
}

void Transport::Impl::work() {
  while (true) {
    Job job;
    {
      std::unique_lock lock(m);
      job_ready.wait(lock, [&] { return stopping.load() || !jobs.empty(); });
      if (jobs.empty()) return;
      job = std::move(jobs.front());
      jobs.pop_front();
    }
    answer(job);
  }
}

void Transport::Impl::dispatch(Route* route, Request& req, Response& res) {
  try {
    if (route) {
      route->handler(req, res);
    } else {
      render_error(res, 404, "No such resource.");
    }
  } catch (...) {
    res = Response{};
    render_error(res, 500, "Internal error.");
  }
}

void Transport::Impl::answer(Job& job) {
  Conn* c = job.conn;
  while (true) {
    Response res;
    for (const auto& h : options.default_headers) res.set_header(h.first, h.second);
    Request& req = job.request;
    bool keep = false;
    if (job.parse.state == ParseResult::State::kError) {
      render_error(res, job.parse.error_status, job.parse.error);
    } else {
      c->in.erase(0, job.parse.consumed);
      c->sent_continue = false;
      req.remote_addr = c->remote_addr;
      req.remote_port = c->remote_port;
      const std::string method = req.method == "HEAD" ? "GET" : req.method;
      Route* found = nullptr;
      std::smatch match;
      for (Route& r : routes) {
        if (r.method == method && std::regex_match(req.path, match, r.pattern)) {
          found = &r;
          for (const auto& g : match) req.matches.push_back(g.str());
          break;
        }
      }
      dispatch(found, req, res);
      keep = req.keep_alive() && !c->peer_closed && !res.streamed() && !stopping.load();
    }
    if (after) after(req, res);
    const bool head_only = req.method == "HEAD";
    if (!send_all(c->fd, write_response(res, keep, head_only), options.write_timeout)) return finish(c);
    if (res.take_over && !head_only) {
      ::epoll_ctl(epoll_fd, EPOLL_CTL_DEL, c->fd, nullptr);
      const int fd = c->fd;
      {
        std::lock_guard lock(m);
        released.push_back(c);
      }
      wake();
      res.take_over(fd);
      return;
    }
    if (!keep) return finish(c);
    // The next request, if its bytes came with this one (pipelining).
    job.request = Request{};
    job.parse = parse_request(c->in, options.limits, job.request);
    if (job.parse.state == ParseResult::State::kIncomplete) return give_back(c);
  }
}

void Transport::Impl::give_back(Conn* c) {
  if (stopping.load()) return finish(c);
  c->started = Clock::now();  // part of the next request may be here already
  {
    std::lock_guard lock(m);
    returned.emplace_back(c, c->in.empty() ? options.keep_alive : options.read_timeout);
  }
  wake();
}

void Transport::Impl::finish(Conn* c) {
  ::shutdown(c->fd, SHUT_RDWR);
  {
    std::lock_guard lock(m);
    finished.push_back(c);
  }
  wake();
}

Transport::Transport(TransportOptions options) : impl_(std::make_unique<Impl>(std::move(options))) {}

Transport::~Transport() {
  stop();
  Impl& m = *impl_;
  for (int fd : {m.listen_fd, m.epoll_fd, m.wake_fd}) {
    if (fd >= 0) ::close(fd);
  }
}

void Transport::route(std::string method, const std::string& pattern, Handler handler) {
  impl_->routes.push_back({std::move(method), std::regex(pattern), std::move(handler)});
}

void Transport::set_after(Handler after) { impl_->after = std::move(after); }

void Transport::set_error_renderer(std::function<void(Response&, int, const std::string&)> render) {
  impl_->render_error = std::move(render);
}

int Transport::bind(const std::string& host, int port, std::string& error) {
  Impl& m = *impl_;
  int bound = 0;
  const int fd = listen_socket(host, port, bound, error);
  if (fd < 0) return -1;
  m.listen_fd = fd;
  m.epoll_fd = ::epoll_create1(EPOLL_CLOEXEC);
  m.wake_fd = ::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  epoll_event ev{};
  ev.events = EPOLLIN;
  ev.data.ptr = &m.listen_fd;
  ::epoll_ctl(m.epoll_fd, EPOLL_CTL_ADD, fd, &ev);
  ev.data.ptr = &m.wake_fd;
  ::epoll_ctl(m.epoll_fd, EPOLL_CTL_ADD, m.wake_fd, &ev);
  return bound;
}

void Transport::listen() {
  Impl& m = *impl_;
  if (m.listen_fd < 0 || m.stopping.load()) return;
  for (std::size_t i = 0; i < std::max<std::size_t>(1, m.options.workers); ++i) m.workers.emplace_back([&m] { m.work(); });
  running_ = true;
  m.loop();
  // Stopped: the workers finish what they hold, then every connection closes.
  m.job_ready.notify_all();
  for (auto& t : m.workers) t.join();
  m.workers.clear();
  m.take_finished();
  for (Conn* c : m.conns) {
    ::close(c->fd);
    delete c;
  }
  m.conns.clear();
  running_ = false;
}

void Transport::stop() {
  Impl& m = *impl_;
  if (m.stopping.exchange(true)) return;
  if (m.wake_fd >= 0) m.wake();
  m.job_ready.notify_all();
}

}  // namespace usv::server::http
