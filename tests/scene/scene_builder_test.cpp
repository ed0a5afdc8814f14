// The sample -> Scene mapping and the trail of past headings.
#include "scene/scene_builder.hpp"

#include <gtest/gtest.h>

#include "sim/simulation.hpp"

namespace usv::scene {
namespace {

TEST(TrailTest, EndsAtTheNewestSampleAndStepsBackBySpacing) {
  // dt = 1 ms: the step is 100 samples; 20 points from k = 5000 back to 3100.
  const auto ks = trail_samples(0, 5000, 0.001);
  ASSERT_EQ(ks.size(), kTrailCount);
  EXPECT_EQ(ks.back(), 5000);
  EXPECT_EQ(ks.front(), 5000 - 100 * static_cast<long long>(kTrailCount - 1));
  for (std::size_t i = 1; i < ks.size(); ++i) EXPECT_EQ(ks[i] - ks[i - 1], 100);
}

TEST(TrailTest, StopsAtTheFirstSampleHeld) {
  const auto ks = trail_samples(4750, 5000, 0.001);
  EXPECT_EQ(ks, (std::vector<long long>{4800, 4900, 5000}));
  // A sample period longer than the spacing: one point a sample.
  EXPECT_EQ(trail_samples(0, 3, 0.5), (std::vector<long long>{0, 1, 2, 3}));
}

TEST(HeadingTrailTest, GivesTheHeadingsOfTheTrailSamples) {
  Params p;
  p.duration = 6;
  HeadingTrail trail(p.dt);
  std::vector<double> psi;
  run(p, [&](const Sample& s) {
    trail.add(s);
    psi.push_back(s.psi);
  });
  const std::vector<double> got = trail.points();
  const auto ks = trail_samples(0, static_cast<long long>(psi.size()) - 1, p.dt);
  ASSERT_EQ(got.size(), ks.size());
  for (std::size_t i = 0; i < ks.size(); ++i) EXPECT_EQ(got[i], psi[static_cast<std::size_t>(ks[i])]);
}

TEST(MakeSceneTest, ShowsTheAppliedRudderTheCommandAndTheLimitInForce) {
  Sample s;
  s.psi = 12;
  s.psi_d = 10;
  s.u = 20;
  s.q_tau = 50;
  s.r = -3;
  Params p;
  render::Scene sc = make_scene(s, p, {1, 2});
  EXPECT_EQ(sc.psi_deg, 12);
  EXPECT_EQ(sc.psi_d_deg, 10);
  EXPECT_EQ(sc.rudder_deg, 20);
  EXPECT_EQ(sc.rudder_command_deg, 50);
  EXPECT_EQ(sc.r_deg_s, -3);
  EXPECT_EQ(sc.rudder_limit_deg, render::kDefaultRudderLimitDeg);  // no limit set: the default range
  EXPECT_EQ(sc.trail_psi_deg, (std::vector<double>{1, 2}));
  p.rudder_limit = 25;
  EXPECT_EQ(make_scene(s, p, {}).rudder_limit_deg, 25);
}

}  // namespace
}  // namespace usv::scene
