// sim/sweep on its own: the axes' values, the rules of a sweep, the order of
// its runs, and its one executor against a plain run.
#include "sim/sweep.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "sim/simulation.hpp"

namespace usv {
namespace {

SweepAxis axis(const char* key, double start, double stop, long long count, Spacing spacing = Spacing::kLinear) {
  return {find_param(key), start, stop, count, spacing};
}

TEST(Sweep, LinearAndLogarithmicValuesHitTheirEndsExactly) {
  const SweepAxis lin = axis("chi", 0.0, 0.03, 4);
  EXPECT_EQ(lin.value(0), 0.0);
  EXPECT_DOUBLE_EQ(lin.value(1), 0.01);
  EXPECT_EQ(lin.value(3), 0.03);
  const SweepAxis log = axis("chi", 0.001, 0.1, 3, Spacing::kLog);
  EXPECT_EQ(log.value(0), 0.001);
  EXPECT_NEAR(log.value(1), 0.01, 1e-15);  // the geometric middle
  EXPECT_EQ(log.value(2), 0.1);
  EXPECT_EQ(axis("chi", 0.5, 0.9, 1).value(0), 0.5);  // one run: the start
}

TEST(Sweep, TheRulesOfASweepAsAWhole) {
  const SweepAxis chi = axis("chi", 0, 0.01, 10), c1 = axis("c1", 0.5, 2, 20);
  EXPECT_EQ(check_sweep(std::vector<SweepAxis>{}, 100), SweepProblem::kAxisCount);
  EXPECT_EQ(check_sweep(std::vector<SweepAxis>{chi, c1, chi}, 1000), SweepProblem::kAxisCount);
  EXPECT_EQ(check_sweep(std::vector<SweepAxis>{chi, chi}, 1000), SweepProblem::kSameKey);
  EXPECT_EQ(check_sweep(std::vector<SweepAxis>{chi, c1}, 199), SweepProblem::kTooManyRuns);
  EXPECT_EQ(check_sweep(std::vector<SweepAxis>{chi, c1}, 200), std::nullopt);
  EXPECT_EQ(sweep_runs(std::vector<SweepAxis>{chi, c1}), 200);
}

TEST(Sweep, AGridsFirstAxisIsOutermostAndEveryRunIsChecked) {
  const std::vector<SweepAxis> axes = {axis("chi", 0, 0.01, 2), axis("c1", 1, 3, 3)};
  std::vector<Params> runs;
  ASSERT_TRUE(sweep_params(Params{}, axes, std::nullopt, runs).empty());
  ASSERT_EQ(runs.size(), 6u);
  EXPECT_EQ(axis_values(axes, runs[0]), (std::vector<double>{0, 1}));
  EXPECT_EQ(axis_values(axes, runs[2]), (std::vector<double>{0, 3}));
  EXPECT_EQ(axis_values(axes, runs[3]), (std::vector<double>{0.01, 1}));
  EXPECT_EQ(runs[4].chi_tau, 0.01);  // chi sets each channel's step
  const std::vector<SweepAxis> bad = {axis("epsilon", -1, 1, 3)};
  const auto errors = sweep_params(Params{}, bad, std::nullopt, runs);
  ASSERT_FALSE(errors.empty());
  EXPECT_NE(errors[0].message.find("run"), std::string::npos) << errors[0].message;  // names the run
}

TEST(Sweep, TheExecutorGivesWhatAPlainRunGivesAndStopsWhenAsked) {
  Params p;
  p.duration = 4;
  const RunResult plain = run(p);
  const auto point = run_sweep_point(p, std::nullopt, [] { return true; });
  ASSERT_TRUE(point);
  EXPECT_EQ(point->main.steps, plain.steps);
  EXPECT_EQ(point->main.metrics.q_tau.messages, plain.metrics.q_tau.messages);
  EXPECT_EQ(point->main.metrics.rms_heading_error, plain.metrics.rms_heading_error);
  const auto compared = run_sweep_point(p, Overrides::unquantized(), [] { return true; });
  ASSERT_TRUE(compared);
  EXPECT_EQ(compared->main.metrics.executions_q_tau, plain.metrics.executions_q_tau);  // the twin changes nothing
  EXPECT_NE(compared->comparison.metrics.executions_q_tau, plain.metrics.executions_q_tau);
  int asked = 0;
  EXPECT_FALSE(run_sweep_point(p, std::nullopt, [&] { return ++asked < 2; }));
  EXPECT_EQ(asked, 2);  // once every 1024 samples: stopped at the second
}

}  // namespace
}  // namespace usv
