// Builds the renderer's plain Scene from a simulation sample: the one place
// that knows both (render/ sees no simulation internals).
#pragma once

#include <deque>

#include "render/scene.hpp"
#include "sim/simulation.hpp"

namespace usv {

// The rudder's physical range when the run sets no limit: a ship rudder's
// usual hard-over angle.
constexpr double kDefaultRudderLimitDeg = 35.0;

// Past headings for the picture's trail: one point every `spacing_s`, the last `count`.
class HeadingTrail {
 public:
  explicit HeadingTrail(double spacing_s = 0.1, std::size_t count = 20) : spacing_s_(spacing_s), count_(count) {}
  void add(const Sample& s) {
    if (!points_.empty() && s.t < next_t_) return;
    points_.push_back(s.psi);
    if (points_.size() > count_) points_.pop_front();
    next_t_ = s.t + spacing_s_;
  }
  std::vector<double> points() const { return {points_.begin(), points_.end()}; }

 private:
  double spacing_s_;
  std::size_t count_;
  double next_t_ = 0;
  std::deque<double> points_;
};

inline render::Scene make_scene(const Sample& s, const Params& p, const std::vector<double>& trail) {
  render::Scene sc;
  sc.psi_deg = s.psi;
  sc.psi_d_deg = s.psi_d;
  sc.rudder_deg = s.u;
  sc.rudder_command_deg = s.q_tau;
  sc.rudder_limit_deg = p.rudder_limit > 0 ? p.rudder_limit : kDefaultRudderLimitDeg;
  sc.r_deg_s = s.r;
  sc.t_s = s.t;
  sc.chi = p.chi;
  sc.trail_psi_deg = trail;
  return sc;
}

}  // namespace usv
