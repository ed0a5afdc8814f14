#include "apps/cli.hpp"

#include <algorithm>
#include <array>
#include <fstream>
#include <iostream>
#include <sstream>

#include "io/io.hpp"

namespace usv::cli {
namespace {

const Flag* find_flag(std::span<const Flag> flags, std::string_view name) {
  for (const Flag& f : flags) {
    if (f.name == name) return &f;
  }
  return nullptr;
}

}  // namespace

int report_usage_errors(std::string_view program, const std::vector<ParamError>& errors,
                        std::string_view consequence) {
  for (const auto& e : errors) std::cerr << program << ": " << e.message << "\n";
  std::cerr << program << ": " << consequence << " (see --help)\n";
  return 2;
}

void parse_overrides(std::string_view flag, std::string_view text, Overrides& out, std::vector<ParamError>& errors) {
  Overrides next;
  const std::string name(flag);
  std::size_t begin = 0;
  while (begin <= text.size()) {
    const std::size_t end = std::min(text.find(',', begin), text.size());
    const std::string_view item = text.substr(begin, end - begin);
    const std::size_t eq = item.find('=');
    if (eq == std::string_view::npos || eq == 0) {
      errors.push_back({name, "--" + name + " takes KEY=VALUE[,KEY=VALUE...], e.g. chi=0 or chi_psi=0,chi_r=0; not '" +
                                  std::string(item) + "'"});
      return;
    }
    const std::string_view key = item.substr(0, eq);
    Params probe;
    if (auto e = set_param_from_text(probe, key, item.substr(eq + 1))) {
      errors.push_back({name, "--" + name + ": " + e->message});
      return;
    }
    if (auto e = next.set(key, find_param(key)->get(probe))) {
      errors.push_back({name, "--" + name + ": " + e->message});
      return;
    }
    begin = end + 1;
  }
  out = next;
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

bool read_json_file(std::string_view flag, const std::string& path, nlohmann::json& out,
                    std::vector<ParamError>& errors) {
  const std::string key(flag);
  std::string text, err;
  if (!read_file(path, text, err)) {
    errors.push_back({key, "--" + key + ": " + err});
    return false;
  }
  io::ParsedJson parsed = io::parse_json_object(text);
  if (!parsed.error.empty()) {
    errors.push_back({key, "--" + key + " " + path + ": " + parsed.error});
    return false;
  }
  out = std::move(parsed.value);
  return true;
}

Parsed parse(int argc, const char* const* argv, std::span<const Flag> own_flags) {
  Parsed out;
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
    const Flag* own = find_flag(own_flags, name);
    const bool is_param = find_param(name) != nullptr;
    if (own == nullptr && !is_param && name != "config") {
      out.errors.push_back({name, "unknown flag --" + name});
      continue;
    }
    if (own != nullptr && !own->takes_value()) {
      if (has_value) {
        out.errors.push_back({name, "--" + name + " takes no value"});
      } else {
        out.other.emplace_back(name, "");
      }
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
    nlohmann::json config;
    if (!read_json_file("config", config_path, config, out.errors)) return out;
    // A config may carry a label (the web export does); it is not a parameter.
    static constexpr std::array<std::string_view, 1> kExtra = {"label"};
    for (auto& e : io::set_from_json(config, p, kExtra)) {
      out.errors.push_back({e.key, "--config " + config_path + ": " + e.message});
    }
    if (!out.errors.empty()) return out;
  }
  // Rows that set other keys (--chi) first: a per-channel flag beside them wins.
  for (int pass = 0; pass < 2; ++pass) {
    for (const auto& [key, value] : table_flags) {
      if (apply_pass(key) != pass) continue;
      if (auto e = set_param_from_text(p, key, value)) out.errors.push_back(*e);
    }
  }
  if (out.errors.empty()) out.errors = validate(p);
  out.params = p;
  return out;
}

std::string flags_help(std::span<const Flag> flags) {
  constexpr std::size_t kColumn = 22;
  std::string out;
  for (const Flag& f : flags) {
    std::string head = "  --";
    head.append(f.name);
    if (f.takes_value()) head.append(" ").append(f.value);
    if (head.size() + 1 < kColumn) {
      head.append(kColumn - head.size(), ' ');
    } else {
      head.append("\n").append(kColumn, ' ');
    }
    out += head;
    for (char c : f.help) {
      if (c == '\n') {
        out.append("\n").append(kColumn, ' ');
      } else {
        out += c;
      }
    }
    out += '\n';
  }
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

}  // namespace usv::cli
