#include "sim/challenge.hpp"

#include "sim/metric_table.hpp"

namespace usv {
namespace {

// The column `name` names (a per-channel one with its channel's suffix),
// and the channel.
const MetricColumn* metric_column(const std::string& name, std::size_t& channel) {
  for (const MetricColumn& c : kMetricColumns) {
    if (c.source != MetricSource::kMetrics) continue;
    if (!c.per_channel && name == c.name) {
      channel = 0;
      return &c;
    }
    if (c.per_channel) {
      for (std::size_t i = 0; i < kMetricChannels.size(); ++i) {
        if (name.size() == c.name.size() + 1 + kMetricChannels[i].suffix.size() && name.starts_with(c.name) &&
            name[c.name.size()] == '_' && name.ends_with(kMetricChannels[i].suffix)) {
          channel = i;
          return &c;
        }
      }
    }
  }
  return nullptr;
}

}  // namespace

std::optional<double> metric_value(const std::string& name, const Metrics& m) {
  std::size_t channel = 0;
  const MetricColumn* c = metric_column(name, channel);
  if (c == nullptr) return std::nullopt;
  return c->value(m, channel);
}

bool challenge_met(const Challenge& c, const Metrics& m) {
  for (const ChallengeGoal& g : c.goals) {
    std::size_t channel = 0;
    const MetricColumn* col = metric_column(g.metric, channel);
    if (col == nullptr || (col->settled && m.error_samples == 0)) return false;
    const double v = col->value(m, channel);
    if (!(g.below ? v < g.value : v > g.value)) return false;
  }
  return true;
}

}  // namespace usv
