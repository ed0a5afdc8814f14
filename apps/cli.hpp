// The command-line parser shared by usv-sim, usv-snapshot and usv-server,
// built from the parameter table: --<key> <value> or --<key>=<value> for every
// table key, --config FILE.json, and each program's own flags in the same two
// forms. Bad flags are reported the same way by every program.
#pragma once

#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "sim/comparison.hpp"
#include "sim/params.hpp"

namespace usv::cli {

// One of a program's own flags (not a table parameter) as the parser and
// --help take it: its name, whether it takes a value, its help. A program
// keeps each of its flags in one row with whatever else the flag needs
// (usv-server's ServerFlag adds a whole number's range and the option it
// sets, so --help shows the range and the default from the same row).
struct Flag {
  std::string_view name;   // without the leading --
  std::string_view value;  // the value's placeholder in --help; empty: takes no value
  std::string_view help;
  bool takes_value() const { return !value.empty(); }
};

struct Parsed {
  Params params;  // the defaults, then --config, then table flags; validated
  std::vector<std::pair<std::string, std::string>> other;  // own flags, in order ("" for no value)
  std::vector<ParamError> errors;
  bool help = false;
};

Parsed parse(int argc, const char* const* argv, std::span<const Flag> own_flags);

// Help text for every table parameter, generated from the table.
std::string params_help();
// Help text for a program's own flags, one aligned line each (help text may
// hold further lines, indented to match).
std::string flags_help(std::span<const Flag> flags);

// Prints each problem as "PROGRAM: message", then "PROGRAM: <consequence>
// (see --help)"; returns 2, the exit status for bad input.
int report_usage_errors(std::string_view program, const std::vector<ParamError>& errors,
                        std::string_view consequence = "nothing was written");

// The comparison's overrides from "key=value[,key=value...]" (values as the
// table's flags take them); on a problem adds it to `errors` and leaves `out`.
void parse_overrides(std::string_view flag, std::string_view text, Overrides& out, std::vector<ParamError>& errors);

// A whole decimal number in [lo, hi], the whole text.
bool parse_whole(const std::string& text, long long lo, long long hi, long long& out);

// Reads a whole file; false with a message on failure.
bool read_file(const std::string& path, std::string& out, std::string& error);

// Reads the JSON object in the file named by --`flag` into `out`; false with
// the problem (a missing file, bad JSON, a duplicate key) added to `errors`.
bool read_json_file(std::string_view flag, const std::string& path, nlohmann::json& out,
                    std::vector<ParamError>& errors);

}  // namespace usv::cli
