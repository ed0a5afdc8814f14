// Request bodies (JSON objects) turned into the service's typed requests,
// every rule of a request checked here, once: the keys, their values, the
// limits of a batch run or a sweep. What depends on the server's state (a
// session that exists, a token, the server's capacity) is the service's.
#pragma once

#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "server/outcome.hpp"
#include "server/service.hpp"

namespace usv::server {

inline constexpr std::size_t kMaxLabel = 80;

// The body as a JSON object; an empty body is {} when `allow_empty`.
Outcome<nlohmann::json> parse_body(const std::string& body, bool allow_empty);

// POST /api/sessions: a label, and parameters with a comparison, or an experiment.
Outcome<NewSession> parse_new_session(const nlohmann::json& body, const Params& defaults);
// POST .../control: an action, a time scale, or both.
Outcome<ControlRequest> parse_control(const nlohmann::json& body);
// POST .../notes: a title (1 to kMaxNoteTitle characters), a text (at most
// kMaxNoteText) and whether the run pauses there.
Outcome<NoteRequest> parse_note(const nlohmann::json& body);
// PUT .../comparison: its overrides; an empty body (`empty`) is the default
// comparison, every channel unquantized.
Outcome<Overrides> parse_comparison(const nlohmann::json& body, bool empty);
// PATCH .../params and PATCH .../comparison: the edits the body makes.
ParamsEdit params_edit(nlohmann::json body);
OverridesEdit overrides_edit(nlohmann::json body);

// POST /api/classes: a class from the live setup (params, with compare
// inside), a lesson or an experiment; PUT .../challenge; POST /api/join.
// The lesson is looked up by the service.
struct NewClassRequest : NewClass {
  std::string lesson;
};
Outcome<NewClassRequest> parse_new_class(const nlohmann::json& body, const Params& defaults);
Outcome<Challenge> parse_challenge(const nlohmann::json& body);
Outcome<JoinRequest> parse_join(const nlohmann::json& body);

// POST /api/runs and POST /api/sweeps, within the options' limits.
Outcome<RunRequest> parse_run(const nlohmann::json& body, const ServiceOptions& options);
Outcome<SweepRequest> parse_sweep(const nlohmann::json& body, const ServiceOptions& options);

}  // namespace usv::server
