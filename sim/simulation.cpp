#include "sim/simulation.hpp"

#include "sim/snapshot.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <sstream>

#include <Eigen/Core>

namespace usv {
namespace {

template <std::size_t N, class S = double>
using Vec = std::array<S, N>;

using Pair = Eigen::Array2d;  // lane 0: quantized design, lane 1: shadow

// Simulation's Lanes hold a Pair's two doubles, 16-byte aligned: loading and
// storing them is one aligned vector move each way.
template <class Lanes>
Pair load(const Lanes& s) {
  return Eigen::Map<const Pair, Eigen::Aligned16>(s.lane);
}
template <class Lanes>
void store(Lanes& s, const Pair& v) {
  Eigen::Map<Pair, Eigen::Aligned16>(s.lane) = v;
}

// x + c k, elementwise.
template <std::size_t N, class S>
Vec<N, S> axpy(const Vec<N, S>& x, double c, const Vec<N, S>& k) {
  Vec<N, S> y;
  for (std::size_t i = 0; i < N; ++i) y[i] = x[i] + c * k[i];
  return y;
}

// The step size h with the fractions RK4 uses, computed once per run.
struct StepSize {
  double h, half, sixth;
  explicit StepSize(double dt) : h(dt), half(dt / 2), sixth(dt / 6) {}
};

// One classic RK4 step of size h from (t, x) for x' = f(t, x):
//   x+ = x + h/6 (k1 + 2 k2 + 2 k3 + k4).
// Over one sample period the plant, the filters and the observers are
// decoupled (everything they exchange is held), so stepping each block with
// its own RK4 gives bit for bit the joint RK4 step of docs/MODEL.md, with small
// states that stay in registers.
template <std::size_t N, class S, class F>
[[gnu::always_inline]] inline Vec<N, S> rk4_step(const F& f, double t, const StepSize& h, const Vec<N, S>& x) {
  const Vec<N, S> k1 = f(t, x);
  const Vec<N, S> k2 = f(t + h.half, axpy(x, h.half, k1));
  const Vec<N, S> k3 = f(t + h.half, axpy(x, h.half, k2));
  const Vec<N, S> k4 = f(t + h.h, axpy(x, h.h, k3));
  Vec<N, S> next;
  for (std::size_t i = 0; i < N; ++i) next[i] = x[i] + h.sixth * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
  return next;
}

// Plant (eqs. 1-2) with the rudder u held: x = (psi, r).
[[gnu::always_inline]] inline Vec<2> advance_plant(const NorrbinModel& m, const Disturbance& omega, double u, double t,
                     const StepSize& h, const Vec<2>& x) {
  return rk4_step(
      [&](double ts, const Vec<2>& v) { return Vec<2>{v[1], m.f(v[1], omega(ts)) + m.b * u}; }, t,
      h, x);
}

// Plant with a rudder servo (docs/MODEL.md, section 15; MSS's model): x =
// (psi, r, delta), the command delta_c (already saturated) held:
//   delta' = (delta_c - delta) / T_delta, held to +-rate (rate 0: no limit),
// and the ship's r' = f + b delta, in one RK4 step.
Vec<3> advance_plant_servo(const NorrbinModel& m, const Disturbance& omega, double delta_c, double inv_t_delta,
                           double rate, double t, const StepSize& h, const Vec<3>& x) {
  return rk4_step(
      [&](double ts, const Vec<3>& v) {
        double d = (delta_c - v[2]) * inv_t_delta;
        if (rate > 0) d = std::clamp(d, -rate, rate);
        return Vec<3>{v[1], m.f(v[1], omega(ts)) + m.b * v[2], d};
      },
      t, h, x);
}

// DSC filter (eqs. 6/16) and ESO (eqs. 11/17) of both designs, with their
// inputs held: xbar2, the measured heading y and the command term b_tau.
// x = (alpha, z1, z2, z3 = sigma_hat).
Vec<4, Pair> advance_designs(double inv_varsigma, const EsoGains& l, const Pair& xbar2,
                             const Pair& y, const Pair& b_tau, const StepSize& h,
                             const Vec<4, Pair>& x) {
  return rk4_step(
      [&](double, const Vec<4, Pair>& v) {
        const EsoRates<Pair> d = eso_rates(l, v[1], v[2], v[3], y, b_tau);
        return Vec<4, Pair>{filter_rate(v[0], xbar2, inv_varsigma), d.z1, d.z2, d.z3};
      },
      0.0, h, x);
}

std::string describe_divergence(const char* what, double value, double t) {
  std::ostringstream os;
  os << what << " reached " << value << " at t = " << t
     << " s: the loop is unstable with these settings (try a smaller dt or gentler gains).";
  return os.str();
}

// The command saturated at the rudder's limit (0: none), sections 8 and 15.
double saturated(const Params& p, double command) {
  return p.rudder_limit > 0 ? std::clamp(command, -p.rudder_limit, p.rudder_limit) : command;
}

}  // namespace

ShipState ship_step(const Params& p, const ShipState& x, double command, double t) {
  const NorrbinModel m = NorrbinModel::from(p);
  const Disturbance omega = Disturbance::from(p);
  const StepSize h(p.dt);
  if (p.rudder_time_constant > 0) {
    const Vec<3> y = advance_plant_servo(m, omega, saturated(p, command), 1.0 / p.rudder_time_constant,
                                         p.rudder_rate_limit, t, h, {x.psi, x.r, x.delta});
    return {y[0], y[1], y[2]};
  }
  const Vec<2> y = advance_plant(m, omega, command, t, h, {x.psi, x.r});
  return {y[0], y[1], command};
}

Simulation::Simulation(const Params& params)
    : params_(params), metrics_(params.dt) {
  link_on_ = link_active(params_);
  derive_constants();
  total_steps_ = usv::total_steps(params_);
  sample_.k = 0;
  sample_.psi = params.psi0;
  sample_.r = params.r0;
  // ESO states start at zero (docs/MODEL.md): the peaking transient is real.
  for (std::size_t i = 1; i < 4; ++i) store(designs_[i], Pair::Zero());
  // Filter initial condition alpha(0) = xbar2(0) (eqs. 6, 16).
  const Reference ref = reference(params_, 0.0);
  store(designs_[0], -gains_.c1 * (Pair(quantize(sample_.psi, params_.chi_psi), sample_.psi) - ref.x1d) +
                         ref.x1d_dot);
  compute_sample();
  u_prev_ = sample_.u;
  uc_prev_ = uc_;
  metrics_.add(sample_, params_, model_.b);
}

void Simulation::derive_constants() {
  model_ = NorrbinModel::from(params_);
  omega_ = Disturbance::from(params_);
  // The controller's b (eqs. 17-18): its belief, or the ship's own.
  b_controller_ = params_.b_controller > 0 ? params_.b_controller : model_.b;
  gains_ = Gains::from(params_, b_controller_);
  eso_gains_ = EsoGains::from(params_.epsilon);
  link_bits_ = {fixed_bits(params_.chi_psi, kSpanPsi), fixed_bits(params_.chi_r, kSpanR),
                fixed_bits(params_.chi_tau, kSpanTau)};
}

// Every field of the loop, in one order, for snapshot() and restore().
template <class Archive>
void Simulation::fields(Archive& ar) {
  ar.raw(params_), ar.raw(model_), ar.raw(omega_), ar.raw(gains_), ar.raw(eso_gains_), ar.raw(total_steps_);
  ar.raw(designs_), ar.raw(held_), ar.raw(u_prev_), ar.raw(link_on_);
  for (LinkChannel& c : link_) c.fields(ar);
  ar.raw(link_bits_), ar.raw(uc_), ar.raw(uc_prev_), ar.raw(delta_), ar.raw(delta_c_), ar.raw(b_controller_);
  ar.raw(sample_);
  metrics_.fields(ar);
  ar.raw(status_);
  ar.str(reason_);
}

namespace {
// What a snapshot's bytes start with: a tag, a version and the sizes of the
// records it copies whole, so that another build's bytes are refused.
// Version 2: a link's messages on their way are kept in order of arrival
// (version 1 kept them in send order, taken ones marked).
struct SnapshotHeader {
  char tag[8] = {'U', 'S', 'V', 'S', 'N', 'A', 'P', '2'};
  std::uint32_t sizes[5] = {sizeof(Params), sizeof(Sample), sizeof(Metrics), sizeof(LinkStats), sizeof(double)};
};
}  // namespace

std::vector<std::uint8_t> Simulation::snapshot() const {
  SnapshotWriter w;
  SnapshotHeader h;
  w.raw(h);
  const_cast<Simulation*>(this)->fields(w);  // fields() only reads in a writer
  return w.take();
}

std::optional<Simulation> Simulation::restore(const std::vector<std::uint8_t>& bytes) {
  SnapshotReader r(bytes);
  SnapshotHeader h, expect;
  r.raw(h);
  if (!r.ok() || std::memcmp(&h, &expect, sizeof h) != 0) return std::nullopt;
  Simulation sim{Params{}};
  sim.fields(r);
  if (!r.done()) return std::nullopt;
  return sim;
}

Metrics Simulation::metrics() const {
  Metrics m = metrics_.result();
  if (link_on_) {
    m.link = true;
    for (std::size_t c = 0; c < 3; ++c) m.link_channels[c] = link_[c].stats();
  }
  return m;
}

// Channel c's link starts at this sample with the sender's value q
// (section 14, rule 1), its generator seeded with link_seed + c.
void Simulation::start_link(std::size_t c, double q) {
  const auto seed = static_cast<std::uint64_t>(params_.link_seed) + c;
  link_[c] = LinkChannel(link_settings(params_, static_cast<LinkChannelId>(c)), seed, q, link_bits_[c]);
}

// The value channel c's receiver holds at this sample, given the sender's q
// (section 14): the first sample starts the channel.
// Inline: with c a constant, each channel's fields are at fixed offsets.
[[gnu::always_inline]] inline double Simulation::link_step(std::size_t c, double q) {
  if (sample_.k == 0) {
    start_link(c, q);
    return q;
  }
  return link_[c].step(sample_.k, q, link_bits_[c], params_.dt);
}

double Simulation::saturate(double command) const { return saturated(params_, command); }

// The actuator's optional limits on a command (section 8), from the last
// rudder `prev`.
double Simulation::actuate(double command, double prev) const {
  const Params& p = params_;
  double u = saturated(p, command);
  if (p.rudder_rate_limit > 0 && sample_.k > 0) {
    const double du = p.rudder_rate_limit * p.dt;
    u = std::clamp(u, prev - du, prev + du);
  }
  return u;
}

void Simulation::apply_live(const Params& params) {
  const bool servo_before = servo_on();
  // Rows that set others (chi, ship) first, then the rest take their own
  // values; a key that takes effect on reset keeps the value this run
  // started with, even when a live row (ship) sets it.
  const Params before = params_;
  for (int pass = 0; pass < 2; ++pass) {
    for (const ParamSpec& spec : param_table()) {
      if (spec.live && (spec.sets.empty() ? 1 : 0) == pass) spec.set(params_, spec.get(params));
    }
  }
  for (const ParamSpec& spec : param_table()) {
    if (!spec.live) spec.set(params_, spec.get(before));
  }
  derive_constants();
  // A servo switched on live starts from the rudder applied now, toward the
  // command of this sample; on, it follows a new limit from the next period.
  if (servo_on()) {
    if (!servo_before) delta_ = sample_.u;
    delta_c_ = saturate(sample_.rx_tau);
  }
  // The link (section 14): a channel keeps what is on its way under its new
  // settings; a link switched on starts at the current sample, its receivers
  // holding what the senders hold; switched off, the receivers hold the
  // senders' values again.
  const bool on = link_active(params_);
  if (on) {
    const double q[] = {sample_.q_psi, sample_.q_r, sample_.q_tau};
    for (std::size_t c = 0; c < 3; ++c) {
      if (link_on_) {
        link_[c].set_settings(link_settings(params_, static_cast<LinkChannelId>(c)));
      } else {
        start_link(c, q[c]);
      }
    }
  }
  link_on_ = on;
}

// Fills the sample's controller values from its integrated states at t_k:
// one instantiation with the link and one without, so that the ideal link
// runs none of the link's code (and keeps its registers).
void Simulation::compute_sample() {
  if (link_on_) {
    compute_sample_with<true>();
  } else {
    compute_sample_with<false>();
  }
}

template <bool kLink>
void Simulation::compute_sample_with() {
  Sample& s = sample_;
  const Params& p = params_;
  s.t = static_cast<double>(s.k) * p.dt;
  const Reference ref = reference(p, s.t);
  s.psi_d = ref.x1d;
  s.r_d = ref.x1d_dot;
  const Pair alpha = load(designs_[0]);
  const Pair z1 = load(designs_[1]);
  const Pair z2 = load(designs_[2]);
  const Pair sigma_hat = load(designs_[3]);
  s.alpha = alpha[0];
  s.z1 = z1[0];
  s.z2 = z2[0];
  s.sigma_hat = sigma_hat[0];
  s.alpha_bar = alpha[1];
  s.z1_bar = z1[1];
  s.z2_bar = z2[1];
  s.sigma_hat_bar = sigma_hat[1];

  // 1. Sample and quantize (eq. 3); what the controller's receivers hold
  //    (section 14; the quantized values themselves on the ideal link).
  s.q_psi = quantize(s.psi, p.chi_psi);
  s.q_r = quantize(s.r, p.chi_r);
  s.rx_psi = kLink ? link_step(0, s.q_psi) : s.q_psi;
  s.rx_r = kLink ? link_step(1, s.q_r) : s.q_r;

  // 2. Control (eqs. 13-18) on the quantized states, and beside it the
  //    auxiliary design (eqs. 4-12) on the true states.
  const Pair psi_m(s.rx_psi, s.psi);
  const ControlOutput<Pair> c = control_law(gains_, ref, psi_m, Pair(s.rx_r, s.r), alpha, sigma_hat);
  s.eta1 = c.eta1[0];
  s.xbar2 = c.xbar2[0];
  s.eta2 = c.eta2[0];
  s.alpha_dot = c.alpha_dot[0];
  s.tau = c.tau[0];
  s.xbar2_bar = c.xbar2[1];
  s.alpha_bar_dot = c.alpha_dot[1];
  s.eta2_bar = c.eta2[1];
  s.tau_bar = c.tau[1];
  // The three terms of eq. (18), each divided by b: they sum to tau to rounding.
  s.tau_observer = -sigma_hat[0] * gains_.inv_b;
  s.tau_filter = c.alpha_dot[0] * gains_.inv_b;
  s.tau_damping = -gains_.c2 * c.eta2[0] * gains_.inv_b;

  // 3. Quantize the input (eq. 3); the ship's receiver (section 14), then
  //    the actuator's optional limits (section 8).
  s.q_tau = quantize(s.tau, p.chi_tau);
  s.rx_tau = kLink ? link_step(2, s.q_tau) : s.q_tau;
  if (servo_on()) {
    // The servo (section 15): the command saturated, the rudder its state.
    delta_c_ = saturate(s.rx_tau);
    s.u = delta_;
  } else {
    s.u = actuate(s.rx_tau, u_prev_);
  }
  // The observer's input stays the controller's side: with a link, its own
  // Q(tau) through the same limits (on the ideal link that is u).
  uc_ = !kLink ? s.u : servo_on() ? saturate(s.q_tau) : actuate(s.q_tau, uc_prev_);

  // Held over the period: the ESO is fed b tau (or b Q(tau), option
  // eso_input), its shadow b tau_bar (eqs. 17, 11).
  store(held_.xbar2, c.xbar2);
  store(held_.y, psi_m);
  store(held_.b_tau, b_controller_ * Pair(p.eso_input == EsoInput::kQTau ? uc_ : s.tau, s.tau_bar));

  s.omega = omega_(s.t);
  s.f = model_.f(s.r, s.omega);
  s.f_dot = model_.f_dot(s.r, s.omega, omega_.derivative(s.t), s.u);
}

void Simulation::step() {
  if (status_ != RunStatus::kRunning) return;
  const Sample& s = sample_;
  const StepSize h(params_.dt);
  // 4. Advance every block over [t_k, t_k + h) with the sampled values held.
  Vec<2> plant;
  double delta = 0;
  if (servo_on()) {
    const Vec<3> x = advance_plant_servo(model_, omega_, delta_c_, 1.0 / params_.rudder_time_constant,
                                         params_.rudder_rate_limit, s.t, h, {s.psi, s.r, delta_});
    plant = {x[0], x[1]};
    delta = x[2];
  } else {
    plant = advance_plant(model_, omega_, s.u, s.t, h, {s.psi, s.r});
  }
  const Vec<4, Pair> d =
      advance_designs(gains_.inv_varsigma, eso_gains_, load(held_.xbar2), load(held_.y), load(held_.b_tau), h,
                      {load(designs_[0]), load(designs_[1]), load(designs_[2]), load(designs_[3])});

  // A run that diverges says so and keeps its last finite sample.
  // !(|x| <= limit) is also true for NaN and infinity. The sum of magnitudes
  // bounds each one and is NaN or infinite when any state is, so only a sum
  // over the limit needs the state-by-state check.
  auto ok = [](double v) { return std::fabs(v) <= kDivergenceLimit; };
  const Pair lanes = d[0].abs() + d[1].abs() + d[2].abs() + d[3].abs();
  if (!ok(std::fabs(plant[0]) + std::fabs(plant[1]) + lanes[0] + lanes[1] + std::fabs(delta))) {
    const std::pair<const char*, double> states[] = {
        {"heading psi", plant[0]},           {"yaw rate r", plant[1]},           {"rudder angle delta", delta},
        {"filter state alpha", d[0][0]},     {"ESO state z1", d[1][0]},
        {"ESO state z2", d[2][0]},           {"ESO estimate sigma_hat", d[3][0]},
        {"shadow filter state", d[0][1]},    {"shadow ESO z1", d[1][1]},
        {"shadow ESO z2", d[2][1]},          {"shadow ESO sigma_hat", d[3][1]}};
    for (const auto& [name, value] : states) {
      if (ok(value)) continue;
      status_ = RunStatus::kDiverged;
      reason_ = describe_divergence(name, value, static_cast<double>(s.k + 1) * h.h);
      return;
    }
  }
  u_prev_ = s.u;
  uc_prev_ = uc_;
  delta_ = delta;
  sample_.psi = plant[0];
  sample_.r = plant[1];
  for (std::size_t i = 0; i < 4; ++i) store(designs_[i], d[i]);

  // With every state bounded by kDivergenceLimit, every derived value of the
  // sample is finite too, so no non-finite number reaches a sample.
  ++sample_.k;
  compute_sample();
  metrics_.add(sample_, params_, model_.b);
}

}  // namespace usv
