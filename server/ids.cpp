#include "server/ids.hpp"

#include <random>

namespace usv::server {

std::string random_id(const std::string& prefix) { return prefix + random_hex((16 - prefix.size()) / 2); }

std::string random_hex(std::size_t bytes) {
  std::random_device rd;  // libstdc++: the OS's generator (getrandom/urandom)
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out;
  for (std::size_t i = 0; i < bytes; i += 4) {
    const unsigned v = rd();
    for (std::size_t b = 0; b < 4 && i + b < bytes; ++b) {
      const unsigned byte = (v >> (8 * b)) & 0xffu;
      out += kHex[byte >> 4];
      out += kHex[byte & 0xf];
    }
  }
  return out;
}

bool same_token(const std::string& a, const std::string& b) {
  if (a.size() != b.size()) return false;
  unsigned diff = 0;
  for (std::size_t i = 0; i < a.size(); ++i) diff |= static_cast<unsigned>(a[i] ^ b[i]);
  return diff == 0;
}

}  // namespace usv::server
