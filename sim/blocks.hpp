// The blocks of the quantized heading loop, each written like its equation.
// Equation numbers are the paper's, as docs/MODEL.md states each of them.
// Units: psi in deg, r in deg/s, rudder in deg, t in s.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>

#include "sim/params.hpp"

namespace usv {

// Uniform mid-tread quantizer (eq. 3): Q(s) = chi * floor(s/chi + 1/2), the
// nearest level with ties going up, so |s - Q(s)| <= chi/2. chi = 0 is the
// identity (no quantization).
inline double quantize(double s, double chi) {
  return chi > 0.0 ? chi * std::floor(s / chi + 0.5) : s;
}

// Norrbin yaw model (eqs. 1-2):
//   psi' = r
//   r'   = a1 r + a2 r^3 + omega(t) + b u,   a1 = -1/T, a2 = -a/T, b = K/T.
struct NorrbinModel {
  double a1;
  double a2;
  double b;

  static NorrbinModel from(const Params& p) { return {-1.0 / p.T, -p.a / p.T, p.K / p.T}; }

  // f(x, t) = a1 r + a2 r^3 + omega, the "unknown" part of eq. (2).
  double f(double r, double omega) const { return a1 * r + a2 * r * r * r + omega; }
  // df/dt along the trajectory, given r' = f + b u (for Hypothesis 3's f*).
  double f_dot(double r, double omega, double omega_dot, double u) const {
    return (a1 + 3.0 * a2 * r * r) * (f(r, omega) + b * u) + omega_dot;
  }
};

// Disturbance omega(t) = bias + amp sin(2 pi t / period) (the paper leaves it
// unspecified; docs/MODEL.md: zero by default).
struct Disturbance {
  double bias;
  double amp;
  double period_s;

  static Disturbance from(const Params& p) { return {p.omega_bias, p.omega_amp, p.omega_period}; }

  double operator()(double t) const {
    // amp * sin(...) is exactly 0 when amp is 0: skipping sin() changes no bit.
    return amp == 0.0 ? bias : bias + amp * std::sin(kTwoPi * t / period_s);
  }
  double derivative(double t) const {
    return amp == 0.0 ? 0.0 : amp * (kTwoPi / period_s) * std::cos(kTwoPi * t / period_s);
  }

  static constexpr double kTwoPi = 6.283185307179586476925286766559;
};

// Desired heading x1d and its analytic derivatives (section 3).
struct Reference {
  double x1d;
  double x1d_dot;   // x2d, the desired yaw rate
  double x1d_ddot;
};

inline Reference reference(Scenario s, double t) {
  switch (s) {
    case Scenario::kPaper2: {
      // x1d = sin(t/10) + cos(t/5)
      const double s10 = std::sin(t / 10.0), c10 = std::cos(t / 10.0);
      const double s5 = std::sin(t / 5.0), c5 = std::cos(t / 5.0);
      return {s10 + c5, c10 / 10.0 - s5 / 5.0, -s10 / 100.0 - c5 / 25.0};
    }
    case Scenario::kPaper1:
    default: {
      // x1d = 5 sin(t/10)
      const double s10 = std::sin(t / 10.0), c10 = std::cos(t / 10.0);
      return {5.0 * s10, 0.5 * c10, -0.05 * s10};
    }
  }
}

// The desired heading of a run: the paper's two, or (beyond the paper,
// docs/MODEL.md section 15) a smooth course change of A = course_change deg
// with time constant tc = course_time:
//   x1d = A (1 - (1 + t/tc) e^(-t/tc)),  x1d' = A t/tc^2 e^(-t/tc),
//   x1d'' = A (1 - t/tc)/tc^2 e^(-t/tc).
inline Reference reference(const Params& p, double t) {
  if (p.scenario != Scenario::kCourseChange) return reference(p.scenario, t);
  const double A = p.course_change, tc = p.course_time, x = t / tc, e = std::exp(-x);
  return {A * (1.0 - (1.0 + x) * e), A * x / tc * e, A * (1.0 - x) / (tc * tc) * e};
}

// Gains of the control law, with the divisions of eqs. (9)/(16) and (12)/(18)
// mapped once to reciprocals.
struct Gains {
  double c1;
  double c2;
  double inv_varsigma;  // 1/varsigma
  double inv_b;         // 1/b

