#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "sim/params.hpp"

namespace usv {
namespace {

bool has_error_for(const std::vector<ParamError>& errors, std::string_view key) {
  for (const auto& e : errors) {
    if (e.key == key && !e.message.empty()) return true;
  }
  return false;
}

TEST(ParamsTest, DefaultsAreThePapersAndValid) {
  const Params p;
  EXPECT_TRUE(validate(p).empty());
  EXPECT_EQ(p.chi, 0.002);
  EXPECT_EQ(p.c1, 1.5);
  EXPECT_EQ(p.c2, 2.0);
  EXPECT_EQ(p.varsigma, 0.01);
  EXPECT_EQ(p.epsilon, 0.01);
  EXPECT_EQ(p.K, 0.71);
  EXPECT_EQ(p.T, 0.32);
  EXPECT_EQ(p.psi0, 5.0);
  EXPECT_EQ(p.r0, 2.0);
  EXPECT_EQ(p.dt, 0.001);
  EXPECT_EQ(p.duration, 100.0);
}

TEST(ParamsTest, TableHasTheRequiredKeysWithDefaultsInRange) {
  for (const char* key : {"scenario", "chi", "c1", "c2", "varsigma", "epsilon", "K", "T", "a",
                          "psi0", "r0", "dt", "duration", "omega_bias", "omega_amp",
                          "omega_period", "exec_delta"}) {
    const ParamSpec* spec = find_param(key);
    ASSERT_NE(spec, nullptr) << key;
    EXPECT_GE(spec->default_value, spec->min) << key;
    EXPECT_LE(spec->default_value, spec->max) << key;
    EXPECT_FALSE(spec->description.empty()) << key;
  }
}

class EveryRealParam : public ::testing::TestWithParam<std::string> {};

TEST_P(EveryRealParam, RejectsNonFiniteAndOutOfRange) {
  const ParamSpec* spec = find_param(GetParam());
  ASSERT_NE(spec, nullptr);
  const double bad[] = {std::numeric_limits<double>::quiet_NaN(),
                        std::numeric_limits<double>::infinity(),
                        -std::numeric_limits<double>::infinity(), spec->min - 1.0,
                        spec->max * 2 + 1.0};
  for (double v : bad) {
    Params p;
    spec->set(p, v);
    EXPECT_TRUE(has_error_for(validate(p), spec->key)) << spec->key << " = " << v;
  }
  Params ok;
  spec->set(ok, spec->default_value);
  EXPECT_TRUE(validate(ok).empty());
}

std::vector<std::string> real_keys() {
  std::vector<std::string> keys;
  for (const auto& s : param_table()) {
    if (s.type == ParamType::kReal) keys.emplace_back(s.key);
  }
  return keys;
}

INSTANTIATE_TEST_SUITE_P(Table, EveryRealParam, ::testing::ValuesIn(real_keys()),
                         [](const auto& info) { return info.param; });

TEST(ParamsTest, RejectsFilterAndObserverFasterThanTheSamplePeriod) {
  Params p;
  p.varsigma = 0.0005;
  p.epsilon = 0.0002;
  const auto errors = validate(p);
  EXPECT_TRUE(has_error_for(errors, "varsigma"));
  EXPECT_TRUE(has_error_for(errors, "epsilon"));
  EXPECT_NE(errors[0].message.find("dt"), std::string::npos);
  p.dt = 0.0001;
  EXPECT_TRUE(validate(p).empty());
}

TEST(ParamsTest, RejectsDurationShorterThanOneSample) {
  Params p;
  p.duration = 0.0001;
  EXPECT_TRUE(has_error_for(validate(p), "duration"));
}

TEST(ParamsTest, SetFromTextParsesNumbersAndChoicesStrictly) {
  Params p;
  EXPECT_FALSE(set_param_from_text(p, "chi", "0.01"));
  EXPECT_EQ(p.chi, 0.01);
  EXPECT_FALSE(set_param_from_text(p, "scenario", "paper-2"));
  EXPECT_EQ(p.scenario, Scenario::kPaper2);
  const Params before = p;
  for (auto [key, text] : {std::pair{"chi", "0.01x"}, {"chi", ""}, {"chi", "abc"},
                           {"scenario", "paper-3"}, {"nope", "1"}}) {
    auto e = set_param_from_text(p, key, text);
    ASSERT_TRUE(e.has_value()) << key << "=" << text;
    EXPECT_EQ(e->key, key);
  }
  EXPECT_EQ(p.chi, before.chi);
  EXPECT_EQ(p.scenario, before.scenario);
}

TEST(ParamsTest, ValueTextRoundTrips) {
  Params p;
  p.chi = 0.1 + 0.2;  // not a short decimal
  Params q;
  ASSERT_FALSE(set_param_from_text(q, "chi", param_value_text(p, *find_param("chi"))));
  EXPECT_EQ(q.chi, p.chi);
  EXPECT_EQ(param_value_text(p, *find_param("scenario")), "paper-1");
}

}  // namespace
}  // namespace usv
