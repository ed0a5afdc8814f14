#include "server/http_server.hpp"

#include <atomic>
#include <filesystem>

#include "server/http_transport.hpp"
#include "server/routes.hpp"
#include "server/stream_hub.hpp"

namespace usv::server {
namespace {

// Headers on every answer, for a page that a class opens: scripts, styles,
// fonts and connections only from this server (the page has no inline script
// or style element), no plug-ins, framed only by pages of this server (a
// course site embeds it by a link, or puts it behind its own proxy), no
// content sniffing, and no referrer sent to other sites.
std::vector<std::pair<std::string, std::string>> security_headers() {
  return {{"Content-Security-Policy",
           "default-src 'none'; script-src 'self'; style-src 'self'; font-src 'self'; img-src 'self' data: blob:; "
           "connect-src 'self'; base-uri 'none'; form-action 'self'; frame-ancestors 'self'"},
          {"X-Content-Type-Options", "nosniff"},
          {"Referrer-Policy", "no-referrer"},
          {"X-Frame-Options", "SAMEORIGIN"}};
}

}  // namespace

// In order of construction; destroyed in reverse: the transport's threads
// first, then the hub (its streams' sockets), then the service.
struct HttpServer::Impl {
  explicit Impl(const ServerOptions& o)
      : options(o),
        service(o),
        http(http::TransportOptions{.workers = o.extra_workers,
                                    .limits = {.max_head = 16 * 1024, .max_body = o.max_body_bytes},
                                    .read_timeout = std::chrono::seconds(5),
                                    .write_timeout = std::chrono::seconds(2),
                                    .keep_alive = std::chrono::seconds(5),
                                    .max_connections = o.max_streams + 4096,
                                    .default_headers = security_headers()}),
        routes(add_routes(http, RouteContext{service, hub, o.proxy, o.web_dir})) {}

  const ServerOptions options;
  std::atomic<bool> stopping{false};
  Service service;
  StreamHub hub;  // before http: its streams' connections end before the server's threads do
  http::Transport http;
  std::shared_ptr<const void> routes;
};

HttpServer::HttpServer(ServerOptions options) : impl_(std::make_unique<Impl>(options)) {}

HttpServer::~HttpServer() { stop(); }

int HttpServer::bind(std::string& error) {
  Impl& m = *impl_;
  if (!m.options.web_dir.empty() && !std::filesystem::is_directory(m.options.web_dir)) {
    error = "--web " + m.options.web_dir + " is not a folder";
    return -1;
  }
  return m.http.bind(m.options.host, m.options.port, error);
}

void HttpServer::listen() { impl_->http.listen(); }

void HttpServer::stop() {
  Impl& m = *impl_;
  if (m.stopping.exchange(true)) return;
  m.service.stop();
  m.hub.stop();  // every stream's socket is closed
  m.http.stop();
}

bool HttpServer::is_running() const { return impl_->http.is_running(); }
Service& HttpServer::service() { return impl_->service; }

}  // namespace usv::server
