#include "tools/usv_io.hpp"

#include <array>
#include <cmath>
#include <fstream>
#include <iostream>
#include <set>
#include <sstream>

namespace usv::io {
namespace {

#define USV_FIELD(m) SampleField { #m, &Sample::m }
const std::array kSampleFields = {
    USV_FIELD(t),        USV_FIELD(psi),       USV_FIELD(r),         USV_FIELD(psi_d),
    USV_FIELD(r_d),      USV_FIELD(q_psi),     USV_FIELD(q_r),       USV_FIELD(eta1),
    USV_FIELD(xbar2),    USV_FIELD(alpha),     USV_FIELD(alpha_dot), USV_FIELD(eta2),
    USV_FIELD(z1),       USV_FIELD(z2),        USV_FIELD(sigma_hat), USV_FIELD(tau),
    USV_FIELD(q_tau),    USV_FIELD(u),         USV_FIELD(tau_bar),   USV_FIELD(sigma_hat_bar),
    USV_FIELD(omega),    USV_FIELD(f),
};
#undef USV_FIELD

bool is_extra(std::string_view key, std::span<const std::string_view> extra) {
  for (auto e : extra) {
    if (e == key) return true;
  }
  return false;
}

}  // namespace

ParsedJson parse_json_object(std::string_view text) {
  ParsedJson out;
  // Duplicate top-level keys would silently keep the last one: refuse them.
  std::set<std::string> seen;
  std::string duplicate;
  json::parser_callback_t cb = [&](int depth, json::parse_event_t event, json& parsed) {
    if (event == json::parse_event_t::key && depth == 1) {
      const auto& k = parsed.get_ref<const std::string&>();
      if (!seen.insert(k).second && duplicate.empty()) duplicate = k;
    }
    return true;
  };
  out.value = json::parse(text.begin(), text.end(), cb, /*allow_exceptions=*/false);
  if (out.value.is_discarded()) {
    out.error = "The body is not valid JSON.";
  } else if (!out.value.is_object()) {
    out.error = "Expected a JSON object such as {\"chi\": 0.002}.";
  } else if (!duplicate.empty()) {
    out.error = "The key '" + duplicate + "' appears more than once.";
  }
  if (!out.error.empty()) out.value = json();
  return out;
}

std::vector<ParamError> set_from_json(const json& obj, Params& base,
                                      std::span<const std::string_view> extra_keys) {
  std::vector<ParamError> errors;
  if (!obj.is_object()) return {{"", "Expected a JSON object of parameters."}};
  Params p = base;
  for (const auto& [key, value] : obj.items()) {
    if (is_extra(key, extra_keys)) continue;
    const ParamSpec* spec = find_param(key);
    if (spec == nullptr) {
      errors.push_back({key, "'" + key + "' is not a parameter (see GET /api/schema)."});
      continue;
    }
    if (spec->type == ParamType::kChoice) {
      if (!value.is_string()) {
        errors.push_back({key, key + " must be a string naming one of its choices."});
        continue;
      }
      if (auto e = set_param_from_text(p, key, value.get_ref<const std::string&>())) {
        errors.push_back(*e);
      }
      continue;
    }
    if (!value.is_number()) {
      errors.push_back({key, key + " must be a number."});
      continue;
    }
    const double v = value.get<double>();
    if (!std::isfinite(v)) {
      errors.push_back({key, key + " must be a finite number."});
      continue;
    }
    spec->set(p, v);
  }
  if (errors.empty()) base = p;
  return errors;
}

std::vector<ParamError> apply_json(const json& obj, Params& base,
                                   std::span<const std::string_view> extra_keys) {
  Params p = base;
  std::vector<ParamError> errors = set_from_json(obj, p, extra_keys);
  if (errors.empty()) errors = validate(p);
  if (errors.empty()) base = p;
  return errors;
}

json params_to_json(const Params& p) {
  json j = json::object();
  for (const ParamSpec& spec : param_table()) {
    if (spec.type == ParamType::kChoice) {
      j[std::string(spec.key)] = param_value_text(p, spec);
    } else {
      j[std::string(spec.key)] = spec.get(p);
    }
  }
  return j;
}

json schema_to_json() {
  json rows = json::array();
  const Params defaults;
  for (const ParamSpec& spec : param_table()) {
    json row = {{"key", spec.key},
                {"unit", spec.unit},
                {"description", spec.description},
                {"apply", spec.live ? "live" : "on-reset"}};
    if (spec.type == ParamType::kChoice) {
      row["type"] = "choice";
      row["choices"] = json::array();
      for (auto c : spec.choices) row["choices"].push_back(c);
      row["default"] = param_value_text(defaults, spec);
    } else {
      row["type"] = "number";
      row["min"] = spec.min;
      row["max"] = spec.max;
      row["step"] = spec.step;
      row["default"] = spec.default_value;
    }
    rows.push_back(std::move(row));
  }
  return {{"params", rows}};
}

json metrics_to_json(const Metrics& m) {
  return {
      {"samples", m.samples},
      {"executions_tau", m.executions_tau},
      {"executions_q_tau", m.executions_q_tau},
      {"messages_q_psi", m.q_psi.messages},
      {"messages_q_r", m.q_r.messages},
      {"messages_q_tau", m.q_tau.messages},
      {"max_quant_error_q_psi", m.q_psi.max_abs_error},
      {"max_quant_error_q_r", m.q_r.max_abs_error},
      {"max_quant_error_q_tau", m.q_tau.max_abs_error},
      {"error_samples", m.error_samples},
      {"rms_heading_error", m.rms_heading_error},
      {"max_abs_heading_error", m.max_abs_heading_error},
      {"max_abs_tau_gap", m.max_abs_tau_gap},
      {"lemma3_ratio_max", m.lemma3_ratio_max},
      {"f_star", m.f_star},
      {"eso_error_max", m.eso_error_max},
      {"lemma2_bound", m.lemma2_bound},
  };
}

json errors_to_json(const std::vector<ParamError>& errors) {
  json list = json::array();
  for (const auto& e : errors) list.push_back({{"key", e.key}, {"error", e.message}});
  json out = {{"error", errors.empty() ? "" : errors.front().message}, {"errors", list}};
  if (!errors.empty() && !errors.front().key.empty()) out["key"] = errors.front().key;
  return out;
}

json summary_to_json(const Params& p, const RunResult& r) {
  json j = metrics_to_json(r.metrics);
  j["steps"] = r.steps;
  j["diverged"] = r.status == RunStatus::kDiverged;
  if (r.status == RunStatus::kDiverged) j["reason"] = r.divergence_reason;
  const Lemma2 l2 = lemma2_constants();
  json P = json::array();
  for (int i = 0; i < 3; ++i) P.push_back({l2.P(i, 0), l2.P(i, 1), l2.P(i, 2)});
  j["lemma2_P"] = P;
  j["lemma2_norm_PB"] = l2.norm_PB;
  j["params"] = params_to_json(p);
  return j;
}

std::span<const SampleField> sample_fields() { return kSampleFields; }

std::vector<SampleField> select_fields(std::span<const std::string> names,
                                       std::vector<std::string>& unknown) {
  std::vector<SampleField> out;
  for (const auto& n : names) {
    bool found = false;
    for (const auto& f : kSampleFields) {
      if (f.name == n) {
        out.push_back(f);
        found = true;
      }
    }
    if (!found) unknown.push_back(n);
  }
  return out;
}

void append_csv_row(std::string& out, const Sample& s, std::span<const SampleField> fields) {
  bool first = true;
  for (const auto& f : fields) {
    if (!first) out += ',';
    first = false;
    out += format_number(s.*f.member);
  }
  out += '\n';
}

std::string csv_header(std::span<const SampleField> fields) {
  std::string h;
  for (const auto& f : fields) {
    if (!h.empty()) h += ',';
    h += f.name;
  }
  return h + '\n';
}

int report_usage_errors(std::string_view program, const std::vector<ParamError>& errors) {
  for (const auto& e : errors) std::cerr << program << ": " << e.message << "\n";
  std::cerr << program << ": nothing was written (see --help)\n";
  return 2;
}

bool parse_whole(const std::string& text, long long lo, long long hi, long long& out) {
  try {
    std::size_t used = 0;
    out = std::stoll(text, &used);
    return used == text.size() && out >= lo && out <= hi;
  } catch (...) {
    return false;
  }
}

bool read_file(const std::string& path, std::string& out, std::string& error) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    error = "cannot open '" + path + "'";
    return false;
  }
  std::ostringstream ss;
  ss << in.rdbuf();
  out = ss.str();
  return true;
}

