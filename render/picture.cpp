// The ship picture's shapes, in the order they are drawn. Lengths in units of
// S = min(width, height); see picture.hpp for the frames and the shapes.
#include "render/picture.hpp"

#include <algorithm>
#include <cmath>

namespace usv::render {
namespace {


constexpr double kRingR = 0.33;   // compass ring radius
constexpr double kGaugeR = 0.13;  // rudder gauge radius

enum Color { kRing, kTick, kNorth, kHull, kHullEdge, kDeck, kDesired, kError, kRudder, kSaturated, kTrail, kRate,
             kHeadingLine, kGhost, kGhostRudder };
enum FrameIndex { kDial, kShip, kRudderFrame, kMarker, kGauge, kNeedle, kScale, kGhostShip, kGhostRudderFrame,
                  kGhostNeedleFrame };


Picture build() {
  Picture p;
  p.background = {0.04f, 0.16f, 0.29f, 1.f};
  p.colors = {{"ring", {0.62f, 0.70f, 0.78f, 1.f}},      {"tick", {0.90f, 0.93f, 0.96f, 1.f}},
              {"north", {0.95f, 0.35f, 0.30f, 1.f}},     {"hull", {0.91f, 0.89f, 0.82f, 1.f}},
              {"hull_edge", {0.20f, 0.22f, 0.25f, 1.f}}, {"deck", {0.55f, 0.60f, 0.66f, 1.f}},
              {"desired", {0.24f, 0.86f, 0.52f, 1.f}},   {"error", {1.00f, 0.62f, 0.20f, 0.55f}},
              {"rudder", {1.00f, 0.55f, 0.10f, 1.f}},    {"saturated", {0.95f, 0.15f, 0.15f, 1.f}},
              {"trail", {0.35f, 0.85f, 0.95f, 1.f}},     {"rate", {0.98f, 0.86f, 0.25f, 0.8f}},
              {"heading_line", {0.90f, 0.93f, 0.96f, 0.45f}}, {"ghost", {0.72f, 0.82f, 1.00f, 0.42f}},
              {"ghost_rudder", {0.72f, 0.82f, 1.00f, 0.70f}}};
  // Frames, in FrameIndex order.
  p.frames.resize(10);
  p.frames[kDial] = {"dial", -1, 0.5, 0.44, 0, 0, {0, 0}, {}};
  p.frames[kShip] = {"ship", kDial, 0, 0, 0, 0, {0, 0}, {Binding::kPsi, 1, 0}};
  // The blade points aft: a rudder to starboard (positive) swings its trailing
  // edge to starboard, so its frame turns by -rudder.
  p.frames[kRudderFrame] = {"rudder", kShip, 0, 0, 0, 0, {0, -0.205}, {Binding::kRudder, -1, 0}};
  p.frames[kMarker] = {"marker", kDial, 0, 0, 0, 0, {0, 0}, {Binding::kPsiD, 1, 0}};
  p.frames[kGauge] = {"gauge", -1, 0.5, 1.0, 0, -0.06, {0, 0}, {}};
  p.frames[kNeedle] = {"needle", kGauge, 0, 0, 0, 0, {0, 0}, {Binding::kNeedle, 1, 0}};
  p.frames[kScale] = {"error_scale", -1, 0.5, 0, 0, 0.022, {0, 0}, {}};
  // The comparison ship's frames: the same as the ship's, bound to its values.
  p.frames[kGhostShip] = {"ghost_ship", kDial, 0, 0, 0, 0, {0, 0}, {Binding::kGhostPsi, 1, 0}};
  p.frames[kGhostRudderFrame] = {"ghost_rudder", kGhostShip, 0, 0, 0, 0, {0, -0.205}, {Binding::kGhostRudder, -1, 0}};
  p.frames[kGhostNeedleFrame] = {"ghost_needle", kGauge, 0, 0, 0, 0, {0, 0}, {Binding::kGhostNeedle, 1, 0}};

  auto add = [&](Element e) { p.elements.push_back(std::move(e)); };
  auto line = [&](int frame, std::array<double, 2> a, std::array<double, 2> b, double w, int color) {
    Element e{ShapeKind::kLine, frame, color};
    e.points = {a, b};
    e.width = w;
    return e;
  };
  auto arc = [&](int frame, double r0, double r1, Angle a0, Angle a1, int color) {
    Element e{ShapeKind::kArc, frame, color};
    e.r0 = r0;
    e.r1 = r1;
    e.a0 = a0;
    e.a1 = a1;
    return e;
  };
  auto disk = [&](int frame, std::array<double, 2> c, double r, int color) {
    Element e{ShapeKind::kDisk, frame, color};
    e.points = {c};
    e.radius = r;
    return e;
  };
  auto polygon = [&](int frame, std::vector<std::array<double, 2>> pts, int color) {
    Element e{ShapeKind::kPolygon, frame, color};
    e.points = std::move(pts);
    return e;
  };
  auto fixed = [](double a) { return Angle{Binding::kNone, 1, a}; };
  auto bound = [](Binding b) { return Angle{b, 1, 0}; };

  // Compass ring and ticks every 10 degrees, north marked.
  const double R = kRingR;
  add(arc(kDial, R, R + 0.012, fixed(0), fixed(360), kRing));
  for (int deg = 0; deg < 360; deg += 10) {
    const bool major = deg % 30 == 0;
    add(line(kDial, polar(deg, R - (major ? 0.06 : 0.03)), polar(deg, R), major ? 0.008 : 0.004,
             deg == 0 ? kNorth : kTick));
  }
  // Heading error psi - psi_d: a wedge on the ring between the two headings...
  add(arc(kDial, 0.80 * R, R, bound(Binding::kPsiD), bound(Binding::kPsiErrorEnd), kError));
  // ... and on a log scale along the top edge, so 0.01 deg is visible too.
  const double half = 0.30, th = 0.012;
  add(line(kScale, {-half, 0}, {half, 0}, 0.004, kRing));
  for (int d = -4; d <= 4; ++d) add(line(kScale, {d * half / 4, -th}, {d * half / 4, th}, 0.003, kRing));
  {
    Element bar{ShapeKind::kBar, kScale, kError};
    bar.r0 = half;
    bar.width = th;
    bar.a0 = bound(Binding::kErrorBar);
    add(bar);
  }
  // Trail of past headings, fading with age.
  {
    Element trail{ShapeKind::kTrail, kDial, kTrail};
    trail.r0 = 0.92 * R;
    trail.radius = 0.006;
    trail.alpha0 = 0.15;
    trail.alpha1 = 0.85;
    add(trail);
  }
  // Turn rate: where the heading goes in the next 2 s at this yaw rate.
  add(arc(kDial, 0.70 * R, 0.74 * R, bound(Binding::kPsi), bound(Binding::kTurnEnd), kRate));
  // Desired heading marker: a triangle outside the ring pointing in.
  {
    const double base = R + 0.055, spread = std::atan2(0.03, base) / kDeg;
    add(polygon(kMarker, {polar(0, R - 0.005), polar(-spread, base), polar(spread, base)}, kDesired));
  }
  // The hull's outline, shared by the ship and its ghost.
  const std::vector<std::array<double, 2>> hull = {{0, 0.23},      {0.045, 0.10},   {0.045, -0.17}, {0.035, -0.21},
                                                   {-0.035, -0.21}, {-0.045, -0.17}, {-0.045, 0.10}};
  std::vector<std::array<double, 2>> outline;
  for (auto [x, y] : hull) outline.push_back({x * 1.12, y * 1.04});
  // The comparison ship, under the ship: one translucent hull and its rudder.
  {
    Element ghost_blade = line(kGhostRudderFrame, {0, 0}, {0, -0.07}, 0.016, kGhostRudder);
    ghost_blade.show = Show::kGhost;
    add(ghost_blade);
    Element ghost_hull = polygon(kGhostShip, outline, kGhost);
    ghost_hull.show = Show::kGhost;
    add(ghost_hull);
  }
  // Heading line from the bow to the ring.
  add(line(kShip, {0, 0.24}, {0, R - 0.065}, 0.004, kHeadingLine));
  // Rudder blade aft of the pivot.
  {
    Element blade = line(kRudderFrame, {0, 0}, {0, -0.07}, 0.016, kRudder);
    blade.color_saturated = kSaturated;
    add(blade);
  }
  // Hull: an outline, the hull, a deckhouse, a bow marker.
  add(polygon(kShip, outline, kHullEdge));
  add(polygon(kShip, hull, kHull));
  add(polygon(kShip, {{-0.025, -0.02}, {0.025, -0.02}, {0.025, -0.11}, {-0.025, -0.11}}, kDeck));
  add(disk(kShip, {0, 0.16}, 0.008, kHullEdge));
  // Rudder-angle gauge: a half ring from -limit (left) to +limit (right).
  const double rg = kGaugeR;
  add(arc(kGauge, rg, rg + 0.01, fixed(-90), fixed(90), kRing));
  {
    Element ticks{ShapeKind::kGaugeTicks, kGauge, kTick};
    ticks.r0 = rg;
    ticks.spacing = 10;
    ticks.len0 = 0.04;
    ticks.len1 = 0.02;
    ticks.width = 0.004;
    add(ticks);
  }
  {
    Element ghost_needle = line(kGhostNeedleFrame, {0, 0}, {0, 0.95 * rg}, 0.01, kGhostRudder);
    ghost_needle.show = Show::kGhost;
    add(ghost_needle);
    Element needle = line(kNeedle, {0, 0}, {0, 0.95 * rg}, 0.01, kRudder);
    needle.color_saturated = kSaturated;
    add(needle);
  }
  add(disk(kGauge, {0, 0}, 0.015, kRing));
  // Saturated: red caps at the end the command ran past.
  {
    Element cap = arc(kGauge, rg - 0.03, rg + 0.03, fixed(78), fixed(90), kSaturated);
    cap.show = Show::kSaturated;
    cap.mirror = true;
    add(cap);
    Element dot = disk(kGauge, {rg + 0.07, 0.02}, 0.02, kSaturated);
    dot.show = Show::kSaturated;
    dot.mirror = true;
    add(dot);
  }
  return p;
}

}  // namespace

const Picture& ship_picture() {
  static const Picture picture = build();
  return picture;
}

double Bound::value(const Angle& a) const {
  double v = 0;
  switch (a.binding) {
    case Binding::kNone: return a.offset;
    case Binding::kPsi: v = psi; break;
    case Binding::kPsiD: v = psi_d; break;
    case Binding::kPsiErrorEnd: v = psi_error_end; break;
    case Binding::kTurnEnd: v = turn_end; break;
    case Binding::kRudder: v = rudder; break;
    case Binding::kNeedle: v = needle; break;
    case Binding::kErrorBar: v = error_bar; break;
    case Binding::kGhostPsi: v = ghost_psi; break;
    case Binding::kGhostRudder: v = ghost_rudder; break;
    case Binding::kGhostNeedle: v = ghost_needle; break;
  }
  return a.scale * v + a.offset;
}

Bound bind(const Scene& sc) {
  Bound b{};
  const double limit = rudder_limit(sc);
  const double err = std::remainder(sc.psi_deg - sc.psi_d_deg, 360.0);
  b.psi = sc.psi_deg;
  b.psi_d = sc.psi_d_deg;
  b.psi_error_end = sc.psi_d_deg + err;
  b.turn_end = sc.psi_deg + std::clamp(2.0 * sc.r_deg_s, -90.0, 90.0);
  b.rudder = std::clamp(sc.rudder_deg, -limit, limit);
  b.needle = std::clamp(sc.rudder_deg / limit, -1.0, 1.0) * 90.0;
  const double mag = err == 0 ? 0.0 : std::clamp((std::log10(std::fabs(err)) + 3.0) / 4.0, 0.0, 1.0);
  b.error_bar = (err < 0 ? -1 : 1) * mag;
  b.ghost = sc.ghost;
  b.ghost_psi = sc.ghost_psi_deg;
  b.ghost_rudder = std::clamp(sc.ghost_rudder_deg, -limit, limit);
  b.ghost_needle = std::clamp(sc.ghost_rudder_deg / limit, -1.0, 1.0) * 90.0;
  b.limit = limit;
  b.saturated = saturated(sc);
  b.command_side = sc.rudder_command_deg > 0 ? 1.0 : -1.0;
  return b;
}

std::string_view binding_name(Binding b) {
  switch (b) {
    case Binding::kNone: return "";
    case Binding::kPsi: return "psi";
    case Binding::kPsiD: return "psi_d";
    case Binding::kPsiErrorEnd: return "psi_error_end";
    case Binding::kTurnEnd: return "turn_end";
    case Binding::kRudder: return "rudder";
    case Binding::kNeedle: return "needle";
    case Binding::kErrorBar: return "error_bar";
    case Binding::kGhostPsi: return "ghost_psi";
    case Binding::kGhostRudder: return "ghost_rudder";
    case Binding::kGhostNeedle: return "ghost_needle";
  }
  return "";
}

std::string_view show_name(Show s) {
  switch (s) {
    case Show::kAlways: return "always";
    case Show::kSaturated: return "saturated";
    case Show::kGhost: return "ghost";
  }
  return "";
}

std::string_view shape_name(ShapeKind k) {
  switch (k) {
    case ShapeKind::kPolygon: return "polygon";
    case ShapeKind::kLine: return "line";
    case ShapeKind::kArc: return "arc";
    case ShapeKind::kDisk: return "disk";
    case ShapeKind::kTrail: return "trail";
    case ShapeKind::kGaugeTicks: return "gauge_ticks";
    case ShapeKind::kBar: return "bar";
  }
  return "";
}

}  // namespace usv::render
