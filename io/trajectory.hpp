// A run's trajectory reduced to at most N points per column: the samples are
// split into N/2 buckets of equal count, and each bucket keeps its smallest
// and largest value of every column (so chatter stays visible), at the times
// of its first and last sample. A run of at most N samples is kept whole.
#pragma once

#include <span>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "sim/params.hpp"
#include "sim/sample.hpp"

namespace usv::io {

// The largest N a request may ask for, and the default.
inline constexpr long long kMaxTrajectoryPoints = 20000, kDefaultTrajectoryPoints = 1000;

class Trajectory {
 public:
  // `samples`: how many samples the run will record (k = 0 .. samples - 1);
  // `points`: at least 2; `columns`: indices into kSampleColumns.
  Trajectory(long long samples, long long points, std::vector<std::size_t> columns);
  void add(const Sample& s, const Params& p);
  // {"t": [...], name: [...], ...}, each name with `prefix`; buckets with no
  // sample (a run cut short by divergence) are left out.
  nlohmann::json to_json(std::string_view prefix = "") const;

 private:
  long long samples_, buckets_;
  std::vector<std::size_t> columns_;
  std::vector<double> t_first_, t_last_;
  std::vector<double> lo_, hi_;  // bucket-major: bucket * columns + column
  std::vector<char> seen_;
  bool whole_;
  std::vector<double> whole_t_, whole_v_;
};

}  // namespace usv::io