CliParse parse_cli(int argc, const char* const* argv, std::span<const std::string_view> value_flags,
                   std::span<const std::string_view> bool_flags) {
  CliParse out;
  std::vector<std::pair<std::string, std::string>> table_flags;
  std::string config_path;
  for (int i = 1; i < argc; ++i) {
    std::string arg = argv[i];
    if (arg == "--help" || arg == "-h") {
      out.help = true;
      continue;
    }
    if (arg.rfind("--", 0) != 0) {
      out.errors.push_back({"", "unexpected argument '" + arg + "' (flags start with --)"});
      continue;
    }
    std::string name = arg.substr(2), value;
    bool has_value = false;
    if (auto eq = name.find('='); eq != std::string::npos) {
      value = name.substr(eq + 1);
      name = name.substr(0, eq);
      has_value = true;
    }
    const bool is_bool = is_extra(name, bool_flags);
    const bool is_param = find_param(name) != nullptr;
    if (!is_bool && !is_param && name != "config" && !is_extra(name, value_flags)) {
      out.errors.push_back({name, "unknown flag --" + name + " (see --help)"});
      continue;
    }
    if (is_bool) {
      out.other.emplace_back(name, "");
      continue;
    }
    if (!has_value) {
      if (i + 1 >= argc) {
        out.errors.push_back({name, "--" + name + " needs a value"});
        continue;
      }
      value = argv[++i];
    }
    if (name == "config") {
      config_path = value;
    } else if (is_param) {
      table_flags.emplace_back(name, value);
    } else {
      out.other.emplace_back(name, value);
    }
  }
  if (!out.errors.empty()) return out;

  // The config file first, then flags override it.
  Params p;
  if (!config_path.empty()) {
    std::string text, err;
    if (!read_file(config_path, text, err)) {
      out.errors.push_back({"config", "--config: " + err});
      return out;
    }
    ParsedJson parsed = parse_json_object(text);
    if (!parsed.error.empty()) {
      out.errors.push_back({"config", "--config " + config_path + ": " + parsed.error});
      return out;
    }
    // A config may carry a label (the web export does); it is not a parameter.
    static constexpr std::array<std::string_view, 1> kExtra = {"label"};
    for (auto& e : set_from_json(parsed.value, p, kExtra)) {
      out.errors.push_back({e.key, "--config " + config_path + ": " + e.message});
    }
    if (!out.errors.empty()) return out;
  }
  for (const auto& [key, value] : table_flags) {
    if (auto e = set_param_from_text(p, key, value)) out.errors.push_back(*e);
  }
  if (out.errors.empty()) out.errors = validate(p);
  out.params = p;
  return out;
}

std::string params_help() {
  std::ostringstream os;
  const Params defaults;
  for (const ParamSpec& spec : param_table()) {
    os << "  --" << spec.key << ' ';
    if (spec.type == ParamType::kChoice) {
      std::string names;
      for (auto c : spec.choices) names.append(names.empty() ? "" : "|").append(c);
      os << names;
    } else {
      os << "<" << (spec.unit.empty() ? "number" : spec.unit) << "> in [" << format_number(spec.min)
         << ", " << format_number(spec.max) << "]";
    }
    os << "  (default " << param_value_text(defaults, spec) << ", "
       << (spec.live ? "live" : "on reset") << ")\n      " << spec.description << "\n";
  }
  return os.str();
}

}  // namespace usv::io
