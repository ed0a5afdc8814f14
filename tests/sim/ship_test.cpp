// The ships beyond the paper (docs/MODEL.md, section 15): MSS's frigate
// against its own equations in SI units, integrated here in radians, and
// the hulls' presets in the closed loop.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "sim/params.hpp"
#include "sim/simulation.hpp"

namespace usv {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kRad = kPi / 180.0;

// MSS frigate.m at 9 m/s, as that file writes it: radians and seconds,
//   T r' + n3 r^3 + n1 r = K delta,  delta' = sat((sat(delta_c, 30 deg) - delta) / T_delta, 10 deg/s),
// K = 0.18, T = 27, n3 = 0.6, n1 = 1, T_delta = 1 s; integrated with a fine
// Euler step of the test's own (not the simulator's RK4).
struct SiFrigate {
  double psi = 0, r = 0, delta = 0;  // rad, rad/s, rad
  void advance(double delta_c, double dt) {
    const double K = 0.18, T = 27, n3 = 0.6, n1 = 1, t_delta = 1.0;
    const double dmax = 30 * kRad, rate_max = 10 * kRad;
    const double c = std::clamp(delta_c, -dmax, dmax);
    const double delta_dot = std::clamp((c - delta) / t_delta, -rate_max, rate_max);
    const double r_dot = (K * delta - n3 * r * r * r - n1 * r) / T;
    psi += dt * r;
    r += dt * r_dot;
    delta += dt * delta_dot;
  }
};

TEST(Ships, TheFrigatesRudderStepMatchesMssInSiUnits) {
  Params p;
  set_param_from_text(p, "ship", "frigate-9");
  ASSERT_TRUE(validate(p).empty());
  EXPECT_EQ(p.K, 0.18);
  EXPECT_EQ(p.T, 27);
  EXPECT_DOUBLE_EQ(p.a, 0.6 * kRad * kRad);  // n3 r^3 in rad becomes n3 (pi/180)^2 r^3 in degrees
  // A 35 deg command (beyond the 30 deg limit) from rest, for 300 s (over
  // ten time constants of the yaw rate).
  ShipState x;
  SiFrigate si;
  const int n = 300000;
  const int sub = 100;  // Euler substeps per sample for the reference
  double max_diff_r = 0, max_diff_psi = 0, max_diff_delta = 0;
  for (int k = 0; k < n; ++k) {
    x = ship_step(p, x, 35.0, k * p.dt);
    for (int j = 0; j < sub; ++j) si.advance(35 * kRad, p.dt / sub);
    max_diff_delta = std::max(max_diff_delta, std::fabs(x.delta - si.delta / kRad));
    max_diff_r = std::max(max_diff_r, std::fabs(x.r - si.r / kRad));
    max_diff_psi = std::max(max_diff_psi, std::fabs(x.psi - si.psi / kRad));
  }
  // The rudder reaches its 30 deg limit at the servo's 10 deg/s.
  EXPECT_NEAR(x.delta, 30.0, 1e-6);
  EXPECT_LT(max_diff_delta, 1e-3);
  // The yaw rate settles where n1 r + n3 r^3 = K delta (in rad): about 5.4 deg/s.
  EXPECT_LT(max_diff_r, 1e-4 * std::max(1.0, std::fabs(x.r)));
  EXPECT_LT(max_diff_psi, 1e-3 * std::max(1.0, std::fabs(x.psi)));
  double r_ss = 0.05;  // Newton on n3 r^3 + r - K 30 deg = 0, in rad/s
  for (int i = 0; i < 50; ++i) r_ss -= (0.6 * r_ss * r_ss * r_ss + r_ss - 0.18 * 30 * kRad) / (1.8 * r_ss * r_ss + 1);
  EXPECT_NEAR(x.r, r_ss / kRad, 0.01);
}

TEST(Ships, EveryHullTracksItsCourseChangeWithinItsRudderLimit) {
  for (const char* ship : {"frigate-6", "frigate-9", "frigate-12", "zeefakkel-4"}) {
    Params p;
    ASSERT_FALSE(set_param_from_text(p, "ship", ship).has_value());
    ASSERT_TRUE(validate(p).empty()) << ship;
    double max_u = 0, max_err = 0;
    Simulation sim(p);
    while (sim.sample().k < sim.total_steps()) {
      sim.step();
      max_u = std::max(max_u, std::fabs(sim.sample().u));
      max_err = std::max(max_err, std::fabs(sim.sample().psi - sim.sample().psi_d));
    }
    ASSERT_EQ(sim.status(), RunStatus::kRunning) << ship;
    EXPECT_LT(max_u, 30.0) << ship;          // the rudder never reaches its limit
    EXPECT_LT(max_err, 0.5) << ship;          // the heading follows the 20 deg course change
    // By the end (200 s, 6.7 time constants) the course is 99% changed.
    EXPECT_NEAR(sim.sample().psi_d, 20.0, 0.25) << ship;
    EXPECT_NEAR(sim.sample().psi, 20.0, 0.3) << ship;
  }
}

TEST(Ships, AWrongBeliefOfBChangesTheRunAndTheRightOneDoesNot) {
  Params p;
  set_param_from_text(p, "ship", "frigate-9");
  p.duration = 50;
  Params right = p, wrong = p;
  right.b_controller = p.K / p.T;  // the ship's own, given explicitly
  wrong.b_controller = 2 * p.K / p.T;
  const RunResult a = run(p), b = run(right), c = run(wrong);
  EXPECT_EQ(a.metrics.rms_heading_error, b.metrics.rms_heading_error);
  EXPECT_NE(a.metrics.rms_heading_error, c.metrics.rms_heading_error);
}

TEST(Ships, AShipChosenLiveLeavesTheRunsStartToTheNextReset) {
  Params p;
  Simulation sim(p);
  for (int k = 0; k < 100; ++k) sim.step();
  Params next = p;
  ASSERT_FALSE(set_param_from_text(next, "ship", "frigate-9").has_value());
  ASSERT_EQ(next.psi0, 0);
  sim.apply_live(next);
  EXPECT_EQ(sim.params().K, 0.18);            // live: the hull now
  EXPECT_EQ(sim.params().ship, Ship::kFrigate9);
  EXPECT_EQ(sim.params().psi0, p.psi0);       // on reset: as the run started
  EXPECT_EQ(sim.params().duration, p.duration);
  EXPECT_EQ(sim.params().dt, p.dt);
}

TEST(Ships, TheCourseChangeIsSmoothWithItsDerivatives) {
  Params p;
  p.scenario = Scenario::kCourseChange;
  p.course_change = 20;
  p.course_time = 30;
  EXPECT_EQ(reference(p, 0).x1d, 0.0);
  EXPECT_EQ(reference(p, 0).x1d_dot, 0.0);
  for (double t : {5.0, 30.0, 90.0}) {
    const double d = 1e-4;
    const Reference a = reference(p, t - d), b = reference(p, t + d), m = reference(p, t);
    EXPECT_NEAR((b.x1d - a.x1d) / (2 * d), m.x1d_dot, 1e-6);
    EXPECT_NEAR((b.x1d_dot - a.x1d_dot) / (2 * d), m.x1d_ddot, 1e-6);
  }
  EXPECT_NEAR(reference(p, 1000).x1d, 20.0, 1e-9);
}

}  // namespace
}  // namespace usv
