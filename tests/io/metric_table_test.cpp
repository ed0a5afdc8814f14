// The metric table drives summaries, sweep rows and the schema: each name is
// unique, each summary value is the Metrics field it names, and a sweep row
// has a cell for every column.
#include "sim/metric_table.hpp"

#include <gtest/gtest.h>

#include <set>

#include "io/io.hpp"
#include "sim/simulation.hpp"

namespace usv {
namespace {

using nlohmann::json;

RunResult short_run() {
  Params p;
  p.duration = 3.0;
  return run(p, [](const Sample&) {});
}

TEST(MetricTable, EveryExpandedNameIsUnique) {
  std::set<std::string> names;
  std::size_t count = 0;
  const json table = io::metrics_table_to_json();
  for (const json& c : table["columns"]) {
    for (const json& n : c["names"]) {
      names.insert(n.get<std::string>());
      ++count;
    }
  }
  EXPECT_EQ(names.size(), count);
  EXPECT_TRUE(names.count("messages_q_tau"));
  EXPECT_TRUE(names.count("bits_per_s_fixed"));        // the sweep's total over the channels
  EXPECT_TRUE(names.count("bits_per_s_fixed_q_psi"));  // and each channel's
}

TEST(MetricTable, SummaryValuesAreTheFieldsTheyName) {
  const RunResult r = short_run();
  const Metrics& m = r.metrics;
  const json j = io::metrics_to_json(m);
  EXPECT_EQ(j["samples"], m.samples);
  EXPECT_EQ(j["executions_q_tau"], m.executions_q_tau);
  EXPECT_EQ(j["messages_q_r"], m.q_r.messages);
  EXPECT_EQ(j["bits_delta_q_psi"], m.q_psi.bits_delta);
  EXPECT_EQ(j["bits_last_s_fixed_q_tau"], m.q_tau.bits_fixed_last_s);
  EXPECT_DOUBLE_EQ(j["bits_per_s_delta_q_r"].get<double>(), m.q_r.bits_delta / m.duration_s);
  EXPECT_DOUBLE_EQ(j["rms_heading_error"].get<double>(), m.rms_heading_error);
  EXPECT_DOUBLE_EQ(j["max_quant_error_q_tau"].get<double>(), m.q_tau.max_abs_error);
  EXPECT_TRUE(j["messages_q_psi"].is_number_integer());  // a count stays a whole number
  EXPECT_TRUE(j["bits_per_s_fixed_q_psi"].is_number_float());
  EXPECT_GT(m.q_tau.messages, 0);  // the run sent something: the checks above compare real numbers
  // Nothing but the table's summary columns.
  std::size_t summary_names = 0;
  const json table = io::metrics_table_to_json();
  for (const json& c : table["columns"]) {
    if (c["summary"]) summary_names += c["names"].size();
  }
  EXPECT_EQ(j.size(), summary_names);
}

TEST(MetricTable, ASweepRowHasACellForEveryColumn) {
  const RunResult r = short_run();
  const std::string_view keys[] = {"chi"};
  const double values[] = {0.002};
  const json row = io::sweep_row(values, r, &r);
  const auto columns = io::sweep_columns(keys, true);
  ASSERT_EQ(row.size(), columns.size());
  EXPECT_EQ(columns[1], "steps");
  EXPECT_EQ(row[1], r.steps);
  const auto at = [&](const std::string& name) {
    for (std::size_t i = 0; i < columns.size(); ++i) {
      if (columns[i] == name) return row[i];
    }
    ADD_FAILURE() << name;
    return json();
  };
  EXPECT_EQ(at("diverged"), false);
  EXPECT_EQ(at("messages_q_psi"), r.metrics.q_psi.messages);
  const long long fixed = r.metrics.q_psi.bits_fixed + r.metrics.q_r.bits_fixed + r.metrics.q_tau.bits_fixed;
  EXPECT_DOUBLE_EQ(at("bits_per_s_fixed").get<double>(), fixed / r.metrics.duration_s);
  EXPECT_EQ(at("cmp_messages_q_tau"), r.metrics.q_tau.messages);
}

}  // namespace
}  // namespace usv
