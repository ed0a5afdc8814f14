// Conversions between the simulation's plain structs and the outside world:
// JSON (config files, the HTTP API, summaries) and CSV rows. Every parameter
// goes through sim/params.hpp's table and validate(), every sample column
// through sim/sample.hpp's table. No command-line parsing, no printing.
#pragma once

#include <nlohmann/json.hpp>

#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "render/scene.hpp"
#include "sim/comparison.hpp"
#include "sim/params.hpp"
#include "sim/simulation.hpp"
#include "sim/sweep.hpp"

namespace usv::io {

using nlohmann::json;

// A parsed body or file: the JSON, or the reason it is not acceptable JSON
// (malformed, duplicate top-level key). Never throws.
struct ParsedJson {
  json value;
  std::string error;
};
ParsedJson parse_json_object(std::string_view text);

// Applies the keys of a JSON object to `base` strictly: every key must be a
// parameter (or listed in `extra_keys`, which are skipped), numbers must be
// JSON numbers and finite, choices must be one of their names. Then
// validate()s the result. On any problem returns every problem and leaves
// `base` unchanged; otherwise writes the new parameters into `base`.
// The same key and type checks without validate(): for a config file that
// flags may still override.
std::vector<ParamError> set_from_json(const json& obj, Params& base,
                                      std::span<const std::string_view> extra_keys = {});
std::vector<ParamError> apply_json(const json& obj, Params& base,
                                   std::span<const std::string_view> extra_keys = {});

// One parameter's JSON value as the table's double (a choice's index), with
// the key and type checks of set_from_json.
std::optional<ParamError> value_from_json(const ParamSpec& spec, const json& value, double& out);

// Applies a JSON object of the comparison's parameters to `o`: every key a
// parameter the comparison may override, values typed as in set_from_json;
// with null_erases, a null value removes that override. On any problem
// returns every problem and leaves `o` unchanged. Ranges are
// validate_comparison()'s (the caller knows the main loop's parameters).
std::vector<ParamError> overrides_from_json(const json& obj, Overrides& o, bool null_erases);
// Parameter values by key: a number, or a choice's name.
json values_to_json(std::span<const ParamValue> values);
json overrides_to_json(const Overrides& o);

json params_to_json(const Params& p);
// One parameter's value: a number, or a choice's name.
json param_to_json(const Params& p, const ParamSpec& spec);
// The parameter table, with `defaults` as each row's default.
json schema_to_json(const Params& defaults = Params{});
json metrics_to_json(const Metrics& m);
// The same object's keys written into `o` (an object that holds others: a
// detail's, a comparison's).
void metrics_into(json::object_t& o, const Metrics& m);
// The same object as JSON text appended to `out`, its keys in the order
// of a JSON object's (by name), every number as append_json_number writes
// it: what metrics_to_json(m).dump() reads back as, number for number (a
// stream event's metrics, 30 times a second a client).
void append_metrics_json(std::string& out, const Metrics& m);
// Whether `s` holds a control character (below 0x20, or DEL): a title or a
// name shown as text on other screens holds none.
inline bool has_control_characters(std::string_view s) {
  for (const unsigned char c : s) {
    if (c < 0x20 || c == 0x7f) return true;
  }
  return false;
}
// A number as JSON text: the shortest that reads back as the same double
// (std::to_chars), a whole one with ".0" as nlohmann's dump writes it;
// null when it is not finite.
void append_json_number(std::string& out, double v);
void append_json_number(std::string& out, long long v);
// The metric table (sim/metric_table.hpp): every column with its names (one
// per channel for a per-channel one), unit, label and where it appears, and
// the channels.
json metrics_table_to_json();

// o[key], made (null) when absent, found without building a key string.
inline json& slot(json::object_t& o, std::string_view key) {
  const auto it = o.find(key);
  return it != o.end() ? it->second : o.emplace(std::string(key), nullptr).first->second;
}
// `j` as an object (made one, empty, when it is not), to fill with slot().
inline json::object_t& as_object(json& j) {
  if (!j.is_object()) j = json::object();
  return *j.get_ptr<json::object_t*>();
}
// Sets a JSON value to `s`, reusing its buffer when it is a string already.
inline void set_string(json& j, std::string_view s) {
  if (auto* p = j.get_ptr<std::string*>()) p->assign(s);
  else j = std::string(s);
}
// How far one level of Q(psi) and Q(r) moves tau (sim/sensitivity.hpp).
json sensitivity_to_json(const Params& p);
json errors_to_json(const std::vector<ParamError>& errors);
// The summary object the CLI writes for a run.
json summary_to_json(const Params& p, const RunResult& r);

// The comparison's summary: summary_to_json of its combined parameters, and
// its overrides.
json comparison_summary_to_json(const Params& main, const Overrides& o, const RunResult& r);

// The sample-column table as JSON rows (name, unit, label, description,
// streamed), for the schema.
json columns_to_json();
// Every column of the table for one sample, keyed by name, plus k.
json sample_to_json(const Sample& s, const Params& p);

// CSV of the sample-column table: the header line and one row a sample.
// With a comparison, its columns follow, each name with kComparisonPrefix,
// and a row whose comparison has diverged leaves them empty (cmp null).
// with_link: the receivers' columns (kLinkColumns) after each block's, for
// a run whose link is not ideal (docs/MODEL.md, section 14).
std::string csv_header(bool with_comparison = false, bool with_link = false);
void append_csv_row(std::string& out, const Sample& s, const Params& p, bool with_link = false);
void append_csv_row(std::string& out, const Sample& s, const Params& p, const Sample* cmp, const Params& cmp_p,
                    bool with_link = false);
// What each channel's link did (sent, lost, ... per channel): a summary's
// "link" object, present only when the link is not ideal.
json link_to_json(const Metrics& m);

// A sweep's table (the CLI's CSV, the server's sweep results): one row a run,
// the swept keys' values, then the run's metrics (and, with a comparison, the
// comparison's, each name with kComparisonPrefix). A row is a JSON array of
// cells (numbers, a bool, a string); its CSV line is the same cells.
// One sweep axis from {"key": name, "start": x, "stop": y, "count": n,
// "spacing": "linear" | "log"} (spacing optional), checked by check_axis().
std::optional<ParamError> axis_from_json(const json& obj, SweepAxis& out);
// with_link: the link's columns (link_<stat>_<channel>, docs/MODEL.md section 14) after each
// block's metrics, for a sweep whose runs have a link that is not ideal (runs_have_link).
std::vector<std::string> sweep_columns(std::span<const std::string_view> keys, bool with_comparison,
                                       bool with_link = false);
json sweep_row(std::span<const double> values, const RunResult& r, const RunResult* cmp, bool with_link = false);
std::string sweep_header(std::span<const std::string_view> keys, bool with_comparison, bool with_link = false);
void append_sweep_csv_row(std::string& out, const json& row);

// The ship picture's shapes (render/picture.hpp) as JSON: colours as
// [r, g, b, a] in 0..1, frames and elements with their fields by name.
json picture_to_json();

// A Scene from a JSON object with the keys psi, psi_d, rudder, rudder_command,
// rudder_limit, r (numbers, degrees), trail (an array of headings) and ghost
// (the comparison ship: {"psi": deg, "rudder": deg}); every
// key is optional (the Scene's default). Unknown keys, non-numbers and
// non-finite values are errors; on any error `out` is unchanged.
std::vector<ParamError> scene_from_json(const json& obj, render::Scene& out);

}  // namespace usv::io
