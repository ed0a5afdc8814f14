#include "io/io.hpp"

#include <algorithm>
#include <set>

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

TEST(ApplyJsonTest, APerChannelKeyWinsOverChiForItsChannel) {
  Params p;
  ASSERT_TRUE(apply_json(json::parse(R"({"chi_tau": 0, "chi": 0.01})"), p).empty());
  EXPECT_EQ(p.chi_psi, 0.01);
  EXPECT_EQ(p.chi_r, 0.01);
  EXPECT_EQ(p.chi_tau, 0);
  ASSERT_TRUE(apply_json(json::parse(R"({"chi": 0.05})"), p).empty());
  EXPECT_EQ(p.chi_tau, 0.05);  // chi alone moves all three again
}

TEST(CsvTest, RowsReadBackToTheSameDoubles) {
  Sample s;
  s.t = 0.1 + 0.2;
  s.psi = -1.0 / 3.0;
  s.f = 1e-300;
  std::string row;
  const Params params;
  append_csv_row(row, s, params);
  ASSERT_EQ(row.back(), '\n');
  std::vector<double> values;
  for (std::size_t pos = 0; pos < row.size();) {
    const std::size_t end = std::min(row.find(',', pos), row.size() - 1);
    values.push_back(std::stod(row.substr(pos, end - pos)));
    pos = end + 1;
  }
  ASSERT_EQ(values.size(), kSampleColumns.size());
  for (std::size_t i = 0; i < kSampleColumns.size(); ++i) {
    EXPECT_EQ(values[i], kSampleColumns[i].value(s, params)) << kSampleColumns[i].name;
  }
}

TEST(CsvTest, HeaderNamesEveryColumnOfTheTableInOrder) {
  std::string expected;
  for (const SampleColumn& c : kSampleColumns) {
    if (!expected.empty()) expected += ',';
    expected += c.name;
  }
  EXPECT_EQ(csv_header(), expected + "\n");
  EXPECT_EQ(csv_header().rfind("t,psi,r,", 0), 0u);
}

TEST(ColumnsJsonTest, EveryColumnHasAUnitALabelAndADescription) {
  const json cols = columns_to_json();
  ASSERT_EQ(cols.size(), kSampleColumns.size() + kLinkColumns.size());  // the receivers' last, marked
  EXPECT_EQ(cols.back()["name"], "rx_tau");
  EXPECT_TRUE(cols.back()["link"].get<bool>());
  EXPECT_FALSE(cols.front().contains("link"));
  std::size_t streamed = 0;
  for (const json& c : cols) {
    EXPECT_FALSE(c["label"].get<std::string>().empty()) << c;
    EXPECT_FALSE(c["description"].get<std::string>().empty()) << c;
    EXPECT_TRUE(c.contains("unit")) << c;
    streamed += c["streamed"].get<bool>() ? 1 : 0;
  }
  EXPECT_EQ(streamed, kStreamColumnCount);
}

TEST(SceneJsonTest, ReadsEveryKeyAndRefusesBadOnesWholly) {
  render::Scene sc;
  const json ok = {{"psi", 30}, {"psi_d", 40}, {"rudder", -5}, {"rudder_command", -5.5},
                   {"rudder_limit", 20}, {"r", 2}, {"trail", {28, 29, 30}}};
  ASSERT_TRUE(scene_from_json(ok, sc).empty());
  EXPECT_EQ(sc.psi_deg, 30);
  EXPECT_EQ(sc.psi_d_deg, 40);
  EXPECT_EQ(sc.rudder_deg, -5);
  EXPECT_EQ(sc.rudder_command_deg, -5.5);
  EXPECT_EQ(sc.rudder_limit_deg, 20);
  EXPECT_EQ(sc.r_deg_s, 2);
  EXPECT_EQ(sc.trail_psi_deg, (std::vector<double>{28, 29, 30}));
  for (const json& bad : {json{{"psi", "x"}}, json{{"nope", 1}}, json{{"trail", {1, "a"}}}, json{{"trail", 3}},
                          json::parse(R"({"psi": 1e400})", nullptr, false)}) {
    render::Scene before = sc;
    const auto errors = scene_from_json(bad, sc);
    EXPECT_FALSE(errors.empty()) << bad;
    EXPECT_EQ(sc.psi_deg, before.psi_deg);
    EXPECT_EQ(sc.trail_psi_deg, before.trail_psi_deg);
  }
}

