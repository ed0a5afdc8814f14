#include "server/sample_ring.hpp"

#include <algorithm>

namespace usv::server {

void stream_row_into(StreamRow& row, const Sample& s, const Params& p) {
  for (std::size_t c = 0; c < kStreamColumns.size(); ++c) row[c] = kStreamColumns[c].value(s, p);
  for (std::size_t c = 0; c < kLinkColumns.size(); ++c) row[kStreamColumnCount + c] = kLinkColumns[c].value(s, p);
}

StreamRow stream_row(const Sample& s, const Params& p) {
  StreamRow row;
  stream_row_into(row, s, p);
  return row;
}

}  // namespace usv::server
