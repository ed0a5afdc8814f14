#include "scene/scene_builder.hpp"

#include <algorithm>
#include <cmath>

namespace usv::scene {
namespace {

long long trail_step(double dt) { return std::max<long long>(1, std::llround(kTrailSpacing_s / dt)); }

}  // namespace

std::vector<long long> trail_samples(long long first_k, long long last_k, double dt) {
  std::vector<long long> ks;
  const long long step = trail_step(dt);
  for (long long k = last_k; k >= first_k && ks.size() < kTrailCount; k -= step) ks.push_back(k);
  std::reverse(ks.begin(), ks.end());
  return ks;
}

HeadingTrail::HeadingTrail(double dt)
    : psi_(static_cast<std::size_t>(trail_step(dt) * static_cast<long long>(kTrailCount - 1) + 1)), dt_(dt) {}

void HeadingTrail::add(const Sample& s) {
  psi_[static_cast<std::size_t>(s.k) % psi_.size()] = s.psi;
  if (last_k_ < 0) first_k_ = s.k;
  last_k_ = s.k;
  first_k_ = std::max(first_k_, last_k_ - static_cast<long long>(psi_.size()) + 1);
}

std::vector<double> HeadingTrail::points() const {
  std::vector<double> out;
  if (last_k_ < 0) return out;
  for (long long k : trail_samples(first_k_, last_k_, dt_)) out.push_back(psi_[static_cast<std::size_t>(k) % psi_.size()]);
  return out;
}

render::Scene make_scene(const Sample& s, const Params& p, std::vector<double> trail) {
  render::Scene sc;
  sc.psi_deg = s.psi;
  sc.psi_d_deg = s.psi_d;
  sc.rudder_deg = s.u;
  sc.rudder_command_deg = s.q_tau;
  sc.rudder_limit_deg = p.rudder_limit > 0 ? p.rudder_limit : render::kDefaultRudderLimitDeg;
  sc.r_deg_s = s.r;
  sc.trail_psi_deg = std::move(trail);
  return sc;
}

void add_ghost(render::Scene& scene, const Sample& comparison) {
  scene.ghost = true;
  scene.ghost_psi_deg = comparison.psi;
  scene.ghost_rudder_deg = comparison.u;
}

}  // namespace usv::scene
