// The ship picture as coloured triangles. Layout is relative to S = min(w, h)
// so the picture reads the same at 256x256 and at 1024x1024.
#include <algorithm>
#include <cmath>

#include "render/renderer.hpp"

namespace usv::render {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

struct Color {
  float r, g, b, a;
};
constexpr Color kRing{0.62f, 0.70f, 0.78f, 1.f};
constexpr Color kTick{0.90f, 0.93f, 0.96f, 1.f};
constexpr Color kNorth{0.95f, 0.35f, 0.30f, 1.f};
constexpr Color kHull{0.91f, 0.89f, 0.82f, 1.f};
constexpr Color kHullEdge{0.20f, 0.22f, 0.25f, 1.f};
constexpr Color kDeck{0.55f, 0.60f, 0.66f, 1.f};
constexpr Color kDesired{0.24f, 0.86f, 0.52f, 1.f};
constexpr Color kError{1.00f, 0.62f, 0.20f, 0.55f};
constexpr Color kRudder{1.00f, 0.55f, 0.10f, 1.f};
constexpr Color kSaturated{0.95f, 0.15f, 0.15f, 1.f};
constexpr Color kTrail{0.35f, 0.85f, 0.95f, 1.f};
constexpr Color kRate{0.98f, 0.86f, 0.25f, 0.8f};
constexpr Color kHeadingLine{0.90f, 0.93f, 0.96f, 0.45f};

struct P {
  double x, y;
};
P operator+(P a, P b) { return {a.x + b.x, a.y + b.y}; }
P operator*(double k, P a) { return {k * a.x, k * a.y}; }

class Builder {
 public:
  explicit Builder(std::vector<Vertex>& out) : out_(out) {}

  void tri(P a, P b, P c, Color k) {
    for (P p : {a, b, c}) out_.push_back({static_cast<float>(p.x), static_cast<float>(p.y), k.r, k.g, k.b, k.a});
  }
  void quad(P a, P b, P c, P d, Color k) {
    tri(a, b, c, k);
    tri(a, c, d, k);
  }
  // A bar of width w from a to b.
  void line(P a, P b, double w, Color k) {
    const double dx = b.x - a.x, dy = b.y - a.y, len = std::hypot(dx, dy);
    if (len <= 0) return;
    const P n{-dy / len * w / 2, dx / len * w / 2};
    quad(a + n, b + n, b + -1 * n, a + -1 * n, k);
  }
  // Compass point: angle theta_deg (0 up, clockwise) at radius rho around c.
  static P polar(P c, double theta_deg, double rho) {
    return {c.x + rho * std::sin(theta_deg * kDeg), c.y - rho * std::cos(theta_deg * kDeg)};
  }
  // Sides of a polygon whose outline stays within 0.1 px of a circle of
  // radius r pixels, per full turn.
  static double sides_per_turn(double r) {
    return kPi / std::acos(std::max(-1.0, 1.0 - 0.1 / std::max(r, 0.1)));
  }
  // A band between radii r0 and r1 from angle a0 to a1 (degrees, a0 < a1).
  void arc(P c, double r0, double r1, double a0, double a1, Color k) {
    const double turns = (a1 - a0) / 360.0;
    const int n = std::max(2, static_cast<int>(std::ceil(turns * std::clamp(sides_per_turn(r1), 60.0, 240.0))));
    for (int i = 0; i < n; ++i) {
      const double t0 = a0 + (a1 - a0) * i / n, t1 = a0 + (a1 - a0) * (i + 1) / n;
      quad(polar(c, t0, r0), polar(c, t0, r1), polar(c, t1, r1), polar(c, t1, r0), k);
    }
  }
  // A disk of radius r pixels, 8 to 24 sides: the trail's twenty 3 px dots
  // were half the triangles of a frame with 24 sides each.
  void disk(P c, double r, Color k) {
    const int n = std::clamp(static_cast<int>(std::ceil(sides_per_turn(r))), 8, 24);
    for (int i = 0; i < n; ++i) tri(c, polar(c, 360.0 * i / n, r), polar(c, 360.0 * (i + 1) / n, r), k);
  }
  // A convex polygon as a fan.
  void polygon(const std::vector<P>& pts, Color k) {
    for (std::size_t i = 1; i + 1 < pts.size(); ++i) tri(pts[0], pts[i], pts[i + 1], k);
  }

