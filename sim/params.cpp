#include "sim/params.hpp"

#include <array>
#include <charconv>
#include <cmath>
#include <string>

namespace usv {
namespace {

constexpr std::array<std::string_view, 2> kScenarioNames = {"paper-1", "paper-2"};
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
};

#undef USV_REAL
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
  return errors;
}

}  // namespace usv
