#include "server/requests.hpp"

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
