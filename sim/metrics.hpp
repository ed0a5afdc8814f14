// Run metrics, updated at every sample.
#pragma once

#include <algorithm>
#include <cmath>

#include "sim/blocks.hpp"
#include "sim/lemma2.hpp"
#include "sim/params.hpp"
#include "sim/sample.hpp"

namespace usv {

// One quantized channel, Q(psi), Q(r) or Q(tau).
struct ChannelStats {
  long long messages = 0;      // samples whose quantized value differs from the previous one
  double max_abs_error = 0;    // largest |s - Q(s)| seen
};

struct Metrics {
  long long samples = 0;            // samples seen (k = 0 .. steps)
  long long executions_tau = 0;     // send-on-delta executions of tau (section 3)
  long long executions_q_tau = 0;   // ... and of Q(tau)
  ChannelStats q_psi, q_r, q_tau;
  // Tracking error psi - psi_d over samples with t >= settle_time.
  long long error_samples = 0;
  double rms_heading_error = 0;
  double max_abs_heading_error = 0;
  // Lemma 3 (after settle_time): largest |tau - tau_bar|, and the largest ratio
  // of |tau - tau_bar| to the right side of eq. (42) measured at the same sample.
  double max_abs_tau_gap = 0;
  double lemma3_ratio_max = 0;
  // Lemma 2 (after settle_time), for the auxiliary ESO (11): f* = max |f'|, the
  // largest observed ||theta|| (eq. 27) and the bound of eq. (33).
  double f_star = 0;
  double eso_error_max = 0;
  double lemma2_bound = 0;
};

class MetricsAccumulator {
 public:
  MetricsAccumulator();
  // Folds in one sample computed with these settings.
  void add(const Sample& s, const Params& p, double b);
  Metrics result() const;

 private:
  Metrics m_;
  Lemma2 lemma2_;
  SendOnDelta exec_tau_, exec_q_tau_;
  double prev_q_psi_ = 0, prev_q_r_ = 0, prev_q_tau_ = 0;
  double sum_sq_error_ = 0;
  double max_theta_sq_ = 0;
  double epsilon_ = 0;  // of the latest sample, for the bound
};

// Inline: it runs once per sample, in the loop's hot path.
inline void MetricsAccumulator::add(const Sample& s, const Params& p, double b) {
  // Send-on-delta executions (section 3), for tau and for Q(tau).
  exec_tau_.update(s.tau, p.exec_delta);
  exec_q_tau_.update(s.q_tau, p.exec_delta);
  m_.executions_tau = exec_tau_.count();
  m_.executions_q_tau = exec_q_tau_.count();

  // Channel load: a message each time a quantized value changes.
  if (m_.samples > 0) {
    m_.q_psi.messages += s.q_psi != prev_q_psi_;
    m_.q_r.messages += s.q_r != prev_q_r_;
    m_.q_tau.messages += s.q_tau != prev_q_tau_;
  }
  prev_q_psi_ = s.q_psi;
  prev_q_r_ = s.q_r;
  prev_q_tau_ = s.q_tau;
  m_.q_psi.max_abs_error = std::max(m_.q_psi.max_abs_error, std::fabs(s.psi - s.q_psi));
  m_.q_r.max_abs_error = std::max(m_.q_r.max_abs_error, std::fabs(s.r - s.q_r));
  m_.q_tau.max_abs_error = std::max(m_.q_tau.max_abs_error, std::fabs(s.tau - s.q_tau));
  ++m_.samples;

  if (s.t < p.settle_time) return;

  // Tracking error after the settling time.
  const double e = s.psi - s.psi_d;
  sum_sq_error_ += e * e;
  ++m_.error_samples;
  m_.max_abs_heading_error = std::max(m_.max_abs_heading_error, std::fabs(e));

  // Lemma 3: tau - tau_bar against the right side of eq. (42), with
  // o1 = sigma_hat_bar - f, o2 = sigma_hat - f.
  const double gap = std::fabs(s.tau - s.tau_bar);
  m_.max_abs_tau_gap = std::max(m_.max_abs_tau_gap, gap);
  const double rhs = (std::fabs(s.sigma_hat_bar - s.f) + std::fabs(s.sigma_hat - s.f) +
                      std::fabs(s.alpha_bar_dot - s.alpha_dot) +
                      p.c2 * std::fabs(s.eta2_bar - s.eta2)) /
                     b;
  if (gap > m_.lemma3_ratio_max * rhs && rhs > 0) m_.lemma3_ratio_max = gap / rhs;

  // Lemma 2: theta of eq. (27) for the auxiliary ESO (11), and the bound (33).
  const double eps = p.epsilon;
  const double th1 = (s.psi - s.z1_bar) / (eps * eps);
  const double th2 = (s.r - s.z2_bar) / eps;
  const double th3 = s.f - s.sigma_hat_bar;
  max_theta_sq_ = std::max(max_theta_sq_, th1 * th1 + th2 * th2 + th3 * th3);
  m_.f_star = std::max(m_.f_star, std::fabs(s.f_dot));
  epsilon_ = eps;
}

}  // namespace usv
