// The comparison lane: overrides, and a second loop in lockstep that is, bit
// for bit, the run its combined parameters make on their own.
#include <gtest/gtest.h>

#include <cstring>
#include <vector>

#include "sim/comparison.hpp"

namespace usv {
namespace {

// Every column of two samples, bit for bit.
::testing::AssertionResult same(const Sample& a, const Sample& b, const Params& p) {
  if (a.k != b.k) return ::testing::AssertionFailure() << "k " << a.k << " vs " << b.k;
  for (const SampleColumn& c : kSampleColumns) {
    const double x = c.value(a, p), y = c.value(b, p);
    if (std::memcmp(&x, &y, sizeof x) != 0) {
      return ::testing::AssertionFailure() << c.name << " at k = " << a.k << ": " << x << " vs " << y;
    }
  }
  return ::testing::AssertionSuccess();
}

Params short_run(double duration = 20.0) {
  Params p;
  p.duration = duration;
  return p;
}

Overrides overrides(std::initializer_list<std::pair<std::string_view, double>> kv) {
  Overrides o;
  for (const auto& [k, v] : kv) EXPECT_FALSE(o.set(k, v).has_value()) << k;
  return o;
}

TEST(OverridesTest, TheDefaultIsTheShipWithoutQuantization) {
  const Params c = Overrides::unquantized().apply(Params{});
  EXPECT_EQ(c.chi, 0.0);
  EXPECT_EQ(c.chi_psi, 0.0);
  EXPECT_EQ(c.chi_r, 0.0);
  EXPECT_EQ(c.chi_tau, 0.0);
  Params expected;
  find_param("chi")->set(expected, 0.0);
  EXPECT_EQ(c, expected);
}

TEST(OverridesTest, APerChannelOverrideBesideChiWinsWhateverTheOrder) {
  Overrides a, b;
  a.set("chi_tau", 0.004);
  a.set("chi", 0.0);
  b.set("chi", 0.0);
  b.set("chi_tau", 0.004);
  EXPECT_EQ(a, b);
  const Params c = a.apply(Params{});
  EXPECT_EQ(c.chi_psi, 0.0);
  EXPECT_EQ(c.chi_tau, 0.004);
}

TEST(OverridesTest, SharedAndUnknownKeysAreRefusedAndChangeNothing) {
  Overrides o = Overrides::unquantized();
  const Overrides before = o;
  for (std::string_view key : {"dt", "duration", "no_such_key"}) {
    const auto e = o.set(key, 0.5);
    ASSERT_TRUE(e.has_value()) << key;
    EXPECT_EQ(e->key, key);
    EXPECT_EQ(o, before);
  }
  o.set("epsilon", 0.02);
  o.set("epsilon", 0.03);  // replaces
  ASSERT_EQ(o.items().size(), 2u);
  EXPECT_EQ(o.items()[1].value, 0.03);
  o.erase("chi");
  ASSERT_EQ(o.items().size(), 1u);
  EXPECT_EQ(o.items()[0].spec->key, "epsilon");
}

TEST(OverridesTest, TheInverseRestoresTheMainLoopsValues) {
  Params main;
  main.chi_r = 0.005;  // unlinked channel: chi's inverse must restore it too
  main.epsilon = 0.02;
  const Overrides o = overrides({{"chi", 0.0}, {"epsilon", 0.05}, {"scenario", 1}});
  const Params cmp = o.apply(main);
  EXPECT_EQ(cmp.epsilon, 0.05);
  EXPECT_EQ(cmp.scenario, Scenario::kPaper2);
  EXPECT_EQ(o.inverse(main).apply(cmp), main);
}

TEST(OverridesTest, ValidationNamesTheComparison) {
  Params main;
  main.dt = 0.002;
  const auto errors = validate_comparison(main, overrides({{"epsilon", 0.001}}));
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_EQ(errors[0].key, "epsilon");
  EXPECT_NE(errors[0].message.find("comparison"), std::string::npos);
  EXPECT_TRUE(validate_comparison(main, overrides({{"epsilon", 0.004}})).empty());
}

// The comparison lane from sample 0 is the run of the combined parameters,
// bit for bit, and stays so across a live change of a key it does not
// override, applied to both between the same two samples.
TEST(LockstepTest, TheComparisonIsTheRunOfItsCombinedParametersBitForBit) {
  const Params main = short_run(20.0);
  const Overrides o = overrides({{"chi", 0.0}, {"epsilon", 0.02}});
  Params changed = main;
  changed.c1 = 2.5;       // not overridden: both loops take it
  changed.epsilon = 0.005;  // overridden: only the main loop takes it
  const long long k_change = 7321;

  Lockstep pair(main, o);
  Simulation alone_main(main), alone_cmp(o.apply(main));
  for (long long k = 0; k < 20000; ++k) {
    if (k == k_change) {
      pair.apply_live(changed);
      alone_main.apply_live(changed);
      alone_cmp.apply_live(o.apply(changed));
    }
    ASSERT_TRUE(same(pair.main().sample(), alone_main.sample(), main));
    ASSERT_TRUE(same(pair.comparison()->sample(), alone_cmp.sample(), main));
    pair.step();
    alone_main.step();
    alone_cmp.step();
  }
  EXPECT_EQ(pair.comparison()->params().epsilon, 0.02);
  EXPECT_EQ(pair.comparison()->params().c1, 2.5);
  EXPECT_EQ(pair.main().params().epsilon, 0.005);
  // The comparison really differs: unquantized, its heading is never rounded.
  EXPECT_EQ(pair.comparison()->sample().q_psi, pair.comparison()->sample().psi);
  EXPECT_NE(pair.main().sample().q_psi, pair.main().sample().psi);
  EXPECT_NE(pair.main().metrics().executions_q_tau, pair.comparison()->metrics().executions_q_tau);
}

TEST(LockstepTest, TheBatchRunCallsBackWithBothLoopsAtTheSameSample) {
  const Params main = short_run(2.0);
  const Overrides o = Overrides::unquantized();
  std::vector<Sample> cmp;
  long long calls = 0;
  const ComparedResult r = run(main, o, [&](const Sample& m, const Sample* c) {
    ASSERT_NE(c, nullptr);
    EXPECT_EQ(m.k, c->k);
    cmp.push_back(*c);
    ++calls;
  });
  EXPECT_EQ(calls, 2001);
  std::vector<Sample> alone;
  const RunResult r_alone = run(o.apply(main), [&](const Sample& s) { alone.push_back(s); });
  ASSERT_EQ(alone.size(), cmp.size());
  for (std::size_t i = 0; i < alone.size(); ++i) ASSERT_TRUE(same(cmp[i], alone[i], main));
  EXPECT_EQ(r.comparison.metrics.executions_q_tau, r_alone.metrics.executions_q_tau);
  EXPECT_EQ(r.comparison.metrics.rms_heading_error, r_alone.metrics.rms_heading_error);
  EXPECT_EQ(r.main.metrics.executions_q_tau, run(main).metrics.executions_q_tau);
}

// Set at k0 > 0, the comparison is the main run up to k0 and from there the
// main run with the combined parameters applied live at k0.
TEST(LockstepTest, AComparisonSetMidRunPartsFromTheMainLoopAtThatSample) {
  const Params main = short_run(20.0);
  const Overrides o = overrides({{"chi_psi", 0.0}, {"chi_r", 0.0}});
  const long long k0 = 4000;
  Lockstep pair(main);
  Simulation reference(main);
  for (long long k = 0; k < k0; ++k) {
    pair.step();
    reference.step();
  }
  pair.set_comparison(o, main);
  EXPECT_EQ(pair.comparison_from_k(), k0);
  EXPECT_EQ(pair.comparison()->metrics().executions_q_tau, pair.main().metrics().executions_q_tau);
  reference.apply_live(o.apply(main));
  for (long long k = k0; k < 12000; ++k) {
    ASSERT_TRUE(same(pair.comparison()->sample(), reference.sample(), main));
    pair.step();
    reference.step();
  }
  EXPECT_NE(pair.comparison()->sample().psi, pair.main().sample().psi);
}

TEST(LockstepTest, TheComparisonDivergesAloneAndTheMainLoopGoesOn) {
  Params main = short_run(5.0);
  main.dt = 0.005;
  ASSERT_TRUE(validate(main).empty());
  ASSERT_EQ(run(main).status, RunStatus::kRunning);
  const Overrides o = overrides({{"epsilon", 0.005}});  // epsilon = dt: the observer's RK4 blows up
  ASSERT_TRUE(validate_comparison(main, o).empty());
  long long with_cmp = 0, without = 0;
  const ComparedResult r = run(main, o, [&](const Sample&, const Sample* c) { ++(c ? with_cmp : without); });
  EXPECT_EQ(r.main.status, RunStatus::kRunning);
  EXPECT_EQ(r.main.steps, 1000);
  EXPECT_EQ(r.comparison.status, RunStatus::kDiverged);
  EXPECT_FALSE(r.comparison.divergence_reason.empty());
  EXPECT_LT(r.comparison.steps, r.main.steps);
  EXPECT_GT(without, 0);
  EXPECT_EQ(with_cmp + without, 1001);
  EXPECT_EQ(with_cmp, r.comparison.steps + 1);
}

TEST(LockstepTest, NeitherLoopStepsOnceTheMainLoopHasDiverged) {
  Params main = short_run(5.0);
  main.dt = 0.01;  // diverges (docs/MODEL.md, section 11)
  Lockstep pair(main, Overrides::unquantized());
  for (int i = 0; i < 1000; ++i) pair.step();
  ASSERT_EQ(pair.main().status(), RunStatus::kDiverged);
  const long long k = pair.comparison()->sample().k;
  pair.step();
  EXPECT_EQ(pair.comparison()->sample().k, k);
  EXPECT_LE(k, pair.main().sample().k + 1);
}

TEST(LockstepTest, SwapMakesTheComparisonTheMainLoopWithoutABreak) {
  Params requested = short_run(20.0);
  const Overrides o = overrides({{"chi", 0.0}, {"c2", 3.0}});
  Lockstep pair(requested, o), untouched(requested, o);
  for (int k = 0; k < 3000; ++k) {
    pair.step();
    untouched.step();
  }
  const Params before = requested;
  pair.swap(requested);
  EXPECT_EQ(requested, o.apply(before));
  EXPECT_EQ(pair.overrides()->apply(requested), before);
  for (int k = 0; k < 3000; ++k) {
    ASSERT_TRUE(same(pair.main().sample(), untouched.comparison()->sample(), requested));
    ASSERT_TRUE(same(pair.comparison()->sample(), untouched.main().sample(), requested));
    pair.step();
    untouched.step();
  }
}

}  // namespace
}  // namespace usv
