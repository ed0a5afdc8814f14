// What every route shares: the one table from an error's kind to a status,
// JSON answers, a request's body and its bearer token, and who asked.
#pragma once

#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "io/io.hpp"
#include "server/http_message.hpp"
#include "server/outcome.hpp"
#include "server/requests.hpp"

namespace usv::server {

using http::Request;
using http::Response;
using nlohmann::json;

inline int status_of(ErrorKind kind) {
  switch (kind) {
    case ErrorKind::kInvalid: return 400;
    case ErrorKind::kNotFound: return 404;
    case ErrorKind::kUnauthorized: return 401;
    case ErrorKind::kForbidden: return 403;
    case ErrorKind::kConflict: return 409;
    case ErrorKind::kBusy: return 503;
    case ErrorKind::kClientLimit: return 429;
    case ErrorKind::kTooLarge: return 413;
  }
  return 500;
}

inline void send_json(Response& res, int status, const json& body) {
  res.status = status;
  res.set_content(body.dump(-1, ' ', false, json::error_handler_t::replace), "application/json");
}

// The service's reasons say what is wrong in its own terms; how to say it
// in HTTP (the header a token goes in) is added here, the one layer that
// knows HTTP.
inline void send_error(Response& res, const Error& e) {
  if (!e.params.empty()) return send_json(res, status_of(e.kind), io::errors_to_json(e.params));
  json body = {{"error", e.kind == ErrorKind::kUnauthorized ? e.message + " Send it as 'Authorization: Bearer <token>'."
                                                             : e.message}};
  if (!e.key.empty()) body["key"] = e.key;
  send_json(res, status_of(e.kind), body);
}

// Renders a result with `status` by `render`, or the error.
template <class T, class Render>
inline void answer(Response& res, const Outcome<T>& outcome, int status, Render render) {
  if (!outcome) return send_error(res, outcome.error());
  send_json(res, status, render(outcome.value()));
}

// The route's body as a JSON object, then `then` with it; or the parse error.
template <class Then>
inline void with_body(const Request& req, Response& res, bool allow_empty, Then then) {
  auto body = parse_body(req.body, allow_empty);
  if (!body) return send_error(res, body.error());
  then(*body);
}

// The token of "Authorization: Bearer <token>"; empty when there is none.
inline std::string bearer(const Request& req) {
  static constexpr std::string_view kBearer = "Bearer ";
  const std::string auth = req.get_header_value("Authorization");
  return auth.rfind(kBearer, 0) == 0 ? auth.substr(kBearer.size()) : "";
}

// Who asked: the peer, or behind the configured proxy the last address
// of X-Forwarded-For (the one the proxy itself saw), so that per-client
// limits count the class's devices, not the proxy.
inline std::string client_address(const Request& req, const std::string& proxy) {
  if (proxy.empty() || req.remote_addr != proxy) return req.remote_addr;
  const std::string fwd = req.get_header_value("X-Forwarded-For");
  const auto comma = fwd.rfind(',');
  std::string last = comma == std::string::npos ? fwd : fwd.substr(comma + 1);
  last.erase(0, last.find_first_not_of(' '));
  last.erase(last.find_last_not_of(' ') + 1);
  return last.empty() ? req.remote_addr : last;
}

}  // namespace usv::server
