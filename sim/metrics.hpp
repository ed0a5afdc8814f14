// Run metrics, updated at every sample.
#pragma once

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <vector>

#include "sim/blocks.hpp"
#include "sim/lemma2.hpp"
#include "sim/link.hpp"
#include "sim/params.hpp"
#include "sim/sample.hpp"

namespace usv {

// One quantized channel, Q(psi), Q(r) or Q(tau), and what it costs in bits
// under two codes (docs/MODEL.md, section 9).
struct ChannelStats {
  long long messages = 0;      // samples whose quantized value differs from the previous one
  double max_abs_error = 0;    // largest |s - Q(s)| seen
  long long bits_fixed = 0;    // fixed-length index: ceil(log2(levels in the span)) a message
  long long bits_delta = 0;    // Elias-gamma of the zig-zag mapped change of index
  long long bits_fixed_last_s = 0;  // the same over the last second of the run
  long long bits_delta_last_s = 0;
};

// The span of values each channel's index covers, for the fixed-length code:
// a heading of -180..180 deg, a yaw rate of -100..100 deg/s, a rudder command
// of -90..90 deg. An unquantized channel (step 0) sends a 64-bit double.
inline constexpr double kSpanPsi = 360.0, kSpanR = 200.0, kSpanTau = 180.0;
inline constexpr int kRawBits = 64;

// Bits of one message of a channel of step chi under the fixed-length code.
int fixed_bits(double chi, double span);
// Bits of the Elias-gamma code of the zig-zag mapped index change d != 0:
// z = 2d for d > 0, -2d - 1 for d < 0; gamma(z) takes 2 floor(log2 z) + 1 bits.
inline int delta_bits(long long d) {
  // Branch-free (the sign of a chattering command's change is a coin toss):
  // z = (d << 1) ^ (d >> 63) is 2d for d >= 0 and -2d - 1 for d < 0.
  const unsigned long long z = (static_cast<unsigned long long>(d) << 1) ^ static_cast<unsigned long long>(d >> 63);
  return 2 * (std::bit_width(z) - 1) + 1;
}

struct Metrics {
  long long samples = 0;            // samples seen (k = 0 .. steps)
  double duration_s = 0;            // sim time from the first sample to the last
  long long executions_tau = 0;     // send-on-delta executions of tau (section 3)
  long long executions_q_tau = 0;   // ... and of Q(tau)
  ChannelStats q_psi, q_r, q_tau;
  // Tracking error psi - psi_d over samples with t >= settle_time.
  long long error_samples = 0;
  double rms_heading_error = 0;
  double max_abs_heading_error = 0;
  double max_abs_tau = 0;  // largest |tau| over the same samples
  // Lemma 3 (after settle_time): largest |tau - tau_bar|, and the largest ratio
  // of |tau - tau_bar| to the right side of eq. (42) measured at the same sample.
  double max_abs_tau_gap = 0;
  double lemma3_ratio_max = 0;
  // Lemma 2 (after settle_time), for the auxiliary ESO (11): f* = max |f'|, the
  // largest observed ||theta|| (eq. 27) and the bound of eq. (33).
  double f_star = 0;
  double eso_error_max = 0;
  double lemma2_bound = 0;
  // The link's counts per channel (psi, r, tau), when it is not ideal
  // (docs/MODEL.md, section 14).
  bool link = false;
  std::array<LinkStats, 3> link_channels{};
};

class MetricsAccumulator {
 public:
  // dt: the run's sample period, for the last-second bit counts.
  explicit MetricsAccumulator(double dt = 0.001);
  // Folds in one sample computed with these settings.
  [[gnu::always_inline]] void add(const Sample& s, const Params& p, double b);
  Metrics result() const;
  // Every field but the lemma's constants, for a snapshot (sim/snapshot.hpp).
  template <class Archive>
  void fields(Archive& ar) {
    ar.raw(m_), ar.raw(exec_tau_), ar.raw(exec_q_tau_), ar.raw(prev_q_psi_), ar.raw(prev_q_r_), ar.raw(prev_q_tau_);
    ar.raw(coder_psi_), ar.raw(coder_r_), ar.raw(coder_tau_), ar.vec(window_), ar.raw(window_samples_);
    ar.raw(window_stride_), ar.raw(window_countdown_), ar.raw(sum_sq_error_), ar.raw(max_theta_sq_), ar.raw(epsilon_);
    ar.raw(inv_eps_), ar.raw(inv_eps2_);
  }

 private:
  // One channel's coder: its fixed-length size for the step in force and the
  // quantized value of its last message.
  struct Coder {
    double chi = -1, inv_chi = 0;
    int fixed = kRawBits;
    double last_q = 0;
    void message(double q, double step, double span, ChannelStats& c);
  };
  // Out of line, so that add() stays small enough to inline in the loop.
  void window_push();
  void start_channels(const Sample& s);

