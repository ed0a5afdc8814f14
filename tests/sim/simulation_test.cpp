// The closed loop, checked against independent re-computations and the
// paper's lemmas.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <vector>

#include "sim/simulation.hpp"

namespace usv {
namespace {

// `chi` sets the three channels' steps at once, as every interface does.
void set_chi(Params& p, double chi) { find_param("chi")->set(p, chi); }

std::vector<Sample> record(const Params& p) {
  std::vector<Sample> out;
  run(p, [&](const Sample& s) { out.push_back(s); });
  return out;
}

Params short_run(double duration = 20.0) {
  Params p;
  p.duration = duration;
  return p;
}

TEST(SimulationTest, SamplesRunFromZeroToRoundDurationOverDtInclusive) {
  Params p = short_run(1.0);
  p.dt = 0.003;  // 1/0.003 = 333.33 -> 333 steps
  const auto samples = record(p);
  ASSERT_EQ(samples.size(), 334u);
  for (std::size_t k = 0; k < samples.size(); ++k) {
    EXPECT_EQ(samples[k].k, static_cast<long long>(k));
    EXPECT_EQ(samples[k].t, static_cast<double>(k) * p.dt);
  }
}

TEST(SimulationTest, FirstStepMatchesAnIndependentRk4OfThePlant) {
  // Sample 0 from the paper's initial state; one RK4 step of eq. (2) by hand
  // with u = Q(tau_0) held must give sample 1's psi and r.
  Params p = short_run(0.01);
  p.omega_bias = 0.3;
  p.omega_amp = 0.5;
  p.omega_period = 2.0;
  const auto s = record(p);
  const double h = p.dt, a1 = -1 / p.T, a2 = -p.a / p.T, b = p.K / p.T, u = s[0].u;
  auto om = [&](double t) { return 0.3 + 0.5 * std::sin(2 * M_PI * t / 2.0); };
  auto rdot = [&](double t, double r) { return a1 * r + a2 * r * r * r + om(t) + b * u; };
  const double psi = 5, r = 2;
  const double k1p = r, k1r = rdot(0, r);
  const double k2p = r + h / 2 * k1r, k2r = rdot(h / 2, r + h / 2 * k1r);
  const double k3p = r + h / 2 * k2r, k3r = rdot(h / 2, r + h / 2 * k2r);
  const double k4p = r + h * k3r, k4r = rdot(h, r + h * k3r);
  EXPECT_NEAR(s[1].psi, psi + h / 6 * (k1p + 2 * k2p + 2 * k3p + k4p), 1e-14);
  EXPECT_NEAR(s[1].r, r + h / 6 * (k1r + 2 * k2r + 2 * k3r + k4r), 1e-13);
  // And sample 0's controller values follow eqs. (13)-(18) from the initial state.
  const double q_psi = 0.002 * std::floor(5 / 0.002 + 0.5), q_r = 0.002 * std::floor(2 / 0.002 + 0.5);
  const double xbar2 = -1.5 * (q_psi - 0) + 0.5;  // x1d(0) = 0, x1d'(0) = 0.5
  EXPECT_DOUBLE_EQ(s[0].alpha, xbar2);           // alpha(0) = xbar2(0)
  EXPECT_DOUBLE_EQ(s[0].alpha_dot, 0.0);
  EXPECT_NEAR(s[0].tau, (0 + 0 - 2 * (q_r - xbar2)) / b, 1e-12);  // ESO starts at zero
}

TEST(SimulationTest, UnquantizedLoopTracksScenario1ToSmallResidual) {
  Params p;
  set_chi(p, 0);
  const RunResult r = run(p);
  ASSERT_EQ(r.status, RunStatus::kRunning);
  EXPECT_EQ(r.steps, 100000);
  // The heading amplitude is 5: after settling the error is well under 1% of it.
  EXPECT_LT(r.metrics.rms_heading_error, 0.02);
  EXPECT_LT(r.metrics.max_abs_heading_error, 0.05);
  EXPECT_EQ(r.metrics.error_samples, 90001);
}

TEST(SimulationTest, UnquantizedControllerEqualsTheAuxiliaryDesign) {
  // With chi = 0, eqs. (13)-(18) see exactly what eqs. (4)-(12) see.
  Params p = short_run(5.0);
  set_chi(p, 0);
  for (const Sample& s : record(p)) ASSERT_EQ(s.tau, s.tau_bar) << "t=" << s.t;
}

class QuantizedRunTest : public ::testing::TestWithParam<double> {};

TEST_P(QuantizedRunTest, QuantizationErrorsStayWithinHalfStepAndLemma3Holds) {
  Params p = short_run(30.0);
  set_chi(p, GetParam());
  p.settle_time = 5.0;
  const auto samples = record(p);
  const double tol = 1e-12;
  for (const Sample& s : samples) {
    ASSERT_LE(std::fabs(s.psi - s.q_psi), p.chi_psi / 2 + tol);
    ASSERT_LE(std::fabs(s.r - s.q_r), p.chi_r / 2 + tol);
    ASSERT_LE(std::fabs(s.tau - s.q_tau), p.chi_tau / 2 + tol);
    // Lemma 3, eqs. (34)-(36): beta_eta1 = psi - Q(psi); beta_xbar2 = -c1 beta_eta1
    // (bounded by c1 chi/2 for this quantizer; the paper prints chi).
    const double eta1_bar = s.psi - s.psi_d;
    ASSERT_LE(std::fabs(eta1_bar - s.eta1), p.chi_psi / 2 + tol);
    ASSERT_LE(std::fabs(s.xbar2_bar - s.xbar2), p.c1 * p.chi_psi / 2 + tol);
  }
  const Metrics& m = run(p).metrics;
  EXPECT_LE(m.q_psi.max_abs_error, p.chi_psi / 2 + tol);
  EXPECT_GT(m.q_psi.max_abs_error, p.chi_psi / 4);  // the grid is actually in use
  // Eq. (42): |tau - tau_bar| <= (|o1| + |o2| + |beta_alpha'| + c2 |beta_eta2|)/b, each sample.
  EXPECT_LE(m.lemma3_ratio_max, 1.0 + 1e-9);
  EXPECT_GT(m.max_abs_tau_gap, 0.0);
}

INSTANTIATE_TEST_SUITE_P(Steps, QuantizedRunTest, ::testing::Values(0.002, 0.01, 0.05));

TEST(SimulationTest, IdenticalParamsGiveBitIdenticalRuns) {
  Params p = short_run(10.0);
  p.scenario = Scenario::kPaper2;
  p.omega_bias = 0.2;
  p.omega_amp = 1.0;
  p.omega_period = 3.0;
  const auto a = record(p), b = record(p);
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(Sample)), 0);
}

