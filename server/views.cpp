#include "server/views.hpp"

#include <cctype>

#include "io/experiment.hpp"
#include "io/io.hpp"
#include "io/trajectory.hpp"
#include "render/scene.hpp"
#include "scene/scene_builder.hpp"
#include "server/stream_limits.hpp"
#include "sim/metric_table.hpp"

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

using io::as_object;
using io::slot;

void erase_key(json::object_t& o, std::string_view key) {
  if (const auto it = o.find(key); it != o.end()) o.erase(it);
}

// The comparison lane's state into `j`, or null when there is none.
void comparison_into(json& j, const SessionStatusView& v) {
  if (!v.comparison) {
    j = nullptr;
    return;
  }
  const ComparisonStatus& c = *v.comparison;
  json::object_t& o = as_object(j);
  slot(o, "overrides") = io::overrides_to_json(c.overrides);
  io::set_string(slot(o, "status"), c.status == RunStatus::kDiverged ? "diverged" : "running");
  slot(o, "from_k") = c.from_k;
  io::metrics_into(as_object(slot(o, "metrics")), c.metrics);
  if (c.status == RunStatus::kDiverged) io::set_string(slot(o, "reason"), c.reason);
  else erase_key(o, "reason");
}

json comparison_json(const SessionStatusView& v) {
  json j;
  comparison_into(j, v);
  return j;
}

// How the run is going: its metrics and how far it is behind real time.
void progress_into(json::object_t& o, const SessionStatusView& v) {
  io::metrics_into(as_object(slot(o, "metrics")), v.metrics);
  slot(o, "lag_s") = v.lag_s;
  slot(o, "resyncs") = v.resyncs;
}

void add_progress(json& j, const SessionStatusView& v) { progress_into(as_object(j), v); }

void status_into(json::object_t& o, const std::string& id, const std::string& label, const SessionStatusView& v) {
  io::set_string(slot(o, "id"), id);
  io::set_string(slot(o, "label"), label);
  io::set_string(slot(o, "status"), status_name(v.status));
  slot(o, "params_version") = v.params_version;
  slot(o, "time_scale") = v.time_scale;
  slot(o, "t") = v.t;
  if (v.status == SessionStatus::kDiverged) io::set_string(slot(o, "reason"), v.reason);
  else erase_key(o, "reason");
  if (v.note.index >= 0) {
    slot(o, "note") = {{"index", v.note.index}, {"k", v.note.k}, {"title", v.note.title}, {"text", v.note.text}, {"pause", v.note.pause}};
  } else {
    erase_key(o, "note");
  }
  if (v.script_left > 0) slot(o, "script_left") = v.script_left;
  else erase_key(o, "script_left");
}

}  // namespace

json status_json(const std::string& id, const std::string& label, const SessionStatusView& v) {
  json j;
  status_into(as_object(j), id, label, v);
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

// Column c of the rows as the array `key`; a row that `has` marks absent is
// null. Written over the array already there.
void column_into(json::object_t& samples, const std::string& key, const std::vector<StreamRow>& rows, std::size_t c,
                 const std::vector<char>* has = nullptr) {
  json& col = slot(samples, key);
  if (!col.is_array()) col = json::array();
  json::array_t& a = *col.get_ptr<json::array_t*>();
  a.resize(rows.size());
  for (std::size_t i = 0; i < rows.size(); ++i) {
    if (has == nullptr || (*has)[i]) a[i] = rows[i][c];
    else a[i] = nullptr;
  }
}

// The rows' streamed columns as arrays, each named with `prefix`.
void columns_into(json::object_t& samples, std::string_view prefix, const std::vector<StreamRow>& rows,
                  const std::vector<char>* has = nullptr) {
  std::string key(prefix);
  for (std::size_t c = 0; c < kStreamColumns.size(); ++c) {
    key.resize(prefix.size());
    column_into(samples, key.append(kStreamColumns[c].name), rows, c, has);
  }
}

void stream_event_into(json::object_t& o, const std::string& id, const std::string& label, const StreamBatch& b) {
  status_into(o, id, label, b);
  json::object_t& columns = as_object(slot(o, "samples"));
  slot(columns, "k") = b.ks;
  columns_into(columns, "", b.rows);
  // The receivers' values while the link is on (section 14): what the
  // controller and the ship hold, to plot over what was sent.
  for (std::size_t c = 0; c < kLinkColumns.size(); ++c) {
    const std::string key(kLinkColumns[c].name);
    if (b.link) column_into(columns, key, b.rows, kStreamColumnCount + c);
    else erase_key(columns, key);
  }
  if (!b.cmp_rows.empty()) {
    columns_into(columns, kComparisonPrefix, b.cmp_rows, &b.cmp_has);
  } else if (columns.size() > kStreamColumns.size() + 1 + (b.link ? kLinkColumns.size() : 0)) {  // the comparison's, from an earlier event
    std::string key(kComparisonPrefix);
    for (const SampleColumn& c : kStreamColumns) {
      key.resize(kComparisonPrefix.size());
      erase_key(columns, key.append(c.name));
    }
  }
  progress_into(o, b);
  comparison_into(slot(o, "comparison"), b);
  if (b.skipped > 0) slot(o, "skipped") = b.skipped;
  else erase_key(o, "skipped");
}

}  // namespace

