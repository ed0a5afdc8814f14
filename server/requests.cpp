#include "server/requests.hpp"

#include <cctype>
#include <cmath>
#include <span>
#include <string_view>

#include "io/experiment.hpp"
#include "io/io.hpp"
#include "io/trajectory.hpp"

namespace usv::server {
namespace {

using nlohmann::json;

// The parameters of a request that makes a run (a session, a batch run, a
// sweep): `defaults` with the body's table keys, and its comparison
// ("compare"), both validated. `extra`: the request's own keys beside them.
std::optional<Error> request_params(const json& body, std::span<const std::string_view> extra, const Params& defaults,
                                    Params& p, std::optional<Overrides>& compare) {
  p = defaults;
  if (auto e = parameter_error(io::apply_json(body, p, extra))) return e;
  if (body.contains("compare")) {
    compare.emplace();
    auto errors = io::overrides_from_json(body["compare"], *compare, false);
    if (errors.empty()) errors = validate_comparison(p, *compare);
    if (auto e = parameter_error(std::move(errors))) return e;
  }
  return std::nullopt;
}

// Every run of a batch request stays under the sample cap.
std::optional<Error> within_samples(const Params& p, long long cap) {
  const long long samples = total_steps(p) + 1;
  if (samples <= cap) return std::nullopt;
  return Error::invalid("A batch run may hold at most " + std::to_string(cap) + " samples (duration/dt); this one " +
                            std::to_string(samples) + ".",
                        "duration");
}

}  // namespace

Outcome<json> parse_body(const std::string& body, bool allow_empty) {
  if (body.empty() && allow_empty) return json::object();
  io::ParsedJson parsed = io::parse_json_object(body);
  if (!parsed.error.empty()) return Error::invalid(parsed.error);
  return std::move(parsed.value);
}

Outcome<NewSession> parse_new_session(const json& body, const Params& defaults) {
  NewSession r;
  if (body.contains("label")) {
    if (!body["label"].is_string() || body["label"].get_ref<const std::string&>().size() > kMaxLabel) {
      return Error::invalid("label must be a string of at most 80 bytes.", "label");
    }
    r.label = body["label"];
  }
  if (body.contains("experiment")) {  // a session that replays an experiment file
    for (const auto& [key, value] : body.items()) {
      if (key != "experiment" && key != "label") {
        return Error::invalid("With an experiment, give '" + key + "' inside it (its params), not beside it.", key);
      }
    }
    r.experiment.emplace();
    if (auto e = parameter_error(io::experiment_from_json(body["experiment"], *r.experiment))) return *e;
    return r;
  }
  static constexpr std::string_view kExtra[] = {"label", "compare"};
  if (auto e = request_params(body, kExtra, defaults, r.params, r.compare)) return *e;
  return r;
}

Outcome<ControlRequest> parse_control(const json& body) {
  ControlRequest r;
  for (const auto& [key, value] : body.items()) {
    if (key == "action") {
      const auto parsed = value.is_string() ? parse_action(value.get<std::string>()) : std::nullopt;
      if (!parsed) return Error::invalid("action must be one of pause, resume, reset, step.", key);
      r.action = *parsed;
    } else if (key == "time_scale") {
      if (!value.is_number()) return Error::invalid("time_scale must be a number.", key);
      r.time_scale = value.get<double>();
    } else {
      return Error::invalid("'" + key + "' is not a control field (action, time_scale).", key);
    }
  }
  if (r.action == Action::kNone && !r.time_scale) {
    return Error::invalid("Send an action (pause, resume, reset, step) or a time_scale.");
  }
  return r;
}

Outcome<NoteRequest> parse_note(const json& body) {
  NoteRequest r;
  for (const auto& [key, value] : body.items()) {
    if (key == "title" || key == "text") {
      const std::size_t most = key == "title" ? kMaxNoteTitle : kMaxNoteText;
      if (!value.is_string() || value.get_ref<const std::string&>().size() > most) {
        return Error::invalid(key + " must be a string of at most " + std::to_string(most) + " bytes.", key);
      }
      (key == "title" ? r.title : r.text) = value.get<std::string>();
    } else if (key == "pause") {
      if (!value.is_boolean()) return Error::invalid("pause must be true or false.", key);
      r.pause = value.get<bool>();
    } else {
      return Error::invalid("'" + key + "' is not a note field (title, text, pause).", key);
    }
  }
  if (r.title.empty()) return Error::invalid("A note needs a title.", "title");
  return r;
}

namespace {

// A string of 1 to `most` bytes (0 to `most` when `may_be_empty`), with no
// control characters: a title or a name shown as text on other screens.
std::optional<Error> plain_text(const json& v, const std::string& key, std::size_t most, bool may_be_empty, std::string& out) {
  const std::string what = key + " must be a string of " + (may_be_empty ? "0" : "1") + " to " + std::to_string(most) +
                           " bytes without control characters.";
  if (!v.is_string()) return Error::invalid(what, key);
  const std::string& s = v.get_ref<const std::string&>();
  if (s.size() > most || (s.empty() && !may_be_empty) || io::has_control_characters(s)) return Error::invalid(what, key);
  out = s;
  return std::nullopt;
}

}  // namespace

Outcome<Challenge> parse_challenge(const json& body) {
  Challenge c;
  if (auto why = io::challenge_from_json(body, c)) return Error::invalid(why->message, why->key);
  return c;
}

Outcome<NewClassRequest> parse_new_class(const json& body, const Params& defaults) {
  NewClassRequest r;
  r.setup.params = defaults;
  int sources = 0;
  for (const auto& [key, value] : body.items()) {
    if (key == "title") {
      if (auto e = plain_text(value, key, kMaxClassTitle, false, r.title)) return *e;
    } else if (key == "mode") {
      if (value == "free") r.mode = ClassMode::kFree;
      else if (value == "follow") r.mode = ClassMode::kFollow;
      else return Error::invalid("mode must be \"free\" (students change their own runs) or \"follow\" (only the teacher does).", key);
    } else if (key == "study") {
      if (!value.is_string() || !find_param(value.get<std::string>())) {
        return Error::invalid("study must be the key of a parameter (GET /api/schema).", key);
      }
      r.study = value.get<std::string>();
    } else if (key == "challenge") {
      if (value.is_null()) continue;
      if (!value.is_object()) return Error::invalid("challenge must be an object (title, goals) or null.", key);
      auto c = parse_challenge(value);
      if (!c) return c.error();
      r.challenge = std::move(*c);
    } else if (key == "lesson") {
      ++sources;
      if (!value.is_string() || value.get_ref<const std::string&>().empty()) return Error::invalid("lesson must be a lesson's id.", key);
      r.lesson = value.get<std::string>();
    } else if (key == "experiment") {
      ++sources;
      if (auto e = parameter_error(io::experiment_from_json(value, r.setup))) return *e;
    } else if (key == "params") {
      ++sources;
      if (!value.is_object()) return Error::invalid("params must be an object of parameter keys (and compare).", key);
      static constexpr std::string_view kExtra[] = {"compare"};
      if (auto e = request_params(value, kExtra, defaults, r.setup.params, r.setup.compare)) return *e;
    } else {
      return Error::invalid("'" + key + "' is not a class field (title, mode, study, challenge, and one of params, lesson, experiment).", key);
    }
  }
  if (r.title.empty()) return Error::invalid("A class needs a title.", "title");
  if (sources > 1) return Error::invalid("Start a class from one of params, lesson and experiment, not several.");
  return r;
}

Outcome<JoinRequest> parse_join(const json& body) {
  JoinRequest r;
  for (const auto& [key, value] : body.items()) {
    if (key == "code") {
      if (!value.is_string() || value.get_ref<const std::string&>().size() > 32) return Error::invalid("code must be the class's join code.", key);
      for (const char c : value.get<std::string>()) {
        if (c == ' ' || c == '-') continue;
        r.code += static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
      }
    } else if (key == "name") {
      std::string name;
      if (auto e = plain_text(value, key, kMaxStudentName, true, name)) return *e;
      const auto first = name.find_first_not_of(' ');
      r.name = first == std::string::npos ? "" : name.substr(first, name.find_last_not_of(' ') - first + 1);
    } else {
      return Error::invalid("'" + key + "' is not a join field (code, name).", key);
    }
  }
  if (r.code.empty()) return Error::invalid("Type the class's join code.", "code");
  return r;
}

Outcome<Overrides> parse_comparison(const json& body, bool empty) {
  Overrides o = empty ? Overrides::unquantized() : Overrides{};
  if (auto e = parameter_error(io::overrides_from_json(body, o, false))) return *e;
  return o;
}

ParamsEdit params_edit(json body) {
  return [body = std::move(body)](Params& p) { return io::apply_json(body, p); };
}

OverridesEdit overrides_edit(json body) {
  return [body = std::move(body)](Overrides& o) { return io::overrides_from_json(body, o, true); };
}

Outcome<RunRequest> parse_run(const json& body, const ServiceOptions& options) {
  static constexpr std::string_view kExtra[] = {"compare", "points", "columns"};
  RunRequest r;
  if (auto e = request_params(body, kExtra, options.defaults, r.params, r.compare)) return *e;
  if (auto e = within_samples(r.params, options.max_batch_samples)) return *e;
  r.points = io::kDefaultTrajectoryPoints;
  if (body.contains("points")) {
    const json& v = body["points"];
    if (!v.is_number_integer() || v.get<long long>() < 2 || v.get<long long>() > io::kMaxTrajectoryPoints) {
      return Error::invalid("points must be a whole number from 2 to " + std::to_string(io::kMaxTrajectoryPoints) + ".",
                            "points");
    }
    r.points = v.get<long long>();
  }
  if (!body.contains("columns")) {
    for (std::size_t c = 1; c < kSampleColumns.size(); ++c) r.columns.push_back(c);  // every column but t
    return r;
  }
  const json& v = body["columns"];
  if (!v.is_array() || v.empty() || v.size() > kSampleColumns.size()) {
    return Error::invalid("columns must be a non-empty array of sample column names (see GET /api/schema).", "columns");
  }
  for (const json& name : v) {
    std::size_t c = 0;
    while (c < kSampleColumns.size() && !(name.is_string() && kSampleColumns[c].name == name.get<std::string>())) ++c;
    if (c == kSampleColumns.size()) {
      return Error::invalid("'" + name.dump() + "' is not a sample column (see GET /api/schema).", "columns");
    }
    r.columns.push_back(c);
  }
  return r;
}

Outcome<SweepRequest> parse_sweep(const json& body, const ServiceOptions& options) {
  static constexpr std::string_view kExtra[] = {"compare", "axes"};
  SweepRequest r;
  Params base;
  if (auto e = request_params(body, kExtra, options.defaults, base, r.compare)) return *e;
  r.axes_json = body.contains("axes") ? body["axes"] : json();
  const Error shape = Error::invalid("axes must be an array of one or two sweeps like {\"key\": \"chi\", \"start\": 0, "
                                     "\"stop\": 0.05, \"count\": 64, \"spacing\": \"linear\"}.",
                                     "axes");
  if (!r.axes_json.is_array()) return shape;
  r.axes.resize(r.axes_json.size());  // not parsed yet: the rule on their count reads only that
  if (check_sweep(r.axes, options.batch.max_runs_per_job) == SweepProblem::kAxisCount) return shape;
  for (std::size_t i = 0; i < r.axes.size(); ++i) {
    if (auto e = io::axis_from_json(r.axes_json[i], r.axes[i])) return Error::invalid("axes: " + e->message, "axes");
  }
  if (const auto problem = check_sweep(r.axes, options.batch.max_runs_per_job)) {
    if (*problem == SweepProblem::kSameKey) return Error::invalid("axes: a grid needs two different keys.", "axes");
    return Error::invalid("A sweep may hold at most " + std::to_string(options.batch.max_runs_per_job) +
                              " runs; this one has " + std::to_string(sweep_runs(r.axes)) + ".",
                          "axes");
  }
  if (auto e = parameter_error(sweep_params(base, r.axes, r.compare, r.runs))) return *e;
  for (const Params& p : r.runs) {
    if (auto e = within_samples(p, options.max_batch_samples)) return *e;
  }
  return r;
}

}  // namespace usv::server
