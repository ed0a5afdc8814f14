// Plain socket calls for the transport (server/http_transport.cpp).
#pragma once

#include <chrono>
#include <string>
#include <string_view>

namespace usv::server::http {

// Sends all of `data` on a non-blocking socket within `timeout`; false on
// an error or when the time ran out.
bool send_all(int fd, std::string_view data, std::chrono::milliseconds timeout);
// The peer's address and port (left as they are when it has none).
void peer_address(int fd, std::string& ip, int& port);
// A non-blocking listening socket on host:port (port 0: any free one), with
// the port it got in `bound`; -1 with the reason in `error`.
int listen_socket(const std::string& host, int port, int& bound, std::string& error);

}  // namespace usv::server::http