 private:
  std::vector<Vertex>& out_;
};

// Ship frame (x to starboard, y forward, units of S) to screen, heading psi.
struct ShipFrame {
  P c;
  double s, psi_deg;
  P operator()(double x, double y) const {
    const double sp = std::sin(psi_deg * kDeg), cp = std::cos(psi_deg * kDeg);
    // forward = (sin psi, -cos psi), starboard = (cos psi, sin psi) on screen
    return {c.x + s * (x * cp + y * sp), c.y + s * (x * sp - y * cp)};
  }
};

}  // namespace

std::vector<Vertex> scene_triangles(const Scene& sc, int width_px, int height_px) {
  std::vector<Vertex> v;
  v.reserve(4096);
  Builder b(v);
  const double w = width_px, h = height_px, S = std::min(w, h);
  const P c{w / 2, h * 0.44};
  const double R = 0.33 * S;

  // Compass ring and ticks, north marked.
  b.arc(c, R, R + 0.012 * S, 0, 360, kRing);
  for (int deg = 0; deg < 360; deg += 10) {
    const bool major = deg % 30 == 0;
    const double len = (major ? 0.06 : 0.03) * S, wid = (major ? 0.008 : 0.004) * S;
    b.line(Builder::polar(c, deg, R - len), Builder::polar(c, deg, R), wid, deg == 0 ? kNorth : kTick);
  }

  // Heading error psi - psi_d: a wedge on the ring between the two headings.
  const double err = std::remainder(sc.psi_deg - sc.psi_d_deg, 360.0);
  const double e0 = std::min(sc.psi_d_deg, sc.psi_d_deg + err), e1 = std::max(sc.psi_d_deg, sc.psi_d_deg + err);
  if (e1 - e0 > 1e-9) b.arc(c, 0.80 * R, R, e0, e1, kError);
  // ... and on a log scale along the top edge, so 0.01 deg is visible too:
  // the bar's length grows by a quarter of its half-range per decade from 0.001 deg.
  {
    const double half = 0.30 * w, y = 0.022 * S, th = 0.012 * S;
    const double mag = std::fabs(err) <= 0 ? 0.0 : std::clamp((std::log10(std::fabs(err)) + 3.0) / 4.0, 0.0, 1.0);
    const double len = (err < 0 ? -1 : 1) * mag * half;
    b.line({w / 2 - half, y}, {w / 2 + half, y}, 0.004 * S, kRing);
    for (int d = -4; d <= 4; ++d) b.line({w / 2 + d * half / 4, y - th}, {w / 2 + d * half / 4, y + th}, 0.003 * S, kRing);
    if (len != 0) b.quad({w / 2, y - th / 2}, {w / 2 + len, y - th / 2}, {w / 2 + len, y + th / 2}, {w / 2, y + th / 2}, kError);
  }

  // Trail of past headings, fading with age.
  const std::size_t n = sc.trail_psi_deg.size();
  for (std::size_t i = 0; i < n; ++i) {
    Color k = kTrail;
    k.a = static_cast<float>(0.15 + 0.85 * (i + 1) / static_cast<double>(n));
    b.disk(Builder::polar(c, sc.trail_psi_deg[i], 0.92 * R), 0.006 * S, k);
  }

  // Turn rate: where the heading goes in the next 2 s at this yaw rate.
  const double sweep = std::clamp(2.0 * sc.r_deg_s, -90.0, 90.0);
  if (std::fabs(sweep) > 1e-6) {
    b.arc(c, 0.70 * R, 0.74 * R, std::min(sc.psi_deg, sc.psi_deg + sweep), std::max(sc.psi_deg, sc.psi_deg + sweep), kRate);
  }

  // Desired heading marker: a triangle outside the ring pointing in.
  {
    const P tip = Builder::polar(c, sc.psi_d_deg, R - 0.005 * S);
    const double base = R + 0.055 * S, spread = std::atan2(0.03 * S, base) / kDeg;
    b.tri(tip, Builder::polar(c, sc.psi_d_deg - spread, base), Builder::polar(c, sc.psi_d_deg + spread, base), kDesired);
  }

  // Heading line from the bow to the ring.
  const ShipFrame ship{c, S, sc.psi_deg};
  b.line(ship(0, 0.24), Builder::polar(c, sc.psi_deg, R - 0.065 * S), 0.004 * S, kHeadingLine);

  // Rudder at the stern: blade aft of the pivot, turned by the rudder angle
  // (positive to starboard, which turns the ship to starboard, r' = ... + b u).
  const bool sat = saturated(sc);
  {
    const double lim = sc.rudder_limit_deg > 0 ? sc.rudder_limit_deg : 35.0;
    const double delta = std::clamp(sc.rudder_deg, -lim, lim) * kDeg;  // drawn at its physical limit
    const P pivot = ship(0, -0.205);
    const double len = 0.07;
    const P tail = ship(len * std::sin(delta), -0.205 - len * std::cos(delta));
    b.line(pivot, tail, 0.016 * S, sat ? kSaturated : kRudder);
  }

  // Hull: an outline, the hull, a deckhouse.
  const std::vector<std::pair<double, double>> hull = {{0, 0.23},       {0.045, 0.10},  {0.045, -0.17},
                                                       {0.035, -0.21},  {-0.035, -0.21}, {-0.045, -0.17},
                                                       {-0.045, 0.10}};
  std::vector<P> outline, body;
  for (auto [x, y] : hull) {
    outline.push_back(ship(x * 1.12, y * 1.04));
    body.push_back(ship(x, y));
  }
  b.polygon(outline, kHullEdge);
  b.polygon(body, kHull);
  b.polygon({ship(-0.025, -0.02), ship(0.025, -0.02), ship(0.025, -0.11), ship(-0.025, -0.11)}, kDeck);
  b.disk(ship(0, 0.16), 0.008 * S, kHullEdge);  // bow marker

  // Rudder-angle gauge: a half ring from -limit (left) to +limit (right).
  {
    const P g{w / 2, h - 0.06 * S};
    const double rg = 0.13 * S, limit = sc.rudder_limit_deg > 0 ? sc.rudder_limit_deg : 35.0;
    b.arc(g, rg, rg + 0.01 * S, -90, 90, kRing);
    for (double d = 0; d <= limit + 1e-9; d += 10) {
      for (double sgn : {-1.0, 1.0}) {
        const double a = sgn * d / limit * 90.0;
        b.line(Builder::polar(g, a, rg - (d == 0 ? 0.04 : 0.02) * S), Builder::polar(g, a, rg), 0.004 * S, kTick);
      }
    }
    const double a = std::clamp(sc.rudder_deg / limit, -1.0, 1.0) * 90.0;
    b.line(g, Builder::polar(g, a, rg * 0.95), 0.01 * S, sat ? kSaturated : kRudder);
    b.disk(g, 0.015 * S, kRing);
    if (sat) {  // the "saturated" mark: red caps at the end the command ran past
      const double end = sc.rudder_command_deg > 0 ? 90.0 : -90.0;
      b.arc(g, rg - 0.03 * S, rg + 0.03 * S, std::min(end, end - std::copysign(12.0, end)),
            std::max(end, end - std::copysign(12.0, end)), kSaturated);
      b.disk({g.x + (end > 0 ? 1 : -1) * (rg + 0.07 * S), g.y - 0.02 * S}, 0.02 * S, kSaturated);
    }
  }
  return v;
}

