// Parameters of one simulation run, and the one table that describes them.
//
// The table (param_table()) is the only list of parameters in the project: the
// CLI flags, the JSON API, GET /api/schema and the web sliders are all built
// from it, and validate() is the only place that judges values.
#pragma once

#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace usv {

// Desired-heading signal of the paper's section 3.
enum class Scenario {
  kPaper1,  // x1d = 5 sin(t/10)
  kPaper2,  // x1d = sin(t/10) + cos(t/5)
  kCourseChange,  // beyond the paper: a smooth course change of course_change deg (docs/MODEL.md, section 15)
};

// The ship (docs/MODEL.md, section 15): the paper's, or a Norrbin model of a
// real hull from Fossen's MSS (Van Amerongen 1982). A choice sets the ship's
// keys, its actuator, a manoeuvre that suits it and gains for it.
enum class Ship {
  kPaper,
  kFrigate6,    // frigate, 100 m, at 6 m/s
  kFrigate9,    // ... at 9 m/s
  kFrigate12,   // ... at 12 m/s
  kZeefakkel4,  // Zeefakkel, 45 m, at 4 m/s
};

// Which rudder command feeds the ESO's b*tau term (eq. 17).
enum class EsoInput {
  kTau,   // b*tau, as printed in eq. (17) (default)
  kQTau,  // b*Q(tau), the command actually applied
};

struct Params {
  Scenario scenario = Scenario::kPaper1;
  // Quantization steps (eq. 3); 0 = none. `chi` is the step last set for all
  // three channels at once; the quantizers use the per-channel steps.
  double chi = 0.002;
  double chi_psi = 0.002;  // step of Q(psi)
  double chi_r = 0.002;    // step of Q(r)
  double chi_tau = 0.002;  // step of Q(tau)
  double c1 = 1.5;         // heading-error gain (eq. 15)
  double c2 = 2.0;         // yaw-rate-error gain (eq. 18)
  double varsigma = 0.01;  // DSC filter time constant, s (eq. 16)
  double epsilon = 0.01;   // ESO bandwidth parameter, s (eq. 17)
  double K = 0.71;         // Norrbin gain, 1/s (eqs. 1-2)
  double T = 0.32;         // Norrbin time constant, s (eqs. 1-2)
  double a = 0.001;        // Norrbin nonlinearity coefficient (eqs. 1-2)
  double psi0 = 5.0;       // initial heading, deg
  double r0 = 2.0;         // initial yaw rate, deg/s
  double dt = 0.001;       // sample period h of the sampled-data loop, s
  double duration = 100.0; // batch run length, s
  double omega_bias = 0.0;     // disturbance omega(t) = bias + amp sin(2 pi t / period)
  double omega_amp = 0.0;
  double omega_period = 10.0;  // s
  double exec_delta = 0.01;    // send-on-delta threshold of the execution count
  double settle_time = 10.0;   // tracking-error metrics use samples with t >= this, s
  double rudder_limit = 0.0;       // |u| <= this, deg; 0 = off
  double rudder_rate_limit = 0.0;  // |du/dt| <= this, deg/s; 0 = off
  EsoInput eso_input = EsoInput::kTau;
  // The link of each channel (docs/MODEL.md, section 14; beyond the paper):
  // Q(psi) and Q(r) from the ship to the controller, Q(tau) back. The
  // all-channel key (delay, ...) is the value last set for all three at
  // once, like chi; the link uses the per-channel values. All 0: the ideal
  // link of the paper.
  double delay = 0, delay_psi = 0, delay_r = 0, delay_tau = 0;     // whole samples
  double jitter = 0, jitter_psi = 0, jitter_r = 0, jitter_tau = 0;  // whole samples
  double loss = 0, loss_psi = 0, loss_r = 0, loss_tau = 0;          // probability a message is lost
  double burst = 0, burst_psi = 0, burst_r = 0, burst_tau = 0;      // mean loss-burst length; <= 1: independent
  double budget = 0, budget_psi = 0, budget_r = 0, budget_tau = 0;  // bit/s; 0 = unlimited
  double link_seed = 0;  // seeds the three channels' generators (whole number)
  // The ship beyond the paper (docs/MODEL.md, section 15).
  Ship ship = Ship::kPaper;
  double rudder_time_constant = 0;  // s; > 0: a rudder servo (MSS), 0: none
  double b_controller = 0;          // the controller's belief of b = K/T, 1/s^2; 0: the ship's own
  double course_change = 20;        // deg, scenario course-change
  double course_time = 10;          // s, its time constant

  bool operator==(const Params&) const = default;
};

enum class ParamType { kReal, kChoice };

// One row of the parameter table. Choice parameters are read and written as
// the index into `choices`.
struct ParamSpec {
  std::string_view key;
  std::string_view unit;
  std::string_view description;
  ParamType type;
  double min;
  double max;
  double step;
  double default_value;
  bool live;  // true: applied between two steps; false: takes effect on reset
  std::span<const std::string_view> choices;
  // Keys this row also sets (chi sets chi_psi, chi_r, chi_tau). In one
  // request or command line such a row is applied first, so that the keys it
  // sets win when they are given too.
  std::span<const std::string_view> sets;
  double (*get)(const Params&);
  void (*set)(Params&, double);
};

// The table, in display order.
std::span<const ParamSpec> param_table();

// A key beyond the paper (the link of docs/MODEL.md section 14, the ships
// of section 15). A parameter object leaves such a key out while it is at
// its default, so that the paper's runs write what they wrote before.
bool beyond_the_paper(std::string_view key);
// A key of the link (section 14): delay, jitter, loss, burst, budget (for
// all channels or one) and link_seed.
bool is_link_key(std::string_view key);

// The row for `key`, or nullptr.
const ParamSpec* find_param(std::string_view key);

// One parameter's value, a choice as its index (as ParamSpec::get gives it).
struct ParamValue {
  const ParamSpec* spec;
  double value;
  bool operator==(const ParamValue&) const = default;
};

// `p` with `values` applied in apply_pass() order: rows that set other keys
// (chi) first, so that a per-channel value given beside chi wins.
Params with_values(const Params& p, std::span<const ParamValue> values);

// The pass in which a key is applied within one request or command line:
// 0 for rows that set other keys (chi), 1 for the rest, so that a
// per-channel key given beside chi wins for its channel.
int apply_pass(std::string_view key);

struct ParamError {
  std::string key;      // the parameter at fault
  std::string message;  // a sentence a student understands
};

// The smallest positive quantization step: below it s/chi would leave the
// integers a double holds exactly for the states a run allows (|s| <= 1e6).
constexpr double kMinQuantStep = 1e-9;

// Every problem with `p`; empty when the parameters can be simulated.
std::vector<ParamError> validate(const Params& p);

// Sets `key` from its text form (a number, or a choice's name). On failure
// returns the problem and leaves `p` unchanged. Range rules are validate()'s.
std::optional<ParamError> set_param_from_text(Params& p, std::string_view key,
                                              std::string_view text);

// A choice parameter's value as its name; a real one via shortest round-trip.
std::string param_value_text(const Params& p, const ParamSpec& spec);

// Shortest text that reads back as the same double.
std::string format_number(double v);

// Index of `name` among `spec.choices`, if it is one.
std::optional<int> choice_index(const ParamSpec& spec, std::string_view name);

}  // namespace usv