TEST(PictureJsonTest, NamesEveryFrameAndColourAnElementUses) {
  const json pic = picture_to_json();
  std::set<std::string> frames, colors;
  for (const json& f : pic["frames"]) frames.insert(f["name"]);
  for (const auto& [name, rgba] : pic["colors"].items()) {
    colors.insert(name);
    EXPECT_EQ(rgba.size(), 4u);
  }
  for (const json& f : pic["frames"]) {
    if (f.contains("parent")) {
      EXPECT_TRUE(frames.count(f["parent"])) << f;
    }
  }
  ASSERT_FALSE(pic["elements"].empty());
  for (const json& e : pic["elements"]) {
    EXPECT_TRUE(frames.count(e["frame"])) << e;
    EXPECT_TRUE(colors.count(e["color"])) << e;
  }
}

}  // namespace
}  // namespace usv::io

namespace usv::io {
namespace {

// The link's reports (docs/MODEL.md, section 14): present only when the link
// is on, in the summary, the parameters and a sweep's columns alike.
TEST(LinkJsonTest, TheIdealLinkAddsNothingAndALossyOneReportsEachChannel) {
  Params ideal;
  ideal.duration = 1;
  const RunResult plain = run(ideal);
  const json s = summary_to_json(ideal, plain);
  EXPECT_FALSE(s.contains("link"));
  EXPECT_FALSE(s["params"].contains("loss"));
  EXPECT_FALSE(s["params"].contains("link_seed"));
  EXPECT_EQ(sweep_columns(std::vector<std::string_view>{"chi"}, false).size(),
            sweep_columns(std::vector<std::string_view>{"chi"}, false, false).size());

  Params lossy = ideal;
  lossy.loss_tau = 0.3;
  const RunResult r = run(lossy);
  const json l = summary_to_json(lossy, r);
  ASSERT_TRUE(l.contains("link"));
  EXPECT_EQ(l["params"]["loss_tau"], 0.3);
  EXPECT_FALSE(l["params"].contains("loss_psi"));  // a key beyond the paper at its default is left out
  const json& tau = l["link"]["q_tau"];
  EXPECT_GT(tau["lost"].get<long long>(), 0);
  EXPECT_EQ(tau["sent"].get<long long>(), r.metrics.link_channels[2].sent);
  EXPECT_EQ(l["link"]["q_psi"]["lost"], 0);
  // bits_per_s: the bits of the messages sent over the run's sim time.
  EXPECT_DOUBLE_EQ(tau["bits_per_s"].get<double>(),
                   static_cast<double>(tau["bits_sent"].get<long long>()) / r.metrics.duration_s);

  // A sweep's link columns name each statistic per channel, and a row's
  // cells are the summary's numbers.
  const std::vector<std::string_view> keys{"loss_tau"};
  const auto cols = sweep_columns(keys, false, true);
  const json row = sweep_row(std::vector<double>{0.3}, r, nullptr, true);
  ASSERT_EQ(cols.size(), row.size());
  const auto at = [&](const std::string& name) {
    const auto it = std::find(cols.begin(), cols.end(), name);
    EXPECT_NE(it, cols.end()) << name;
    return row[static_cast<std::size_t>(it - cols.begin())];
  };
  EXPECT_EQ(at("link_lost_q_tau"), tau["lost"]);
  EXPECT_EQ(at("link_stale_q_psi"), l["link"]["q_psi"]["stale"]);
  EXPECT_EQ(at("link_max_samples_since_agreed_q_r"), l["link"]["q_r"]["max_samples_since_agreed"]);
}

}  // namespace
}  // namespace usv::io
