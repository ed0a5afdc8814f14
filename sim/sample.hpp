// The record of one sample of the loop, as every consumer sees it, and the
// one table of its columns (name, unit, label, description) that the CSV
// header, the stream's columns, GET /api/schema and the dashboard's legends
// are all built from.
#pragma once

#include <array>
#include <cmath>
#include <string_view>

#include "sim/params.hpp"

namespace usv {

// Everything known at sample k: the state at t_k before the step and the
// controller values computed at t_k. Equation numbers: docs/MODEL.md.
struct Sample {
  long long k = 0;
  double t = 0;
  double psi = 0, r = 0;          // plant state, deg and deg/s
  double psi_d = 0, r_d = 0;      // x1d and x1d'
  double q_psi = 0, q_r = 0;      // quantized measurements (eq. 3)
  double eta1 = 0, xbar2 = 0;     // (13), (15)
  double alpha = 0, alpha_dot = 0;  // filter state and rate (16)
  double eta2 = 0;                // (14)
  double z1 = 0, z2 = 0, sigma_hat = 0;  // ESO state (17)
  double tau = 0;                 // control law (18)
  double q_tau = 0;               // quantized command Q(tau)
  double u = 0;                   // rudder applied (Q(tau) after optional limits)
  double tau_bar = 0;             // auxiliary non-quantized command (12)
  // Shadow: the auxiliary design (4)-(12) on the true states.
  double xbar2_bar = 0, alpha_bar = 0, alpha_bar_dot = 0, eta2_bar = 0;
  double z1_bar = 0, z2_bar = 0, sigma_hat_bar = 0;
  double omega = 0;               // disturbance omega(t_k)
  double f = 0;                   // true f = a1 r + a2 r^3 + omega
  double f_dot = 0;               // df/dt at t_k along the trajectory
  // The three terms of eq. (18), each divided by b (they sum to tau to rounding).
  double tau_observer = 0;        // -sigma_hat / b
  double tau_filter = 0;          // alpha' / b
  double tau_damping = 0;         // -c2 eta2 / b
  // What each channel's receiver holds (docs/MODEL.md, section 14): with the
  // ideal link, the quantized values themselves. The controller computes with
  // rx_psi and rx_r, the ship applies rx_tau.
  double rx_psi = 0, rx_r = 0, rx_tau = 0;
};

// The lemmas' quantities at one sample (docs/MODEL.md, section 10). The two
// sums are shared with the run metrics (sim/metrics.hpp), which fold them in
// at every sample after the settling time; the columns below are derived from
// the sample and the parameters when a column is written, never in the loop.
// Lemma 2: ||theta||^2 of eq. (27) for the shadow's ESO (11), given 1/eps and 1/eps^2.
inline double eso_error_sq(const Sample& s, double inv_eps, double inv_eps2) {
  const double th1 = (s.psi - s.z1_bar) * inv_eps2, th2 = (s.r - s.z2_bar) * inv_eps, th3 = s.f - s.sigma_hat_bar;
  return th1 * th1 + th2 * th2 + th3 * th3;
}
// Lemma 3: the right side of eq. (42) times b, with o1 = sigma_hat_bar - f, o2 = sigma_hat - f.
inline double lemma3_rhs_times_b(const Sample& s, double c2) {
  return std::fabs(s.sigma_hat_bar - s.f) + std::fabs(s.sigma_hat - s.f) + std::fabs(s.alpha_bar_dot - s.alpha_dot) +
         c2 * std::fabs(s.eta2_bar - s.eta2);
}
inline double eso_error_norm(const Sample& s, const Params& p) {
  return std::sqrt(eso_error_sq(s, 1.0 / p.epsilon, 1.0 / (p.epsilon * p.epsilon)));
}
// Lemma 3: |tau - tau_bar| and the right side of eq. (42) at the same sample.
inline double tau_gap(const Sample& s, const Params&) { return std::fabs(s.tau - s.tau_bar); }
inline double tau_gap_bound(const Sample& s, const Params& p) { return lemma3_rhs_times_b(s, p.c2) / (p.K / p.T); }
// Lemma 3: |xbar2(8) - xbar2(15)| and its bound c1 chi_psi / 2 (eqs. 35-36).
inline double xbar2_gap(const Sample& s, const Params&) { return std::fabs(s.xbar2_bar - s.xbar2); }
inline double xbar2_gap_bound(const Sample&, const Params& p) { return p.c1 * p.chi_psi / 2; }
// The tracking error psi - x1d (the paper's figures draw it).
inline double heading_error(const Sample& s, const Params&) { return s.psi - s.psi_d; }

// One recorded column of a Sample: a member, or a quantity derived from the
// sample and the parameters. `streamed` columns also go to the live stream
// (the others are in the CSV and the session detail only).
struct SampleColumn {
  std::string_view name;         // CSV header, stream key
  std::string_view unit;
  std::string_view label;        // the symbol a plot legend shows
  std::string_view description;
  double Sample::*member;
  bool streamed;
  double (*derive)(const Sample&, const Params&) = nullptr;  // when member is null

