#include "sim/metrics.hpp"

#include <bit>
#include <cmath>

namespace usv {

int fixed_bits(double chi, double span) {
  if (chi <= 0) return kRawBits;
  const double levels = std::floor(span / chi) + 1;
  return static_cast<int>(std::ceil(std::log2(levels)));
}

MetricsAccumulator::MetricsAccumulator(double dt) : lemma2_(lemma2_constants()) {
  // The last second in samples, and a stride that keeps the window at about
  // a hundred entries (the counts are then exact to within a stride).
  window_samples_ = std::max<long long>(1, std::llround(1.0 / dt));
  window_stride_ = std::max<long long>(1, window_samples_ / 100);
  window_.assign(static_cast<std::size_t>(window_samples_ / window_stride_ + 2), {});
}

void MetricsAccumulator::start_channels(const Sample& s) {
  coder_psi_.last_q = s.q_psi;
  coder_r_.last_q = s.q_r;
  coder_tau_.last_q = s.q_tau;
}

void MetricsAccumulator::window_push() {
  const std::size_t slot = static_cast<std::size_t>(m_.samples / window_stride_) % window_.size();
  window_[slot] = {m_.q_psi.bits_fixed, m_.q_psi.bits_delta, m_.q_r.bits_fixed,
                   m_.q_r.bits_delta,   m_.q_tau.bits_fixed, m_.q_tau.bits_delta};
}

Metrics MetricsAccumulator::result() const {
  // The square roots and the bound are taken here, once, not every sample.
  Metrics m = m_;
  if (m.error_samples > 0) {
    m.rms_heading_error = std::sqrt(sum_sq_error_ / static_cast<double>(m.error_samples));
  }
  m.eso_error_max = std::sqrt(max_theta_sq_);
  m.lemma2_bound = lemma2_.bound(epsilon_, m.f_star);
  // Bits of the last second: the totals now less the totals a second ago
  // (the entry pushed at the stride at or before it); all of a shorter run.
  const long long last = m.samples - 1, then = last - window_samples_;
  std::array<long long, 6> base{};
  if (then >= 0) base = window_[static_cast<std::size_t>(then / window_stride_) % window_.size()];
  ChannelStats* channels[] = {&m.q_psi, &m.q_r, &m.q_tau};
  for (std::size_t c = 0; c < 3; ++c) {
    channels[c]->bits_fixed_last_s = channels[c]->bits_fixed - base[2 * c];
    channels[c]->bits_delta_last_s = channels[c]->bits_delta - base[2 * c + 1];
  }
  return m;
}

}  // namespace usv
