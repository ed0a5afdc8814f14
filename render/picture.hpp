// The ship picture as data: every shape the picture is made of (compass ring
// and ticks, heading-error wedge and scale, trail, turn-rate arc, desired-
// heading marker, hull, rudder, rudder gauge), with its colour and the frame it
// is drawn in. Both drawings of the ship read this one description: the
// renderers (OSMesa, EGL) tessellate it (scene_triangles), and the dashboard
// receives it as JSON (GET /api/schema, its "ship") and fills the same shapes
// on its canvas. The rules that
// turn it into pixels are stated here once; web/ship.js follows them.
//
// Coordinates. S = min(width, height) pixels. A frame's points are (x, y) in
// units of S, x to the right, y up (in the ship frame: x to starboard, y
// forward). Angles are compass angles in degrees: 0 along the frame's y axis,
// positive clockwise; polar(a, rho) = (rho sin a, rho cos a).
// - A root frame has its origin at (ox_w w + ox_s S, oy_h h + oy_s S) pixels
//   from the top-left corner, y down, and no rotation.
// - A child frame has its origin at `at` of its parent and is turned by the
//   angle `rotate` (clockwise): its point (x, y) is, in the parent,
//   at + (x cos t + y sin t, -x sin t + y cos t).
//
// Shapes, drawn in order over the background, blended source-over:
// - polygon: a convex polygon, corners `points`;
// - line: the rectangle of width `width` whose centre line runs from
//   points[0] to points[1] (square ends, no caps);
// - arc: the band between radii r0 and r1 around the origin, from the smaller
//   to the larger of the angles a0 and a1; none when they differ by 1e-9 or less;
// - disk: a disk of radius `radius` at points[0];
// - trail: a disk of radius `radius` at polar(trail[i], r0) for every
//   heading of the scene's trail, oldest first, alpha = alpha0 + alpha1 (i + 1) / n;
// - gauge_ticks: for d = 0, spacing, 2 spacing, ... up to the rudder limit
//   (+1e-9), and for each sign s of -1, +1, a line of `width` from
//   polar(a, r0 - (d == 0 ? len0 : len1)) to polar(a, r0), a = s d / limit * 90;
// - bar: the rectangle from (0, -width/2) to (v r0, width/2), v the binding
//   `value`; none when v is 0.
// An element with show = saturated is drawn only while the command exceeds the
// rudder limit, one with show = ghost only when the scene has a ghost; one with `mirror` has its x coordinates and angles multiplied
// by command_side. `color_saturated`, when set, replaces `color` while saturated.
//
// Bindings, the scene values shapes are tied to (angles as Angle below):
//   psi, psi_d                   the heading and the desired heading
//   psi_error_end = psi_d + remainder(psi - psi_d, 360)
//   turn_end      = psi + clamp(2 r, -90, 90)        (where the heading is in 2 s)
//   rudder        = clamp(rudder, -limit, limit)     (drawn at its physical limit)
//   needle        = clamp(rudder / limit, -1, 1) 90
//   error_bar     = sign(e) clamp((log10 |e| + 3) / 4, 0, 1), e = remainder(psi - psi_d, 360)
//                   (0 when e is 0): a quarter of the scale per decade from 0.001 deg
//   saturated     = |command| > limit;  command_side = +1 if command > 0, else -1
//   ghost_psi, ghost_rudder, ghost_needle: psi, rudder and needle of the
//                   comparison ship (the ghost), with the same limit
#pragma once

#include <array>
#include <cmath>
#include <string_view>
#include <vector>

#include "render/scene.hpp"

namespace usv::render {

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kDeg = kPi / 180.0;

// polar(a, rho) = (rho sin a, rho cos a): compass angle a in degrees, in a
// frame's coordinates (x right, y up).
inline std::array<double, 2> polar(double a_deg, double rho) {
  return {rho * std::sin(a_deg * kDeg), rho * std::cos(a_deg * kDeg)};
}

struct Rgba {
  float r, g, b, a;
};

// A named colour of the picture.
struct NamedColor {
  std::string_view name;
  Rgba rgba;
};

enum class Binding {
  kNone, kPsi, kPsiD, kPsiErrorEnd, kTurnEnd, kRudder, kNeedle, kErrorBar, kGhostPsi, kGhostRudder, kGhostNeedle
};

// When an element is drawn.
enum class Show { kAlways, kSaturated, kGhost };

// An angle or scalar: scale * binding + offset (binding kNone: offset alone).
struct Angle {
  Binding binding = Binding::kNone;
  double scale = 1.0;
  double offset = 0.0;
};

struct Frame {
  std::string_view name;
  int parent = -1;  // index into Picture::frames; -1 for a root frame
  double ox_w = 0, oy_h = 0, ox_s = 0, oy_s = 0;  // root frames
  std::array<double, 2> at{0, 0};                 // child frames
  Angle rotate;                                   // child frames
};

enum class ShapeKind { kPolygon, kLine, kArc, kDisk, kTrail, kGaugeTicks, kBar };

struct Element {
  ShapeKind kind;
  int frame;  // index into Picture::frames
  int color;  // index into Picture::colors
  int color_saturated = -1;
  Show show = Show::kAlways;
  bool mirror = false;
  std::vector<std::array<double, 2>> points{};
  double width = 0, radius = 0, r0 = 0, r1 = 0;
  Angle a0{}, a1{};  // arcs; a0 is also a bar's value
  double spacing = 0, len0 = 0, len1 = 0;  // gauge ticks
  double alpha0 = 0, alpha1 = 0;            // trail
};

struct Picture {
  Rgba background;
  std::vector<NamedColor> colors;
  std::vector<Frame> frames;
  std::vector<Element> elements;
};

// The ship picture (built once).
const Picture& ship_picture();

// The bindings' values for a scene (see the header comment).
struct Bound {
  double psi, psi_d, psi_error_end, turn_end, rudder, needle, error_bar;
  double ghost_psi, ghost_rudder, ghost_needle;
  double limit;
  bool saturated, ghost;
  bool shown(Show s) const { return s == Show::kAlways || (s == Show::kSaturated ? saturated : ghost); }
  double command_side;
  double value(const Angle& a) const;
};
Bound bind(const Scene& scene);

// Binding names as the JSON and the dashboard spell them.
std::string_view binding_name(Binding b);
std::string_view shape_name(ShapeKind k);
std::string_view show_name(Show s);

}  // namespace usv::render
