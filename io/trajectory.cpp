#include "io/trajectory.hpp"

#include <algorithm>
#include <limits>
#include <string>

namespace usv::io {

Trajectory::Trajectory(long long samples, long long points, std::vector<std::size_t> columns)
    : samples_(std::max<long long>(1, samples)),
      buckets_(std::max<long long>(1, points / 2)),
      columns_(std::move(columns)),
      whole_(samples_ <= points) {
  if (whole_) return;
  const auto n = static_cast<std::size_t>(buckets_);
  t_first_.assign(n, 0);
  t_last_.assign(n, 0);
  lo_.assign(n * columns_.size(), std::numeric_limits<double>::infinity());
  hi_.assign(n * columns_.size(), -std::numeric_limits<double>::infinity());
  seen_.assign(n, 0);
}

void Trajectory::add(const Sample& s, const Params& p) {
  if (whole_) {
    whole_t_.push_back(s.t);
    for (std::size_t c : columns_) whole_v_.push_back(kSampleColumns[c].value(s, p));
    return;
  }
  // Equal counts: sample k goes to bucket floor(k buckets / samples).
  const auto b = static_cast<std::size_t>(std::min(buckets_ - 1, s.k * buckets_ / samples_));
  if (!seen_[b]) {
    seen_[b] = 1;
    t_first_[b] = s.t;
  }
  t_last_[b] = s.t;
  double* lo = &lo_[b * columns_.size()];
  double* hi = &hi_[b * columns_.size()];
  for (std::size_t i = 0; i < columns_.size(); ++i) {
    const double v = kSampleColumns[columns_[i]].value(s, p);
    lo[i] = std::min(lo[i], v);
    hi[i] = std::max(hi[i], v);
  }
}

nlohmann::json Trajectory::to_json(std::string_view prefix) const {
  using nlohmann::json;
  const std::size_t n = columns_.size();
  json t = json::array();
  std::vector<json> cols(n, json::array());
  if (whole_) {
    for (std::size_t j = 0; j < whole_t_.size(); ++j) {
      t.push_back(whole_t_[j]);
      for (std::size_t i = 0; i < n; ++i) cols[i].push_back(whole_v_[j * n + i]);
    }
  } else {
    for (std::size_t b = 0; b < seen_.size(); ++b) {
      if (!seen_[b]) continue;
      t.push_back(t_first_[b]);
      t.push_back(t_last_[b]);
      for (std::size_t i = 0; i < n; ++i) {
        cols[i].push_back(lo_[b * n + i]);
        cols[i].push_back(hi_[b * n + i]);
      }
    }
  }
  json out = json::object();
  out[std::string(prefix) + "t"] = std::move(t);
  for (std::size_t i = 0; i < n; ++i) {
    out[std::string(prefix).append(kSampleColumns[columns_[i]].name)] = std::move(cols[i]);
  }
  return out;
}

}  // namespace usv::io
