// The sampled-data quantized heading loop (docs/MODEL.md, "The sampled-data loop").
//
// A Simulation owns every value that changes during a run; the parameters are
// the only input. Per sample k, at t_k = k dt, step() reads in block-diagram order:
//   1. sample and quantize:   Q(psi(t_k)), Q(r(t_k))                     (eq. 3)
//   2. control:               eta1, xbar2, eta2, alpha', tau             (eqs. 13-18)
//   3. quantize the input:    u = Q(tau) (then optional rudder limits)   (eq. 3)
//      (with a link that is not ideal, section 14 of docs/MODEL.md, the
//      controller computes with what its receivers hold and the ship applies
//      the Q(tau) its receiver holds)
//   4. advance:               plant, DSC filter and ESO together by one classic RK4
//                             step with every sampled quantity held over [t_k, t_k+dt);
//                             inside the stages only omega(t) varies       (eqs. 2, 16, 17)
// The non-quantized auxiliary design (eqs. 4-12) runs beside it on the true
// states as a shadow with its own filter and ESO; it never drives the plant.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "sim/blocks.hpp"
#include "sim/link.hpp"
#include "sim/metrics.hpp"
#include "sim/params.hpp"
#include "sim/sample.hpp"

namespace usv {

enum class RunStatus { kRunning, kDiverged };

class Simulation {
 public:
  // Precondition: validate(params) is empty.
  explicit Simulation(const Params& params);

  // Advances from sample k to k+1 and computes sample k+1. Does nothing once
  // the run has diverged.
  void step();

  // Applies the parameters marked live in the table; the others are ignored
  // (they take effect when a new Simulation is made). Precondition: validated.
  void apply_live(const Params& params);

  const Sample& sample() const { return sample_; }
  const Params& params() const { return params_; }
  // Whether the link is simulated (link_active of the parameters in force).
  bool link_on() const { return link_on_; }
  Metrics metrics() const;
  RunStatus status() const { return status_; }
  const std::string& divergence_reason() const { return reason_; }
  // Number of samples a batch run of params().duration records minus one.
  long long total_steps() const { return total_steps_; }

  // The loop's whole state, exact to the bit: a restore continues the same
  // run (sim/snapshot.hpp). For this build only: restore() answers nullopt
  // for bytes that are not a snapshot of this build's layout.
  std::vector<std::uint8_t> snapshot() const;
  static std::optional<Simulation> restore(const std::vector<std::uint8_t>& bytes);

  // Beyond this magnitude any state counts as diverged.
  static constexpr double kDivergenceLimit = 1e6;

 private:
  void compute_sample();
  template <bool kLink>
  void compute_sample_with();
  void derive_constants();
  template <class Archive>
  void fields(Archive& ar);
  void start_link(std::size_t c, double q);
  double link_step(std::size_t c, double q);
  double actuate(double command, double prev) const;
  double saturate(double command) const;
  bool servo_on() const { return params_.rudder_time_constant > 0; }

  Params params_;
  NorrbinModel model_{};
  Disturbance omega_{};
  Gains gains_{};
  EsoGains eso_gains_{};
  long long total_steps_ = 0;

  // The quantized design (eqs. 13-18) and its shadow, the auxiliary design on
  // the true states (eqs. 4-12), apply the same filter and observer equations
  // to different inputs, so they are stepped side by side as the two lanes of
  // an Eigen::Array2d in simulation.cpp: lane 0 the quantized design, lane 1
  // the shadow. Each lane does exactly the arithmetic of the scalar equations.
  // Here they are kept as the same 16-byte-aligned pair of doubles, so that
  // this header needs no Eigen (and include order stops mattering).
  struct alignas(16) Lanes {
    double lane[2];
  };
  // Filter and ESO states of both designs: alpha, z1, z2, z3 = sigma_hat.
  std::array<Lanes, 4> designs_{};
  // What the designs hold over the current sample period (eqs. 16-17, 6, 11):
  // the filter input xbar2, the measured heading y and the command term b tau.
  struct DesignInputs {
    Lanes xbar2, y, b_tau;
  } held_{};
  double u_prev_ = 0;  // last applied rudder, for the rate limit
  // The link (docs/MODEL.md, section 14), simulated only when not ideal:
  // channels psi, r, tau, and the bits of one message of each.
  bool link_on_ = false;
  std::array<LinkChannel, 3> link_{};
  std::array<int, 3> link_bits_{};
  // With the link, the controller's side of the rudder: its Q(tau) after the
  // actuator's limits, for the ESO's input with eso_input = q_tau.
  double uc_ = 0, uc_prev_ = 0;
  // The rudder servo (docs/MODEL.md, section 15): its state delta and the
  // command it follows over the period; the controller's b.
  double delta_ = 0, delta_c_ = 0;
  double b_controller_ = 0;

  Sample sample_;
  MetricsAccumulator metrics_;
  RunStatus status_ = RunStatus::kRunning;
  std::string reason_;
};

// The ship alone over one sample period from t (eqs. 1-2, with the rudder
// servo of docs/MODEL.md section 15 when rudder_time_constant > 0): the
// command saturated at rudder_limit and followed by the servo; without a
// servo the command is the rudder, held. The loop steps its ship with the
// same code; this is for looking at a hull on its own (a rudder step).
struct ShipState {
  double psi = 0, r = 0, delta = 0;  // deg, deg/s, deg
};
ShipState ship_step(const Params& p, const ShipState& x, double command, double t);

// The outcome of a batch run.
struct RunResult {
  Metrics metrics;
  RunStatus status = RunStatus::kRunning;  // kRunning here means "completed"
  std::string divergence_reason;
  long long steps = 0;  // RK4 steps taken (samples seen minus one)
};

// The steps of a run of `p`: samples k = 0 .. round(duration / dt), so one
// sample more than this.
inline long long total_steps(const Params& p) { return std::llround(p.duration / p.dt); }

// Where a run stands: its metrics, status and steps so far.
inline RunResult run_result(const Simulation& sim) {
  return {sim.metrics(), sim.status(), sim.divergence_reason(), sim.sample().k};
}

// Runs samples k = 0 .. round(duration/dt), calling on_sample(const Sample&)
// for each, and stops early if the loop diverges.
template <class OnSample>
RunResult run(const Params& params, OnSample&& on_sample) {
  Simulation sim(params);
  on_sample(sim.sample());
  while (sim.sample().k < sim.total_steps() && sim.status() == RunStatus::kRunning) {
    sim.step();
    if (sim.status() == RunStatus::kRunning) on_sample(sim.sample());
  }
  return run_result(sim);
}

inline RunResult run(const Params& params) {
  return run(params, [](const Sample&) {});
}

}  // namespace usv
