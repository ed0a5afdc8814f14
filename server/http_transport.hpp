// The server's HTTP/1.1 transport: one thread that accepts connections and
// reads requests from every idle or arriving connection (epoll; an open
// connection costs no thread), a pool of workers that run the routes and
// write their answers, and a hand-over of a connection's socket to whoever
// a route names (the stream hub). Why the server owns this rather than
// using a library's loop: server/http_message.hpp.
//
// Rules:
// - a request's head may hold 16 KiB, its body limits.max_body (413
//   beyond); chunked request bodies are refused (501); "Expect:
//   100-continue" is answered;
// - a request's bytes must arrive within read_timeout once begun (408); an
//   idle connection is closed after keep_alive;
// - an answer must be taken by the client within write_timeout, else the
//   connection is closed;
// - a client that half-closes its side after sending a request still gets
//   the answer (then the connection closes);
// - requests on one connection are answered in order (pipelining).
#pragma once

#include <atomic>
#include <chrono>
#include <functional>
#include <memory>
#include <regex>
#include <string>
#include <vector>

#include "server/http_message.hpp"

namespace usv::server::http {

using Handler = std::function<void(const Request&, Response&)>;

struct TransportOptions {
  std::size_t workers = 16;
  ParseLimits limits;
  std::chrono::milliseconds read_timeout{5000};
  std::chrono::milliseconds write_timeout{2000};
  std::chrono::milliseconds keep_alive{5000};
  std::size_t max_connections = 16384;  // beyond: new connections are closed at once
  // Headers on every answer.
  std::vector<std::pair<std::string, std::string>> default_headers;
};

class Transport {
 public:
  explicit Transport(TransportOptions options);
  ~Transport();
  Transport(const Transport&) = delete;
  Transport& operator=(const Transport&) = delete;

  // A route: `pattern` is matched against the whole decoded path, its groups
  // go to Request::matches. The first route that matches method and path
  // answers; HEAD is answered by GET's route without the body.
  void route(std::string method, const std::string& pattern, Handler handler);
  // Called on every answer after its route (or the error) made it.
  void set_after(Handler after);
  // Makes the answer for an error found outside any route: a malformed or too
  // large request, no route, a route that threw.
  void set_error_renderer(std::function<void(Response&, int status, const std::string& message)> render);

  // Binds and listens; returns the port (the free one chosen for port 0),
  // or -1 with the reason in `error`.
  int bind(const std::string& host, int port, std::string& error);
  // Serves until stop(); returns once every worker has stopped.
  void listen();
  void stop();  // from any thread
  bool is_running() const { return running_.load(); }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::atomic<bool> running_{false};
};

}  // namespace usv::server::http