TEST(SimulationTest, ExecutionAndMessageCountsMatchTheirDefinitions) {
  Params p = short_run(20.0);
  const auto samples = record(p);
  long long exec_tau = 0, exec_q = 0, msg_psi = 0, msg_r = 0, msg_tau = 0;
  double sent_tau = samples[0].tau, sent_q = samples[0].q_tau;
  for (std::size_t k = 1; k < samples.size(); ++k) {
    const Sample& s = samples[k];
    // tau is continuous: rounding cannot decide a move of exactly delta.
    if (std::fabs(s.tau - sent_tau) >= p.exec_delta) ++exec_tau, sent_tau = s.tau;
    // Q(tau) in whole levels: exec_delta = 0.01 is 5 levels of 0.002.
    if (std::llround(std::fabs(s.q_tau - sent_q) / p.chi_tau) >= 5) ++exec_q, sent_q = s.q_tau;
    msg_psi += s.q_psi != samples[k - 1].q_psi;
    msg_r += s.q_r != samples[k - 1].q_r;
    msg_tau += s.q_tau != samples[k - 1].q_tau;
  }
  const Metrics m = run(p).metrics;
  EXPECT_EQ(m.executions_tau, exec_tau);
  EXPECT_EQ(m.executions_q_tau, exec_q);
  EXPECT_EQ(m.q_psi.messages, msg_psi);
  EXPECT_EQ(m.q_r.messages, msg_r);
  EXPECT_EQ(m.q_tau.messages, msg_tau);
  EXPECT_GT(exec_q, 0);
}