json stream_event_json(const std::string& id, const std::string& label, const StreamBatch& b) {
  json j;
  stream_event_into(as_object(j), id, label, b);
  return j;
}

const std::string& StreamEventWriter::write(const std::string& id, const std::string& label, const StreamBatch& b) {
  stream_event_into(as_object(doc_), id, label, b);
  // The event's id is the sample index of its last row: a client that
  // reconnects with it (Last-Event-ID) continues with the next sample.
  text_.assign("id: ").append(std::to_string(b.last_k)).append("\ndata: ");
  text_ += doc_.dump(-1, ' ', false, json::error_handler_t::replace);
  text_ += "\n\n";
  return text_;
}

json sweep_json(const SweepJobView& v) {
  return {{"id", v.id},         {"status", job_status_name(v.status)}, {"total", v.total}, {"done", v.done},
          {"columns", v.columns}, {"axes", v.axes},                     {"rows_from", v.rows_from}, {"rows", v.rows}};
}

json challenge_to_json(const Challenge& c) {
  json goals = json::array();
  for (const ChallengeGoal& g : c.goals) goals.push_back({{"metric", g.metric}, {g.below ? "below" : "above", g.value}});
  return {{"title", c.title}, {"goals", goals}};
}

namespace {

// The tile's figures: the studied key's value, the tracking error and the
// three channels' bits a second (fixed code), NaN as null.
json tile_json(const StudentTile& t) {
  json j = {{"id", t.id}, {"name", t.name}, {"session", t.session}, {"present", t.present}};
  if (!t.present) return j;
  j["status"] = status_name(t.status);
  j["t"] = t.t;
  j["value"] = t.value;
  for (const char* m : {"rms_heading_error", "max_abs_heading_error", "bits_per_s_fixed"}) j[m] = *metric_value(m, t.metrics);
  j["settled"] = t.metrics.error_samples > 0;
  j["psi"] = t.psi;
  j["psi_d"] = t.psi_d;
  j["rudder"] = t.rudder;
  j["met"] = t.met;
  return j;
}

}  // namespace

json student_class_json(const ClassView& v) {
  json j = {{"id", v.id}, {"title", v.title}, {"study", v.study}, {"mode", class_mode_name(v.mode)},
            {"challenge", v.challenge ? challenge_to_json(*v.challenge) : json(nullptr)}};
  if (v.met) j["met"] = *v.met;
  return j;
}

json class_json(const ClassView& v, bool with_students) {
  json j = student_class_json(v);
  j["code"] = v.code;
  j["params"] = io::params_to_json(v.setup.params);
  j["spotlight"] = v.spotlight.empty() ? json(nullptr) : json(v.spotlight);
  if (with_students) {
    json tiles = json::array();
    for (const StudentTile& t : v.students) tiles.push_back(tile_json(t));
    j["students"] = std::move(tiles);
  }
  j["size"] = v.students.size();
  return j;
}

namespace {

// A CSV field: quoted when it must be, and a text a spreadsheet would take
// for a formula (=, +, -, @) led by an apostrophe.
std::string csv_field(const std::string& s) {
  std::string v;
  if (!s.empty() && std::string_view("=+-@").find(s.front()) != std::string_view::npos) v += '\'';
  v += s;
  if (v.find_first_of(",\"\r\n") == std::string::npos) return v;
  std::string q(1, '"');
  for (const char c : v) {
    q += c;
    if (c == '"') q += c;
  }
  q += '"';
  return q;
}

}  // namespace