  Metrics m_;
  Lemma2 lemma2_;
  SendOnDelta exec_tau_, exec_q_tau_;
  double prev_q_psi_ = 0, prev_q_r_ = 0, prev_q_tau_ = 0;
  Coder coder_psi_, coder_r_, coder_tau_;
  // Cumulative bits (fixed, delta of psi, r, tau) every window_stride_
  // samples over the last second, for the last-second counts.
  std::vector<std::array<long long, 6>> window_;
  long long window_samples_ = 1, window_stride_ = 1, window_countdown_ = 1;
  double sum_sq_error_ = 0;
  double max_theta_sq_ = 0;
  double epsilon_ = 0;  // of the latest sample, for the bound
  double inv_eps_ = 0, inv_eps2_ = 0;
};

// Only at a message. The change of index is the change of the quantized
// value in levels of the step in force, (Q_k - Q_last) / chi rounded: exact
// for values on one grid, where it is a whole number up to rounding.
inline void MetricsAccumulator::Coder::message(double q, double step, double span, ChannelStats& c) {
  ++c.messages;
  if (step != chi) {
    chi = step;
    inv_chi = step > 0 ? 1.0 / step : 0.0;
    fixed = fixed_bits(step, span);
  }
  if (step <= 0) {
    c.bits_fixed += kRawBits;
    c.bits_delta += kRawBits;
    last_q = q;
    return;
  }
  const double levels = (q - last_q) * inv_chi;
  long long d = static_cast<long long>(levels + std::copysign(0.5, levels));  // rounded, without a branch
  // A step changed live can move the value by less than half a level of the
  // new step: count the smallest change then.
  if (d == 0) d = 1;
  c.bits_fixed += fixed;
  c.bits_delta += delta_bits(d);
  last_q = q;
}

// Inline: it runs once per sample, in the loop's hot path.
[[gnu::always_inline]] inline void MetricsAccumulator::add(const Sample& s, const Params& p, double b) {
  // Send-on-delta executions (section 3), for tau and for Q(tau).
  exec_tau_.update(s.tau, p.exec_delta);
  exec_q_tau_.update(s.q_tau, p.exec_delta);
  m_.executions_tau = exec_tau_.count();
  m_.executions_q_tau = exec_q_tau_.count();

  // Channel load: a message each time a quantized value changes, and its bits.
  if (m_.samples > 0) {
    if (s.q_psi != prev_q_psi_) coder_psi_.message(s.q_psi, p.chi_psi, kSpanPsi, m_.q_psi);
    if (s.q_r != prev_q_r_) coder_r_.message(s.q_r, p.chi_r, kSpanR, m_.q_r);
    if (s.q_tau != prev_q_tau_) coder_tau_.message(s.q_tau, p.chi_tau, kSpanTau, m_.q_tau);
  } else {
    start_channels(s);  // the first sample sets each channel's index; it is not a message
  }
  if (--window_countdown_ <= 0) {  // every window_stride_ samples, without a division
    window_push();
    window_countdown_ = window_stride_;
  }
  prev_q_psi_ = s.q_psi;
  prev_q_r_ = s.q_r;
  prev_q_tau_ = s.q_tau;
  m_.q_psi.max_abs_error = std::max(m_.q_psi.max_abs_error, std::fabs(s.psi - s.q_psi));
  m_.q_r.max_abs_error = std::max(m_.q_r.max_abs_error, std::fabs(s.r - s.q_r));
  m_.q_tau.max_abs_error = std::max(m_.q_tau.max_abs_error, std::fabs(s.tau - s.q_tau));
  ++m_.samples;
  m_.duration_s = s.t;

  if (s.t < p.settle_time) return;

  // Tracking error after the settling time.
  const double e = s.psi - s.psi_d;
  sum_sq_error_ += e * e;
  ++m_.error_samples;
  m_.max_abs_heading_error = std::max(m_.max_abs_heading_error, std::fabs(e));
  m_.max_abs_tau = std::max(m_.max_abs_tau, std::fabs(s.tau));

  // Lemma 3: tau - tau_bar against the right side of eq. (42), taken times b
  // so that only a new largest ratio divides.
  const double gap = std::fabs(s.tau - s.tau_bar);
  m_.max_abs_tau_gap = std::max(m_.max_abs_tau_gap, gap);
  const double rhs_b = lemma3_rhs_times_b(s, p.c2);
  if (gap * b > m_.lemma3_ratio_max * rhs_b && rhs_b > 0) m_.lemma3_ratio_max = gap * b / rhs_b;

  // Lemma 2: theta of eq. (27) for the auxiliary ESO (11), and the bound (33).
  const double eps = p.epsilon;
  if (eps != epsilon_) {  // reciprocals once per epsilon, not a division a sample
    epsilon_ = eps;
    inv_eps_ = 1.0 / eps;
    inv_eps2_ = 1.0 / (eps * eps);
  }
  max_theta_sq_ = std::max(max_theta_sq_, eso_error_sq(s, inv_eps_, inv_eps2_));
  m_.f_star = std::max(m_.f_star, std::fabs(s.f_dot));
}

}  // namespace usv
