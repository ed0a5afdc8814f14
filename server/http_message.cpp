#include "server/http_message.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cstdio>

namespace usv::server::http {
namespace {

char lower(char c) { return static_cast<char>(std::tolower(static_cast<unsigned char>(c))); }

bool iequal(std::string_view a, std::string_view b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) { return lower(x) == lower(y); });
}

// RFC 9110 token characters (method and header names).
bool is_token(std::string_view s) {
  if (s.empty()) return false;
  return std::all_of(s.begin(), s.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || std::string_view("!#$%&'*+-.^_`|~").find(c) != std::string_view::npos;
  });
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

// Any byte a header value may not hold (controls other than tab).
bool clean_value(std::string_view v) {
  return std::none_of(v.begin(), v.end(), [](char c) {
    const auto u = static_cast<unsigned char>(c);
    return (u < 0x20 && c != '\t') || u == 0x7f;
  });
}

ParseResult error(int status, std::string why) {
  ParseResult r;
  r.state = ParseResult::State::kError;
  r.error_status = status;
  r.error = std::move(why);
  return r;
}

int hex(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  c = lower(c);
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

bool parse_query(std::string_view q, std::multimap<std::string, std::string>& out) {
  while (!q.empty()) {
    const std::size_t amp = q.find('&');
    const std::string_view pair = q.substr(0, amp);
    q = amp == std::string_view::npos ? std::string_view() : q.substr(amp + 1);
    if (pair.empty()) continue;
    const std::size_t eq = pair.find('=');
    std::string key, value;
    if (!percent_decode(pair.substr(0, eq), true, key)) return false;
    if (eq != std::string_view::npos && !percent_decode(pair.substr(eq + 1), true, value)) return false;
    out.emplace(std::move(key), std::move(value));
  }
  return true;
}

}  // namespace

bool Request::has_header(std::string_view name) const {
  return std::any_of(headers.begin(), headers.end(), [&](const auto& h) { return iequal(h.first, name); });
}

std::string Request::get_header_value(std::string_view name) const {
  for (const auto& [k, v] : headers) {
    if (iequal(k, name)) return v;
  }
  return "";
}

std::string Request::get_param_value(const std::string& name) const {
  const auto it = params.find(name);
  return it == params.end() ? "" : it->second;
}

bool Request::keep_alive() const {
  const std::string c = get_header_value("connection");
  if (version == "HTTP/1.0") return iequal(c, "keep-alive");
  return !iequal(c, "close");
}

void Response::set_header(std::string name, std::string value) {
  for (auto& h : headers) {
    if (iequal(h.first, name)) {
      h.second = std::move(value);
      return;
    }
  }
  headers.emplace_back(std::move(name), std::move(value));
}

bool Response::has_header(std::string_view name) const {
  return std::any_of(headers.begin(), headers.end(), [&](const auto& h) { return iequal(h.first, name); });
}

void Response::set_content(std::string content, std::string content_type) {
  body = std::move(content);
  set_header("Content-Type", std::move(content_type));
}

std::string_view reason_phrase(int status) {
  switch (status) {
    case 100: return "Continue";
    case 200: return "OK";
    case 201: return "Created";
    case 202: return "Accepted";
    case 204: return "No Content";
    case 400: return "Bad Request";
    case 401: return "Unauthorized";
    case 403: return "Forbidden";
    case 404: return "Not Found";
    case 405: return "Method Not Allowed";
    case 408: return "Request Timeout";
    case 409: return "Conflict";
    case 411: return "Length Required";
    case 413: return "Payload Too Large";
    case 429: return "Too Many Requests";
    case 431: return "Request Header Fields Too Large";
    case 500: return "Internal Server Error";
    case 501: return "Not Implemented";
    case 503: return "Service Unavailable";
    case 505: return "HTTP Version Not Supported";
    default: return status < 300 ? "OK" : status < 500 ? "Client Error" : "Server Error";
  }
}

bool percent_decode(std::string_view in, bool plus_is_space, std::string& out) {
  out.clear();
  out.reserve(in.size());
  for (std::size_t i = 0; i < in.size(); ++i) {
    const char c = in[i];
    if (c == '%') {
      if (i + 2 >= in.size()) return false;
      const int hi = hex(in[i + 1]), lo = hex(in[i + 2]);
      if (hi < 0 || lo < 0) return false;
      out.push_back(static_cast<char>(hi * 16 + lo));
      i += 2;
    } else {
      out.push_back(plus_is_space && c == '+' ? ' ' : c);
    }
  }
  return true;
}

