// An in-process server on a free loopback port, and an SSE reader, for tests.
#pragma once

#include <atomic>
#include <chrono>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

// httplib.h first, on purpose: its <resolv.h> defines _res, which breaks
// Eigen, and no header of the project's includes Eigen any more.
#include <httplib.h>
#include <nlohmann/json.hpp>

#include "server/http_server.hpp"

namespace usv::server::testing {

// Options for a test server: a small worker pool (each worker is a thread,
// and thread start-up is slow under the sanitizers).
inline ServerOptions test_options() {
  ServerOptions o;
  o.max_streams = 16;
  o.extra_workers = 8;
  return o;
}

// Polls `pred` every 5 ms until it holds (true) or `timeout` passes (false):
// for a state the server reaches on its own time, without guessing how long.
template <class Pred>
bool eventually(Pred pred, std::chrono::milliseconds timeout = std::chrono::milliseconds(3000)) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (!pred()) {
    if (std::chrono::steady_clock::now() >= end) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

class TestServer {
 public:
  explicit TestServer(ServerOptions o = test_options()) {
    o.host = "127.0.0.1";
    o.port = 0;
    server_ = std::make_unique<HttpServer>(std::move(o));
    std::string error;
    port_ = server_->bind(error);
    thread_ = std::thread([this] { server_->listen(); });
    for (int i = 0; i < 200 && !server_->is_running(); ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }
  ~TestServer() {
    server_->stop();
    if (thread_.joinable()) thread_.join();
  }
  // Stops and joins; returns how long that took.
  std::chrono::milliseconds stop_and_join() {
    const auto t0 = std::chrono::steady_clock::now();
    server_->stop();
    thread_.join();
    return std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now() - t0);
  }
  int port() const { return port_; }
  HttpServer& server() { return *server_; }
  httplib::Client client() const {
    httplib::Client c("127.0.0.1", port_);
    c.set_read_timeout(5, 0);
    c.set_connection_timeout(2, 0);
    return c;
  }

 private:
  std::unique_ptr<HttpServer> server_;
  int port_ = -1;
  std::thread thread_;
};

struct Created {
  std::string id, token;
  nlohmann::json body;
};

inline Created create_session(const TestServer& s, const std::string& body = "{}") {
  auto c = s.client();
  auto r = c.Post("/api/sessions", body, "application/json");
  Created out;
  if (r && r->status == 201) {
    out.body = nlohmann::json::parse(r->body);
    out.id = out.body["id"];
    out.token = out.body["token"];
  }
  return out;
}

inline httplib::Headers bearer(const std::string& token) {
  return {{"Authorization", "Bearer " + token}};
}

// Reads an SSE stream on its own thread and keeps every data event, with the
// time it arrived.
class SseReader {
 public:
  struct Event {
    std::chrono::steady_clock::time_point at;
    nlohmann::json data;
    std::string id;  // its "id:" line, if it had one
  };

  // `last_event_id`: sent as Last-Event-ID, as a reconnecting EventSource does.
  SseReader(const TestServer& s, const std::string& path, const std::string& last_event_id = "")
      : client_(s.client()) {
    thread_ = std::thread([this, path, last_event_id] {
      std::string buffer;
      httplib::Headers headers;
      if (!last_event_id.empty()) headers.emplace("Last-Event-ID", last_event_id);
      auto res = client_.Get(path, headers, [&](const char* data, std::size_t len) {
        buffer.append(data, len);
        for (std::size_t end; (end = buffer.find("\n\n")) != std::string::npos;) {
          const std::string frame = buffer.substr(0, end);
          buffer.erase(0, end + 2);
          std::string id;
          for (std::size_t pos = 0; pos < frame.size();) {
            std::size_t nl = frame.find('\n', pos);
            if (nl == std::string::npos) nl = frame.size();
            const std::string line = frame.substr(pos, nl - pos);
            if (line.rfind("id: ", 0) == 0) id = line.substr(4);
            if (line.rfind("data: ", 0) == 0) {
              std::lock_guard lock(m_);
              events_.push_back({std::chrono::steady_clock::now(), nlohmann::json::parse(line.substr(6)), id});
            } else if (line.rfind(": heartbeat", 0) == 0) {
              ++heartbeats_;
            }
            pos = nl + 1;
          }
        }
        return !stop_.load();
      });
      if (res) status_ = res->status;
      done_ = true;
    });
  }
  ~SseReader() { close(); }
  void close() {
    stop_ = true;
    client_.stop();
    if (thread_.joinable()) thread_.join();
  }
  std::vector<Event> events() const {
    std::lock_guard lock(m_);
    return events_;
  }
  // Waits up to `timeout` for an event satisfying `pred`.
  bool wait_for(const std::function<bool(const nlohmann::json&)>& pred, std::chrono::milliseconds timeout,
                Event* found = nullptr) const {
    const auto end = std::chrono::steady_clock::now() + timeout;
    std::size_t seen = 0;
    while (std::chrono::steady_clock::now() < end) {
      {
        std::lock_guard lock(m_);
        for (; seen < events_.size(); ++seen) {
          if (pred(events_[seen].data)) {
            if (found) *found = events_[seen];
            return true;
          }
        }
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    return false;
  }
  int heartbeats() const { return heartbeats_.load(); }
  bool done() const { return done_.load(); }
  int status() const { return status_.load(); }

 private:
  httplib::Client client_;
  mutable std::mutex m_;
  std::vector<Event> events_;
  std::atomic<bool> stop_{false}, done_{false};
  std::atomic<int> heartbeats_{0}, status_{0};
  std::thread thread_;
};

}  // namespace usv::server::testing
