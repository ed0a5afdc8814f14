#include "server/sample_ring.hpp"

#include <algorithm>
#include <utility>

namespace usv::server {

namespace {

// Column I of the row, its table entry known when compiling: a member's load,
// or its derivation called directly (every sample of every session, so no
// call through the table's pointers).
template <std::size_t I>
double column(const Sample& s, const Params& p) {
  constexpr SampleColumn c = I < kStreamColumnCount ? kStreamColumns[I] : kLinkColumns[I - kStreamColumnCount];
  if constexpr (c.member != nullptr) {
    return s.*(c.member);
  } else {
    return c.derive(s, p);
  }
}

template <std::size_t... I>
void fill(StreamRow& row, const Sample& s, const Params& p, std::index_sequence<I...>) {
  ((row[I] = column<I>(s, p)), ...);
}

}  // namespace

void stream_row_into(StreamRow& row, const Sample& s, const Params& p) {
  fill(row, s, p, std::make_index_sequence<kStreamRowSize>{});
}

StreamRow stream_row(const Sample& s, const Params& p) {
  StreamRow row;
  stream_row_into(row, s, p);
  return row;
}

}  // namespace usv::server
