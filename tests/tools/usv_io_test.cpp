#include "tools/usv_io.hpp"

#include <gtest/gtest.h>

namespace usv::io {
namespace {

TEST(ParseJsonTest, RejectsMalformedNonObjectAndDuplicateKeys) {
  EXPECT_FALSE(parse_json_object("{\"chi\": 0.01").error.empty());
  EXPECT_FALSE(parse_json_object("[1,2]").error.empty());
  EXPECT_FALSE(parse_json_object("3").error.empty());
  const ParsedJson dup = parse_json_object("{\"chi\": 0.01, \"chi\": 0.02}");
  EXPECT_NE(dup.error.find("chi"), std::string::npos);
  const ParsedJson nested = parse_json_object("{\"a\": {\"x\": 1, \"x\": 2}}");
  EXPECT_TRUE(nested.error.empty());  // only top-level keys name parameters
  EXPECT_TRUE(parse_json_object("{\"chi\": 0.01}").error.empty());
}

TEST(ApplyJsonTest, AppliesAValidChangeWholly) {
  Params p;
  const auto errors = apply_json(json{{"chi", 0.05}, {"scenario", "paper-2"}}, p);
  EXPECT_TRUE(errors.empty());
  EXPECT_EQ(p.chi, 0.05);
  EXPECT_EQ(p.scenario, Scenario::kPaper2);
}

TEST(ApplyJsonTest, RejectsEachBadInputClassAndChangesNothing) {
  const json bad[] = {
      {{"nope", 1}},                       // unknown key
      {{"chi", "0.01"}},                   // wrong type
      {{"chi", true}},                     // a bool is not a number
      {{"chi", nullptr}},                  // NaN arrives as null
      {{"chi", -0.5}},                     // out of range
      {{"scenario", 1}},                   // choice must be a name
      {{"scenario", "paper-9"}},           // unknown choice
      {{"varsigma", 0.0001}},              // too fast for dt
      {{"chi", 0.01}, {"c1", 1e9}},        // one bad key spoils the whole change
  };
  for (const json& body : bad) {
    Params p;
    const Params before = p;
    const auto errors = apply_json(body, p);
    ASSERT_FALSE(errors.empty()) << body.dump();
    EXPECT_FALSE(errors[0].key.empty()) << body.dump();
    EXPECT_EQ(p.chi, before.chi) << body.dump();
    EXPECT_EQ(p.c1, before.c1) << body.dump();
    EXPECT_EQ(p.scenario, before.scenario) << body.dump();
  }
}

TEST(ApplyJsonTest, ReportsEveryBadKey) {
  Params p;
  const auto errors = apply_json(json{{"nope", 1}, {"chi", "x"}}, p);
  ASSERT_EQ(errors.size(), 2u);
}

TEST(ParamsJsonTest, RoundTripsThroughApplyJson) {
  Params p;
  p.chi = 0.123;
  p.eso_input = EsoInput::kQTau;
  p.omega_amp = 1.25;
  Params q;
  ASSERT_TRUE(apply_json(params_to_json(p), q).empty());
  EXPECT_EQ(params_to_json(q), params_to_json(p));
}

TEST(SchemaJsonTest, ListsEveryTableRowWithRangeAndApplyMode) {
  const json schema = schema_to_json();
  ASSERT_EQ(schema["params"].size(), param_table().size());
  for (const json& row : schema["params"]) {
    const ParamSpec* spec = find_param(row["key"].get<std::string>());
    ASSERT_NE(spec, nullptr);
    EXPECT_EQ(row["apply"], spec->live ? "live" : "on-reset");
    if (spec->type == ParamType::kReal) {
      EXPECT_EQ(row["min"].get<double>(), spec->min);
      EXPECT_EQ(row["max"].get<double>(), spec->max);
    } else {
      EXPECT_EQ(row["choices"].size(), spec->choices.size());
    }
  }
}

TEST(CsvTest, RowsReadBackToTheSameDoubles) {
  Sample s;
  s.t = 0.1 + 0.2;
  s.psi = -1.0 / 3.0;
  std::vector<std::string> unknown;
  const std::vector<std::string> names = {"t", "psi", "nope"};
  const auto fields = select_fields(names, unknown);
  ASSERT_EQ(fields.size(), 2u);
  ASSERT_EQ(unknown, std::vector<std::string>{"nope"});
  std::string row;
  append_csv_row(row, s, fields);
  const auto comma = row.find(',');
  EXPECT_EQ(std::stod(row.substr(0, comma)), s.t);
  EXPECT_EQ(std::stod(row.substr(comma + 1)), s.psi);
  EXPECT_EQ(csv_header(fields), "t,psi\n");
}

TEST(CliTest, FlagsOverrideConfigAndBadFlagsAreNamed) {
  const char* argv[] = {"prog", "--chi", "0.01", "--scenario=paper-2", "--csv", "x.csv"};
  constexpr std::string_view kFlags[] = {"csv"};
  const CliParse ok = parse_cli(6, argv, kFlags, {});
  ASSERT_TRUE(ok.errors.empty());
  EXPECT_EQ(ok.params.chi, 0.01);
  EXPECT_EQ(ok.params.scenario, Scenario::kPaper2);
  ASSERT_EQ(ok.other.size(), 1u);
  EXPECT_EQ(ok.other[0].second, "x.csv");

  const char* bad[] = {"prog", "--chi", "2", "--bogus", "1"};
  const CliParse b = parse_cli(3, bad, kFlags, {});
  ASSERT_FALSE(b.errors.empty());
  EXPECT_EQ(b.errors[0].key, "chi");
  const CliParse u = parse_cli(5, bad, kFlags, {});
  ASSERT_FALSE(u.errors.empty());
  EXPECT_EQ(u.errors[0].key, "bogus");
}

}  // namespace
}  // namespace usv::io
