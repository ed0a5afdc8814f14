// The picture's bindings and tessellation, without GL.
#include "render/picture.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "render/renderer.hpp"

namespace usv::render {
namespace {

Scene scene(double psi, double psi_d, double rudder, double command, double r = 0) {
  Scene s;
  s.psi_deg = psi;
  s.psi_d_deg = psi_d;
  s.rudder_deg = rudder;
  s.rudder_command_deg = command;
  s.r_deg_s = r;
  return s;
}

TEST(BindTest, HeadingErrorWrapsAndItsBarIsAQuarterOfTheScalePerDecade) {
  const Bound b = bind(scene(179, -179, 0, 0));
  EXPECT_NEAR(b.psi_error_end, -181, 1e-12);  // psi - psi_d = -2 deg the short way round
  EXPECT_NEAR(bind(scene(0.01, 0, 0, 0)).error_bar, 0.25, 1e-12);  // 0.01 deg: one decade above 0.001
  EXPECT_NEAR(bind(scene(0, 1, 0, 0)).error_bar, -0.75, 1e-12);    // -1 deg
  EXPECT_EQ(bind(scene(0, 0.0001, 0, 0)).error_bar, 0);            // below the scale
  EXPECT_EQ(bind(scene(0, 100, 0, 0)).error_bar, -1);              // beyond it
  EXPECT_EQ(bind(scene(5, 5, 0, 0)).error_bar, 0);
}

TEST(BindTest, RudderTurnRateAndSaturation) {
  Bound b = bind(scene(10, 0, 50, 60, 100));
  EXPECT_EQ(b.rudder, kDefaultRudderLimitDeg);  // drawn at the physical limit
  EXPECT_EQ(b.needle, 90);
  EXPECT_EQ(b.turn_end, 100);  // 2 s ahead, at most a quarter turn
  EXPECT_TRUE(b.saturated);
  EXPECT_EQ(b.command_side, 1);
  b = bind(scene(10, 0, -17.5, -17.5, -1));
  EXPECT_EQ(b.needle, -45);
  EXPECT_EQ(b.turn_end, 8);
  EXPECT_FALSE(b.saturated);
  EXPECT_EQ(b.command_side, -1);
}

TEST(BindTest, NoLimitSetMeansTheDefaultRangeForTheGaugeAndForSaturation) {
  Scene s = scene(0, 0, 10, 10);
  s.rudder_limit_deg = 0;  // as a --scene file or the dashboard may say it
  Bound b = bind(s);
  EXPECT_EQ(b.limit, kDefaultRudderLimitDeg);
  EXPECT_FALSE(b.saturated);  // 10 deg is inside the default 35
  s.rudder_command_deg = kDefaultRudderLimitDeg + 1;
  EXPECT_TRUE(bind(s).saturated);
}

TEST(PictureTest, SaturatedOnlyShapesAppearOnlyWhenSaturated) {
  const auto calm = scene_triangles(scene(0, 0, 10, 10), 256, 256);
  const auto sat = scene_triangles(scene(0, 0, 35, 50), 256, 256);
  EXPECT_GT(sat.size(), calm.size());
  // The red caps go to the side the command ran past.
  float max_x_pos = 0, min_x_neg = 256;
  const Rgba red = ship_picture().colors[9].rgba;
  ASSERT_EQ(ship_picture().colors[9].name, "saturated");
  auto is_red = [&](const Vertex& v) { return v.r == red.r && v.g == red.g && v.b == red.b; };
  for (const Vertex& v : sat) {
    if (is_red(v)) max_x_pos = std::max(max_x_pos, v.x);
  }
  for (const Vertex& v : scene_triangles(scene(0, 0, -35, -50), 256, 256)) {
    if (is_red(v)) min_x_neg = std::min(min_x_neg, v.x);
  }
  EXPECT_GT(max_x_pos, 128 + 0.19 * 256);
  EXPECT_LT(min_x_neg, 128 - 0.19 * 256);
}

TEST(PictureTest, TheShipFrameTurnsWithTheHeading) {
  // The hull polygon's bow point (0, 0.23) in the ship frame: straight up at
  // psi = 0, to the right at psi = 90 (compass convention).
  const Rgba hull = ship_picture().colors[3].rgba;
  ASSERT_EQ(ship_picture().colors[3].name, "hull");
  auto bow = [&](double psi) {
    for (const Vertex& v : scene_triangles(scene(psi, psi, 0, 0), 400, 400)) {
      if (v.r == hull.r && v.g == hull.g && v.b == hull.b) return std::pair<double, double>(v.x, v.y);
    }
    return std::pair<double, double>(0, 0);
  };
  const auto [x0, y0] = bow(0);
  EXPECT_NEAR(x0, 200, 1e-3);
  EXPECT_NEAR(y0, 0.44 * 400 - 0.23 * 400, 1e-3);
  const auto [x1, y1] = bow(90);
  EXPECT_NEAR(x1, 200 + 0.23 * 400, 1e-3);
  EXPECT_NEAR(y1, 0.44 * 400, 1e-3);
}

TEST(PictureTest, TheGhostAppearsOnlyWithOneAndTurnsWithItsOwnHeading) {
  const auto& colors = ship_picture().colors;
  const auto find = [&](std::string_view name) {
    for (const auto& c : colors) {
      if (c.name == name) return c.rgba;
    }
    ADD_FAILURE() << name;
    return Rgba{};
  };
  const Rgba ghost = find("ghost"), ghost_rudder = find("ghost_rudder");
  EXPECT_LT(ghost.a, 1.f);  // translucent
  auto is = [](const Vertex& v, const Rgba& c) { return v.r == c.r && v.g == c.g && v.b == c.b && v.a == c.a; };
  Scene plain = scene(0, 0, 5, 5);
  for (const Vertex& v : scene_triangles(plain, 400, 400)) {
    ASSERT_FALSE(is(v, ghost) || is(v, ghost_rudder));
  }
  Scene with = plain;
  with.ghost = true;
  with.ghost_psi_deg = 90;
  with.ghost_rudder_deg = 50;  // beyond the default range: drawn at it, like the ship's
  double max_x = 0;
  int ghost_vertices = 0, rudder_vertices = 0;
  for (const Vertex& v : scene_triangles(with, 400, 400)) {
    if (is(v, ghost)) {
      ++ghost_vertices;
      max_x = std::max(max_x, static_cast<double>(v.x));
    }
    rudder_vertices += is(v, ghost_rudder) ? 1 : 0;
  }
  EXPECT_GT(ghost_vertices, 0);
  EXPECT_EQ(rudder_vertices, 12);  // its blade and its gauge needle: two rectangles
  // The ghost hull's bow (0, 0.23 * 1.04) at heading 90: to the right of the dial's centre.
  EXPECT_NEAR(max_x, 200 + 0.23 * 1.04 * 400, 1e-3);
  const Bound b = bind(with);
  EXPECT_EQ(b.ghost_rudder, kDefaultRudderLimitDeg);
  EXPECT_EQ(b.ghost_needle, 90);
  EXPECT_FALSE(b.saturated);  // the ghost's command says nothing about the ship's
}

}  // namespace
}  // namespace usv::render