std::vector<PixelRect> touched_tiles(const std::vector<Vertex>& tris, int width_px, int height_px,
                                     int tile_px) {
  const int cols = (width_px + tile_px - 1) / tile_px, rows = (height_px + tile_px - 1) / tile_px;
  std::vector<char> hit(static_cast<std::size_t>(cols) * rows, 0);
  auto cell = [&](double px, int n) { return std::clamp(static_cast<int>(std::floor(px / tile_px)), 0, n - 1); };
  for (std::size_t i = 0; i + 2 < tris.size(); i += 3) {
    const float x0 = std::min({tris[i].x, tris[i + 1].x, tris[i + 2].x});
    const float x1 = std::max({tris[i].x, tris[i + 1].x, tris[i + 2].x});
    const float y0 = std::min({tris[i].y, tris[i + 1].y, tris[i + 2].y});
    const float y1 = std::max({tris[i].y, tris[i + 1].y, tris[i + 2].y});
    if (x1 < -1 || y1 < -1 || x0 > width_px + 1 || y0 > height_px + 1) continue;  // off the image
    const int c0 = cell(x0 - 1.0, cols), c1 = cell(x1 + 1.0, cols);
    const int r0 = cell(y0 - 1.0, rows), r1 = cell(y1 + 1.0, rows);
    for (int r = r0; r <= r1; ++r) {
      for (int c = c0; c <= c1; ++c) hit[static_cast<std::size_t>(r) * cols + c] = 1;
    }
  }
  std::vector<PixelRect> runs;
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols;) {
      if (!hit[static_cast<std::size_t>(r) * cols + c]) {
        ++c;
        continue;
      }
      const int start = c;
      while (c < cols && hit[static_cast<std::size_t>(r) * cols + c]) ++c;
      runs.push_back({start * tile_px, r * tile_px, std::min(c * tile_px, width_px),
                      std::min((r + 1) * tile_px, height_px)});
    }
  }
  return runs;
}

}  // namespace usv::render
