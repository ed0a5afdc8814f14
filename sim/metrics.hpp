// Run metrics, updated at every sample.
#pragma once

#include "sim/blocks.hpp"
#include "sim/lyapunov.hpp"
#include "sim/params.hpp"

namespace usv {

struct Sample;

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

}  // namespace usv
