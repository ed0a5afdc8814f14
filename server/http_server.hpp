// The server, composed: the service (server/service.hpp) under the HTTP
// routes (server/routes.hpp), on the server's own transport
// (server/http_transport.hpp) with the stream hub (server/stream_hub.hpp).
// usv_server_main makes one; docs/ARCHITECTURE.md draws the layers.
#pragma once

#include <memory>
#include <string>

#include "server/service.hpp"

namespace usv::server {

struct ServerOptions : ServiceOptions {
  std::string host = "127.0.0.1";
  int port = 8080;  // 0: any free port
  std::string web_dir;  // static files; empty: none
  std::size_t extra_workers = 16;  // the transport's workers: they answer every request but the streams, which cost none
  std::size_t max_body_bytes = 16 * 1024;
  // Behind a reverse proxy (deploy/): the proxy's address, whose
  // X-Forwarded-For names the client (empty: none).
  std::string proxy;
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

  Service& service();
  SessionManager& sessions() { return service().manager(); }
  BatchRunner& batch() { return service().batch(); }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace usv::server
