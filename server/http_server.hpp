// The HTTP API over the session manager, on the server's own transport
// (server/http_transport.hpp).
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "server/batch.hpp"
#include "server/session_manager.hpp"

namespace usv::server {

// What a frame shows of a session (its sample, parameters and trail), and
// at what size.
struct FrameRequest : Session::FrameState {
  int width_px;
  int height_px;
};
// Renders a frame as PNG bytes; empty on failure with the reason in `error`.
// Supplied by main() (the OSMesa render thread), so this library needs no GL.
using FrameFunction = std::function<std::vector<std::uint8_t>(const FrameRequest&, std::string& error)>;

struct ServerOptions {
  std::string host = "127.0.0.1";
  int port = 8080;  // 0: any free port
  std::string web_dir;  // static files; empty: none
  std::string lessons_dir;  // experiment files listed by GET /api/lessons; empty: none
  std::size_t max_sessions = 256;
  std::size_t max_streams = 256;
  std::size_t extra_workers = 16;  // the transport's workers: they answer every request but the streams, which cost none
  std::chrono::seconds idle_timeout{300};
  std::size_t max_body_bytes = 16 * 1024;
  Params defaults;      // what a new session starts from before its own keys
  FrameFunction frame;  // optional
  BatchOptions batch;   // POST /api/sweeps
  std::size_t max_batch_runs = 2;        // POST /api/runs answered at once; beyond: 503
  // Behind a reverse proxy (deploy/): this server's id, 0..255, the first two
  // hex digits of every session and sweep id it makes (-1: none), and the
  // proxy's address, whose X-Forwarded-For names the client (empty: none).
  int server_id = -1;
  std::string proxy;
  long long max_batch_samples = 2000000;  // samples of one run of /api/runs or /api/sweeps
};

class HttpServer {
 public:
  explicit HttpServer(ServerOptions options);
  ~HttpServer();
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  // Binds the socket; returns the port, or -1 with a message in `error`.
  int bind(std::string& error);
  // Serves until stop(); call after bind().
  void listen();
  // Ends every stream and makes listen() return; safe from any thread.
  void stop();
  bool is_running() const;

  SessionManager& sessions();
  BatchRunner& batch();
  std::size_t open_streams() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace usv::server
