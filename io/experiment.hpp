// Experiment files as JSON (docs/EXPERIMENTS.md): version 1.
#pragma once

#include <nlohmann/json.hpp>

#include <vector>

#include "sim/experiment.hpp"

namespace usv::io {

inline constexpr int kExperimentVersion = 1;
inline constexpr const char* kExperimentFormat = "usv-heading-lab experiment";

nlohmann::json experiment_to_json(const Experiment& x);
// Reads and validates (validate_experiment) a file's JSON: an unknown key,
// an unknown version or format, a bad value or an event out of order is an
// error naming it, and `out` is then unchanged.
std::vector<ParamError> experiment_from_json(const nlohmann::json& j, Experiment& out);

}  // namespace usv::io
