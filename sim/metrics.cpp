#include "sim/metrics.hpp"

#include <algorithm>
#include <cmath>

#include "sim/simulation.hpp"

namespace usv {

MetricsAccumulator::MetricsAccumulator() : lemma2_(lemma2_constants()) {}

void MetricsAccumulator::add(const Sample& s, const Params& p, double b) {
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
