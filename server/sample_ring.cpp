#include "server/sample_ring.hpp"

#include <algorithm>

namespace usv::server {

StreamRow stream_row(const Sample& s, const Params& p) {
  StreamRow row;
  for (std::size_t c = 0; c < kStreamColumns.size(); ++c) row[c] = kStreamColumns[c].value(s, p);
  for (std::size_t c = 0; c < kLinkColumns.size(); ++c) row[kStreamColumnCount + c] = kLinkColumns[c].value(s, p);
  return row;
}

void SampleRing::push(long long k, const StreamRow& row) {
  if (count_ > 0 && k != last_k_ + 1) count_ = 0;  // a gap (reset): start over
  rows_[static_cast<std::size_t>(k) % rows_.size()] = row;
  last_k_ = k;
  count_ = std::min(count_ + 1, rows_.size());
}

}  // namespace usv::server