std::string class_results_csv(const ClassView& v) {
  // The setting's columns: the studied key, then every key a run differs from the setup in.
  std::vector<const ParamSpec*> keys;
  if (const ParamSpec* s = find_param(v.study)) keys.push_back(s);
  for (const ParamSpec& spec : param_table()) {
    if (&spec == keys.front()) continue;
    for (const StudentTile& t : v.students) {
      if (t.present && spec.get(t.requested) != spec.get(v.setup.params)) {
        keys.push_back(&spec);
        break;
      }
    }
  }
  std::vector<std::pair<std::string, std::size_t>> metrics;  // name (a per-channel one with its suffix)
  for (const MetricColumn& c : kMetricColumns) {
    if (!c.in_sweep || c.source != MetricSource::kMetrics) continue;
    if (!c.per_channel) metrics.emplace_back(std::string(c.name), 0);
    else for (const MetricChannel& ch : kMetricChannels) metrics.emplace_back(std::string(c.name) + "_" + std::string(ch.suffix), 0);
  }
  std::string out = "student,name,present,status,t";
  for (const ParamSpec* k : keys) out.append(",").append(k->key);
  for (const auto& m : metrics) out.append(",").append(m.first);
  out += ",met\n";
  for (const StudentTile& t : v.students) {
    out += csv_field(t.id) + "," + csv_field(t.name) + "," + (t.present ? "true" : "false") + ",";
    if (t.present) out += std::string(status_name(t.status)) + "," + format_number(t.t);
    else out += ",";
    for (const ParamSpec* k : keys) {
      out += ',';
      if (t.present) out += format_number(k->get(t.requested));
    }
    for (const auto& m : metrics) {
      out += ',';
      if (t.present) out += format_number(*metric_value(m.first, t.metrics));
    }
    out += std::string(",") + (t.present && t.met ? "true" : "false") + "\n";
  }
  return out;
}

namespace {

// A file name's part made of a student's name: letters, digits, '-' and '_' only.
std::string file_part(const std::string& name) {
  std::string out;
  for (const unsigned char c : name) {
    if (std::isalnum(c) || c == '-' || c == '_') out += static_cast<char>(c);
    else if (!out.empty() && out.back() != '-') out += '-';
    if (out.size() >= 32) break;
  }
  return out;
}

}  // namespace

std::vector<ArchiveFile> class_archive_files(const std::vector<Classes::StudentExperiment>& xs) {
  std::vector<ArchiveFile> files(1);
  json index = json::array();
  for (const auto& x : xs) {
    const std::string part = file_part(x.name);
    std::string name = x.student;
    if (!part.empty()) name.append("-").append(part);
    name += ".json";
    index.push_back({{"student", x.student}, {"name", x.name}, {"file", name}});
    files.push_back({name, io::experiment_to_json(x.experiment).dump(1) + "\n"});
  }
  files[0] = {"students.json", index.dump(1) + "\n"};
  return files;
}

json schema_json(const Params& defaults, const BatchOptions& batch_limits) {
  json schema = io::schema_to_json(defaults);
  schema["columns"] = io::columns_to_json();
  for (json& c : schema["columns"]) {  // the comparison's name of each streamed column
    if (c["streamed"]) c["comparison"] = std::string(kComparisonPrefix).append(c["name"].get<std::string>());
  }
  schema["metrics"] = io::metrics_table_to_json();
  schema["time_scale"] = {{"min", kMinTimeScale}, {"max", kMaxTimeScale}, {"default", kDefaultTimeScale}};
  json streamed = json::array();
  for (const SampleColumn& c : kStreamColumns) streamed.push_back(c.name);
  json link_fields = json::array();  // streamed while the link is on
  for (const SampleColumn& c : kLinkColumns) link_fields.push_back(c.name);
  schema["stream"] = {{"rate_default", kDefaultEventRate},
                      {"rate_max", kMaxEventRate},
                      {"samples_per_s_default", kDefaultSamplesPerSecond},
                      {"samples_per_s_max", kMaxSamplesPerSecond},
                      {"fields", streamed},
                      {"link_fields", link_fields}};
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
