// The one table of a run's metrics (sim/metrics.hpp) and of the run's own
// outcome (its steps, whether and why it diverged): every column's name,
// unit, label, whether it is a whole number, whether there is one per
// quantized channel, and where it appears. It drives the summary JSON and
// the metrics of every stream event (io::metrics_into), a sweep's columns
// and rows (io::sweep_columns, io::sweep_row), the schema (GET /api/schema,
// "metrics") and from there the dashboard's comparison table.
#pragma once

#include <array>
#include <cstddef>
#include <string_view>

#include "sim/metrics.hpp"

namespace usv {

// The three quantized channels, in the order every per-channel column follows.
struct MetricChannel {
  std::string_view suffix;  // appended to a per-channel column's name, after '_'
  std::string_view label;   // what a page calls it
  ChannelStats Metrics::*stats;
};
inline constexpr std::array<MetricChannel, 3> kMetricChannels = {{
    {"q_psi", "Q(ψ)", &Metrics::q_psi},
    {"q_r", "Q(r)", &Metrics::q_r},
    {"q_tau", "Q(τ)", &Metrics::q_tau},
}};

// Where a column's value comes from: the Metrics, or the run's outcome
// (steps, diverged, reason: a RunResult's own fields, in sweeps only here;
// io::summary_to_json adds them to a summary).
enum class MetricSource { kMetrics, kSteps, kDiverged, kReason };

struct MetricColumn {
  std::string_view name;   // the key; per channel: name + "_" + the channel's suffix
  std::string_view unit;   // "" for a count or a ratio
  std::string_view label;  // the dashboard's words, without the unit; per channel, '#' stands for the channel's label
  bool whole;              // a whole number (a count), else a real
  bool per_channel;        // one column for each of kMetricChannels
  bool in_summary;         // a key of summaries and of stream events' metrics
  bool in_sweep;           // a column of a sweep's rows, in this table's order
  bool in_comparison;      // a row of the dashboard's comparison table
  bool settled;            // counted from settle_time on (none before: the page shows '–')
  MetricSource source = MetricSource::kMetrics;
  // The value (a kMetrics column's): `channel` indexes kMetricChannels.
  double (*value)(const Metrics& m, std::size_t channel) = nullptr;
};

namespace metric_detail {
inline const ChannelStats& ch(const Metrics& m, std::size_t c) { return m.*kMetricChannels[c].stats; }
inline double per_second(const Metrics& m, long long bits) {
  return m.duration_s > 0 ? static_cast<double>(bits) / m.duration_s : 0.0;
}
// The three channels' bits over the run's duration (1 s for a run of no duration).
inline double total_per_second(const Metrics& m, long long ChannelStats::*bits) {
  long long sum = 0;
  for (const MetricChannel& c : kMetricChannels) sum += (m.*c.stats).*bits;
  return static_cast<double>(sum) / (m.duration_s > 0 ? m.duration_s : 1.0);
}
}  // namespace metric_detail

// In sweep column order for the in_sweep rows. Degrees: heading and rudder
// are in degrees throughout (sim/sample.hpp).
inline constexpr MetricColumn kMetricColumns[] = {
    // name, unit, label, whole, per_channel, in_summary, in_sweep, in_comparison, settled
    {"steps", "", "steps", true, false, false, true, false, false, MetricSource::kSteps},
    {"samples", "", "samples", true, false, true, false, false, false, MetricSource::kMetrics,
     [](const Metrics& m, std::size_t) { return static_cast<double>(m.samples); }},
    {"executions_tau", "", "executions of τ", true, false, true, true, true, false, MetricSource::kMetrics,
     [](const Metrics& m, std::size_t) { return static_cast<double>(m.executions_tau); }},
    {"executions_q_tau", "", "executions of Q(τ)", true, false, true, true, true, false, MetricSource::kMetrics,
     [](const Metrics& m, std::size_t) { return static_cast<double>(m.executions_q_tau); }},
    {"messages", "", "messages of #", true, true, true, true, true, false, MetricSource::kMetrics,
     [](const Metrics& m, std::size_t c) { return static_cast<double>(metric_detail::ch(m, c).messages); }},
    {"max_quant_error", "", "largest quantization error of #", false, true, true, false, false, false,
     MetricSource::kMetrics, [](const Metrics& m, std::size_t c) { return metric_detail::ch(m, c).max_abs_error; }},
    {"error_samples", "", "samples after settle_time", true, false, true, false, false, false, MetricSource::kMetrics,
     [](const Metrics& m, std::size_t) { return static_cast<double>(m.error_samples); }},
    {"rms_heading_error", "deg", "RMS heading error", false, false, true, true, true, true, MetricSource::kMetrics,
     [](const Metrics& m, std::size_t) { return m.rms_heading_error; }},
    {"max_abs_heading_error", "deg", "max |heading error|", false, false, true, true, true, true,
     MetricSource::kMetrics, [](const Metrics& m, std::size_t) { return m.max_abs_heading_error; }},
    {"diverged", "", "diverged", true, false, false, true, false, false, MetricSource::kDiverged},
    {"reason", "", "why it diverged", false, false, false, true, false, false, MetricSource::kReason},
    {"max_abs_tau", "deg", "largest |τ|", false, false, true, false, true, true, MetricSource::kMetrics,
     [](const Metrics& m, std::size_t) { return m.max_abs_tau; }},
    {"max_abs_tau_gap", "deg", "largest |τ − τ̄| (Lemma 3)", false, false, true, false, false, true,
     MetricSource::kMetrics, [](const Metrics& m, std::size_t) { return m.max_abs_tau_gap; }},
    {"lemma3_ratio_max", "", "largest ratio to eq. (42)", false, false, true, false, false, true,
     MetricSource::kMetrics, [](const Metrics& m, std::size_t) { return m.lemma3_ratio_max; }},
    {"f_star", "", "f* = max |f'| (Lemma 2)", false, false, true, false, false, true, MetricSource::kMetrics,
     [](const Metrics& m, std::size_t) { return m.f_star; }},
    {"eso_error_max", "", "largest ||θ|| (eq. 27)", false, false, true, false, false, true, MetricSource::kMetrics,
     [](const Metrics& m, std::size_t) { return m.eso_error_max; }},
    {"lemma2_bound", "", "the bound of eq. (33)", false, false, true, false, false, true, MetricSource::kMetrics,
     [](const Metrics& m, std::size_t) { return m.lemma2_bound; }},
    {"duration_s", "s", "sim time", false, false, true, false, false, false, MetricSource::kMetrics,
     [](const Metrics& m, std::size_t) { return m.duration_s; }},
    {"bits_fixed", "bit", "#, fixed code", true, true, true, true, false, false, MetricSource::kMetrics,
     [](const Metrics& m, std::size_t c) { return static_cast<double>(metric_detail::ch(m, c).bits_fixed); }},
    {"bits_delta", "bit", "#, Δ-code", true, true, true, true, false, false, MetricSource::kMetrics,
     [](const Metrics& m, std::size_t c) { return static_cast<double>(metric_detail::ch(m, c).bits_delta); }},
    {"bits_per_s_fixed", "bit/s", "all three channels, fixed code", false, false, false, true, false, false,
     MetricSource::kMetrics,
     [](const Metrics& m, std::size_t) { return metric_detail::total_per_second(m, &ChannelStats::bits_fixed); }},
    {"bits_per_s_delta", "bit/s", "all three channels, Δ-code", false, false, false, true, false, false,
     MetricSource::kMetrics,
     [](const Metrics& m, std::size_t) { return metric_detail::total_per_second(m, &ChannelStats::bits_delta); }},
    {"bits_per_s_fixed", "bit/s", "#, fixed code", false, true, true, false, true, false, MetricSource::kMetrics,
     [](const Metrics& m, std::size_t c) { return metric_detail::per_second(m, metric_detail::ch(m, c).bits_fixed); }},
    {"bits_per_s_delta", "bit/s", "#, Δ-code", false, true, true, false, true, false, MetricSource::kMetrics,
     [](const Metrics& m, std::size_t c) { return metric_detail::per_second(m, metric_detail::ch(m, c).bits_delta); }},
    {"bits_last_s_fixed", "bit", "#, fixed code, over the last second", true, true, true, false, false, false,
     MetricSource::kMetrics,
     [](const Metrics& m, std::size_t c) { return static_cast<double>(metric_detail::ch(m, c).bits_fixed_last_s); }},
    {"bits_last_s_delta", "bit", "#, Δ-code, over the last second", true, true, true, false, false, false,
     MetricSource::kMetrics,
     [](const Metrics& m, std::size_t c) { return static_cast<double>(metric_detail::ch(m, c).bits_delta_last_s); }},
};

}  // namespace usv