ParseResult parse_request(std::string_view in, const ParseLimits& limits, Request& out) {
  // Leading empty lines before a request are ignored (RFC 9112, 2.2).
  std::size_t start = 0;
  while (start < in.size() && (in[start] == '\r' || in[start] == '\n')) ++start;
  const std::string_view rest = in.substr(start);
  // The head ends at an empty line; a bare LF is taken for CRLF.
  std::size_t head_end = std::string_view::npos, body_start = 0;
  for (std::size_t i = rest.find('\n'); i != std::string_view::npos; i = rest.find('\n', i + 1)) {
    if (i + 1 < rest.size() && rest[i + 1] == '\n') {
      head_end = i;
      body_start = i + 2;
      break;
    }
    if (i + 2 < rest.size() && rest[i + 1] == '\r' && rest[i + 2] == '\n') {
      head_end = i;
      body_start = i + 3;
      break;
    }
  }
  if (head_end == std::string_view::npos) {
    if (rest.size() > limits.max_head) return error(431, "The request's head is larger than " + std::to_string(limits.max_head / 1024) + " KiB.");
    return {};
  }
  if (head_end > limits.max_head) return error(431, "The request's head is larger than " + std::to_string(limits.max_head / 1024) + " KiB.");

  Request r;
  std::string_view head = rest.substr(0, head_end);
  auto next_line = [&]() {
    const std::size_t nl = head.find('\n');
    std::string_view line = head.substr(0, nl);
    head = nl == std::string_view::npos ? std::string_view() : head.substr(nl + 1);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    return line;
  };
  const std::string_view line = next_line();
  const std::size_t sp1 = line.find(' '), sp2 = sp1 == std::string_view::npos ? sp1 : line.find(' ', sp1 + 1);
  if (sp2 == std::string_view::npos || line.find(' ', sp2 + 1) != std::string_view::npos) return error(400, "Malformed request line.");
  r.method = std::string(line.substr(0, sp1));
  r.target = std::string(line.substr(sp1 + 1, sp2 - sp1 - 1));
  r.version = std::string(line.substr(sp2 + 1));
  if (!is_token(r.method)) return error(400, "Malformed request line.");
  if (r.version != "HTTP/1.1" && r.version != "HTTP/1.0") {
    if (r.version.rfind("HTTP/", 0) == 0) return error(505, "Only HTTP/1.0 and HTTP/1.1 are served.");
    return error(400, "Malformed request line.");
  }
  if (r.target.empty() || r.target.front() != '/') return error(400, "The request target must be a path starting with '/'.");
  const std::size_t q = r.target.find('?');
  if (!percent_decode(std::string_view(r.target).substr(0, q), false, r.path) || r.path.find('\0') != std::string::npos) {
    return error(400, "Malformed path.");
  }
  if (q != std::string::npos && !parse_query(std::string_view(r.target).substr(q + 1), r.params)) return error(400, "Malformed query.");

  while (!head.empty()) {
    const std::string_view h = next_line();
    if (h.empty()) continue;
    if (h.front() == ' ' || h.front() == '\t') return error(400, "Folded header lines are not accepted.");
    const std::size_t colon = h.find(':');
    if (colon == std::string_view::npos || !is_token(h.substr(0, colon))) return error(400, "Malformed header line.");
    const std::string_view value = trim(h.substr(colon + 1));
    if (!clean_value(value)) return error(400, "A header value holds a control character.");
    std::string name(h.substr(0, colon));
    std::transform(name.begin(), name.end(), name.begin(), lower);
    r.headers.emplace_back(std::move(name), std::string(value));
  }

  if (r.has_header("transfer-encoding")) return error(501, "Request bodies in chunked transfer coding are not accepted; send Content-Length.");
  std::size_t length = 0;
  bool have_length = false;
  for (const auto& [k, v] : r.headers) {
    if (k != "content-length") continue;
    std::size_t n = 0;
    const auto [end, ec] = std::from_chars(v.data(), v.data() + v.size(), n);
    if (v.empty() || ec != std::errc() || end != v.data() + v.size()) return error(400, "Malformed Content-Length.");
    if (have_length && n != length) return error(400, "Conflicting Content-Length headers.");
    length = n;
    have_length = true;
  }
  if (length > limits.max_body) {
    return error(413, "The request body is larger than " + std::to_string(limits.max_body / 1024) + " KiB.");
  }
  const std::size_t body_at = start + body_start;
  if (in.size() - body_at < length) {
    ParseResult wait;
    wait.expects_continue = iequal(r.get_header_value("expect"), "100-continue");
    return wait;
  }
  r.body = std::string(in.substr(body_at, length));
  out = std::move(r);
  ParseResult done;
  done.state = ParseResult::State::kDone;
  done.consumed = body_at + length;
  return done;
}

std::string write_response(const Response& res, bool keep_alive, bool head_only) {
  std::string out;
  out.reserve(256 + (head_only ? 0 : res.body.size()));
  out.append("HTTP/1.1 ").append(std::to_string(res.status)).append(" ").append(reason_phrase(res.status)).append("\r\n");
  for (const auto& [k, v] : res.headers) out.append(k).append(": ").append(v).append("\r\n");
  if (res.streamed()) {
    out.append("Transfer-Encoding: chunked\r\n");
  } else {
    out.append("Content-Length: ").append(std::to_string(res.body.size())).append("\r\n");
  }
  out.append(keep_alive ? "Connection: keep-alive\r\n" : "Connection: close\r\n");
  out.append("\r\n");
  if (!head_only && !res.streamed()) out.append(res.body);
  return out;
}

std::string chunk(std::string_view data) {
  char size[24];
  const int n = std::snprintf(size, sizeof size, "%zx\r\n", data.size());
  std::string out(size, static_cast<std::size_t>(n));
  out.append(data).append("\r\n");
  return out;
}

}  // namespace usv::server::http