  static Gains from(const Params& p, double b) { return {p.c1, p.c2, 1.0 / p.varsigma, 1.0 / b}; }
};

// What the backstepping/DSC law computes at one sample from a heading and a
// yaw rate (quantized ones, eqs. 13-18, or true ones, eqs. 4-12). T is double,
// or an Eigen array whose lanes are designs evaluated side by side.
template <class T>
struct ControlOutput {
  T eta1;       // (13) / (4):  eta1 = psi_m - x1d
  T xbar2;      // (15) / (8):  xbar2 = -c1 eta1 + x1d'
  T eta2;       // (14) / (5):  eta2 = r_m - alpha
  T alpha_dot;  // (16) / (9):  alpha' = (xbar2 - alpha) / varsigma
  T tau;        // (18) / (12): tau = (-sigma_hat + alpha' - c2 eta2) / b
};

template <class T>
inline ControlOutput<T> control_law(const Gains& g, const Reference& ref, const T& psi_m, const T& r_m,
                             const T& alpha, const T& sigma_hat) {
  ControlOutput<T> o;
  o.eta1 = psi_m - ref.x1d;
  o.xbar2 = -g.c1 * o.eta1 + ref.x1d_dot;
  o.eta2 = r_m - alpha;
  o.alpha_dot = (o.xbar2 - alpha) * g.inv_varsigma;
  o.tau = (-sigma_hat + o.alpha_dot - g.c2 * o.eta2) * g.inv_b;
  return o;
}

// Extended state observer (eq. 17, and eq. 11 on true states), y the measured
// heading, b_tau the command term, e = y - z1:
//   z1' = z2 + 3 e / eps
//   z2' = z3 + b tau + 3 e / eps^2
//   z3' = e / eps^3              (z3 = sigma_hat, the estimate of f)
// The observer gains 3/eps, 3/eps^2, 1/eps^3 are computed once.
struct EsoGains {
  double l1;
  double l2;
  double l3;

  static EsoGains from(double eps) { return {3.0 / eps, 3.0 / (eps * eps), 1.0 / (eps * eps * eps)}; }
};

template <class T>
struct EsoRates {
  T z1;
  T z2;
  T z3;
};

template <class T>
EsoRates<T> eso_rates(const EsoGains& l, const T& z1, const T& z2, const T& z3, const T& y,
                      const T& b_tau) {
  const T e = y - z1;
  return {z2 + l.l1 * e, z3 + b_tau + l.l2 * e, l.l3 * e};
}

// First-order DSC filter (eqs. 6/16, rate form 9): varsigma alpha' + alpha = xbar2.
template <class T>
T filter_rate(const T& alpha, const T& xbar2, double inv_varsigma) {
  return (xbar2 - alpha) * inv_varsigma;
}

// Send-on-delta execution counter (section 3): the first value initialises the
// last sent value uncounted; afterwards a value at least `delta` away from the
// last sent one counts one execution and becomes the last sent value. A move
// of exactly delta counts: the difference of two quantized values carries
// rounding (0.03 - 0.02 = 0.009999999999999998), so the comparison allows four
// units in the last place of the largest magnitude involved.
class SendOnDelta {
 public:
  void update(double v, double delta) {
    if (!started_) {
      started_ = true;
      sent_ = v;
    } else if (const double d = std::fabs(v - sent_);
               d >= delta || (d >= 0.5 * delta && d >= delta - 4 * kUlp * std::max({std::fabs(v), std::fabs(sent_), delta}))) {
      ++count_;
      sent_ = v;
    }
  }
  long long count() const { return count_; }

 private:
  static constexpr double kUlp = std::numeric_limits<double>::epsilon();
  bool started_ = false;
  double sent_ = 0.0;
  long long count_ = 0;
};

}  // namespace usv