TEST(SimulationTest, CoarserQuantizationSendsFewerHeadingMessages) {
  Params fine = short_run(30.0), coarse = short_run(30.0);
  set_chi(fine, 0.002);
  set_chi(coarse, 0.05);
  EXPECT_LT(run(coarse).metrics.q_psi.messages, run(fine).metrics.q_psi.messages / 5);
}

TEST(SimulationTest, TrueFIsTheNorrbinTermPlusDisturbance) {
  Params p = short_run(2.0);
  p.omega_bias = 0.4;
  p.omega_amp = 0.3;
  p.omega_period = 1.5;
  for (const Sample& s : record(p)) {
    const double om = 0.4 + 0.3 * std::sin(2 * M_PI * s.t / 1.5);
    ASSERT_NEAR(s.omega, om, 1e-12);
    ASSERT_NEAR(s.f, -s.r / p.T - p.a / p.T * s.r * s.r * s.r + om, 1e-9);
  }
}

TEST(SimulationTest, EsoEstimatesTheDisturbanceInClosedLoop) {
  Params p = short_run(30.0);
  set_chi(p, 0);
  p.omega_bias = 1.0;
  p.omega_amp = 0.5;
  p.omega_period = 20.0;
  const auto samples = record(p);
  double worst = 0;
  for (const Sample& s : samples) {
    if (s.t > 5) worst = std::max(worst, std::fabs(s.sigma_hat - s.f));
  }
  EXPECT_LT(worst, 0.05);
}

TEST(SimulationTest, DivergenceIsReportedAndKeepsTheLastFiniteSample) {
  Params p;
  p.dt = 0.01;  // docs/MODEL.md: h = 1e-2 is unstable for the paper's gains
  Simulation sim(p);
  while (sim.status() == RunStatus::kRunning && sim.sample().k < sim.total_steps()) sim.step();
  ASSERT_EQ(sim.status(), RunStatus::kDiverged);
  EXPECT_NE(sim.divergence_reason().find("unstable"), std::string::npos);
  const Sample& s = sim.sample();
  for (double v : {s.psi, s.r, s.tau, s.q_tau, s.sigma_hat, s.f}) EXPECT_TRUE(std::isfinite(v));
  const long long k = s.k;
  sim.step();
  EXPECT_EQ(sim.sample().k, k);  // a diverged run no longer advances
}

TEST(SimulationTest, RudderLimitsBoundTheAppliedCommand) {
  Params p = short_run(5.0);
  p.rudder_limit = 3.0;
  p.rudder_rate_limit = 50.0;
  const auto samples = record(p);
  for (std::size_t k = 1; k < samples.size(); ++k) {
    ASSERT_LE(std::fabs(samples[k].u), 3.0);
    ASSERT_LE(std::fabs(samples[k].u - samples[k - 1].u), 50.0 * p.dt + 1e-12);
  }
  EXPECT_GT(std::fabs(samples[0].tau), 3.0);  // the peaking transient asks for more
}

TEST(SimulationTest, LiveChangeAppliesGainsButNotInitialState) {
  Params p = short_run(10.0);
  Simulation sim(p);
  for (int i = 0; i < 1000; ++i) sim.step();
  Params changed = sim.params();
  set_chi(changed, 0.05);
  changed.dt = 0.0005;  // on-reset: must be ignored live
  sim.apply_live(changed);
  EXPECT_EQ(sim.params().chi, 0.05);
  EXPECT_EQ(sim.params().dt, 0.001);
  sim.step();
  const double q = sim.sample().q_psi / 0.05;
  EXPECT_NEAR(q, std::round(q), 1e-9);
}

}  // namespace
}  // namespace usv
