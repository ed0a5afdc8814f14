#include "server/views.hpp"

#include "io/io.hpp"
#include "io/trajectory.hpp"
#include "render/scene.hpp"
#include "scene/scene_builder.hpp"
#include "server/stream_limits.hpp"

namespace usv::server {
namespace {

long long seconds_since_epoch(std::chrono::system_clock::time_point t) {
  return std::chrono::duration_cast<std::chrono::seconds>(t.time_since_epoch()).count();
}

// The keys of `requested` that differ from `in_force`: on-reset values still pending.
json pending_json(const Params& in_force, const Params& requested) {
  json pending = json::object();
  for (const ParamSpec& spec : param_table()) {
    if (spec.get(in_force) != spec.get(requested)) {
      pending[std::string(spec.key)] = io::param_to_json(requested, spec);
    }
  }
  return pending;
}

// The comparison lane's state, or null when there is none.
json comparison_json(const SessionStatusView& v) {
  if (!v.comparison) return nullptr;
  const ComparisonStatus& c = *v.comparison;
  json j = {{"overrides", io::overrides_to_json(c.overrides)},
            {"status", c.status == RunStatus::kDiverged ? "diverged" : "running"},
            {"from_k", c.from_k},
            {"metrics", io::metrics_to_json(c.metrics)}};
  if (c.status == RunStatus::kDiverged) j["reason"] = c.reason;
  return j;
}

// How the run is going: its metrics and how far it is behind real time.
void add_progress(json& j, const SessionStatusView& v) {
  j["metrics"] = io::metrics_to_json(v.metrics);
  j["lag_s"] = v.lag_s;
  j["resyncs"] = v.resyncs;
}

}  // namespace

json status_json(const std::string& id, const std::string& label, const SessionStatusView& v) {
  json j = {{"id", id},
            {"label", label},
            {"status", status_name(v.status)},
            {"params_version", v.params_version},
            {"time_scale", v.time_scale},
            {"t", v.t}};
  if (v.status == SessionStatus::kDiverged) j["reason"] = v.reason;
  if (v.note.index >= 0) {
    j["note"] = {{"index", v.note.index}, {"k", v.note.k}, {"title", v.note.title}, {"text", v.note.text}, {"pause", v.note.pause}};
  }
  if (v.script_left > 0) j["script_left"] = v.script_left;
  return j;
}

json state_json(const SessionView& v) {
  json j = status_json(v.id, v.label, v);
  j["params"] = io::params_to_json(v.in_force);
  j["pending_on_reset"] = pending_json(v.in_force, v.requested);
  j["sensitivity"] = io::sensitivity_to_json(v.in_force);
  j["comparison"] = comparison_json(v);
  if (v.comparison) {
    j["comparison"]["params"] = io::params_to_json(v.cmp_in_force);
    j["comparison"]["pending_on_reset"] = pending_json(v.cmp_in_force, v.cmp_requested);
  }
  return j;
}

json summary_json(const SessionView& v) {
  return {{"id", v.id},
          {"label", v.label},
          {"created", seconds_since_epoch(v.created)},
          {"status", status_name(v.status)},
          {"params", io::params_to_json(v.in_force)},
          {"t", v.t}};
}

json detail_json(const SessionView& v) {
  json j = state_json(v);
  j["sample"] = io::sample_to_json(v.sample, v.in_force);
  add_progress(j, v);
  if (v.comparison) j["comparison"]["sample"] = io::sample_to_json(v.cmp_sample, v.cmp_in_force);
  j["created"] = seconds_since_epoch(v.created);
  return j;
}

namespace {

// The rows' streamed columns as arrays, each named with `prefix`; a row that
// `has` marks absent is null.
void add_columns(json& samples, std::string_view prefix, const std::vector<StreamRow>& rows,
                 const std::vector<char>* has = nullptr) {
  for (std::size_t c = 0; c < kStreamColumns.size(); ++c) {
    json col = json::array();
    for (std::size_t i = 0; i < rows.size(); ++i) {
      col.push_back(has == nullptr || (*has)[i] ? json(rows[i][c]) : json(nullptr));
    }
    samples[std::string(prefix).append(kStreamColumns[c].name)] = std::move(col);
  }
}

}  // namespace

json stream_event_json(const std::string& id, const std::string& label, const StreamBatch& b) {
  json samples = json::object();
  samples["k"] = b.ks;
  add_columns(samples, "", b.rows);
  if (!b.cmp_rows.empty()) add_columns(samples, kComparisonPrefix, b.cmp_rows, &b.cmp_has);
  json j = status_json(id, label, b);
  j["samples"] = std::move(samples);
  add_progress(j, b);
  j["comparison"] = comparison_json(b);
  if (b.skipped > 0) j["skipped"] = b.skipped;
  return j;
}

json sweep_json(const SweepJobView& v) {
  return {{"id", v.id},         {"status", job_status_name(v.status)}, {"total", v.total}, {"done", v.done},
          {"columns", v.columns}, {"axes", v.axes},                     {"rows_from", v.rows_from}, {"rows", v.rows}};
}

json schema_json(const Params& defaults, const BatchOptions& batch_limits) {
  json schema = io::schema_to_json(defaults);
  schema["columns"] = io::columns_to_json();
  for (json& c : schema["columns"]) {  // the comparison's name of each streamed column
    if (c["streamed"]) c["comparison"] = std::string(kComparisonPrefix).append(c["name"].get<std::string>());
  }
  schema["time_scale"] = {{"min", kMinTimeScale}, {"max", kMaxTimeScale}, {"default", kDefaultTimeScale}};
  json streamed = json::array();
  for (const SampleColumn& c : kStreamColumns) streamed.push_back(c.name);
  schema["stream"] = {{"rate_default", kDefaultEventRate},
                      {"rate_max", kMaxEventRate},
                      {"samples_per_s_default", kDefaultSamplesPerSecond},
                      {"samples_per_s_max", kMaxSamplesPerSecond},
                      {"fields", streamed}};
  json cmp_fields = json::array();
  for (const SampleColumn& c : kStreamColumns) cmp_fields.push_back(std::string(kComparisonPrefix).append(c.name));
  json shared = json::array();
  for (const ParamSpec& spec : param_table()) {
    if (shared_with_comparison(spec)) shared.push_back(spec.key);
  }
  schema["comparison"] = {{"prefix", kComparisonPrefix},
                          {"fields", cmp_fields},
                          {"default_overrides", io::overrides_to_json(Overrides::unquantized())},
                          {"shared_keys", shared}};
  // The paper's setting (the table's own defaults, whatever this server's are)
  // and what batch requests may ask for.
  schema["paper"] = io::params_to_json(Params{});
  schema["batch"] = {{"points_default", io::kDefaultTrajectoryPoints},
                     {"points_max", io::kMaxTrajectoryPoints},
                     {"sweep_runs_max", batch_limits.max_runs_per_job},
                     {"sweep_jobs_per_client", batch_limits.max_jobs_per_client}};
  schema["ship"] = {{"picture", io::picture_to_json()},
                    {"rudder_limit_default", render::kDefaultRudderLimitDeg},
                    {"trail_spacing_s", scene::kTrailSpacing_s},
                    {"trail_count", scene::kTrailCount}};
  return schema;
}

}  // namespace usv::server
