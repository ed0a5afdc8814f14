// HTTP/1.1 messages as the server's transport reads and writes them: a
// request parsed from the bytes a connection has received so far, and an
// answer written as bytes. No sockets, threads or clocks here.
//
// The server owns its transport (server/http_transport.hpp) instead of
// cpp-httplib's: the stream hub writes every SSE stream straight to its
// socket from a few threads, which no HTTP library's public interface allows
// (cpp-httplib gives a route neither the socket nor a loop without a thread
// per connection, and its internals change between Debian 12's 0.11 and
// Debian 13's 0.18). Measured: cpp-httplib's public streaming (a thread a
// stream, each woken by the hub to write its own event) delivered 18-19
// thousand events a second to 1,000 streams, against 26-30 thousand here
// (docs/BENCHMARKS.md, "Today's machines").
#pragma once

#include <cstddef>
#include <functional>
#include <map>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace usv::server::http {

struct Request {
  std::string method;   // "GET", "POST", ...
  std::string target;   // as sent: path and query
  std::string path;     // percent-decoded, without the query
  std::string version;  // "HTTP/1.1" or "HTTP/1.0"
  std::vector<std::pair<std::string, std::string>> headers;  // names lower-case, in order
  std::multimap<std::string, std::string> params;           // the query, decoded
  std::string body;
  std::vector<std::string> matches;  // the route's regex groups; [0] the whole path
  std::string remote_addr;
  int remote_port = 0;

  bool has_header(std::string_view name) const;
  // The first value of a header (any case of `name`), or "".
  std::string get_header_value(std::string_view name) const;
  bool has_param(const std::string& name) const { return params.count(name) > 0; }
  std::string get_param_value(const std::string& name) const;
  // Keep the connection open after the answer (HTTP/1.1 unless "close").
  bool keep_alive() const;
};

// An answer. A body-less answer may instead hand its connection over once
// the head is written (`take_over`): the stream hub's streams.
struct Response {
  int status = 200;
  std::vector<std::pair<std::string, std::string>> headers;
  std::string body;

  void set_header(std::string name, std::string value);
  bool has_header(std::string_view name) const;
  void set_content(std::string content, std::string content_type);

  // A chunked answer (Transfer-Encoding: chunked): the connection's socket
  // goes to take_over after the head is written; it then owns the socket
  // (writes the chunks, closes it).
  std::function<void(int socket)> take_over;
  bool streamed() const { return static_cast<bool>(take_over); }
};

// The reason phrase of a status ("Not Found").
std::string_view reason_phrase(int status);

// Reads one request from the front of `in`.
struct ParseResult {
  enum class State { kIncomplete, kDone, kError } state = State::kIncomplete;
  std::size_t consumed = 0;  // bytes of `in` the request took (kDone)
  int error_status = 0;      // kError: 400, 413, 431, 501 or 505
  std::string error;         // kError: why, for the answer
  bool expects_continue = false;  // kIncomplete: the head asked for "100 Continue"
};
struct ParseLimits {
  std::size_t max_head = 16 * 1024;
  std::size_t max_body = 16 * 1024;
};
ParseResult parse_request(std::string_view in, const ParseLimits& limits, Request& out);

// "%41+b" -> "A b" (plus as space when `plus_is_space`); false for a bad escape.
bool percent_decode(std::string_view in, bool plus_is_space, std::string& out);

// The bytes of an answer's head (status line, headers, Content-Length or
// Transfer-Encoding, Connection) and, unless `head_only`, its body.
std::string write_response(const Response& res, bool keep_alive, bool head_only);

// One chunk of a chunked body ("" ends the body).
std::string chunk(std::string_view data);

}  // namespace usv::server::http
