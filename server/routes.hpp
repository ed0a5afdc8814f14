// The HTTP API's routes over the service, on the server's own transport.
#pragma once

#include <memory>
#include <string>

#include "server/http_transport.hpp"
#include "server/service.hpp"
#include "server/stream_hub.hpp"

namespace usv::server {

struct RouteContext {
  Service& service;
  StreamHub& hub;                    // takes over every stream's socket
  std::string proxy;                 // the reverse proxy's address (its X-Forwarded-For names the client); empty: none
  std::string web_dir;               // the dashboard's files; empty: none served
};

// The classes' routes (server/class_routes.cpp), registered by add_routes.
void add_class_routes(http::Transport& http, const RouteContext& context);

// Registers every route on `http`. What it returns holds what the routes
// refer to: keep it until the transport has stopped.
std::shared_ptr<const void> add_routes(http::Transport& http, const RouteContext& context);

}  // namespace usv::server
