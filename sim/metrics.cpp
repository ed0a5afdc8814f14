#include "sim/metrics.hpp"

#include <cmath>

namespace usv {

MetricsAccumulator::MetricsAccumulator() : lemma2_(lemma2_constants()) {}

Metrics MetricsAccumulator::result() const {
  // The square roots and the bound are taken here, once, not every sample.
  Metrics m = m_;
  if (m.error_samples > 0) {
    m.rms_heading_error = std::sqrt(sum_sq_error_ / static_cast<double>(m.error_samples));
  }
  m.eso_error_max = std::sqrt(max_theta_sq_);
  m.lemma2_bound = lemma2_.bound(epsilon_, m.f_star);
  return m;
}

}  // namespace usv
