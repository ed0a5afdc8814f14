// Experiment files as JSON (docs/EXPERIMENTS.md): version 1.
#pragma once

#include <nlohmann/json.hpp>

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "sim/experiment.hpp"

namespace usv::io {

inline constexpr int kExperimentVersion = 1;
inline constexpr const char* kExperimentFormat = "usv-heading-lab experiment";

nlohmann::json experiment_to_json(const Experiment& x);
// One event of an experiment's "events", both ways (the journal keeps
// events one by one). Reading checks its form only (validate_experiment and
// check_event check what it does); on a problem `out` is unchanged.
nlohmann::json event_to_json(const ExperimentEvent& e);
std::optional<std::string> event_from_json(const nlohmann::json& j, ExperimentEvent& out);
// Reads and validates (validate_experiment) a file's JSON: an unknown key,
// an unknown version or format, a bad value or an event out of order is an
// error naming it, and `out` is then unchanged.
std::vector<ParamError> experiment_from_json(const nlohmann::json& j, Experiment& out);
// The same from a document's text (a lesson file, a journal's record): the
// first problem, its JSON's or its content's, or nullopt with `out` set.
std::optional<std::string> experiment_from_text(std::string_view text, Experiment& out);

// A challenge (sim/challenge.hpp) to and from JSON: {"title": ..., "goals":
// [{"metric": a metric's name, "below" or "above": a number}, ...]}; the
// error names the field at fault.
nlohmann::json challenge_to_json(const Challenge& c);
std::optional<ParamError> challenge_from_json(const nlohmann::json& j, Challenge& out);

}  // namespace usv::io
