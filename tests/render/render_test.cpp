// A renderer backend (USV_RENDERER: osmesa or egl; ctest runs the file once
// for each backend the build has): determinism, golden images, sensitivity,
// and what the picture shows where (checked against the layout's own
// geometry rules). Both backends must match the same golden images.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "render/compare.hpp"
#include "render/picture.hpp"
#include "render/png.hpp"
#include "render/renderer.hpp"

namespace usv::render {
namespace {

namespace fs = std::filesystem;
constexpr int kSide = 256;
constexpr int kTolerance = 2;  // per channel, out of 255

Renderer& renderer() {
  static std::unique_ptr<Renderer> r = [] {
    setenv("GALLIUM_DRIVER", "llvmpipe", 1);  // pinned: goldens are per driver
    std::string error;
    const char* backend = std::getenv("USV_RENDERER");
    auto made = make_renderer(backend ? backend : "", error);
    if (!made) ADD_FAILURE() << error;
    return made;
  }();
  return *r;
}

Image draw(const Scene& s, int w = kSide, int h = kSide) {
  Image img;
  std::string error;
  EXPECT_TRUE(renderer().render(s, w, h, img, error)) << error;
  return img;
}

Scene scene(double psi, double rudder) {
  Scene s;
  s.psi_deg = psi;
  s.psi_d_deg = psi + 10;
  s.rudder_deg = rudder;
  s.rudder_command_deg = rudder;
  s.rudder_limit_deg = 35;
  return s;
}

const std::uint8_t* pixel(const Image& img, double x, double y) {
  return &img.rgba[(static_cast<std::size_t>(std::lround(y)) * img.width + std::lround(x)) * 4];
}

bool near_color(const std::uint8_t* p, int r, int g, int b, int tol = 12) {
  return std::abs(p[0] - r) <= tol && std::abs(p[1] - g) <= tol && std::abs(p[2] - b) <= tol;
}

TEST(RendererTest, UsesLlvmpipeInACoreProfile) {
  EXPECT_NE(renderer().gl_renderer().find("llvmpipe"), std::string::npos) << renderer().gl_renderer();
  EXPECT_NE(renderer().gl_version().find("Core Profile"), std::string::npos) << renderer().gl_version();
  if (const char* backend = std::getenv("USV_RENDERER")) {
    EXPECT_EQ(renderer().backend(), backend);
  }
}

TEST(RendererTest, TwoRendersOfTheSameSceneAreIdentical) {
  Scene s = scene(33.3, -12.5);
  s.trail_psi_deg = {30, 31, 32, 33};
  s.r_deg_s = 4;
  const Image a = draw(s), b = draw(s);
  ASSERT_EQ(a.rgba.size(), static_cast<std::size_t>(kSide * kSide * 4));
  EXPECT_EQ(a.rgba, b.rgba);
}

TEST(RendererTest, RefusesBadSizes) {
  Image img;
  std::string error;
  EXPECT_FALSE(renderer().render(scene(0, 0), 8, 256, img, error));
  EXPECT_FALSE(error.empty());
  EXPECT_FALSE(renderer().render(scene(0, 0), 256, 5000, img, error));
}

// Where the layout puts things (geometry.cpp): compass centre (w/2, 0.44 h),
// ring radius 0.33 S, hull from 0.21 S aft to 0.23 S forward of the centre.
struct Layout {
  double cx, cy, S;
  explicit Layout(int w, int h) : cx(w / 2.0), cy(h * 0.44), S(std::min(w, h)) {}
  std::pair<double, double> at(double theta_deg, double rho_s) const {
    const double t = theta_deg * M_PI / 180;
    return {cx + rho_s * S * std::sin(t), cy - rho_s * S * std::cos(t)};
  }
};

class HeadingTest : public ::testing::TestWithParam<double> {};

TEST_P(HeadingTest, HullPointsAlongTheHeadingAndTheMarkerSitsAtTheDesiredHeading) {
  const double psi = GetParam();
  const Image img = draw(scene(psi, 0));
  const Layout L(kSide, kSide);
  auto [bx, by] = L.at(psi, 0.12);        // forward on the hull's axis
  auto [ax, ay] = L.at(psi + 180, 0.12);  // aft on the axis
  auto [sx, sy] = L.at(psi + 90, 0.12);   // abeam: open water
  EXPECT_TRUE(near_color(pixel(img, bx, by), 232, 227, 209)) << "bow at " << psi;
  EXPECT_TRUE(near_color(pixel(img, ax, ay), 232, 227, 209)) << "stern at " << psi;
  EXPECT_TRUE(near_color(pixel(img, sx, sy), 10, 41, 74)) << "water abeam at " << psi;
  auto [mx, my] = L.at(psi + 10, 0.36);   // the desired-heading triangle, outside the ring
  EXPECT_TRUE(near_color(pixel(img, mx, my), 61, 219, 133)) << "marker at " << psi + 10;
}

INSTANTIATE_TEST_SUITE_P(Headings, HeadingTest, ::testing::Values(0.0, 90.0, -135.0, 200.0));

TEST(RudderTest, PositiveRudderSwingsTheBladeToStarboard) {
  const Layout L(kSide, kSide);
  // Heading 0: starboard is +x. The blade hangs aft of the pivot 0.205 S
  // behind the centre; at +35 deg its middle sits right of the centreline.
  const double d = 35 * M_PI / 180, mid = 0.035;
  const double px = L.cx + mid * std::sin(d) * L.S, py = L.cy + (0.205 + mid * std::cos(d)) * L.S;
  const double mx = L.cx - mid * std::sin(d) * L.S;
  const Image pos = draw(scene(0, 35)), neg = draw(scene(0, -35));
  EXPECT_TRUE(near_color(pixel(pos, px, py), 255, 140, 26, 30));
  EXPECT_FALSE(near_color(pixel(pos, mx, py), 255, 140, 26, 30));
  EXPECT_TRUE(near_color(pixel(neg, mx, py), 255, 140, 26, 30));
}

TEST(RudderTest, CommandBeyondTheLimitIsDrawnAtTheLimitAndMarkedSaturated) {
  Scene within = scene(0, 30), beyond = scene(0, 30);
  beyond.rudder_command_deg = 80;
  EXPECT_FALSE(saturated(within));
  EXPECT_TRUE(saturated(beyond));
  const Image a = draw(within), b = draw(beyond);
  // The saturated picture has red where the normal one has none.
  auto reds = [](const Image& img) {
    long n = 0;
    for (std::size_t p = 0; p < img.rgba.size(); p += 4) n += near_color(&img.rgba[p], 242, 38, 38, 20);
    return n;
  };
  EXPECT_EQ(reds(a), 0);
  EXPECT_GT(reds(b), 50);
  // A rudder asked for 80 deg is drawn at 35 deg, not beyond.
  Scene over = scene(0, 80), at_limit = scene(0, 35);
  over.rudder_command_deg = at_limit.rudder_command_deg = 35;
  EXPECT_EQ(draw(over).rgba, draw(at_limit).rgba);
}

TEST(RendererTest, PictureScalesWithTheImage) {
  auto hull_fraction = [](const Image& img) {
    long n = 0;
    for (std::size_t p = 0; p < img.rgba.size(); p += 4) n += near_color(&img.rgba[p], 232, 227, 209, 6);
    return static_cast<double>(n) / (img.width * img.height);
  };
  const double small = hull_fraction(draw(scene(20, 5), 256, 256));
  const double large = hull_fraction(draw(scene(20, 5), 1024, 1024));
  EXPECT_GT(small, 0.01);
  // Anti-aliased edges are not counted: they cost the 23-pixel-wide hull at
  // 256 px about one pixel a side, so up to ~10%; a layout in fixed pixels
  // would be off by a factor of 16.
  EXPECT_NEAR(large / small, 1.0, 0.1);
}

TEST(PngTest, RoundTripsPixelsExactly) {
  const Image img = draw(scene(45, 10));
  const auto bytes = encode_png(img);
  ASSERT_GT(bytes.size(), 100u);
  Image back;
  std::string error;
  ASSERT_TRUE(decode_png(bytes, back, error)) << error;
  EXPECT_EQ(back.width, img.width);
  EXPECT_EQ(back.rgba, img.rgba);
  std::vector<std::uint8_t> junk = {1, 2, 3, 4, 5, 6, 7, 8, 9};
  EXPECT_FALSE(decode_png(junk, back, error));
  std::vector<std::uint8_t> truncated(bytes.begin(), bytes.begin() + bytes.size() / 2);
  EXPECT_FALSE(decode_png(truncated, back, error));
}

TEST(PngTest, KeepsAlphaWhenTheImageIsNotOpaque) {
  // Opaque frames are written as RGB; anything translucent must keep its alpha.
  Image img = draw(scene(45, 10));
  img.rgba[3] = 0;
  img.rgba[4 * 1000 + 3] = 128;
  Image back;
  std::string error;
  ASSERT_TRUE(decode_png(encode_png(img), back, error)) << error;
  EXPECT_EQ(back.rgba, img.rgba);
}

// Random triangles, with a point inside each: it must lie in one of the tiles.
TEST(TilesTest, EveryTrianglePixelLiesInATouchedTile) {
  std::srand(7);
  auto uniform = [](double lo, double hi) { return lo + (hi - lo) * std::rand() / RAND_MAX; };
  for (int round = 0; round < 200; ++round) {
    std::vector<Vertex> tri;
    for (int i = 0; i < 3; ++i) {
      tri.push_back({static_cast<float>(uniform(-50, 690)), static_cast<float>(uniform(-50, 530)), 1, 1, 1, 1});
    }
    const auto runs = touched_tiles(tri, 640, 480, 16);
    for (int k = 0; k < 50; ++k) {
      double a = uniform(0, 1), b = uniform(0, 1);
      if (a + b > 1) a = 1 - a, b = 1 - b;
      const double x = tri[0].x + a * (tri[1].x - tri[0].x) + b * (tri[2].x - tri[0].x);
      const double y = tri[0].y + a * (tri[1].y - tri[0].y) + b * (tri[2].y - tri[0].y);
      if (x < 0 || y < 0 || x >= 640 || y >= 480) continue;
      const bool inside = std::any_of(runs.begin(), runs.end(), [&](const PixelRect& r) {
        return x >= r.x0 && x < r.x1 && y >= r.y0 && y < r.y1;
      });
      EXPECT_TRUE(inside) << "round " << round << " point " << x << "," << y;
    }
  }
  EXPECT_TRUE(touched_tiles({}, 640, 480, 16).empty());
  const std::vector<Vertex> off_image = {{-90, -90, 1, 1, 1, 1}, {-80, -90, 1, 1, 1, 1}, {-90, -80, 1, 1, 1, 1}};
  EXPECT_TRUE(touched_tiles(off_image, 640, 480, 16).empty());
}

// The renderer resolves only the touched tiles: everywhere else must be the
// background, and the tiles must hold the picture.
TEST(TilesTest, OutsideTheTouchedTilesAFrameIsBackground) {
  const Scene s = scene(-135, 35);
  const Image img = draw(s, 640, 480);
  const auto runs = touched_tiles(scene_triangles(s, 640, 480), 640, 480, 16);
  ASSERT_FALSE(runs.empty());
  const std::uint8_t* bg = pixel(img, 0, 0);
  EXPECT_TRUE(near_color(bg, std::lround(ship_picture().background.r * 255), std::lround(ship_picture().background.g * 255),
                         std::lround(ship_picture().background.b * 255), 1));
  long outside = 0, differing_inside = 0;
  for (int y = 0; y < 480; ++y) {
    for (int x = 0; x < 640; ++x) {
      const bool inside = std::any_of(runs.begin(), runs.end(), [&](const PixelRect& r) {
        return x >= r.x0 && x < r.x1 && y >= r.y0 && y < r.y1;
      });
      const std::uint8_t* p = pixel(img, x, y);
      const bool background = std::equal(p, p + 4, bg);
      if (!inside) {
        ++outside;
        EXPECT_TRUE(background) << x << "," << y;
      } else if (!background) {
        ++differing_inside;
      }
    }
  }
  EXPECT_GT(outside, 640 * 480 / 2);         // most of the sea is skipped
  EXPECT_GT(differing_inside, 640 * 480 / 50);  // and the picture is there
}

TEST(CompareTest, CountsPixelsBeyondTheTolerance) {
  Image a = draw(scene(0, 0)), b = a;
  EXPECT_EQ(compare_images(a, b, 0).differing_pixels, 0);
  b.rgba[4 * 1000 + 1] = static_cast<std::uint8_t>(b.rgba[4 * 1000 + 1] + 3);
  EXPECT_EQ(compare_images(a, b, 2).differing_pixels, 1);
  EXPECT_EQ(compare_images(a, b, 3).differing_pixels, 0);
  EXPECT_EQ(compare_images(a, b, 2).max_channel_diff, 3);
  Image c = draw(scene(0, 0), 128, 128);
  EXPECT_FALSE(compare_images(a, c, 2).same_size);
}

// Golden images: committed under tests/golden/scenes, looked at by a person
// when made; USV_UPDATE_GOLDEN=1 rewrites them.
struct GoldenCase {
  double psi, rudder;
};

std::string golden_name(const GoldenCase& g) {
  auto num = [](double v) { return std::string(v < 0 ? "m" : "").append(std::to_string(static_cast<int>(std::fabs(v)))); };
  return "psi_" + num(g.psi) + "_rudder_" + num(g.rudder) + ".png";
}

Image load_golden(const std::string& name) {
  const fs::path path = fs::path(USV_GOLDEN_DIR) / "scenes" / name;
  std::ifstream in(path, std::ios::binary);
  std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  Image img;
  std::string error;
  if (!decode_png(bytes, img, error)) ADD_FAILURE() << "missing or bad golden " << path << ": " << error;
  return img;
}

class GoldenTest : public ::testing::TestWithParam<GoldenCase> {};

TEST_P(GoldenTest, MatchesTheGoldenImage) {
  const GoldenCase g = GetParam();
  const Image img = draw(scene(g.psi, g.rudder));
  const std::string name = golden_name(g);
  if (std::getenv("USV_UPDATE_GOLDEN")) {
    std::ofstream(fs::path(USV_GOLDEN_DIR) / "scenes" / name, std::ios::binary)
        .write(reinterpret_cast<const char*>(encode_png(img).data()), static_cast<std::streamsize>(encode_png(img).size()));
  }
  const Image golden = load_golden(name);
  const CompareResult r = compare_images(golden, img, kTolerance);
  ASSERT_TRUE(r.same_size) << name;
  EXPECT_EQ(r.differing_pixels, 0) << name << ": largest channel difference " << r.max_channel_diff;
}

TEST_P(GoldenTest, HalfADegreeOfHeadingOrTwoOfRudderFailsTheComparison) {
  const GoldenCase g = GetParam();
  const Image golden = load_golden(golden_name(g));
  const Image heading = draw(scene(g.psi + 0.5, g.rudder));
  const Image rudder = draw(scene(g.psi, g.rudder + (g.rudder > 0 ? -2 : 2)));
  EXPECT_GT(compare_images(golden, heading, kTolerance).differing_pixels, 0);
  EXPECT_GT(compare_images(golden, rudder, kTolerance).differing_pixels, 0);
}

INSTANTIATE_TEST_SUITE_P(Scenes, GoldenTest,
                         ::testing::Values(GoldenCase{0, 0}, GoldenCase{0, 35}, GoldenCase{0, -35},
                                           GoldenCase{90, 0}, GoldenCase{90, 35}, GoldenCase{90, -35},
                                           GoldenCase{-135, 0}, GoldenCase{-135, 35}, GoldenCase{-135, -35}),
                         [](const auto& info) {
                           std::string n = golden_name(info.param);
                           return n.substr(0, n.size() - 4);
                         });

}  // namespace
}  // namespace usv::render