  double value(const Sample& s, const Params& p) const { return member != nullptr ? s.*member : derive(s, p); }
};

inline constexpr bool kStreamed = true;
inline constexpr bool kCsvOnly = false;

// The columns in CSV order (the sample number k is always column zero of a
// stream and is not listed: it is a whole number).
inline constexpr std::array kSampleColumns = {
    SampleColumn{"t", "s", "t", "sim time t_k = k dt", &Sample::t, kStreamed},
    SampleColumn{"psi", "deg", "ψ", "heading", &Sample::psi, kStreamed},
    SampleColumn{"r", "deg/s", "r", "yaw rate", &Sample::r, kStreamed},
    SampleColumn{"psi_d", "deg", "ψd", "desired heading x1d", &Sample::psi_d, kStreamed},
    SampleColumn{"r_d", "deg/s", "rd", "desired yaw rate x1d'", &Sample::r_d, kStreamed},
    SampleColumn{"q_psi", "deg", "Q(ψ)", "quantized heading (eq. 3)", &Sample::q_psi, kStreamed},
    SampleColumn{"q_r", "deg/s", "Q(r)", "quantized yaw rate (eq. 3)", &Sample::q_r, kStreamed},
    SampleColumn{"eta1", "deg", "η1", "heading error Q(psi) - x1d (eq. 13)", &Sample::eta1, kCsvOnly},
    SampleColumn{"xbar2", "deg/s", "x̄2", "virtual control -c1 eta1 + x1d' (eq. 15)", &Sample::xbar2,
                 kCsvOnly},
    SampleColumn{"alpha", "deg/s", "α", "DSC filter output (eq. 16)", &Sample::alpha, kStreamed},
    SampleColumn{"alpha_dot", "deg/s^2", "α̇", "filter rate (xbar2 - alpha)/varsigma (eq. 16)",
                 &Sample::alpha_dot, kCsvOnly},
    SampleColumn{"eta2", "deg/s", "η2", "yaw-rate error Q(r) - alpha (eq. 14)", &Sample::eta2, kCsvOnly},
    SampleColumn{"z1", "deg", "z1", "ESO estimate of the heading (eq. 17)", &Sample::z1, kCsvOnly},
    SampleColumn{"z2", "deg/s", "z2", "ESO estimate of the yaw rate (eq. 17)", &Sample::z2, kCsvOnly},
    SampleColumn{"sigma_hat", "deg/s^2", "σ̂", "ESO estimate z3 of f (eq. 17)", &Sample::sigma_hat,
                 kStreamed},
    SampleColumn{"tau", "deg", "τ", "rudder command of the control law (eq. 18)", &Sample::tau, kStreamed},
    SampleColumn{"q_tau", "deg", "Q(τ)", "quantized rudder command (eq. 3)", &Sample::q_tau, kStreamed},
    SampleColumn{"u", "deg", "u", "rudder applied: Q(tau) after the actuator's limits", &Sample::u,
                 kStreamed},
    SampleColumn{"tau_bar", "deg", "τ̄", "command of the unquantized design on the true states (eq. 12)",
                 &Sample::tau_bar, kStreamed},
    SampleColumn{"sigma_hat_bar", "deg/s^2", "σ̄̂", "ESO estimate of f in the unquantized design (eq. 11)",
                 &Sample::sigma_hat_bar, kCsvOnly},
    SampleColumn{"omega", "deg/s^2", "ω", "disturbance omega(t_k)", &Sample::omega, kStreamed},
    SampleColumn{"f", "deg/s^2", "f", "true f = a1 r + a2 r^3 + omega (eq. 2)", &Sample::f, kStreamed},
    SampleColumn{"tau_observer", "deg", "−σ̂/b", "observer term of tau: -sigma_hat / b (eq. 18)",
                 &Sample::tau_observer, kStreamed},
    SampleColumn{"tau_filter", "deg", "α̇/b", "filter term of tau: alpha' / b (eq. 18)", &Sample::tau_filter,
                 kStreamed},
    SampleColumn{"tau_damping", "deg", "−c₂η₂/b", "damping term of tau: -c2 eta2 / b (eq. 18)",
                 &Sample::tau_damping, kStreamed},
    SampleColumn{"eso_error_norm", "", "‖θ‖", "Lemma 2: ||theta|| of the shadow's observer error (eq. 27)", nullptr,
                 kStreamed, eso_error_norm},
    SampleColumn{"tau_gap", "deg", "|τ − τ̄|", "Lemma 3: |tau - tau_bar|", nullptr, kStreamed, tau_gap},
    SampleColumn{"tau_gap_bound", "deg", "bound (42)", "Lemma 3: the right side of eq. (42) at this sample",
                 nullptr, kStreamed, tau_gap_bound},
    SampleColumn{"xbar2_gap", "deg/s", "|x̄₂ − x̆̄₂|", "Lemma 3: |xbar2(8) - xbar2(15)|", nullptr, kStreamed,
                 xbar2_gap},
    SampleColumn{"xbar2_gap_bound", "deg/s", "c₁χψ/2", "Lemma 3: its bound c1 chi_psi / 2 (eqs. 35-36)", nullptr,
                 kStreamed, xbar2_gap_bound},
    SampleColumn{"heading_error", "deg", "ψ − ψd", "tracking error psi - x1d", nullptr, kCsvOnly, heading_error},
};

// What the receivers hold (docs/MODEL.md, section 14): in the CSV only when
// the link is not ideal (on the ideal link they repeat Q(psi), Q(r), Q(tau)).
inline constexpr std::array kLinkColumns = {
    SampleColumn{"rx_psi", "deg", "Q(ψ) held", "Q(psi) as the controller's receiver holds it", &Sample::rx_psi,
                 kCsvOnly},
    SampleColumn{"rx_r", "deg/s", "Q(r) held", "Q(r) as the controller's receiver holds it", &Sample::rx_r, kCsvOnly},
    SampleColumn{"rx_tau", "deg", "Q(τ) held", "Q(tau) as the ship's receiver holds it", &Sample::rx_tau, kCsvOnly},
};

// The streamed columns, in table order.
inline constexpr std::size_t kStreamColumnCount = [] {
  std::size_t n = 0;
  for (const SampleColumn& c : kSampleColumns) n += c.streamed ? 1 : 0;
  return n;
}();
inline constexpr std::array<SampleColumn, kStreamColumnCount> kStreamColumns = [] {
  std::array<SampleColumn, kStreamColumnCount> out{};
  std::size_t i = 0;
  for (const SampleColumn& c : kSampleColumns) {
    if (c.streamed) out[i++] = c;
  }
  return out;
}();

// The index of a streamed column by name (kStreamColumnCount if none).
constexpr std::size_t stream_column(std::string_view name) {
  std::size_t i = 0;
  while (i < kStreamColumns.size() && kStreamColumns[i].name != name) ++i;
  return i;
}

}  // namespace usv
