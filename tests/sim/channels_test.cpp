// Per-channel quantization steps, the bits each channel costs, the terms of
// eq. (18) and the command's sensitivity to one level of each measurement.
#include <gtest/gtest.h>

#include <array>
#include <cmath>

#include "sim/sensitivity.hpp"
#include "sim/simulation.hpp"

namespace usv {
namespace {

Params short_run(double duration = 2.0) {
  Params p;
  p.duration = duration;
  return p;
}

TEST(ChannelStepTest, ChiSetsAllThreeAndEachChannelCanBeAlone) {
  Params p;
  const ParamSpec* chi = find_param("chi");
  ASSERT_NE(chi, nullptr);
  chi->set(p, 0.05);
  EXPECT_EQ(p.chi_psi, 0.05);
  EXPECT_EQ(p.chi_r, 0.05);
  EXPECT_EQ(p.chi_tau, 0.05);
  EXPECT_EQ(apply_pass("chi"), 0);  // applied before the per-channel keys
  EXPECT_EQ(apply_pass("chi_psi"), 1);

  p = short_run();
  p.chi_psi = 0.05;
  p.chi_r = 0;
  p.chi_tau = 0.01;
  long long checked = 0;
  run(p, [&](const Sample& s) {
    EXPECT_EQ(s.q_psi, quantize(s.psi, 0.05));
    EXPECT_EQ(s.q_r, s.r);  // unquantized
    EXPECT_EQ(s.q_tau, quantize(s.tau, 0.01));
    ++checked;
  });
  EXPECT_EQ(checked, 2001);
}

TEST(ChannelStepTest, EqualStepsGiveTheCommonStepsRunBitForBit) {
  Params common = short_run();
  find_param("chi")->set(common, 0.01);
  Params split = short_run();
  split.chi_psi = split.chi_r = split.chi_tau = 0.01;
  std::vector<double> a, b;
  run(common, [&](const Sample& s) { a.push_back(s.psi); });
  run(split, [&](const Sample& s) { b.push_back(s.psi); });
  EXPECT_EQ(a, b);
}

TEST(ChannelStepTest, StepsBelowTheFloorAreRefusedWithAReason) {
  for (const char* key : {"chi", "chi_psi", "chi_r", "chi_tau"}) {
    Params p;
    find_param(key)->set(p, 1e-300);
    const auto errors = validate(p);
    ASSERT_FALSE(errors.empty()) << key;
    EXPECT_NE(errors[0].message.find("below"), std::string::npos) << errors[0].message;
    find_param(key)->set(p, -0.0);  // negative zero is zero: no quantization
    EXPECT_TRUE(validate(p).empty()) << key;
    find_param(key)->set(p, kMinQuantStep);
    EXPECT_TRUE(validate(p).empty()) << key;
  }
}

TEST(SendOnDeltaTest, AMoveOfExactlyDeltaCounts) {
  // Q(tau) on a grid of 0.01 moving one level at a time: every move is one
  // exec_delta of 0.01, however the subtraction rounds.
  SendOnDelta counter;
  long long moves = 0;
  for (int i = 0; i <= 400; ++i) {
    const double level = (i % 50 < 25 ? i % 50 : 50 - i % 50) - 12;  // up and down a triangle
    counter.update(quantize(level * 0.01 + 0.001, 0.01), 0.01);
    if (i > 0) ++moves;
  }
  EXPECT_EQ(counter.count(), moves);
  SendOnDelta c2;
  c2.update(0.02, 0.01);
  c2.update(0.03, 0.01);  // 0.03 - 0.02 = 0.009999999999999998
  EXPECT_EQ(c2.count(), 1);
  c2.update(0.0395, 0.01);  // less than delta: no
  EXPECT_EQ(c2.count(), 1);
}

TEST(SendOnDeltaTest, WithAStepEqualToExecDeltaEveryMoveOfQtauCounts) {
  // The hostile case: chi = exec_delta = 0.01 at dt = 0.0005. Counted in whole
  // levels from the recorded Q(tau), every move of one level or more counts.
  Params p = short_run(10.0);
  p.dt = 0.0005;
  find_param("chi")->set(p, 0.01);
  long long expected = 0;
  bool first = true;
  double sent = 0;
  const Metrics m = run(p, [&](const Sample& s) {
                      if (first) {
                        first = false;
                        sent = s.q_tau;
                      } else if (std::llround(std::fabs(s.q_tau - sent) / 0.01) >= 1) {
                        ++expected;
                        sent = s.q_tau;
                      }
                    }).metrics;
  EXPECT_GT(expected, 1000);
  EXPECT_EQ(m.executions_q_tau, expected);
}

TEST(BitsTest, CodeSizesFromTheirDefinitions) {
  // Heading span 360 deg at 0.002: 180,001 levels need 18 bits (2^17 < 180001 <= 2^18).
  EXPECT_EQ(fixed_bits(0.002, kSpanPsi), 18);
  EXPECT_EQ(fixed_bits(1.0, 3.0), 2);  // 4 levels
  EXPECT_EQ(fixed_bits(1.0, 4.0), 3);  // 5 levels
  EXPECT_EQ(fixed_bits(0.0, kSpanPsi), kRawBits);
  // Zig-zag: 1 -> 2, -1 -> 1, 2 -> 4, -2 -> 3, 3 -> 6; gamma(z) = 2 floor(log2 z) + 1 bits.
  EXPECT_EQ(delta_bits(-1), 1);  // z = 1
  EXPECT_EQ(delta_bits(1), 3);   // z = 2
  EXPECT_EQ(delta_bits(-2), 3);  // z = 3
  EXPECT_EQ(delta_bits(2), 5);   // z = 4
  EXPECT_EQ(delta_bits(3), 5);   // z = 6
  EXPECT_EQ(delta_bits(-4), 5);  // z = 7
  EXPECT_EQ(delta_bits(4), 7);   // z = 8
}

TEST(BitsTest, AHandMadeSequenceCostsWhatTheCodesSay) {
  // The heading channel at chi_psi = 0.5 over a span of 360 deg: 721 levels,
  // 10 bits a message. psi: 0, 0.1 (same level), 0.6 (+1), 2.1 (+3), 1.4 (-2 from 4 to 3: -1)...
  Params p;
  p.chi_psi = 0.5;
  p.chi_r = p.chi_tau = 0;  // r and tau: raw doubles, 64 bits a message
  MetricsAccumulator acc(p.dt);
  const double psis[] = {0, 0.1, 0.6, 2.1, 1.4, 1.4, -0.9};
  // levels:            0   0    1    4    3    3    -2
  // changes:                    +1   +3   -1        -5
  // zig-zag:                    2    6    1         9
  // gamma bits:                 3    5    1         7   -> 16
  long long k = 0;
  for (double psi : psis) {
    Sample s;
    s.k = k;
    s.t = static_cast<double>(k++) * p.dt;
    s.psi = psi;
    s.q_psi = quantize(psi, p.chi_psi);
    s.r = 1.0;  // constant: no message after the first sample
    s.q_r = s.r;
    s.tau = static_cast<double>(k % 2);  // 1, 0, 1, 0, ...: a message at every later sample
    s.q_tau = s.tau;
    acc.add(s, p, 2.0);
  }
  const Metrics m = acc.result();
  EXPECT_EQ(m.q_psi.messages, 4);
  EXPECT_EQ(m.q_psi.bits_fixed, 4 * 10);
  EXPECT_EQ(m.q_psi.bits_delta, 3 + 5 + 1 + 7);
  EXPECT_EQ(m.q_r.messages, 0);
  EXPECT_EQ(m.q_r.bits_fixed, 0);
  EXPECT_EQ(m.q_tau.messages, 6);
  EXPECT_EQ(m.q_tau.bits_fixed, 6 * 64);
  EXPECT_EQ(m.q_tau.bits_delta, 6 * 64);
  // A run shorter than a second: its last second is all of it.
  EXPECT_EQ(m.q_psi.bits_fixed_last_s, m.q_psi.bits_fixed);
  EXPECT_EQ(m.q_tau.bits_delta_last_s, m.q_tau.bits_delta);
}

TEST(BitsTest, TheLastSecondIsTheTotalLessTheTotalASecondAgo) {
  Params p = short_run(5.0);
  p.settle_time = 0;
  std::vector<long long> cumulative;  // q_tau fixed bits after each sample
  Simulation sim(p);
  cumulative.push_back(sim.metrics().q_tau.bits_fixed);
  while (sim.sample().k < sim.total_steps()) {
    sim.step();
    cumulative.push_back(sim.metrics().q_tau.bits_fixed);
  }
  const Metrics m = sim.metrics();
  const long long last = static_cast<long long>(cumulative.size()) - 1;  // 5000
  const long long expected = cumulative[last] - cumulative[last - 1000];
  // Exact to within the window's stride of 10 samples (one message at most 17 bits each).
  EXPECT_GE(m.q_tau.bits_fixed_last_s, expected);
  EXPECT_LE(m.q_tau.bits_fixed_last_s, cumulative[last] - cumulative[last - 1010]);
  EXPECT_GT(m.q_tau.bits_fixed_last_s, 0);
}

TEST(TauTermsTest, TheThreeTermsOfEq18SumToTau) {
  Params p = short_run(5.0);
  run(p, [&](const Sample& s) {
    ASSERT_NEAR(s.tau_observer + s.tau_filter + s.tau_damping, s.tau, 1e-12 * std::max(1.0, std::fabs(s.tau)));
  });
}

TEST(SensitivityTest, OneLevelOfEachMeasurementMovesTauAsAFiniteDifferenceOfTheLaw) {
  Params p;
  p.chi_psi = 0.004;
  p.chi_r = 0.003;
  p.c1 = 1.7;
  p.c2 = 2.5;
  const TauSensitivity sens = tau_sensitivity(p);
  const double b = NorrbinModel::from(p).b;
  const Gains g = Gains::from(p, b);
  const Reference ref = reference(p.scenario, 3.0);
  const double psi = 1.234, r = -0.5, alpha = 0.2, sigma = 0.1;
  const double tau0 = control_law(g, ref, psi, r, alpha, sigma).tau;
  EXPECT_NEAR(tau0 - control_law(g, ref, psi + p.chi_psi, r, alpha, sigma).tau, sens.tau_per_level_psi, 1e-9);
  EXPECT_NEAR(tau0 - control_law(g, ref, psi, r + p.chi_r, alpha, sigma).tau, sens.tau_per_level_r, 1e-9);
  // Through the observer: from rest, one level of Q(psi) held over a step.
  const EsoGains l = EsoGains::from(p.epsilon);
  // Euler's estimate is h chi / eps^3; RK4's exact polynomial is a little less.
  const double euler = p.dt * p.chi_psi * l.l3;
  EXPECT_LT(sens.sigma_per_level_psi, euler);
  EXPECT_GT(sens.sigma_per_level_psi, 0.8 * euler);
  // The same from the matrix form: dz = h (I + hA/2 + h^2 A^2/6 + h^3 A^3/24) L y.
  const double h = p.dt;
  const double A[3][3] = {{-l.l1, 1, 0}, {-l.l2, 0, 1}, {-l.l3, 0, 0}};
  double term[3] = {l.l1 * p.chi_psi, l.l2 * p.chi_psi, l.l3 * p.chi_psi}, sum[3] = {term[0], term[1], term[2]};
  for (int n = 1; n <= 3; ++n) {
    double next[3] = {0, 0, 0};
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) next[i] += A[i][j] * term[j] * h / (n + 1);
    }
    for (int i = 0; i < 3; ++i) sum[i] += (term[i] = next[i]);
  }
  EXPECT_NEAR(sens.sigma_per_level_psi, h * sum[2], 1e-12 * std::fabs(h * sum[2]));
  // And as a finite difference: one RK4 step of the observer's equations from
  // a state in motion, with the measurement one level apart; then the law.
  auto step_z3 = [&](double y) {
    const double b_tau = 0.4;
    double z[3] = {0.3, -0.2, 1.1};
    auto rates = [&](const double* v) {
      const EsoRates<double> r = eso_rates(l, v[0], v[1], v[2], y, b_tau);
      return std::array<double, 3>{r.z1, r.z2, r.z3};
    };
    std::array<double, 3> k[4];
    double tmp[3];
    k[0] = rates(z);
    for (int i = 0; i < 3; ++i) tmp[i] = z[i] + h / 2 * k[0][i];
    k[1] = rates(tmp);
    for (int i = 0; i < 3; ++i) tmp[i] = z[i] + h / 2 * k[1][i];
    k[2] = rates(tmp);
    for (int i = 0; i < 3; ++i) tmp[i] = z[i] + h * k[2][i];
    k[3] = rates(tmp);
    return z[2] + h / 6 * (k[0][2] + 2 * k[1][2] + 2 * k[2][2] + k[3][2]);
  };
  const double dz3 = step_z3(0.25 + p.chi_psi) - step_z3(0.25);
  EXPECT_NEAR(dz3, sens.sigma_per_level_psi, 1e-9 * sens.sigma_per_level_psi);
  const double dtau = control_law(g, ref, psi, r, alpha, sigma).tau - control_law(g, ref, psi, r, alpha, sigma + dz3).tau;
  EXPECT_NEAR(dtau, sens.tau_per_level_psi_via_observer, 1e-9 * sens.tau_per_level_psi_via_observer);
}

