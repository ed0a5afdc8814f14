#include "server/ids.hpp"

#include <openssl/evp.h>

#include <random>

namespace usv::server {
namespace {

void append_hex(std::string& out, unsigned byte) {
  static constexpr char kHex[] = "0123456789abcdef";
  out += kHex[(byte >> 4) & 0xf];
  out += kHex[byte & 0xf];
}

}  // namespace

std::string random_id(const std::string& prefix) { return prefix + random_hex((16 - prefix.size()) / 2); }

std::string random_hex(std::size_t bytes) {
  std::random_device rd;  // libstdc++: the OS's generator (getrandom/urandom)
  std::string out;
  for (std::size_t i = 0; i < bytes; i += 4) {
    const unsigned v = rd();
    for (std::size_t b = 0; b < 4 && i + b < bytes; ++b) append_hex(out, (v >> (8 * b)) & 0xffu);
  }
  return out;
}

std::string token_hash(const std::string& token) {
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int n = 0;
  EVP_Digest(token.data(), token.size(), digest, &n, EVP_sha256(), nullptr);
  std::string out;
  for (unsigned int i = 0; i < n; ++i) append_hex(out, digest[i]);
  return out;
}

bool same_token(const std::string& a, const std::string& b) {
  if (a.size() != b.size()) return false;
  unsigned diff = 0;
  for (std::size_t i = 0; i < a.size(); ++i) diff |= static_cast<unsigned>(a[i] ^ b[i]);
  return diff == 0;
}

}  // namespace usv::server
