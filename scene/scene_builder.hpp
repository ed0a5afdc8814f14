// Builds the renderer's plain Scene from a simulation sample: the one place
// that knows both (render/ sees no simulation internals), as MuJoCo keeps
// building the abstract scene apart from drawing it. The server's frames and
// usv-snapshot both use it.
#pragma once

#include <cstddef>
#include <vector>

#include "render/scene.hpp"
#include "sim/params.hpp"
#include "sim/sample.hpp"

namespace usv::scene {

// The drawn heading history: the heading now and every kTrailSpacing_s of
// sim time back, at most kTrailCount points.
constexpr double kTrailSpacing_s = 0.1;
constexpr std::size_t kTrailCount = 20;

// The samples of the trail that ends at sample last_k, oldest first:
// last_k - i step for i = 0 .. kTrailCount - 1 with step = round(spacing/dt)
// (at least 1), none before first_k.
std::vector<long long> trail_samples(long long first_k, long long last_k, double dt);

// The headings of the latest samples a trail needs, fed one sample at a time.
class HeadingTrail {
 public:
  explicit HeadingTrail(double dt);
  void add(const Sample& s);
  std::vector<double> points() const;  // oldest first

 private:
  std::vector<double> psi_;  // ring indexed by k
  long long first_k_ = 0, last_k_ = -1;
  double dt_;
};

// The scene for a sample: heading, desired heading, rudder applied and
// commanded (Q(tau)), the rudder limit in force (or the default range), the
// yaw rate and the trail.
render::Scene make_scene(const Sample& s, const Params& p, std::vector<double> trail);

// Adds the comparison ship's heading and rudder applied as the scene's ghost.
void add_ghost(render::Scene& scene, const Sample& comparison);

}  // namespace usv::scene