TEST(LemmaColumnsTest, TheDerivedColumnsAgreeWithTheSummarysLemmaFigures) {
  Params p = short_run(20.0);
  p.settle_time = 10;
  double max_norm = 0, max_ratio = 0;
  bool xbar2_within = true;
  const Metrics m = run(p, [&](const Sample& s) {
                      if (s.t < p.settle_time) return;
                      max_norm = std::max(max_norm, eso_error_norm(s, p));
                      const double bound = tau_gap_bound(s, p);
                      if (bound > 0) max_ratio = std::max(max_ratio, tau_gap(s, p) / bound);
                      xbar2_within = xbar2_within && xbar2_gap(s, p) <= xbar2_gap_bound(s, p) * (1 + 1e-12);
                    }).metrics;
  EXPECT_NEAR(max_norm, m.eso_error_max, 1e-9 * m.eso_error_max);
  EXPECT_NEAR(max_ratio, m.lemma3_ratio_max, 1e-9);
  EXPECT_LE(max_ratio, 1 + 1e-9);  // (42) holds at every sample
  EXPECT_TRUE(xbar2_within);       // (36) with the c1 chi_psi / 2 of this quantizer
  EXPECT_GT(m.eso_error_max, m.lemma2_bound);  // the sampled loop exceeds the continuous-time bound
}

}  // namespace
}  // namespace usv
