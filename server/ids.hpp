// Ids and tokens of sessions and sweeps: random, from the OS's generator,
// and compared without a timing that leaks where two tokens differ.
#pragma once

#include <cstddef>
#include <string>

namespace usv::server {

// 128 random bits or more, hex-encoded, from the OS's generator.
std::string random_hex(std::size_t bytes);
// An id of 16 hex digits: `prefix` (a server's id, 0 or 2 digits, so that a
// reverse proxy can route by it), then random ones.
std::string random_id(const std::string& prefix);
// SHA-256 of `token` as 64 hex digits: what a session and the journal keep
// of a token (OpenSSL).
std::string token_hash(const std::string& token);
// Compares two tokens in a time that says nothing about where they differ.
bool same_token(const std::string& a, const std::string& b);

}  // namespace usv::server
