#include "sim/params.hpp"

#include <array>
#include <charconv>
#include <cmath>
#include <string>

namespace usv {
namespace {

constexpr std::array<std::string_view, 3> kScenarioNames = {"paper-1", "paper-2", "course-change"};
constexpr std::array<std::string_view, 5> kShipNames = {"paper", "frigate-6", "frigate-9", "frigate-12", "zeefakkel-4"};
// What a ship sets (docs/MODEL.md, section 15).
constexpr std::array<std::string_view, 16> kShipKeys = {
    "K", "T", "a", "rudder_limit", "rudder_rate_limit", "rudder_time_constant", "c1", "c2", "varsigma", "epsilon",
    "scenario", "course_change", "course_time", "psi0", "r0", "duration"};
constexpr std::array<std::string_view, 2> kEsoInputNames = {"tau", "q_tau"};

// A real-valued row bound to the member `m` of Params.
#define USV_REAL(m, unit, lo, hi, step, live, doc)                                     \
  ParamSpec {                                                                          \
    #m, unit, doc, ParamType::kReal, lo, hi, step, Params{}.m, live, {}, {},           \
        [](const Params& p) { return p.m; }, [](Params& p, double v) { p.m = v; }     \
  }

// A choice row bound to the enum member `m`, whose values are `names`.
#define USV_CHOICE(m, Enum, names, live, doc)                                            \
  ParamSpec {                                                                            \
    #m, "", doc, ParamType::kChoice, 0, static_cast<double>(names.size() - 1), 1,        \
        static_cast<double>(Params{}.m), live, names, {},                                \
        [](const Params& p) { return static_cast<double>(p.m); },                       \
        [](Params& p, double v) { p.m = static_cast<Enum>(static_cast<int>(v)); }       \
  }

constexpr std::array<std::string_view, 3> kChiChannels = {"chi_psi", "chi_r", "chi_tau"};

// A link key for all three channels at once, like chi: sets m_psi, m_r, m_tau.
#define USV_ALL_CHANNELS(m, unit, lo, hi, step, live, doc)                                          \
  ParamSpec {                                                                                       \
    #m, unit, doc, ParamType::kReal, lo, hi, step, Params{}.m, live, {}, k_##m##_channels,          \
        [](const Params& p) { return p.m; },                                                        \
        [](Params& p, double v) { p.m = p.m##_psi = p.m##_r = p.m##_tau = v; }                      \
  }
// The four rows of a link key: for all channels, then one per channel
// (documented as head "Q(psi)" tail, ...). All live (section 14).
#define USV_LINK_ROWS(m, unit, lo, hi, step, doc_all, head, tail)                       \
  USV_ALL_CHANNELS(m, unit, lo, hi, step, kLive, doc_all),                              \
      USV_REAL(m##_psi, unit, lo, hi, step, kLive, head "Q(psi)" tail),                 \
      USV_REAL(m##_r, unit, lo, hi, step, kLive, head "Q(r)" tail),                     \
      USV_REAL(m##_tau, unit, lo, hi, step, kLive, head "Q(tau)" tail)
constexpr std::array<std::string_view, 3> k_delay_channels = {"delay_psi", "delay_r", "delay_tau"};
constexpr std::array<std::string_view, 3> k_jitter_channels = {"jitter_psi", "jitter_r", "jitter_tau"};
constexpr std::array<std::string_view, 3> k_loss_channels = {"loss_psi", "loss_r", "loss_tau"};
constexpr std::array<std::string_view, 3> k_burst_channels = {"burst_psi", "burst_r", "burst_tau"};
constexpr std::array<std::string_view, 3> k_budget_channels = {"budget_psi", "budget_r", "budget_tau"};

// The ships of docs/MODEL.md, section 15: MSS's Norrbin parameters (rad)
// converted to degrees (a = n3 (pi/180)^2, n1 = 1), MSS's actuator, a course
// change that suits the hull and gains chosen for it.
constexpr double kDegPerRad = 57.295779513082320876798;
constexpr double n3_to_a(double n3) { return n3 / (kDegPerRad * kDegPerRad); }
// The hulls' gains, by the paper's rules (c1, c2 > 0, eqs. 15 and 18; a
// filter and an observer faster than the loop, eqs. 16-17) for the
// manoeuvre here: from rest on course 0, a 20 deg course change with a 30 s
// time constant over 200 s. The rate loop (c2 = 0.5/s) stays below the 1 s
// servo, the heading loop (c1 = 0.2/s) below it; with chi = 0.002 every hull's
// command stays within 11 deg of its 30 deg limit (docs/MODEL.md, section 15).
constexpr double kHullC1 = 0.2, kHullC2 = 0.5, kHullVarsigma = 0.5, kHullEpsilon = 0.5;
// A hull's setting: the paper's parameters with the keys a ship sets
// (kShipKeys) changed.
Params hull(double K, double T, double n3) {
  Params h;
  h.K = K;
  h.T = T;
  h.a = n3_to_a(n3);
  h.rudder_limit = 30;
  h.rudder_rate_limit = 10;
  h.rudder_time_constant = 1;
  h.c1 = kHullC1;
  h.c2 = kHullC2;
  h.varsigma = kHullVarsigma;
  h.epsilon = kHullEpsilon;
  h.scenario = Scenario::kCourseChange;
  h.course_change = 20;
  h.course_time = 30;
  h.psi0 = 0;
  h.r0 = 0;
  h.duration = 200;
  return h;
}
Params ship_setting(Ship s) {
  // MSS's frigate.m (U, K, T, n3 at 6, 9, 12 m/s) and zeefakkel.m (K, T at
  // 4 m/s, n3 = 0.4): Van Amerongen (1982).
  switch (s) {
    case Ship::kFrigate6: return hull(0.08, 20, 0.4);
    case Ship::kFrigate9: return hull(0.18, 27, 0.6);
    case Ship::kFrigate12: return hull(0.23, 21, 0.3);
    case Ship::kZeefakkel4: return hull(0.37, 33, 0.4);
    case Ship::kPaper: break;
  }
  return Params{};
}

// The ship row's setter: the keys of kShipKeys take the ship's values,
// through their own rows.
void apply_ship(Params& p, Ship s) {
  const Params x = ship_setting(s);
  for (std::string_view key : kShipKeys) {
    const ParamSpec& spec = *find_param(key);
    spec.set(p, spec.get(x));
  }
  p.ship = s;
}

constexpr bool kLive = true;
constexpr bool kOnReset = false;

const std::array kTable = {
    USV_CHOICE(scenario, Scenario, kScenarioNames, kLive,
               "Desired heading: paper-1 is 5 sin(t/10), paper-2 is sin(t/10) + cos(t/5)."),
    ParamSpec{"chi", "deg",
              "Quantization step of heading, yaw rate and rudder command at once (eq. 3): sets "
              "chi_psi, chi_r and chi_tau. 0 turns quantization off.",
              ParamType::kReal, 0.0, 1.0, 0.001, Params{}.chi, kLive, {}, kChiChannels,
              [](const Params& p) { return p.chi; },
              [](Params& p, double v) { p.chi = p.chi_psi = p.chi_r = p.chi_tau = v; }},
    USV_REAL(chi_psi, "deg", 0.0, 1.0, 0.001, kLive,
             "Quantization step of the heading Q(psi) alone (eq. 3); 0 sends psi unquantized."),
    USV_REAL(chi_r, "deg/s", 0.0, 1.0, 0.001, kLive,
             "Quantization step of the yaw rate Q(r) alone (eq. 3); 0 sends r unquantized."),
    USV_REAL(chi_tau, "deg", 0.0, 1.0, 0.001, kLive,
             "Quantization step of the rudder command Q(tau) alone (eq. 3); 0 applies tau unquantized."),
    USV_REAL(c1, "1/s", 0.01, 50.0, 0.01, kLive,
             "Heading-error gain of the virtual control (eq. 15)."),
    USV_REAL(c2, "1/s", 0.01, 50.0, 0.01, kLive,
             "Yaw-rate-error gain of the control law (eq. 18)."),
    USV_REAL(varsigma, "s", 1e-5, 10.0, 0.001, kLive,
             "Time constant of the dynamic-surface filter on the virtual control (eq. 16)."),
    USV_REAL(epsilon, "s", 1e-5, 10.0, 0.001, kLive,
             "ESO parameter: smaller tracks the unknown dynamics faster but amplifies "
             "quantization noise (eq. 17)."),
    USV_REAL(K, "1/s", 0.01, 10.0, 0.01, kLive, "Norrbin model gain K of the ship (eq. 1)."),
    USV_REAL(T, "s", 0.01, 100.0, 0.01, kLive, "Norrbin model time constant T of the ship (eq. 1)."),
    USV_REAL(a, "", 0.0, 10.0, 0.001, kLive,
             "Norrbin nonlinearity coefficient a (eq. 1): a2 = -a/T."),
    USV_REAL(psi0, "deg", -180.0, 180.0, 0.1, kOnReset, "Initial heading psi(0)."),
    USV_REAL(r0, "deg/s", -100.0, 100.0, 0.1, kOnReset, "Initial yaw rate r(0)."),
    USV_REAL(dt, "s", 1e-5, 0.1, 0.0001, kOnReset,
             "Sample period h of the digital loop (one RK4 step per sample)."),
    USV_REAL(duration, "s", 0.0, 36000.0, 1.0, kOnReset,
             "Length of a batch run (the live server runs until stopped)."),
    USV_REAL(omega_bias, "deg/s^2", -100.0, 100.0, 0.01, kLive,
             "Constant part of the disturbance omega(t)."),
    USV_REAL(omega_amp, "deg/s^2", 0.0, 100.0, 0.01, kLive,
             "Amplitude of the sinusoidal part of the disturbance omega(t)."),
    USV_REAL(omega_period, "s", 0.01, 10000.0, 0.1, kLive,
             "Period of the sinusoidal part of the disturbance omega(t)."),
    USV_REAL(exec_delta, "deg", 1e-6, 10.0, 0.001, kLive,
             "The controller counts one execution each time the command moves this far "
             "from the last value sent (send-on-delta)."),
    USV_REAL(settle_time, "s", 0.0, 36000.0, 1.0, kLive,
             "Tracking-error metrics (RMS, max) and the largest |tau| use only samples from this time on."),
    USV_REAL(rudder_limit, "deg", 0.0, 90.0, 0.5, kLive,
             "Largest rudder angle the actuator can reach; 0 means unlimited."),
    USV_REAL(rudder_rate_limit, "deg/s", 0.0, 1000.0, 1.0, kLive,
             "Fastest the rudder can turn; 0 means unlimited."),
    USV_CHOICE(eso_input, EsoInput, kEsoInputNames, kLive,
               "Command fed to the ESO's b*tau term: tau as printed in eq. (17), or the "
               "applied Q(tau)."),
    // The link (docs/MODEL.md, section 14): beyond the paper, off by default.
    USV_LINK_ROWS(delay, "samples", 0.0, 10000.0, 1.0,
                  "Delay of every channel's messages, in whole samples (sets delay_psi, delay_r, delay_tau).",
                  "Delay of the ", " channel's messages, in whole samples."),
    USV_LINK_ROWS(jitter, "samples", 0.0, 10000.0, 1.0,
                  "Extra random delay of each message, 0 to jitter whole samples, on every channel.",
                  "Extra random delay of each ", " message, 0 to jitter whole samples."),
    USV_LINK_ROWS(loss, "", 0.0, 0.99, 0.01, "Probability that a message is lost, on every channel.",
                  "Probability that a ", " message is lost."),
    USV_LINK_ROWS(burst, "messages", 0.0, 1000.0, 1.0,
                  "Mean length of a burst of losses (a two-state chain); 1 or less: independent losses. Every channel.",
                  "Mean length of a burst of ", " losses; 1 or less: independent losses."),
    USV_LINK_ROWS(budget, "bit/s", 0.0, 1e9, 100.0,
                  "Bit budget of every channel (a token bucket under the fixed-length code); 0: unlimited.",
                  "Bit budget of the ", " channel (a token bucket); 0: unlimited."),
    USV_REAL(link_seed, "", 0.0, 9007199254740991.0, 1.0, kOnReset,
             "Seed of the links' random losses and jitter (whole number): channel psi uses link_seed, r "
             "link_seed + 1, tau link_seed + 2."),
    // The ship beyond the paper (docs/MODEL.md, section 15).
    ParamSpec{"ship", "",
              "The ship: the paper's, or a Norrbin model of a real hull from Fossen's MSS (frigate at 6, 9, 12 m/s; "
              "Zeefakkel at 4 m/s). Sets K, T, a, the rudder's limits and servo, a course change that suits it and "
              "gains for it; a key given beside it wins.",
              ParamType::kChoice, 0, static_cast<double>(kShipNames.size() - 1), 1, static_cast<double>(Params{}.ship),
              kLive, kShipNames, kShipKeys, [](const Params& p) { return static_cast<double>(p.ship); },
              [](Params& p, double v) { apply_ship(p, static_cast<Ship>(static_cast<int>(v))); }},
    USV_REAL(rudder_time_constant, "s", 0.0, 100.0, 0.1, kLive,
             "Time constant of the rudder servo: delta' = (delta_c - delta) / this, held to rudder_rate_limit, "
             "delta_c the command saturated at rudder_limit (MSS's model); 0: no servo."),
    USV_REAL(b_controller, "1/s^2", 0.0, 1000.0, 0.0001, kLive,
             "The controller's belief of b = K/T, in eqs. (17)-(18); 0: the ship's own. Shows what a wrong model does."),
    USV_REAL(course_change, "deg", -180.0, 180.0, 1.0, kLive,
             "Scenario course-change: the new heading, reached smoothly from 0."),
    USV_REAL(course_time, "s", 0.01, 10000.0, 0.1, kLive,
             "Scenario course-change: the time constant of x1d = A (1 - (1 + t/tc) exp(-t/tc))."),
};

#undef USV_REAL
#undef USV_ALL_CHANNELS
#undef USV_LINK_ROWS
#undef USV_CHOICE

}  // namespace

std::string format_number(double v) {
  char buf[32];
  auto res = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, res.ptr);
}

std::span<const ParamSpec> param_table() { return kTable; }

int apply_pass(std::string_view key) {
  const ParamSpec* spec = find_param(key);
  return spec != nullptr && !spec->sets.empty() ? 0 : 1;
}

Params with_values(const Params& p, std::span<const ParamValue> values) {
  Params out = p;
  for (int pass = 0; pass < 2; ++pass) {
    for (const ParamValue& v : values) {
      if (apply_pass(v.spec->key) == pass) v.spec->set(out, v.value);
    }
  }
  return out;
}

bool is_link_key(std::string_view key) {
  for (std::string_view prefix : {"delay", "jitter", "loss", "burst", "budget"}) {
    if (key.starts_with(prefix)) return true;
  }
  return key == "link_seed";
}

bool beyond_the_paper(std::string_view key) {
  if (is_link_key(key)) return true;
  for (std::string_view k : {"ship", "rudder_time_constant", "b_controller", "course_change", "course_time"}) {
    if (key == k) return true;
  }
  return false;
}

const ParamSpec* find_param(std::string_view key) {
  for (const ParamSpec& spec : kTable) {
    if (spec.key == key) return &spec;
  }
  return nullptr;
}

std::optional<int> choice_index(const ParamSpec& spec, std::string_view name) {
  for (std::size_t i = 0; i < spec.choices.size(); ++i) {
    if (spec.choices[i] == name) return static_cast<int>(i);
  }
  return std::nullopt;
}

std::string param_value_text(const Params& p, const ParamSpec& spec) {
  const double v = spec.get(p);
  if (spec.type == ParamType::kChoice) return std::string(spec.choices[static_cast<int>(v)]);
  return format_number(v);
}

std::optional<ParamError> set_param_from_text(Params& p, std::string_view key,
                                              std::string_view text) {
  const ParamSpec* spec = find_param(key);
  if (spec == nullptr) {
    return ParamError{std::string(key), std::string("'").append(key).append("' is not a parameter.")};
  }
  if (spec->type == ParamType::kChoice) {
    auto idx = choice_index(*spec, text);
    if (!idx) {
      std::string names;
      for (auto n : spec->choices) names.append(names.empty() ? "" : ", ").append(n);
      return ParamError{std::string(key), std::string(key) + " must be one of: " + names + "."};
    }
    spec->set(p, *idx);
    return std::nullopt;
  }
  double v = 0;
  auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc() || ptr != text.data() + text.size() || text.empty()) {
    return ParamError{std::string(key),
                      std::string(key) + " must be a number, not '" + std::string(text) + "'."};
  }
  spec->set(p, v);
  return std::nullopt;
}

std::vector<ParamError> validate(const Params& p) {
  std::vector<ParamError> errors;
  auto fail = [&](std::string_view key, std::string message) {
    errors.push_back({std::string(key), std::move(message)});
  };
  bool all_in_range = true;
  for (const ParamSpec& spec : kTable) {
    const double v = spec.get(p);
    const std::string key(spec.key);
    if (!std::isfinite(v)) {
      fail(key, key + " must be a finite number.");
      all_in_range = false;
    } else if (v < spec.min || v > spec.max) {
      fail(key, key + " = " + format_number(v) + " is outside its range [" + format_number(spec.min) +
                    ", " + format_number(spec.max) + "]" +
                    (spec.unit.empty() ? std::string() : std::string(" ").append(spec.unit)) + ".");
      all_in_range = false;
    }
  }
  if (!all_in_range) return errors;

  // A positive step below the floor: s / chi would overflow or lose the
  // integer level count (a step of 1e-300 makes every quantized value NaN).
  for (std::string_view step_key : {"chi", "chi_psi", "chi_r", "chi_tau"}) {
    const ParamSpec& spec = *find_param(step_key);
    const double v = spec.get(p);
    if (v > 0 && v < kMinQuantStep) {
      const std::string key(spec.key);
      fail(key, key + " = " + format_number(v) + " is positive but below " + format_number(kMinQuantStep) +
                    ": the quantizer divides by its step and would lose every level. Use 0 for no "
                    "quantization or a step of at least " + format_number(kMinQuantStep) + ".");
    }
  }

  // Cross-field rules. Each block is advanced by one RK4 step per sample; its
  // own pole must stay well inside RK4's stability region (|h*lambda| < 2.78),
  // so the sample period may not exceed the block's time constant.
  if (p.varsigma < p.dt) {
    fail("varsigma", "varsigma = " + format_number(p.varsigma) +
                         " s is shorter than the sample period dt = " + format_number(p.dt) +
                         " s: the filter cannot be simulated. Raise varsigma or lower dt.");
  }
  if (p.epsilon < p.dt) {
    fail("epsilon", "epsilon = " + format_number(p.epsilon) +
                        " s is shorter than the sample period dt = " + format_number(p.dt) +
                        " s: the observer cannot be simulated. Raise epsilon or lower dt.");
  }
  if (p.duration < p.dt) {
    fail("duration", "duration must be at least one sample period dt.");
  }
  if (p.duration / p.dt > 1e9) {
    fail("duration", "duration/dt is more than 1e9 samples: shorten the run or raise dt.");
  }
  // The link: whole samples and a seed, and a burst chain that exists
  // (p_gb = loss / (burst (1 - loss)) at most 1, docs/MODEL.md section 14).
  for (const ParamSpec& spec : kTable) {
    const bool whole = spec.key.starts_with("delay") || spec.key.starts_with("jitter") || spec.key == "link_seed";
    if (whole && spec.get(p) != std::floor(spec.get(p))) {
      fail(spec.key, std::string(spec.key) + " = " + format_number(spec.get(p)) + " must be a whole number.");
    }
  }
  const std::pair<std::string_view, std::pair<double, double>> chains[] = {
      {"psi", {p.loss_psi, p.burst_psi}}, {"r", {p.loss_r, p.burst_r}}, {"tau", {p.loss_tau, p.burst_tau}}};
  for (const auto& [channel, lb] : chains) {
    const auto [loss, burst] = lb;
    if (burst > 1 && loss > burst / (1 + burst)) {
      const std::string key = "loss_" + std::string(channel);
      fail(key, key + " = " + format_number(loss) + " with burst_" + std::string(channel) + " = " + format_number(burst) +
                    ": bursts that long cannot lose more than burst / (1 + burst) = " +
                    format_number(burst / (1 + burst)) + " of the messages. Lower the loss or lengthen the bursts.");
    }
  }
  return errors;
}

}  // namespace usv
