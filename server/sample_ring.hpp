// The streamed columns of recent samples (sim/sample.hpp's table), in a
// fixed-capacity ring indexed by sample number k.
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <vector>

#include "sim/sample.hpp"

namespace usv::server {

// One sample's streamed columns, in kStreamColumns order, then the
// receivers' (kLinkColumns), which a stream carries only while the link is
// on (on the ideal link they repeat Q(psi), Q(r), Q(tau)).
inline constexpr std::size_t kStreamRowSize = kStreamColumnCount + kLinkColumns.size();
using StreamRow = std::array<double, kStreamRowSize>;
StreamRow stream_row(const Sample& s, const Params& p);
// The same, written into `row`.
void stream_row_into(StreamRow& row, const Sample& s, const Params& p);

class SampleRing {
 public:
  // A capacity of a power of two (or 0): a sample's place is its k masked.
  explicit SampleRing(std::size_t capacity) : rows_(capacity), mask_(capacity - 1) {}
  // Appends sample k; a k that does not follow the newest (a reset) starts over.
  void push(long long k, const StreamRow& row) { next(k) = row; }
  // Appends sample k's row in place (its columns from `s` and `p`): one
  // sample of every session, every millisecond, without a copy.
  void push(long long k, const Sample& s, const Params& p) { stream_row_into(next(k), s, p); }
  void clear() { count_ = 0; }
  // Oldest and newest k held; empty() when nothing is.
  bool empty() const { return count_ == 0; }
  long long first_k() const { return last_k_ - static_cast<long long>(count_) + 1; }
  long long last_k() const { return last_k_; }
  const StreamRow& at(long long k) const { return rows_[static_cast<std::size_t>(k) & mask_]; }
  std::size_t capacity() const { return rows_.size(); }

 private:
  StreamRow& next(long long k) {
    if (count_ > 0 && k != last_k_ + 1) count_ = 0;  // a gap (reset): start over
    last_k_ = k;
    count_ = std::min(count_ + 1, rows_.size());
    return rows_[static_cast<std::size_t>(k) & mask_];
  }
  std::vector<StreamRow> rows_;
  std::size_t mask_;
  std::size_t count_ = 0;
  long long last_k_ = -1;
};

}  // namespace usv::server
