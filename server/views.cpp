#include "server/views.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cstdint>
#include <cctype>
#include <charconv>
#include <cmath>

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

// The latest note the run reached.
json note_json(const NoteView& n) {
  return {{"index", n.index}, {"k", n.k}, {"title", n.title}, {"text", n.text}, {"pause", n.pause}};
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
  if (v.note.index >= 0) slot(o, "note") = note_json(v.note);
  if (v.script_left > 0) slot(o, "script_left") = v.script_left;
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

// Column c of the rows as the array `key`; a row that `has` marks absent is null.
void column_into(json::object_t& samples, const std::string& key, const std::vector<StreamRow>& rows, std::size_t c,
                 const std::vector<char>* has = nullptr) {
  json::array_t a(rows.size());
  for (std::size_t i = 0; i < rows.size(); ++i) {
    if (has == nullptr || (*has)[i]) a[i] = rows[i][c];
  }
  samples[key] = std::move(a);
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

// Every key of a stream event but its samples.
void stream_event_into(json::object_t& o, const std::string& id, const std::string& label, const StreamBatch& b) {
  status_into(o, id, label, b);
  progress_into(o, b);
  comparison_into(slot(o, "comparison"), b);
  if (b.skipped > 0) slot(o, "skipped") = b.skipped;
}

// The samples of an event as a JSON object (stream_event_json's: the
// writer writes the same as text).
void samples_into(json::object_t& columns, const StreamBatch& b) {
  slot(columns, "k") = b.ks;
  columns_into(columns, "", b.rows);
  // The receivers' values while the link is on (section 14): what the
  // controller and the ship hold, to plot over what was sent.
  if (b.link) {
    for (std::size_t c = 0; c < kLinkColumns.size(); ++c) column_into(columns, std::string(kLinkColumns[c].name), b.rows, kStreamColumnCount + c);
  }
  if (!b.cmp_rows.empty()) columns_into(columns, kComparisonPrefix, b.cmp_rows, &b.cmp_has);
}

// One column of an event's samples: the sample numbers, a streamed column of
// the rows, a receiver's column, or the comparison's.
struct EventColumn {
  std::string name;
  enum Source { kK, kRows, kComparison } source;
  std::size_t c;
};

// The columns an event carries, in the order of a JSON object's keys (by
// name, as nlohmann's objects keep them), for each shape of event: with the
// link on or not, with a comparison or not.
const std::vector<EventColumn>& event_columns(bool link, bool comparison) {
  static const std::array<std::vector<EventColumn>, 4> shapes = [] {
    std::array<std::vector<EventColumn>, 4> out;
    for (int shape = 0; shape < 4; ++shape) {
      std::vector<EventColumn>& v = out[static_cast<std::size_t>(shape)];
      v.push_back({"k", EventColumn::kK, 0});
      for (std::size_t c = 0; c < kStreamColumns.size(); ++c) v.push_back({std::string(kStreamColumns[c].name), EventColumn::kRows, c});
      if ((shape & 1) != 0) {
        for (std::size_t c = 0; c < kLinkColumns.size(); ++c) {
          v.push_back({std::string(kLinkColumns[c].name), EventColumn::kRows, kStreamColumnCount + c});
        }
      }
      if ((shape & 2) != 0) {
        for (std::size_t c = 0; c < kStreamColumns.size(); ++c) {
          v.push_back({std::string(kComparisonPrefix).append(kStreamColumns[c].name), EventColumn::kComparison, c});
        }
      }
      std::sort(v.begin(), v.end(), [](const EventColumn& a, const EventColumn& b) { return a.name < b.name; });
    }
    return out;
  }();
  return shapes[(link ? 1u : 0u) + (comparison ? 2u : 0u)];
}

// The samples object as text: what samples_into makes, dumped.
void append_samples(std::string& out, const StreamBatch& b) {
  out += '{';
  bool first = true;
  for (const EventColumn& col : event_columns(b.link, !b.cmp_rows.empty())) {
    if (!first) out += ',';
    first = false;
    out.append("\"").append(col.name).append("\":[");
    const std::size_t n = col.source == EventColumn::kK ? b.ks.size() : b.rows.size();
    // A value the row before had, to the bit, is the same text: quantized
    // columns, the rudder and the constant bounds repeat most of the time,
    // and a number's text costs tens of nanoseconds.
    std::uint64_t prev_bits = 0;
    char prev_text[32];
    std::size_t prev_len = 0;
    auto number = [&](double v) {
      const auto bits = std::bit_cast<std::uint64_t>(v);
      if (prev_len > 0 && bits == prev_bits) {
        out.append(prev_text, prev_len);
        return;
      }
      const std::size_t at = out.size();
      io::append_json_number(out, v);
      prev_len = out.size() - at <= sizeof prev_text ? out.size() - at : 0;  // a number's text is at most 26 bytes
      out.copy(prev_text, prev_len, at);
      prev_bits = bits;
    };
    for (std::size_t i = 0; i < n; ++i) {
      if (i > 0) out += ',';
      if (col.source == EventColumn::kK) {
        io::append_json_number(out, b.ks[i]);
      } else if (col.source == EventColumn::kRows) {
        number(b.rows[i][col.c]);
      } else if (b.cmp_has[i]) {
        number(b.cmp_rows[i][col.c]);
      } else {
        out += "null";
        prev_len = 0;
      }
    }
    out += ']';
  }
  out += '}';
}

}  // namespace

json stream_event_json(const std::string& id, const std::string& label, const StreamBatch& b) {
  json j;
  stream_event_into(as_object(j), id, label, b);
  samples_into(as_object(slot(as_object(j), "samples")), b);
  return j;
}

const std::string& StreamEventWriter::write(std::string& t, const std::string& id, const std::string& label, const StreamBatch& b) {
  const auto dumped = [](const json& j) { return j.dump(-1, ' ', false, json::error_handler_t::replace); };
  if (id != id_ || id_json_.empty()) id_ = id, id_json_ = dumped(id);
  if (label != label_ || label_json_.empty()) label_ = label, label_json_ = dumped(label);
  t.reserve(last_size_ + last_size_ / 8 + 64);
  // The event's id is the stream position of its last row: a client that
  // reconnects with it (Last-Event-ID) continues with the next sample.
  t.assign("id: ");
  io::append_json_number(t, b.last_k);
  // Keys by name, as stream_event_json's object keeps them.
  t.append("\ndata: {\"comparison\":");
  if (b.comparison) t += dumped(comparison_json(b));
  else t += "null";
  t.append(",\"id\":").append(id_json_).append(",\"label\":").append(label_json_).append(",\"lag_s\":");
  io::append_json_number(t, b.lag_s);
  t.append(",\"metrics\":");
  io::append_metrics_json(t, b.metrics);
  if (b.note.index >= 0) {
    if (b.note.index != note_index_) {
      note_index_ = b.note.index;
      note_json_ = dumped(note_json(b.note));
    }
    t.append(",\"note\":").append(note_json_);
  }
  t.append(",\"params_version\":");
  io::append_json_number(t, static_cast<long long>(b.params_version));
  if (b.status == SessionStatus::kDiverged) t.append(",\"reason\":").append(dumped(b.reason));
  t.append(",\"resyncs\":");
  io::append_json_number(t, b.resyncs);
  t.append(",\"samples\":");
  append_samples(t, b);
  if (b.script_left > 0) {
    t.append(",\"script_left\":");
    io::append_json_number(t, b.script_left);
  }
  if (b.skipped > 0) {
    t.append(",\"skipped\":");
    io::append_json_number(t, b.skipped);
  }
  t.append(",\"status\":\"").append(status_name(b.status)).append("\",\"t\":");
  io::append_json_number(t, b.t);
  t.append(",\"time_scale\":");
  io::append_json_number(t, b.time_scale);
  t += "}\n\n";
  last_size_ = t.size();
  return t;
}

json sweep_json(const SweepJobView& v) {
  return {{"id", v.id},         {"status", job_status_name(v.status)}, {"total", v.total}, {"done", v.done},
          {"columns", v.columns}, {"axes", v.axes},                     {"rows_from", v.rows_from}, {"rows", v.rows}};
}

namespace {

// A tile as JSON text: who, and for a present run its status, the studied
// key's value, the tracking error and the three channels' bits a second
// (fixed code), its heading, desired heading and rudder, and whether it
// meets the challenge; NaN as null. Written straight as text: the teacher's
// view holds a tile a student (1,000) twice a second.
void append_tile(std::string& out, const StudentTile& t) {
  const auto str = [&](std::string_view key, const std::string& v) {
    out.append(",\"").append(key).append("\":").append(json(v).dump(-1, ' ', false, json::error_handler_t::replace));
  };
  const auto num = [&](std::string_view key, double v) {
    out.append(",\"").append(key).append("\":");
    io::append_json_number(out, v);
  };
  const auto flag = [&](std::string_view key, bool v) { out.append(",\"").append(key).append(v ? "\":true" : "\":false"); };
  out += "{\"id\":" + json(t.id).dump();
  str("name", t.name);
  flag("present", t.present);
  str("session", t.session);
  if (t.present) {
    num("bits_per_s_fixed", *metric_value("bits_per_s_fixed", t.run.metrics));
    num("max_abs_heading_error", *metric_value("max_abs_heading_error", t.run.metrics));
    flag("met", t.met);
    num("psi", t.run.psi);
    num("psi_d", t.run.psi_d);
    num("rms_heading_error", *metric_value("rms_heading_error", t.run.metrics));
    num("rudder", t.run.rudder);
    flag("settled", t.run.metrics.error_samples > 0);
    str("status", status_name(t.run.status));
    num("t", t.run.t);
    num("value", t.run.value);
  }
  out += '}';
}

}  // namespace

json student_class_json(const ClassView& v) {
  json j = {{"id", v.id}, {"title", v.title}, {"study", v.study}, {"mode", class_mode_name(v.mode)},
            {"challenge", v.challenge ? io::challenge_to_json(*v.challenge) : json(nullptr)}};
  if (v.met) j["met"] = *v.met;
  return j;
}

json class_json(const ClassView& v, bool with_students) {
  if (with_students) return json::parse(class_view_text(v));
  json j = student_class_json(v);
  j["code"] = v.code;
  j["params"] = io::params_to_json(v.params);
  j["spotlight"] = v.spotlight.empty() ? json(nullptr) : json(v.spotlight);
  j["size"] = v.students.size();
  return j;
}

std::string class_view_text(const ClassView& v) {
  std::string out = class_json(v, false).dump(-1, ' ', false, json::error_handler_t::replace);
  out.pop_back();  // the object's '}': the tiles go last
  out += ",\"students\":[";
  out.reserve(out.size() + v.students.size() * 320);
  for (std::size_t i = 0; i < v.students.size(); ++i) {
    if (i > 0) out += ',';
    append_tile(out, v.students[i]);
  }
  out += "]}";
  return out;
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
      if (t.present && spec.get(t.requested) != spec.get(v.params)) {
        keys.push_back(&spec);
        break;
      }
    }
  }
  std::vector<std::string> metrics;  // a per-channel one's name with its channel's suffix
  for (const MetricColumn& c : kMetricColumns) {
    if (!c.in_sweep || c.source != MetricSource::kMetrics) continue;
    if (!c.per_channel) metrics.emplace_back(c.name);
    else for (const MetricChannel& ch : kMetricChannels) metrics.push_back(std::string(c.name) + "_" + std::string(ch.suffix));
  }
  std::string out = "student,name,present,status,t";
  for (const ParamSpec* k : keys) out.append(",").append(k->key);
  for (const std::string& m : metrics) out.append(",").append(m);
  out += ",met\n";
  for (const StudentTile& t : v.students) {
    out += csv_field(t.id) + "," + csv_field(t.name) + "," + (t.present ? "true" : "false") + ",";
    if (t.present) out += std::string(status_name(t.run.status)) + "," + format_number(t.run.t);
    else out += ",";
    for (const ParamSpec* k : keys) {
      out += ',';
      if (t.present) out += format_number(k->get(t.requested));
    }
    for (const std::string& m : metrics) {
      out += ',';
      if (t.present) out += format_number(*metric_value(m, t.run.metrics));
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
