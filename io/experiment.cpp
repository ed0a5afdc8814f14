#include "io/experiment.hpp"

#include <cmath>

#include <string>

#include "io/io.hpp"

namespace usv::io {
namespace {

std::optional<ParamError> values_from_json(const json& obj, std::vector<ParamValue>& out) {
  if (!obj.is_object() || obj.empty()) return ParamError{"params", "params must be a non-empty object of parameters"};
  out.clear();
  for (const auto& [key, value] : obj.items()) {
    const ParamSpec* spec = find_param(key);
    if (spec == nullptr) return ParamError{key, "'" + key + "' is not a parameter"};
    double v = 0;
    if (auto e = value_from_json(*spec, value, v)) return e;
    out.push_back({spec, v});
  }
  return std::nullopt;
}

const char* action_name(EventKind k) {
  switch (k) {
    case EventKind::kReset: return "reset";
    case EventKind::kPause: return "pause";
    case EventKind::kResume: return "resume";
    case EventKind::kSwap: return "swap";
    case EventKind::kCompareRemove: return "compare_remove";
    default: return nullptr;
  }
}

}  // namespace

json event_to_json(const ExperimentEvent& e) {
  json j = {{"k", e.k}};
  switch (e.kind) {
    case EventKind::kParams: j["params"] = values_to_json(e.params); break;
    case EventKind::kCompareSet: j["compare"] = overrides_to_json(e.overrides); break;
    case EventKind::kCompareChange: j["compare_change"] = overrides_to_json(e.overrides); break;
    case EventKind::kTimeScale: j["time_scale"] = e.time_scale; break;
    case EventKind::kNote:
      j["note"] = {{"title", e.title}, {"text", e.text}};
      if (e.pause) j["note"]["pause"] = true;
      break;
    default: j["action"] = action_name(e.kind); break;
  }
  return j;
}

json challenge_to_json(const Challenge& c) {
  json goals = json::array();
  for (const ChallengeGoal& g : c.goals) goals.push_back({{"metric", g.metric}, {g.below ? "below" : "above", g.value}});
  return {{"title", c.title}, {"goals", goals}};
}

std::optional<ParamError> challenge_from_json(const json& j, Challenge& out) {
  if (!j.is_object()) return ParamError{"challenge", "A challenge is an object: title, goals."};
  Challenge c;
  for (const auto& [key, value] : j.items()) {
    if (key == "title") {
      if (!value.is_string() || value.get_ref<const std::string&>().size() > kMaxChallengeTitle) {
        return ParamError{key, "title must be a string of at most " + std::to_string(kMaxChallengeTitle) + " bytes."};
      }
      c.title = value.get<std::string>();
      if (has_control_characters(c.title)) {
        return ParamError{key, "title must be a string without control characters."};
      }
    } else if (key == "goals") {
      if (!value.is_array() || value.empty() || value.size() > kMaxGoals) {
        return ParamError{key, "goals must be a list of 1 to " + std::to_string(kMaxGoals) + " goals."};
      }
      for (const json& g : value) {
        static const std::string kGoal =
            "A goal is {\"metric\": a metric's name, \"below\": a number} or {\"metric\": ..., \"above\": a number}.";
        if (!g.is_object() || g.size() != 2 || !g.contains("metric") || !g["metric"].is_string() ||
            (g.contains("below") == g.contains("above"))) {
          return ParamError{"goals", kGoal};
        }
        ChallengeGoal goal;
        goal.metric = g["metric"].get<std::string>();
        goal.below = g.contains("below");
        const json& v = g[goal.below ? "below" : "above"];
        if (!v.is_number() || !std::isfinite(v.get<double>())) return ParamError{"goals", kGoal};
        goal.value = v.get<double>();
        if (!metric_value(goal.metric, Metrics{})) {
          return ParamError{"goals", "'" + goal.metric + "' is not a metric of the metric table (GET /api/schema, \"metrics\")."};
        }
        c.goals.push_back(std::move(goal));
      }
    } else {
      return ParamError{key, "'" + key + "' is not a challenge field (title, goals)."};
    }
  }
  if (c.goals.empty()) return ParamError{"goals", "A challenge needs its goals."};
  out = std::move(c);
  return std::nullopt;
}

json experiment_to_json(const Experiment& x) {
  json events = json::array();
  for (const ExperimentEvent& e : x.events) events.push_back(event_to_json(e));
  json j = {{"format", kExperimentFormat}, {"version", kExperimentVersion}, {"params", params_to_json(x.params)},
            {"time_scale", x.time_scale}, {"events", std::move(events)}};
  if (!x.title.empty()) j["title"] = x.title;
  if (!x.description.empty()) j["description"] = x.description;
  if (x.compare) j["compare"] = overrides_to_json(*x.compare);
  if (x.end_k >= 0) j["end_k"] = x.end_k;
  if (x.challenge) j["challenge"] = challenge_to_json(*x.challenge);
  return j;
}

std::optional<std::string> event_from_json(const json& ej, ExperimentEvent& out) {
  if (!ej.is_object() || !ej.contains("k") || !ej["k"].is_number_integer() || ej["k"].get<long long>() < 0) {
    return "each event is an object with k, a whole number >= 0, and one of params, action, compare, compare_change, "
           "time_scale, note.";
  }
  if (ej.size() != 2) return "an event holds k and exactly one of params, action, compare, compare_change, time_scale, note.";
  ExperimentEvent e;
  e.k = ej["k"].get<long long>();
  for (const auto& [key, value] : ej.items()) {
    if (key == "k") continue;
    if (key == "params") {
      e.kind = EventKind::kParams;
      if (auto err = values_from_json(value, e.params)) return err->message + ".";
    } else if (key == "action") {
      static const std::pair<const char*, EventKind> kActions[] = {{"reset", EventKind::kReset}, {"pause", EventKind::kPause},
          {"resume", EventKind::kResume}, {"swap", EventKind::kSwap}, {"compare_remove", EventKind::kCompareRemove}};
      bool found = false;
      for (const auto& [name, kind] : kActions) {
        if (value == name) {
          e.kind = kind;
          found = true;
        }
      }
      if (!found) return "action must be one of reset, pause, resume, swap, compare_remove.";
    } else if (key == "compare" || key == "compare_change") {
      e.kind = key == "compare" ? EventKind::kCompareSet : EventKind::kCompareChange;
      if (auto errors = overrides_from_json(value, e.overrides, false); !errors.empty()) return errors.front().message;
    } else if (key == "time_scale") {
      if (!value.is_number()) return "time_scale must be a number.";
      e.kind = EventKind::kTimeScale;
      e.time_scale = value.get<double>();
    } else if (key == "note") {
      e.kind = EventKind::kNote;
      if (!value.is_object() || !value.contains("title") || !value["title"].is_string()) return "a note has a title.";
      for (const auto& [nk, nv] : value.items()) {
        if (nk == "title") e.title = nv.get<std::string>();
        else if (nk == "text" && nv.is_string()) e.text = nv.get<std::string>();
        else if (nk == "pause" && nv.is_boolean()) e.pause = nv.get<bool>();
        else return "a note holds title, text (a string) and pause (true or false).";
      }
    } else {
      return "'" + key + "' is not an event field.";
    }
  }
  out = std::move(e);
  return std::nullopt;
}

std::vector<ParamError> experiment_from_json(const json& j, Experiment& out) {
  if (!j.is_object()) return {{"", "An experiment is a JSON object (docs/EXPERIMENTS.md)."}};
  if (!j.contains("version") || !j["version"].is_number_integer() || j["version"].get<long long>() != kExperimentVersion) {
    return {{"version", "This is not a version " + std::to_string(kExperimentVersion) + " experiment (docs/EXPERIMENTS.md)."}};
  }
  Experiment x;
  for (const auto& [key, value] : j.items()) {
    if (key == "version") continue;
    if (key == "format") {
      if (value != kExperimentFormat) return {{"format", std::string("format must be \"") + kExperimentFormat + "\"."}};
    } else if (key == "title" || key == "description") {
      if (!value.is_string() || value.get_ref<const std::string&>().size() > 4000) return {{key, key + " must be a string."}};
      (key == "title" ? x.title : x.description) = value.get<std::string>();
    } else if (key == "params") {
      // Relative to the table's own defaults, so that a file replays the same on any server.
      if (auto errors = set_from_json(value, x.params); !errors.empty()) return errors;
    } else if (key == "compare") {
      x.compare.emplace();
      if (auto errors = overrides_from_json(value, *x.compare, false); !errors.empty()) return errors;
    } else if (key == "time_scale") {
      if (!value.is_number() || !(value.get<double>() > 0)) return {{key, "time_scale must be a positive number."}};
      x.time_scale = value.get<double>();
    } else if (key == "end_k") {
      if (!value.is_number_integer() || value.get<long long>() < 0) return {{key, "end_k must be a whole number >= 0."}};
      x.end_k = value.get<long long>();
    } else if (key == "events") {
      if (!value.is_array()) return {{key, "events must be an array."}};
    } else if (key == "challenge") {
      x.challenge.emplace();
      if (auto why = challenge_from_json(value, *x.challenge)) return {{key, why->message}};
    } else {
      return {{key, "'" + key + "' is not a key of an experiment (format, version, title, description, params, compare, "
                    "time_scale, events, end_k, challenge)."}};
    }
  }
  if (j.contains("events")) {
    const json& events = j["events"];
    for (std::size_t i = 0; i < events.size(); ++i) {
      ExperimentEvent e;
      if (auto why = event_from_json(events[i], e)) return {{"events", "events[" + std::to_string(i) + "]: " + *why}};
      x.events.push_back(std::move(e));
    }
  }
  if (auto errors = validate_experiment(x); !errors.empty()) return errors;
  out = std::move(x);
  return {};
}

std::optional<std::string> experiment_from_text(std::string_view text, Experiment& out) {
  ParsedJson parsed = parse_json_object(text);
  if (!parsed.error.empty()) return parsed.error;
  std::vector<ParamError> errors = experiment_from_json(parsed.value, out);
  if (!errors.empty()) return errors.front().message;
  return std::nullopt;
}

}  // namespace usv::io
