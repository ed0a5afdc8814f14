// Behaviour of the individual blocks, checked against closed-form expectations.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "sim/blocks.hpp"
#include "sim/lyapunov.hpp"

namespace usv {
namespace {

TEST(QuantizerTest, OutputLiesOnGridWithinHalfStep) {
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> dist(-200.0, 200.0);
  for (double chi : {0.002, 0.01, 0.3, 1.0}) {
    for (int i = 0; i < 20000; ++i) {
      const double s = dist(rng);
      const double q = quantize(s, chi);
      const double level = q / chi;
      EXPECT_NEAR(level, std::round(level), 1e-6) << "s=" << s << " chi=" << chi;
      EXPECT_LE(std::fabs(s - q), chi / 2 * (1 + 1e-12)) << "s=" << s << " chi=" << chi;
    }
  }
}

TEST(QuantizerTest, TieGoesUpAndZeroIsMidTread) {
  const double chi = 0.25;  // exactly representable, so ties are exact
  EXPECT_EQ(quantize(0.125, chi), 0.25);
  EXPECT_EQ(quantize(-0.125, chi), 0.0);
  EXPECT_EQ(quantize(0.1, chi), 0.0);
  EXPECT_EQ(quantize(-0.2, chi), -0.25);
  EXPECT_EQ(quantize(0.375, chi), 0.5);
}

TEST(QuantizerTest, ZeroStepIsIdentity) {
  for (double s : {-3.3, 0.0, 1e-9, 7.25}) EXPECT_EQ(quantize(s, 0.0), s);
}

// Integrates the filter alone with small RK4 steps, input held per step.
double run_filter(double varsigma, double t_end, double (*input)(double)) {
  const double h = varsigma / 1000.0;
  const double inv = 1.0 / varsigma;
  double alpha = 0;
  const long n = std::lround(t_end / h);
  for (long k = 0; k < n; ++k) {
    const double x = input(k * h);
    const double k1 = filter_rate(alpha, x, inv);
    const double k2 = filter_rate(alpha + h / 2 * k1, x, inv);
    const double k3 = filter_rate(alpha + h / 2 * k2, x, inv);
    const double k4 = filter_rate(alpha + h * k3, x, inv);
    alpha += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
  }
  return alpha;
}

TEST(FilterTest, StepResponseReaches63PercentAfterOneVarsigma) {
  for (double varsigma : {0.01, 0.5}) {
    const double a = run_filter(varsigma, varsigma, [](double) { return 1.0; });
    EXPECT_NEAR(a, 1.0 - std::exp(-1.0), 1e-6) << "varsigma=" << varsigma;
  }
}

TEST(FilterTest, SinusoidAtCornerFrequencyIsHalvedInPowerAndLags45Degrees) {
  // A first-order low-pass at w = 1/varsigma: gain 1/sqrt(2), phase -45 deg.
  const double varsigma = 1.0, w = 1.0 / varsigma, h = 1e-3;
  const double inv = 1.0 / varsigma;
  double alpha = 0, peak = 0, t_peak_out = 0;
  for (long k = 0; k < 40000; ++k) {  // 40 s: 6+ periods, transient e^-40 gone
    const double t = k * h;
    const double x = std::sin(w * (t + h / 2));  // midpoint hold keeps the phase unbiased
    const double k1 = filter_rate(alpha, x, inv);
    const double k2 = filter_rate(alpha + h / 2 * k1, x, inv);
    const double k3 = filter_rate(alpha + h / 2 * k2, x, inv);
    const double k4 = filter_rate(alpha + h * k3, x, inv);
    alpha += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
    if (t > 40.0 - 2 * M_PI && alpha > peak) {
      peak = alpha;
      t_peak_out = t + h;
    }
  }
  EXPECT_NEAR(peak, 1.0 / std::sqrt(2.0), 1e-3);
  // Input peaks at w t = pi/2 (mod 2 pi); output 45 degrees (pi/4 s here) later.
  const double lag = std::remainder(t_peak_out * w - M_PI / 2, 2 * M_PI);
  EXPECT_NEAR(lag, M_PI / 4, 5e-3);
}

// A double integrator x1'' = f(t) + b u(t) with f = f0 + A sin(w t) and
// u = cos(0.7 t), solved in closed form, observed by the ESO through x1 only.
// The ESO is integrated by RK4 with y and b u evaluated at the stage times (a
// continuous-time check of eq. 17). Returns max |z3 - f| after `settle`.
double eso_worst_error(double eps, double f0, double A, double w, double settle, double t_end) {
  const double h = eps / 50.0, b = 2.0, x10 = 0.3, x20 = -0.2;
  const EsoGains l = EsoGains::from(eps);
  auto f = [&](double t) { return f0 + A * std::sin(w * t); };
  auto bu = [&](double t) { return b * std::cos(0.7 * t); };
  auto x1 = [&](double t) {
    const double forced = w > 0 ? A * (t - std::sin(w * t) / w) / w : 0.0;
    return x10 + x20 * t + f0 * t * t / 2 + forced + b * (1 - std::cos(0.7 * t)) / 0.49;
  };
  double z1 = 0, z2 = 0, z3 = 0, worst = 0;
  auto rates = [&](double t, double a, double bb, double c) {
    return eso_rates(l, a, bb, c, x1(t), bu(t));
  };
  const long n = std::lround(t_end / h);
  for (long k = 0; k < n; ++k) {
    const double t = k * h;
    const EsoRates k1 = rates(t, z1, z2, z3);
    const EsoRates k2 = rates(t + h / 2, z1 + h / 2 * k1.z1, z2 + h / 2 * k1.z2, z3 + h / 2 * k1.z3);
    const EsoRates k3 = rates(t + h / 2, z1 + h / 2 * k2.z1, z2 + h / 2 * k2.z2, z3 + h / 2 * k2.z3);
    const EsoRates k4 = rates(t + h, z1 + h * k3.z1, z2 + h * k3.z2, z3 + h * k3.z3);
    z1 += h / 6 * (k1.z1 + 2 * k2.z1 + 2 * k3.z1 + k4.z1);
    z2 += h / 6 * (k1.z2 + 2 * k2.z2 + 2 * k3.z2 + k4.z2);
    z3 += h / 6 * (k1.z3 + 2 * k2.z3 + 2 * k3.z3 + k4.z3);
    if (t + h >= settle) worst = std::max(worst, std::fabs(z3 - f(t + h)));
  }
  return worst;
}

TEST(EsoTest, ConvergesToConstantDisturbance) {
  // Constant f: f' = 0, so Lemma 2's bound is 0 and the error decays like
  // e^(-t/eps) (triple pole at -1/eps): after 50 eps nothing measurable is left.
  const double worst = eso_worst_error(0.01, 1.7, 0.0, 0.0, 0.5, 1.0);
  EXPECT_LT(worst, 1e-6);
}

TEST(EsoTest, TracksSlowSinusoidWithinLemma2Bound) {
  const double A = 2.0, w = 0.5, eps = 0.01;
  const double worst = eso_worst_error(eps, 0.0, A, w, 1.0, 15.0);
  // ||theta|| <= 2 eps ||P B|| f* / lambda_min(Q) with f* = A w bounds |theta3| = |z3 - f|.
  const double bound = lemma2_constants().bound(eps, A * w);
  EXPECT_LT(worst, bound);
  EXPECT_GT(worst, 0.0);
}

TEST(SendOnDeltaTest, CountsOnlyMovesOfAtLeastDeltaFromLastSent) {
  SendOnDelta c;
  for (double v : {0.0, 0.004, 0.008, 0.012, 0.013, 0.0, 0.019})  c.update(v, 0.01);
  // 0 sets; 0.012 counts (sent=0.012); 0.0 counts (sent=0); 0.019 counts.
  EXPECT_EQ(c.count(), 3);
}

TEST(LyapunovTest, SolvesLyapunovEquationTo1e12) {
  const Eigen::Matrix3d A = eso_error_matrix();
  const Eigen::Matrix3d P = solve_lyapunov(A, Eigen::Matrix3d::Identity());
  const Eigen::Matrix3d residual = A.transpose() * P + P * A + Eigen::Matrix3d::Identity();
  EXPECT_LT(residual.cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((P - P.transpose()).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(P).eigenvalues().minCoeff(), 0.0);
}

TEST(LyapunovTest, SolvesOtherHurwitzMatrices) {
  Eigen::Matrix3d A;
  A << -2, 1, 0.5, 0, -1, 3, 0.2, 0, -4;
  Eigen::Matrix3d Q;
  Q << 2, 0.1, 0, 0.1, 1, 0.3, 0, 0.3, 5;
  const Eigen::Matrix3d P = solve_lyapunov(A, Q);
  EXPECT_LT((A.transpose() * P + P * A + Q).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(ReferenceTest, DerivativesMatchFiniteDifferences) {
  for (Scenario sc : {Scenario::kPaper1, Scenario::kPaper2}) {
    for (double t : {0.0, 3.0, 41.7}) {
      const double d = 1e-5;
      const Reference a = reference(sc, t - d), b = reference(sc, t + d), m = reference(sc, t);
      EXPECT_NEAR(m.x1d_dot, (b.x1d - a.x1d) / (2 * d), 1e-8);
      EXPECT_NEAR(m.x1d_ddot, (b.x1d_dot - a.x1d_dot) / (2 * d), 1e-8);
    }
  }
  EXPECT_DOUBLE_EQ(reference(Scenario::kPaper1, 5 * M_PI).x1d, 5.0);
  EXPECT_DOUBLE_EQ(reference(Scenario::kPaper2, 0).x1d, 1.0);
}

}  // namespace
}  // namespace usv
