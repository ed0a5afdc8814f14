#include "sim/simulation.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <sstream>

namespace usv {
namespace {

// The integrated state of the loop over one sample period.
enum Index { kPsi, kR, kAlpha, kZ1, kZ2, kZ3, kAlphaBar, kZb1, kZb2, kZb3, kN };
using LoopState = std::array<double, kN>;

// Everything sampled at t_k and held constant over [t_k, t_k + dt).
struct Held {
  double u;         // applied rudder, u = Q(tau) (eq. 2)
  double xbar2;     // filter input (15)
  double q_psi;     // ESO measurement Q(psi) (17)
  double b_tau;     // ESO command term b tau (17)
  double xbar2_bar; // shadow filter input (8)
  double psi;       // shadow ESO measurement psi (11)
  double b_tau_bar; // shadow ESO command term b tau_bar (11)
};

struct Dynamics {
  NorrbinModel model;
  Disturbance omega;
  double inv_varsigma;
  EsoGains eso;

  // d/dt of the loop state at time t with the sampled inputs held.
  LoopState operator()(double t, const LoopState& x, const Held& h) const {
    LoopState d;
    // Plant (eqs. 1-2).
    d[kPsi] = x[kR];
    d[kR] = model.f(x[kR], omega(t)) + model.b * h.u;
    // Quantized design: filter (16), ESO (17) on Q(psi).
    d[kAlpha] = filter_rate(x[kAlpha], h.xbar2, inv_varsigma);
    const EsoRates z = eso_rates(eso, x[kZ1], x[kZ2], x[kZ3], h.q_psi, h.b_tau);
    d[kZ1] = z.z1;
    d[kZ2] = z.z2;
    d[kZ3] = z.z3;
    // Auxiliary design: filter (6), ESO (11) on the true psi.
    d[kAlphaBar] = filter_rate(x[kAlphaBar], h.xbar2_bar, inv_varsigma);
    const EsoRates zb = eso_rates(eso, x[kZb1], x[kZb2], x[kZb3], h.psi, h.b_tau_bar);
    d[kZb1] = zb.z1;
    d[kZb2] = zb.z2;
    d[kZb3] = zb.z3;
    return d;
  }
};

// x + c k, elementwise.
LoopState axpy(const LoopState& x, double c, const LoopState& k) {
  LoopState y;
  for (int i = 0; i < kN; ++i) y[i] = x[i] + c * k[i];
  return y;
}

// One classic RK4 step of size h from (t, x):
//   x+ = x + h/6 (k1 + 2 k2 + 2 k3 + k4).
LoopState rk4_step(const Dynamics& f, double t, double h, const LoopState& x, const Held& held) {
  const LoopState k1 = f(t, x, held);
  const LoopState k2 = f(t + h / 2, axpy(x, h / 2, k1), held);
  const LoopState k3 = f(t + h / 2, axpy(x, h / 2, k2), held);
  const LoopState k4 = f(t + h, axpy(x, h, k3), held);
  LoopState next;
  for (int i = 0; i < kN; ++i) next[i] = x[i] + h / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
  return next;
}

std::string describe_divergence(const char* what, double value, double t) {
  std::ostringstream os;
  os << what << " reached " << value << " at t = " << t
     << " s: the loop is unstable with these settings (try a smaller dt or gentler gains).";
  return os.str();
}

}  // namespace

Simulation::Simulation(const Params& params)
    : params_(params) {
  derive_constants();
  total_steps_ = std::llround(params_.duration / params_.dt);
  Sample& s = sample_;
  s.k = 0;
  s.psi = params.psi0;
  s.r = params.r0;
  // ESO states start at zero (NOTES.md): the peaking transient is real.
  s.z1 = s.z2 = s.sigma_hat = 0;
  s.z1_bar = s.z2_bar = s.sigma_hat_bar = 0;
  // Filter initial condition alpha(0) = xbar2(0) (eqs. 6, 16).
  const Reference ref = reference(params_.scenario, 0.0);
  s.alpha = -gains_.c1 * (quantize(s.psi, params_.chi) - ref.x1d) + ref.x1d_dot;
  s.alpha_bar = -gains_.c1 * (s.psi - ref.x1d) + ref.x1d_dot;
  compute_sample();
  u_prev_ = sample_.u;
  metrics_.add(sample_, params_, model_.b);
}

void Simulation::derive_constants() {
  model_ = NorrbinModel::from(params_);
  omega_ = Disturbance::from(params_);
  gains_ = Gains::from(params_, model_.b);
  eso_gains_ = EsoGains::from(params_.epsilon);
}

void Simulation::apply_live(const Params& params) {
  for (const ParamSpec& spec : param_table()) {
    if (spec.live) spec.set(params_, spec.get(params));
  }
  derive_constants();
}

// Fills the sample's controller values from its integrated states at t_k.
void Simulation::compute_sample() {
  Sample& s = sample_;
  const Params& p = params_;
  s.t = static_cast<double>(s.k) * p.dt;
  const Reference ref = reference(p.scenario, s.t);
  s.psi_d = ref.x1d;
  s.r_d = ref.x1d_dot;

  // 1. Sample and quantize (eq. 3).
  s.q_psi = quantize(s.psi, p.chi);
  s.q_r = quantize(s.r, p.chi);

  // 2. Control on quantized states (eqs. 13-18).
  const ControlOutput c = control_law(gains_, ref, s.q_psi, s.q_r, s.alpha, s.sigma_hat);
  s.eta1 = c.eta1;
  s.xbar2 = c.xbar2;
  s.eta2 = c.eta2;
  s.alpha_dot = c.alpha_dot;
  s.tau = c.tau;

  // 3. Quantize the input (eq. 3), then the actuator's optional limits.
  s.q_tau = quantize(c.tau, p.chi);
  double u = s.q_tau;
  if (p.rudder_limit > 0) u = std::clamp(u, -p.rudder_limit, p.rudder_limit);
  if (p.rudder_rate_limit > 0 && s.k > 0) {
    const double du = p.rudder_rate_limit * p.dt;
    u = std::clamp(u, u_prev_ - du, u_prev_ + du);
  }
  s.u = u;

  // Shadow: the auxiliary design on true states (eqs. 4-12).
  const ControlOutput cb = control_law(gains_, ref, s.psi, s.r, s.alpha_bar, s.sigma_hat_bar);
  s.xbar2_bar = cb.xbar2;
  s.alpha_bar_dot = cb.alpha_dot;
  s.eta2_bar = cb.eta2;
  s.tau_bar = cb.tau;

  s.omega = omega_(s.t);
  s.f = model_.f(s.r, s.omega);
  s.f_dot = model_.f_dot(s.r, s.omega, omega_.derivative(s.t), u);
}

void Simulation::step() {
  if (status_ != RunStatus::kRunning) return;
  const Sample& s = sample_;
  const Held held{s.u,         s.xbar2, s.q_psi,
                  model_.b * (params_.eso_input == EsoInput::kQTau ? s.u : s.tau),
                  s.xbar2_bar, s.psi, model_.b * s.tau_bar};
  const LoopState x = {s.psi, s.r, s.alpha, s.z1, s.z2, s.sigma_hat,
                       s.alpha_bar, s.z1_bar, s.z2_bar, s.sigma_hat_bar};
  const Dynamics f{model_, omega_, gains_.inv_varsigma, eso_gains_};
  const LoopState next = rk4_step(f, s.t, params_.dt, x, held);

  // A run that diverges says so and keeps its last finite sample.
  const double t_next = static_cast<double>(s.k + 1) * params_.dt;
  static constexpr const char* kNames[kN] = {
      "heading psi",        "yaw rate r",       "filter state alpha", "ESO state z1",
      "ESO state z2",       "ESO estimate sigma_hat", "shadow filter state", "shadow ESO z1",
      "shadow ESO z2",      "shadow ESO sigma_hat"};
  // !(|x| <= limit) is also true for NaN and infinity; one branch for all ten.
  bool bounded = true;
  for (int i = 0; i < kN; ++i) bounded &= std::fabs(next[i]) <= kDivergenceLimit;
  if (!bounded) {
    int i = 0;
    while (std::fabs(next[i]) <= kDivergenceLimit) ++i;
    status_ = RunStatus::kDiverged;
    reason_ = describe_divergence(kNames[i], next[i], t_next);
    return;
  }
  u_prev_ = s.u;
  Sample& n = sample_;
  n.psi = next[kPsi];
  n.r = next[kR];
  n.alpha = next[kAlpha];
  n.z1 = next[kZ1];
  n.z2 = next[kZ2];
  n.sigma_hat = next[kZ3];
  n.alpha_bar = next[kAlphaBar];
  n.z1_bar = next[kZb1];
  n.z2_bar = next[kZb2];
  n.sigma_hat_bar = next[kZb3];

  // With every state bounded by kDivergenceLimit, every derived value of the
  // sample is finite too, so no non-finite number reaches a sample.
  ++sample_.k;
  compute_sample();
  metrics_.add(sample_, params_, model_.b);
}

}  // namespace usv
