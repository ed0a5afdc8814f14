// The flag parser every program shares.
#include "apps/cli.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <fstream>

namespace usv::cli {
namespace {

constexpr std::array<Flag, 2> kFlags = {{{"csv", "FILE", "where rows go"}, {"update", "", "rewrite\nthe goldens"}}};

template <std::size_t N>
Parsed run(const char* const (&argv)[N]) {
  return parse(static_cast<int>(N), argv, kFlags);
}

TEST(CliFlagsTest, TableKeysAndOwnFlagsInBothForms) {
  const char* argv[] = {"prog", "--chi", "0.01", "--scenario=paper-2", "--csv", "x.csv", "--update", "--csv=y"};
  const Parsed p = run(argv);
  ASSERT_TRUE(p.errors.empty()) << p.errors[0].message;
  EXPECT_EQ(p.params.chi, 0.01);
  EXPECT_EQ(p.params.scenario, Scenario::kPaper2);
  ASSERT_EQ(p.other.size(), 3u);
  EXPECT_EQ(p.other[0], (std::pair<std::string, std::string>{"csv", "x.csv"}));
  EXPECT_EQ(p.other[1], (std::pair<std::string, std::string>{"update", ""}));
  EXPECT_EQ(p.other[2], (std::pair<std::string, std::string>{"csv", "y"}));
}

TEST(CliFlagsTest, EachBadFlagIsNamed) {
  struct Case {
    std::vector<const char*> argv;
    std::string key;
  };
  const std::vector<Case> cases = {
      {{"prog", "--chi", "2"}, "chi"},            // out of range (validate)
      {{"prog", "--bogus", "1"}, "bogus"},        // unknown
      {{"prog", "--csv"}, "csv"},                 // needs a value
      {{"prog", "--update=1"}, "update"},         // takes none
      {{"prog", "--c1", "abc"}, "c1"},            // not a number
      {{"prog", "stray"}, ""},                    // not a flag
      {{"prog", "--config", "/no/such/file.json"}, "config"},
  };
  for (const Case& c : cases) {
    const Parsed p = parse(static_cast<int>(c.argv.size()), c.argv.data(), kFlags);
    ASSERT_FALSE(p.errors.empty()) << c.argv[1];
    EXPECT_EQ(p.errors[0].key, c.key) << c.argv[1] << ": " << p.errors[0].message;
  }
}

TEST(CliFlagsTest, FlagsOverrideTheConfigFile) {
  const std::string path = ::testing::TempDir() + "cli_flags_test.json";
  std::ofstream(path) << R"({"chi": 0.05, "c1": 3, "label": "from the web"})";
  const char* argv[] = {"prog", "--config", path.c_str(), "--c1", "4"};
  const Parsed p = run(argv);
  ASSERT_TRUE(p.errors.empty()) << p.errors[0].message;
  EXPECT_EQ(p.params.chi, 0.05);
  EXPECT_EQ(p.params.c1, 4);
  std::remove(path.c_str());
}

TEST(CliFlagsTest, HelpListsEveryTableKey) {
  const std::string help = params_help();
  for (const ParamSpec& spec : param_table()) {
    EXPECT_NE(help.find("--" + std::string(spec.key) + " "), std::string::npos) << spec.key;
  }
}

TEST(CliFlagsTest, FlagsHelpAlignsEveryFlagAndItsFurtherLines) {
  EXPECT_EQ(flags_help(kFlags),
            "  --csv FILE          where rows go\n"
            "  --update            rewrite\n"
            "                      the goldens\n");
}

TEST(CliFlagsTest, WholeNumbersMustBeWholeAndInRange) {
  long long n = 0;
  EXPECT_TRUE(parse_whole("42", 0, 100, n));
  EXPECT_EQ(n, 42);
  EXPECT_FALSE(parse_whole("4.2", 0, 100, n));
  EXPECT_FALSE(parse_whole("101", 0, 100, n));
  EXPECT_FALSE(parse_whole("", 0, 100, n));
  EXPECT_FALSE(parse_whole("7x", 0, 100, n));
}

}  // namespace
}  // namespace usv::cli
