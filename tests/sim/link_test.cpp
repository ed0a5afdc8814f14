// The link of docs/MODEL.md, section 14: its generator against the published
// splitmix64 sequence, each rule on a hand-worked short run, and the loop
// with a link against what the rules say it must do.
#include "sim/link.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "sim/simulation.hpp"

namespace usv {
namespace {

TEST(SplitMix64, MatchesThePublishedSequence) {
  // The first output for seed 1234567 of Vigna's reference splitmix64.c.
  SplitMix64 g(1234567);
  EXPECT_EQ(g.next(), 6457827717110365317ULL);
  // u = (x >> 11) 2^-53, from the next output.
  SplitMix64 a(1234567), b(1234567);
  a.next();
  b.next();
  const std::uint64_t x = a.next();
  EXPECT_EQ(b.uniform(), static_cast<double>(x >> 11) / 9007199254740992.0);
}

// A channel whose sender's value changes at every sample (1, 2, 3, ...).
struct ChannelRun {
  std::vector<double> held;  // held[k] for k = 0 .. n
  LinkStats stats;
};
ChannelRun changing_every_sample(const LinkSettings& s, std::uint64_t seed, int n, int bits = 10, double dt = 0.001) {
  LinkChannel c(s, seed, 0.0, bits);
  ChannelRun r{{c.held()}, {}};
  for (int k = 1; k <= n; ++k) r.held.push_back(c.step(k, static_cast<double>(k), bits, dt));
  r.stats = c.stats();
  return r;
}

TEST(LinkChannel, AnIdealChannelHoldsTheSendersValueAtOnce) {
  const ChannelRun r = changing_every_sample({}, 0, 5);
  EXPECT_EQ(r.held, (std::vector<double>{0, 1, 2, 3, 4, 5}));
  EXPECT_EQ(r.stats.sent, 5);
  EXPECT_EQ(r.stats.delivered, 5);
  EXPECT_EQ(r.stats.max_abs_gap, 0.0);
  EXPECT_EQ(r.stats.max_age, 0);
}

TEST(LinkChannel, ADelayOfTwoSamplesHoldsTheValueSentTwoSamplesAgo) {
  LinkSettings s;
  s.delay = 2;
  const ChannelRun r = changing_every_sample(s, 0, 6);
  // Sent at k arrives at k + 2; until then the first sample's value.
  EXPECT_EQ(r.held, (std::vector<double>{0, 0, 0, 1, 2, 3, 4}));
  EXPECT_EQ(r.stats.sent, 6);
  EXPECT_EQ(r.stats.delivered, 4);  // 5 and 6 are still on their way
  // The receiver is behind by 1, 2, then 2 at every sample: gaps 0,1,2,2,2,2,2.
  EXPECT_EQ(r.stats.max_abs_gap, 2.0);
  EXPECT_DOUBLE_EQ(r.stats.sum_abs_gap, 11.0);
  // It never agrees again: 0, 1, 2, ..., 6 samples since it last did.
  EXPECT_EQ(r.stats.max_age, 6);
  EXPECT_EQ(r.stats.sum_age, 21);
}

TEST(LinkChannel, LossesFollowTheGeneratorsDrawsOnePerMessage) {
  LinkSettings s;
  s.loss = 0.5;
  const std::uint64_t seed = 42;
  const ChannelRun r = changing_every_sample(s, seed, 8);
  // The draws, from a generator of the test's own: message k is lost when
  // its u < 0.5; the receiver then keeps the newest value that came through.
  SplitMix64 g(seed);
  double expect_held = 0;
  long long lost = 0;
  for (int k = 1; k <= 8; ++k) {
    if (g.uniform() < 0.5) {
      ++lost;
    } else {
      expect_held = k;
    }
    EXPECT_EQ(r.held[static_cast<std::size_t>(k)], expect_held) << "k = " << k;
  }
  EXPECT_EQ(r.stats.lost, lost);
  EXPECT_GT(lost, 0);  // the seed gives both outcomes within 8 messages
  EXPECT_LT(lost, 8);
  EXPECT_EQ(r.stats.delivered, 8 - lost);
}

TEST(LinkChannel, JitterDrawsADelayAndALateOldMessageIsStale) {
  LinkSettings s;
  s.delay = 1;
  s.jitter = 3;
  const std::uint64_t seed = 7;
  const int n = 40;
  const ChannelRun r = changing_every_sample(s, seed, n);
  // The test's own account of the rule: message k arrives at
  // k + 1 + floor(u * 4); at each sample the arrivals in send order, the
  // newest-sent held, an older one stale.
  SplitMix64 g(seed);
  std::vector<long long> arrive(n + 1);
  for (int k = 1; k <= n; ++k) arrive[k] = k + 1 + static_cast<long long>(std::floor(g.uniform() * 4));
  double held = 0;
  long long held_k = 0, stale = 0, delivered = 0;
  for (int t = 1; t <= n; ++t) {
    for (int k = 1; k <= n; ++k) {
      if (arrive[k] != t) continue;
      if (k < held_k) {
        ++stale;
      } else {
        held = k;
        held_k = k;
        ++delivered;
      }
    }
    EXPECT_EQ(r.held[static_cast<std::size_t>(t)], held) << "t = " << t;
  }
  EXPECT_EQ(r.stats.stale, stale);
  EXPECT_EQ(r.stats.delivered, delivered);
  EXPECT_GT(stale, 0);  // with 4 possible delays over 40 messages some overtake others
}

TEST(LinkChannel, TheTokenBucketAgainstAHandCount) {
  // 1000 bit/s at dt = 1 ms: 1 bit a sample; depth max(1000 / 10, 18) = 100,
  // full at the start; a message of 18 bits.
  LinkSettings s;
  s.budget = 1000;
  const ChannelRun r = changing_every_sample(s, 0, 30, 18);
  // Tokens before each send: 100, 83, 66, 49, 32 (sent), 15, 16, 17 (not),
  // 18 (sent, 0 left), then 1 a sample: the next at k = 27.
  const std::vector<int> sent_at = {1, 2, 3, 4, 5, 9, 27};
  double expect = 0;
  for (int k = 1; k <= 30; ++k) {
    for (int j : sent_at) {
      if (j == k) expect = k;
    }
    EXPECT_EQ(r.held[static_cast<std::size_t>(k)], expect) << "k = " << k;
  }
  EXPECT_EQ(r.stats.sent, 7);
  EXPECT_EQ(r.stats.not_sent_budget, 23);
  EXPECT_EQ(r.stats.bits_sent, 7 * 18);
}

TEST(LinkChannel, BurstsLoseTheirShareInBurstsOfTheirMeanLength) {
  LinkSettings s;
  s.loss = 0.2;
  s.burst = 5;
  LinkChannel c(s, 99, 0.0, 10);
  const int n = 200000;
  long long bursts = 0, lost = 0;
  bool was_lost = false;
  for (int k = 1; k <= n; ++k) {
    const long long before = c.stats().lost;
    c.step(k, static_cast<double>(k), 10, 0.001);
    const bool now_lost = c.stats().lost > before;
    if (now_lost && !was_lost) ++bursts;
    lost += now_lost ? 1 : 0;
    was_lost = now_lost;
  }
  // The chain's stationary share of bad is p_gb / (p_gb + p_bg) = loss and
  // its bad runs last 1 / p_bg = burst on average (statistical: 200,000 draws).
  EXPECT_NEAR(static_cast<double>(lost) / n, 0.2, 0.01);
  EXPECT_NEAR(static_cast<double>(lost) / static_cast<double>(bursts), 5.0, 0.25);
}

Params paper() {
  Params p;
  p.duration = 2;
  return p;
}

TEST(LinkLoop, ALinkThatNeverBindsLeavesTheLoopBitForBit) {
  // A budget no run can spend turns the link on without changing anything.
  Params on = paper();
  on.budget = on.budget_psi = on.budget_r = on.budget_tau = 1e9;
  ASSERT_TRUE(link_active(on));
  ASSERT_TRUE(validate(on).empty());
  Simulation a(paper()), b(on);
  for (int k = 0; k < 2000; ++k) {
    ASSERT_EQ(a.sample().psi, b.sample().psi) << k;
    ASSERT_EQ(a.sample().u, b.sample().u) << k;
    ASSERT_EQ(a.sample().sigma_hat, b.sample().sigma_hat) << k;
    a.step();
    b.step();
  }
  EXPECT_FALSE(a.metrics().link);
  EXPECT_TRUE(b.metrics().link);
  EXPECT_EQ(b.metrics().link_channels[2].sent, b.metrics().q_tau.messages);
}

TEST(LinkLoop, TheShipAppliesTheCommandSentDelaySamplesAgo) {
  Params p = paper();
  p.delay_tau = 7;
  ASSERT_TRUE(validate(p).empty());
  Simulation sim(p);
  std::vector<double> q_tau;
  for (int k = 0; k < 1500; ++k) {
    const Sample& s = sim.sample();
    q_tau.push_back(s.q_tau);
    // The sender sends every change, so what arrives is Q(tau) of k - 7.
    const double expect = k >= 7 ? q_tau[static_cast<std::size_t>(k - 7)] : q_tau[0];
    ASSERT_EQ(s.rx_tau, expect) << k;
    ASSERT_EQ(s.u, s.rx_tau) << k;  // no actuator limits here
    ASSERT_EQ(s.rx_psi, s.q_psi) << k;  // the other channels are ideal
    sim.step();
  }
}

TEST(LinkLoop, ALinkSwitchedOnLiveStartsAtTheCurrentSample) {
  Params p = paper();
  Simulation sim(p);
  for (int k = 0; k < 300; ++k) sim.step();
  const long long k0 = sim.sample().k;
  std::vector<double> q_tau = {sim.sample().q_tau};  // q_tau[j] at sample k0 + j
  p.delay_tau = 3;
  sim.apply_live(p);
  for (int j = 1; j <= 200; ++j) {
    sim.step();
    ASSERT_EQ(sim.sample().k, k0 + j);
    q_tau.push_back(sim.sample().q_tau);
    // The receiver starts with the sender's value at k0; from then on what
    // was sent three samples before.
    const double expect = j >= 3 ? q_tau[static_cast<std::size_t>(j - 3)] : q_tau[0];
    ASSERT_EQ(sim.sample().rx_tau, expect) << j;
  }
  // Switched off again: the receiver is the sender at once.
  p.delay_tau = 0;
  sim.apply_live(p);
  sim.step();
  EXPECT_EQ(sim.sample().rx_tau, sim.sample().q_tau);
  EXPECT_FALSE(sim.metrics().link);
}

TEST(LinkLoop, TheControllerComputesWithWhatItsReceiverHolds) {
  // Every heading message lost after the first sample: the controller keeps
  // Q(psi(0)), and its heading error eta1 is that against the desired heading.
  Params p = paper();
  p.loss_psi = 0.99;
  p.link_seed = 3;
  Simulation sim(p);
  int held_back = 0;
  for (int k = 0; k < 500; ++k) {
    const Sample& s = sim.sample();
    ASSERT_DOUBLE_EQ(s.eta1, s.rx_psi - s.psi_d) << k;
    if (s.rx_psi != s.q_psi) ++held_back;
    sim.step();
  }
  EXPECT_GT(held_back, 400);
}

TEST(LinkParams, WholeSamplesAndABurstChainThatExists) {
  Params p;
  p.delay_psi = 1.5;
  auto e = validate(p);
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0].key, "delay_psi");
  p = Params{};
  p.loss_r = 0.9;
  p.burst_r = 2;  // at most 2/3 can be lost in bursts of 2
  e = validate(p);
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0].key, "loss_r");
  p.burst_r = 20;
  EXPECT_TRUE(validate(p).empty());
  // One key for all three channels, per-channel keys win (like chi).
  const Params q = with_values(Params{}, std::vector<ParamValue>{{find_param("delay_tau"), 3}, {find_param("delay"), 5}});
  EXPECT_EQ(q.delay_psi, 5);
  EXPECT_EQ(q.delay_r, 5);
  EXPECT_EQ(q.delay_tau, 3);
}

}  // namespace
}  // namespace usv
