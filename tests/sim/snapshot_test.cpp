// A loop's snapshot continues the same run to the bit (sim/snapshot.hpp):
// the ground a restore after a restart stands on.
#include <gtest/gtest.h>

#include <cstring>

#include "sim/comparison.hpp"
#include "sim/simulation.hpp"

namespace usv {
namespace {

// Every field of two samples, bit for bit (NaN-safe: bytes, not ==).
bool same_bits(const Sample& a, const Sample& b) { return std::memcmp(&a, &b, sizeof(Sample)) == 0; }

void expect_same_metrics(const Metrics& a, const Metrics& b) {
  EXPECT_EQ(a.executions_q_tau, b.executions_q_tau);
  EXPECT_EQ(a.q_psi.bits_fixed_last_s, b.q_psi.bits_fixed_last_s);  // the last-second window too
  EXPECT_EQ(a.q_tau.bits_delta, b.q_tau.bits_delta);
  EXPECT_EQ(std::memcmp(&a.rms_heading_error, &b.rms_heading_error, sizeof(double)), 0);
  EXPECT_EQ(a.eso_error_max, b.eso_error_max);
  EXPECT_EQ(a.lemma2_bound, b.lemma2_bound);
  EXPECT_EQ(a.link, b.link);
  for (std::size_t c = 0; c < 3; ++c) {
    EXPECT_EQ(a.link_channels[c].sent, b.link_channels[c].sent);
    EXPECT_EQ(a.link_channels[c].stale, b.link_channels[c].stale);
    EXPECT_EQ(a.link_channels[c].sum_abs_gap, b.link_channels[c].sum_abs_gap);
  }
}

// Runs `p` for `before` samples, snapshots, and checks that the restored
// loop and the original step the next `after` samples identically.
void check_continues(const Params& p, int before, int after, const Params* live = nullptr) {
  Simulation original(p);
  for (int k = 0; k < before; ++k) original.step();
  if (live != nullptr) original.apply_live(*live);
  const std::vector<std::uint8_t> bytes = original.snapshot();
  std::optional<Simulation> restored = Simulation::restore(bytes);
  ASSERT_TRUE(restored.has_value());
  EXPECT_EQ(restored->snapshot(), bytes);  // nothing lost on the way
  // The metrics at once and within the next second too: the last-second
  // counts come from the window of the second before the snapshot.
  expect_same_metrics(original.metrics(), restored->metrics());
  for (int k = 0; k < after; ++k) {
    ASSERT_TRUE(same_bits(original.sample(), restored->sample())) << "sample " << original.sample().k;
    if (k == 100) expect_same_metrics(original.metrics(), restored->metrics());
    original.step();
    restored->step();
  }
  EXPECT_TRUE(same_bits(original.sample(), restored->sample()));
  expect_same_metrics(original.metrics(), restored->metrics());
  EXPECT_EQ(original.params(), restored->params());
}

TEST(SnapshotTest, ThePapersLoopContinuesBitForBit) { check_continues(Params{}, 12345, 3000); }

TEST(SnapshotTest, ALinkWithMessagesOnTheirWayContinuesBitForBit) {
  Params p;
  p.delay = p.delay_psi = p.delay_r = p.delay_tau = 3;
  p.jitter = p.jitter_psi = p.jitter_r = p.jitter_tau = 4;
  p.loss = p.loss_psi = p.loss_r = p.loss_tau = 0.1;
  p.burst = p.burst_psi = p.burst_r = p.burst_tau = 3;
  p.budget_tau = 12000;
  p.link_seed = 77;
  check_continues(p, 5001, 3000);  // the generators, the chains, the bucket and the queue carry over
}

TEST(SnapshotTest, AHullWithItsServoAndALiveChangeContinuesBitForBit) {
  Params p;
  ASSERT_FALSE(set_param_from_text(p, "ship", "frigate-6").has_value());
  Params live = p;
  live.c1 = 0.3;
  live.loss_tau = 0.05;  // a link switched on at the snapshot's sample
  check_continues(p, 20000, 5000, &live);
}

TEST(SnapshotTest, ADivergedLoopKeepsItsReason) {
  Params p;
  p.c1 = 50;
  p.c2 = 50;
  p.epsilon = 0.001;
  p.varsigma = 0.001;
  Simulation sim(p);
  for (int k = 0; k < 20000 && sim.status() == RunStatus::kRunning; ++k) sim.step();
  ASSERT_EQ(sim.status(), RunStatus::kDiverged);
  const auto restored = Simulation::restore(sim.snapshot());
  ASSERT_TRUE(restored.has_value());
  EXPECT_EQ(restored->status(), RunStatus::kDiverged);
  EXPECT_EQ(restored->divergence_reason(), sim.divergence_reason());
}

TEST(SnapshotTest, BytesThatAreNotASnapshotAreRefused) {
  Simulation sim{Params{}};
  for (int k = 0; k < 10; ++k) sim.step();
  std::vector<std::uint8_t> bytes = sim.snapshot();
  EXPECT_FALSE(Simulation::restore({}).has_value());
  std::vector<std::uint8_t> cut(bytes.begin(), bytes.end() - 1);  // the last byte missing
  EXPECT_FALSE(Simulation::restore(cut).has_value());
  std::vector<std::uint8_t> longer = bytes;
  longer.push_back(0);  // one byte too many
  EXPECT_FALSE(Simulation::restore(longer).has_value());
  std::vector<std::uint8_t> other = bytes;
  other[0] = 'X';  // not this format
  EXPECT_FALSE(Simulation::restore(other).has_value());
  std::vector<std::uint8_t> garbage(bytes.size(), 0xAB);
  EXPECT_FALSE(Simulation::restore(garbage).has_value());
}

// Both loops of a comparison set mid-run, and its overrides, carry over.
TEST(SnapshotTest, AComparisonSetMidRunContinuesBitForBit) {
  Params p;
  Lockstep original(p);
  for (int k = 0; k < 4000; ++k) original.step();
  Overrides o;
  ASSERT_FALSE(o.set("chi", 0.05).has_value());
  ASSERT_FALSE(o.set("c1", 0.7).has_value());
  original.set_comparison(o, p);
  for (int k = 0; k < 1500; ++k) original.step();
  const std::vector<std::uint8_t> bytes = original.snapshot();
  std::optional<Lockstep> restored = Lockstep::restore(bytes);
  ASSERT_TRUE(restored.has_value());
  EXPECT_EQ(restored->snapshot(), bytes);
  ASSERT_TRUE(restored->has_comparison());
  EXPECT_EQ(*restored->overrides(), o);
  EXPECT_EQ(restored->comparison_from_k(), 4000);
  for (int k = 0; k < 2000; ++k) {
    original.step();
    restored->step();
  }
  EXPECT_TRUE(same_bits(original.main().sample(), restored->main().sample()));
  EXPECT_TRUE(same_bits(original.comparison()->sample(), restored->comparison()->sample()));
  EXPECT_FALSE(same_bits(original.main().sample(), original.comparison()->sample()));  // two runs, not one twice

  std::vector<std::uint8_t> cut(bytes.begin(), bytes.end() - 3);
  EXPECT_FALSE(Lockstep::restore(cut).has_value());
  const std::optional<Lockstep> alone = Lockstep::restore(Lockstep(p).snapshot());
  ASSERT_TRUE(alone.has_value());
  EXPECT_FALSE(alone->has_comparison());
}

}  // namespace
}  // namespace usv
