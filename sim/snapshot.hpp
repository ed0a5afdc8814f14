// A loop's whole state as bytes, exact to the bit (for issue "Sessions that
// outlive the server process": a restore continues the same run). No I/O:
// the bytes are the caller's to keep. A snapshot is for the build that made
// it: its header records the layout (sizes of the records it copies whole),
// and a reader refuses one that does not match.
#pragma once

#include <cstdint>
#include <cstring>
#include <string>
#include <type_traits>
#include <vector>

namespace usv {

// Writes or reads fields in one order; each class lists its fields once, in
// a template `fields(Archive&)`, which serves both directions.
class SnapshotWriter {
 public:
  static constexpr bool kReading = false;
  template <class T>
  void raw(T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    append(&v, sizeof(T));
  }
  template <class T>
  void vec(std::vector<T>& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    std::uint64_t n = v.size();
    raw(n);
    append(v.data(), n * sizeof(T));
  }
  void str(std::string& s) {
    std::uint64_t n = s.size();
    raw(n);
    append(s.data(), s.size());
  }
  std::vector<std::uint8_t> take() { return std::move(bytes_); }

 private:
  // Grown, then copied into (GCC 12 at -O1 took vector::insert of the first
  // bytes for an overflow, -Wstringop-overflow).
  void append(const void* p, std::size_t n) {
    if (n == 0) return;
    const std::size_t at = bytes_.size();
    bytes_.resize(at + n);
    std::memcpy(bytes_.data() + at, p, n);
  }
  std::vector<std::uint8_t> bytes_;
};

class SnapshotReader {
 public:
  static constexpr bool kReading = true;
  explicit SnapshotReader(const std::vector<std::uint8_t>& bytes) : bytes_(bytes) {}
  template <class T>
  void raw(T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    if (!take(sizeof(T))) return;
    std::memcpy(&v, bytes_.data() + at_ - sizeof(T), sizeof(T));
  }
  template <class T>
  void vec(std::vector<T>& v) {
    std::uint64_t n = 0;
    raw(n);
    if (!ok_ || n > (bytes_.size() - at_) / sizeof(T)) {
      ok_ = false;
      return;
    }
    v.resize(n);
    if (n > 0) std::memcpy(v.data(), bytes_.data() + at_, n * sizeof(T));
    at_ += n * sizeof(T);
  }
  void str(std::string& s) {
    std::uint64_t n = 0;
    raw(n);
    if (!ok_ || n > bytes_.size() - at_) {
      ok_ = false;
      return;
    }
    s.assign(reinterpret_cast<const char*>(bytes_.data() + at_), n);
    at_ += n;
  }
  // Every field read, and nothing left over.
  bool done() const { return ok_ && at_ == bytes_.size(); }
  bool ok() const { return ok_; }

 private:
  bool take(std::size_t n) {
    if (!ok_ || n > bytes_.size() - at_) return ok_ = false;
    at_ += n;
    return true;
  }
  const std::vector<std::uint8_t>& bytes_;
  std::size_t at_ = 0;
  bool ok_ = true;
};

}  // namespace usv
