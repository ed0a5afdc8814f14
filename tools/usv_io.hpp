// Conversions between the simulation's plain structs and the outside world:
// JSON (config files, the HTTP API, summaries), CLI flags and CSV columns.
// Every parameter goes through sim/params.hpp's table and validate().
#pragma once

#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "sim/params.hpp"
#include "sim/simulation.hpp"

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

json params_to_json(const Params& p);
json schema_to_json();
json metrics_to_json(const Metrics& m);
json errors_to_json(const std::vector<ParamError>& errors);
// The summary object the CLI writes for a run.
json summary_to_json(const Params& p, const RunResult& r);

// Named columns of a Sample, in CSV/stream order.
struct SampleField {
  std::string_view name;
  double Sample::*member;
};
std::span<const SampleField> sample_fields();
// `fields` by name; unknown names are reported in `unknown`.
std::vector<SampleField> select_fields(std::span<const std::string> names,
                                       std::vector<std::string>& unknown);

// Appends one CSV row of the sample's fields to `out`.
void append_csv_row(std::string& out, const Sample& s, std::span<const SampleField> fields);
std::string csv_header(std::span<const SampleField> fields);

// Command-line parameters shared by usv-sim and usv-snapshot:
// --<key> <value> or --<key>=<value> for every table key, and --config FILE.
struct CliParse {
  Params params;
  std::vector<std::pair<std::string, std::string>> other;  // flags not in the table, in order
  std::vector<ParamError> errors;
  bool help = false;
};
// `value_flags` are the program's own flags that take a value; `bool_flags` take none.
CliParse parse_cli(int argc, const char* const* argv, std::span<const std::string_view> value_flags,
                   std::span<const std::string_view> bool_flags);
// Help text for every table parameter, generated from the table.
std::string params_help();
// Prints each problem as "PROGRAM: message" and that nothing was written;
// returns 2, the exit status for bad input.
int report_usage_errors(std::string_view program, const std::vector<ParamError>& errors);
// A whole decimal number in [lo, hi], the whole text.
bool parse_whole(const std::string& text, long long lo, long long hi, long long& out);
// Reads a whole file; false with a message on failure.
bool read_file(const std::string& path, std::string& out, std::string& error);

}  // namespace usv::io
