// A challenge for a class (server/classes.hpp), as a lesson may state it
// (docs/EXPERIMENTS.md, "challenge"): goals in the metric table's terms
// (sim/metric_table.hpp), all of which a run's metrics must meet.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "sim/metrics.hpp"

namespace usv {

inline constexpr std::size_t kMaxChallengeTitle = 120, kMaxGoals = 8;

// A metric (a column's name of the metric table; a per-channel one with its
// channel's suffix) and the side of `value` it must be on.
struct ChallengeGoal {
  std::string metric;
  bool below = true;  // metric < value; else metric > value
  double value = 0;
  bool operator==(const ChallengeGoal&) const = default;
};
struct Challenge {
  std::string title;
  std::vector<ChallengeGoal> goals;
  bool operator==(const Challenge&) const = default;
};

// The value of the metric `name` (a column of the metric table that comes
// from the metrics), or nullopt when the table has no such column.
std::optional<double> metric_value(const std::string& name, const Metrics& m);
// Whether a run's metrics meet every goal; a goal on a metric counted after
// settle_time is not met before a sample was counted.
bool challenge_met(const Challenge& c, const Metrics& m);

}  // namespace usv
