#include "sim/simulation.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <sstream>

namespace usv {
namespace {

template <std::size_t N>
using Vec = std::array<double, N>;

// x + c k, elementwise.
template <std::size_t N>
Vec<N> axpy(const Vec<N>& x, double c, const Vec<N>& k) {
  Vec<N> y;
  for (std::size_t i = 0; i < N; ++i) y[i] = x[i] + c * k[i];
  return y;
}

// One classic RK4 step of size h from (t, x) for x' = f(t, x):
//   x+ = x + h/6 (k1 + 2 k2 + 2 k3 + k4).
// Over one sample period the plant, the filters and the observers are
// decoupled (everything they exchange is held), so stepping each block with
// its own RK4 gives bit for bit the joint RK4 step of NOTES.md, with small
// states that stay in registers.
template <std::size_t N, class F>
Vec<N> rk4_step(const F& f, double t, double h, const Vec<N>& x) {
  const Vec<N> k1 = f(t, x);
  const Vec<N> k2 = f(t + h / 2, axpy(x, h / 2, k1));
  const Vec<N> k3 = f(t + h / 2, axpy(x, h / 2, k2));
  const Vec<N> k4 = f(t + h, axpy(x, h, k3));
  Vec<N> next;
  for (std::size_t i = 0; i < N; ++i) next[i] = x[i] + h / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
  return next;
}

// Plant (eqs. 1-2) with the rudder u held: x = (psi, r).
Vec<2> advance_plant(const NorrbinModel& m, const Disturbance& omega, double u, double t, double h,
                     const Vec<2>& x) {
  return rk4_step(
      [&](double ts, const Vec<2>& v) { return Vec<2>{v[1], m.f(v[1], omega(ts)) + m.b * u}; }, t,
      h, x);
}

// DSC filter (eqs. 6/16) with its input xbar2 held.
double advance_filter(double inv_varsigma, double xbar2, double h, double alpha) {
  return rk4_step([&](double, const Vec<1>& a) { return Vec<1>{filter_rate(a[0], xbar2, inv_varsigma)}; },
                  0.0, h, Vec<1>{alpha})[0];
}

// ESO (eqs. 11/17) with its measurement y and command term b_tau held.
Vec<3> advance_eso(const EsoGains& l, double y, double b_tau, double h, const Vec<3>& z) {
  return rk4_step(
      [&](double, const Vec<3>& v) {
        const EsoRates d = eso_rates(l, v[0], v[1], v[2], y, b_tau);
        return Vec<3>{d.z1, d.z2, d.z3};
      },
      0.0, h, z);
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
  const double h = params_.dt;
  // 4. Advance every block over [t_k, t_k + h) with the sampled values held.
  const Vec<2> plant = advance_plant(model_, omega_, s.u, s.t, h, {s.psi, s.r});
  const double alpha = advance_filter(gains_.inv_varsigma, s.xbar2, h, s.alpha);
  const double b_tau = model_.b * (params_.eso_input == EsoInput::kQTau ? s.u : s.tau);
  const Vec<3> z = advance_eso(eso_gains_, s.q_psi, b_tau, h, {s.z1, s.z2, s.sigma_hat});
  // The auxiliary design on the true states, eqs. (6) and (11).
  const double alpha_bar = advance_filter(gains_.inv_varsigma, s.xbar2_bar, h, s.alpha_bar);
  const Vec<3> zb = advance_eso(eso_gains_, s.psi, model_.b * s.tau_bar, h,
                                {s.z1_bar, s.z2_bar, s.sigma_hat_bar});

  // A run that diverges says so and keeps its last finite sample.
  // !(|x| <= limit) is also true for NaN and infinity.
  auto ok = [](double v) { return std::fabs(v) <= kDivergenceLimit; };
  if (!(ok(plant[0]) & ok(plant[1]) & ok(alpha) & ok(z[0]) & ok(z[1]) & ok(z[2]) &
        ok(alpha_bar) & ok(zb[0]) & ok(zb[1]) & ok(zb[2]))) {
    const std::pair<const char*, double> states[] = {
        {"heading psi", plant[0]},          {"yaw rate r", plant[1]},
        {"filter state alpha", alpha},      {"ESO state z1", z[0]},
        {"ESO state z2", z[1]},             {"ESO estimate sigma_hat", z[2]},
        {"shadow filter state", alpha_bar}, {"shadow ESO z1", zb[0]},
        {"shadow ESO z2", zb[1]},           {"shadow ESO sigma_hat", zb[2]}};
    for (const auto& [name, value] : states) {
      if (ok(value)) continue;
      status_ = RunStatus::kDiverged;
      reason_ = describe_divergence(name, value, static_cast<double>(s.k + 1) * h);
      return;
    }
  }
  u_prev_ = s.u;
  Sample& n = sample_;
  n.psi = plant[0];
  n.r = plant[1];
  n.alpha = alpha;
  n.z1 = z[0];
  n.z2 = z[1];
  n.sigma_hat = z[2];
  n.alpha_bar = alpha_bar;
  n.z1_bar = zb[0];
  n.z2_bar = zb[1];
  n.sigma_hat_bar = zb[2];

  // With every state bounded by kDivergenceLimit, every derived value of the
  // sample is finite too, so no non-finite number reaches a sample.
  ++sample_.k;
  compute_sample();
  metrics_.add(sample_, params_, model_.b);
}

}  // namespace usv
