// What the ship picture shows: a plain struct, no simulation internals.
// Angles in degrees, compass convention: 0 is up (north), positive clockwise.
#pragma once

#include <cstdint>
#include <vector>

namespace usv::render {

// The rudder range drawn when the run sets no rudder limit: a ship rudder's
// usual hard-over angle.
constexpr double kDefaultRudderLimitDeg = 35.0;

struct Scene {
  double psi_deg = 0;           // heading
  double psi_d_deg = 0;         // desired heading
  double rudder_deg = 0;        // rudder angle applied, Q(tau) after any limit
  double rudder_command_deg = 0;  // the quantized command Q(tau), for "saturated"
  double rudder_limit_deg = kDefaultRudderLimitDeg;  // gauge range and physical limit; <= 0: the default
  double r_deg_s = 0;           // yaw rate (drawn as a turn-rate arc)
  std::vector<double> trail_psi_deg;  // past headings, oldest first
  // The comparison ship, drawn as a translucent ghost on the same dial.
  bool ghost = false;
  double ghost_psi_deg = 0;
  double ghost_rudder_deg = 0;  // its rudder applied
};

// The rudder's range: the limit in force, or the default range when none is set.
inline double rudder_limit(const Scene& s) {
  return s.rudder_limit_deg > 0 ? s.rudder_limit_deg : kDefaultRudderLimitDeg;
}

// True when the command exceeds what the rudder can do.
inline bool saturated(const Scene& s) {
  const double limit = rudder_limit(s);
  return s.rudder_command_deg > limit || s.rudder_command_deg < -limit;
}

// Top-down RGBA pixels, row 0 at the top.
struct Image {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgba;  // width * height * 4
};

}  // namespace usv::render
