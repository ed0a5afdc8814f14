// Tessellates the ship picture (render/picture.hpp) into coloured triangles.
// Circles get as many sides as keep them within 0.1 px of the true curve.
#include <algorithm>
#include <cmath>

#include "render/picture.hpp"
#include "render/renderer.hpp"

namespace usv::render {
namespace {

struct P {
  double x, y;
};

// Sides of a polygon whose outline stays within 0.1 px of a circle of radius
// r pixels, per full turn.
double sides_per_turn(double r_px) { return kPi / std::acos(std::max(-1.0, 1.0 - 0.1 / std::max(r_px, 0.1))); }

// Where a frame sits: its root's origin in pixels, its own origin in the
// root's units of S (y up) and its total rotation.
struct Placement {
  double root_x, root_y, x, y, theta_deg;
};

class Painter {
 public:
  Painter(const Picture& pic, const Bound& bound, int w, int h, std::vector<Vertex>& out)
      : pic_(pic), bound_(bound), w_(w), h_(h), s_(std::min(w, h)), out_(out) {
    for (std::size_t i = 0; i < pic.frames.size(); ++i) placed_.push_back(place(static_cast<int>(i)));
  }

  void draw(const Element& e, const std::vector<double>& trail) {
    if (!bound_.shown(e.show)) return;
    frame_ = e.frame;
    mirror_ = e.mirror ? bound_.command_side : 1.0;
    const Rgba k = pic_.colors[static_cast<std::size_t>(
                                   bound_.saturated && e.color_saturated >= 0 ? e.color_saturated : e.color)]
                       .rgba;
    switch (e.kind) {
      case ShapeKind::kPolygon: {
        for (std::size_t i = 1; i + 1 < e.points.size(); ++i) tri(pt(e.points[0]), pt(e.points[i]), pt(e.points[i + 1]), k);
        break;
      }
      case ShapeKind::kLine: line(e.points[0], e.points[1], e.width, k); break;
      case ShapeKind::kArc: {
        const double a = mirror_ * bound_.value(e.a0), b = mirror_ * bound_.value(e.a1);
        if (std::max(a, b) - std::min(a, b) > 1e-9) arc(e.r0, e.r1, std::min(a, b), std::max(a, b), k);
        break;
      }
      case ShapeKind::kDisk: disk(e.points[0], e.radius, k); break;
      case ShapeKind::kTrail: {
        const std::size_t n = trail.size();
        for (std::size_t i = 0; i < n; ++i) {
          Rgba c = k;
          c.a = static_cast<float>(e.alpha0 + e.alpha1 * static_cast<double>(i + 1) / static_cast<double>(n));
          disk(polar(trail[i], e.r0), e.radius, c);
        }
        break;
      }
      case ShapeKind::kGaugeTicks: {
        const double limit = bound_.limit;
        for (double d = 0; d <= limit + 1e-9; d += e.spacing) {
          for (double sgn : {-1.0, 1.0}) {
            const double a = sgn * d / limit * 90.0;
            line(polar(a, e.r0 - (d == 0 ? e.len0 : e.len1)), polar(a, e.r0), e.width, k);
          }
        }
        break;
      }
      case ShapeKind::kBar: {
        const double len = bound_.value(e.a0) * e.r0, hw = e.width / 2;
        if (len != 0) {
          const P a = pt({0, -hw}), b = pt({len, -hw}), c = pt({len, hw}), d = pt({0, hw});
          tri(a, b, c, k);
          tri(a, c, d, k);
        }
        break;
      }
    }
  }

 private:
  Placement place(int i) const {
    const Frame& f = pic_.frames[static_cast<std::size_t>(i)];
    if (f.parent < 0) return {f.ox_w * w_ + f.ox_s * s_, f.oy_h * h_ + f.oy_s * s_, 0, 0, 0};
    const Placement parent = place(f.parent);
    const auto [x, y] = rotate(f.at[0], f.at[1], parent.theta_deg);
    return {parent.root_x, parent.root_y, parent.x + x, parent.y + y, parent.theta_deg + bound_.value(f.rotate)};
  }
  static std::array<double, 2> rotate(double x, double y, double theta_deg) {
    const double c = std::cos(theta_deg * kDeg), s = std::sin(theta_deg * kDeg);
    return {x * c + y * s, -x * s + y * c};
  }
  // A point of the current frame (mirrored when the element is) in pixels.
  P pt(std::array<double, 2> q) const {
    const Placement& f = placed_[static_cast<std::size_t>(frame_)];
    const auto [x, y] = rotate(mirror_ * q[0], q[1], f.theta_deg);
    return {f.root_x + s_ * (f.x + x), f.root_y - s_ * (f.y + y)};
  }
  void tri(P a, P b, P c, Rgba k) {
    for (P p : {a, b, c}) out_.push_back({static_cast<float>(p.x), static_cast<float>(p.y), k.r, k.g, k.b, k.a});
  }
  void line(std::array<double, 2> a, std::array<double, 2> b, double width, Rgba k) {
    const double dx = b[0] - a[0], dy = b[1] - a[1], len = std::hypot(dx, dy);
    if (len <= 0) return;
    const double nx = -dy / len * width / 2, ny = dx / len * width / 2;
    const P p0 = pt({a[0] + nx, a[1] + ny}), p1 = pt({b[0] + nx, b[1] + ny});
    const P p2 = pt({b[0] - nx, b[1] - ny}), p3 = pt({a[0] - nx, a[1] - ny});
    tri(p0, p1, p2, k);
    tri(p0, p2, p3, k);
  }
  void arc(double r0, double r1, double a0, double a1, Rgba k) {
    const double turns = (a1 - a0) / 360.0;
    const int n = std::max(2, static_cast<int>(std::ceil(turns * std::clamp(sides_per_turn(r1 * s_), 60.0, 240.0))));
    for (int i = 0; i < n; ++i) {
      const double t0 = a0 + (a1 - a0) * i / n, t1 = a0 + (a1 - a0) * (i + 1) / n;
      const P p0 = pt(polar(t0, r0)), p1 = pt(polar(t0, r1)), p2 = pt(polar(t1, r1)), p3 = pt(polar(t1, r0));
      tri(p0, p1, p2, k);
      tri(p0, p2, p3, k);
    }
  }
  void disk(std::array<double, 2> c, double r, Rgba k) {
    const int n = std::clamp(static_cast<int>(std::ceil(sides_per_turn(r * s_))), 8, 24);
    const P centre = pt(c);
    for (int i = 0; i < n; ++i) {
      const auto a = polar(360.0 * i / n, r), b = polar(360.0 * (i + 1) / n, r);
      tri(centre, pt({c[0] + a[0], c[1] + a[1]}), pt({c[0] + b[0], c[1] + b[1]}), k);
    }
  }

  const Picture& pic_;
  const Bound& bound_;
  const double w_, h_, s_;
  std::vector<Vertex>& out_;
  std::vector<Placement> placed_;
  int frame_ = 0;
  double mirror_ = 1.0;
};

}  // namespace

std::vector<Vertex> scene_triangles(const Scene& sc, int width_px, int height_px) {
  std::vector<Vertex> v;
  v.reserve(4096);
  const Picture& pic = ship_picture();
  const Bound bound = bind(sc);
  Painter painter(pic, bound, width_px, height_px, v);
  for (const Element& e : pic.elements) painter.draw(e, sc.trail_psi_deg);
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
