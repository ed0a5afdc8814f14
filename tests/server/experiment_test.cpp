// Experiments: a live session's timeline, downloaded and replayed by usv-sim,
// gives every sample the session streamed, bit for bit; a session created
// from an experiment replays it live; bad files are refused naming the event.
#include "server_test_util.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "io/experiment.hpp"

namespace usv::server::testing {
namespace {

using nlohmann::json;
using namespace std::chrono_literals;

std::string send(const TestServer& s, const std::string& method, const std::string& path, const std::string& token,
                 const std::string& body = "{}") {
  auto c = s.client();
  const httplib::Headers h = bearer(token);
  httplib::Result r = method == "PATCH" ? c.Patch(path, h, body, "application/json")
                      : method == "PUT" ? c.Put(path, h, body, "application/json")
                                        : c.Post(path, h, body, "application/json");
  EXPECT_TRUE(r) << path;
  if (r) {
    EXPECT_EQ(r->status, 200) << method << " " << path << " " << body << ": " << r->body;
  }
  return r ? r->body : "";
}

// CSV rows of usv-sim by run of the experiment (a new run where t falls back to 0) and k = round(t / dt).
using Rows = std::map<std::pair<int, long long>, std::map<std::string, std::string>>;

TEST(ExperimentTest, ALiveSessionsTimelineReplaysInUsvSimBitForBit) {
  TestServer s;
  const Created c = create_session(s, R"({"chi": 0.004})");
  ASSERT_FALSE(c.id.empty());
  const std::string base = "/api/sessions/" + c.id;
  SseReader reader(s, base + "/stream?rate=30&samples_per_s=2000");
  ASSERT_TRUE(reader.wait_for([](const json& e) { return !e["samples"]["k"].empty(); }, 3000ms));
  // Changes at uneven moments of the wall clock, of every kind the timeline
  // records: that a live run, paced for real and streamed over a socket,
  // records what it did is what this tests (the sleeps place the changes at
  // samples nobody chose; units_test.cpp replays a session stepped by hand).
  std::this_thread::sleep_for(137ms);
  send(s, "PATCH", base + "/params", c.token, R"({"c1": 2.2})");
  std::this_thread::sleep_for(61ms);
  send(s, "PATCH", base + "/params", c.token, R"({"chi_tau": 0.01, "omega_bias": 0.3})");
  std::this_thread::sleep_for(203ms);
  send(s, "PUT", base + "/comparison", c.token, R"({"chi": 0})");
  std::this_thread::sleep_for(89ms);
  send(s, "PATCH", base + "/comparison", c.token, R"({"epsilon": 0.02})");
  std::this_thread::sleep_for(151ms);
  send(s, "POST", base + "/control", c.token, R"({"action": "pause"})");
  std::this_thread::sleep_for(40ms);
  for (int i = 0; i < 3; ++i) send(s, "POST", base + "/control", c.token, R"({"action": "step"})");
  send(s, "POST", base + "/control", c.token, R"({"action": "resume", "time_scale": 2})");
  std::this_thread::sleep_for(117ms);
  send(s, "PATCH", base + "/params", c.token, R"({"psi0": 7, "c2": 2.5})");  // psi0 waits for the reset
  std::this_thread::sleep_for(73ms);
  send(s, "POST", base + "/control", c.token, R"({"action": "reset"})");
  std::this_thread::sleep_for(181ms);
  send(s, "PATCH", base + "/params", c.token, R"({"chi": 0.02})");
  std::this_thread::sleep_for(97ms);
  // A swap exchanges the rings too: rows the stream had not yet sent then
  // come from the other loop. Let the stream catch up first (paused).
  send(s, "POST", base + "/control", c.token, R"({"action": "pause"})");
  std::this_thread::sleep_for(150ms);
  send(s, "POST", base + "/comparison/swap", c.token);
  send(s, "POST", base + "/control", c.token, R"({"action": "resume"})");
  std::this_thread::sleep_for(250ms);
  send(s, "POST", base + "/control", c.token, R"({"action": "pause"})");
  std::this_thread::sleep_for(150ms);  // the stream catches up with the paused run
  auto r = s.client().Get(base + "/experiment");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200);
  reader.close();
  const json x = json::parse(r->body);
  EXPECT_EQ(x["version"], 1);
  ASSERT_GE(x["events"].size(), 12u);

  const auto dir = std::filesystem::temp_directory_path() / ("usv-exp-" + c.id);
  std::filesystem::create_directories(dir);
  const auto file = dir / "x.json", csv = dir / "x.csv";
  std::ofstream(file) << r->body;
  const std::string cmd = std::string(USV_SIM_BIN) + " --experiment " + file.string() + " --csv " + csv.string();
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;

  Rows rows;
  {
    std::ifstream in(csv);
    std::string line;
    std::getline(in, line);
    std::vector<std::string> names;
    for (std::stringstream h(line); std::getline(h, line, ',');) names.push_back(line);
    int run = 0;
    double last_t = -1;
    long long k = -1;
    while (std::getline(in, line)) {
      std::vector<std::string> cells;
      std::stringstream ss(line);
      for (std::string cell; std::getline(ss, cell, ',');) cells.push_back(cell);
      cells.resize(names.size());
      const double t = std::strtod(cells[0].c_str(), nullptr);
      if (t < last_t) run++, k = -1;
      last_t = t;
      ++k;  // one row a sample
      auto& row = rows[{run, k}];
      for (std::size_t i = 0; i < names.size(); ++i) row[names[i]] = cells[i];
    }
  }
  // Every sample the stream carried: the run counts up where k falls back (the reset).
  int run = 0;
  long long last_k = -1, compared = 0, compared_cmp = 0;
  for (const auto& ev : reader.events()) {
    const json& smp = ev.data["samples"];
    for (std::size_t i = 0; i < smp["k"].size(); ++i) {
      const long long k = smp["k"][i];
      if (k < last_k) ++run;
      last_k = k;
      auto it = rows.find({run, k});
      ASSERT_NE(it, rows.end()) << "run " << run << " k " << k << " is not in the replay";
      for (const auto& [name, col] : smp.items()) {
        if (name == "k" || col[i].is_null()) continue;
        const std::string& cell = it->second[name];
        if (name.rfind("cmp_", 0) == 0 && cell.empty()) continue;  // the stream's copied history
        const double replayed = std::strtod(cell.c_str(), nullptr), streamed = col[i].get<double>();
        ASSERT_EQ(std::memcmp(&replayed, &streamed, sizeof(double)), 0)
            << name << " at run " << run << " k " << k << ": streamed " << streamed << ", replayed " << cell;
        ++(name.rfind("cmp_", 0) == 0 ? compared_cmp : compared);
      }
    }
  }
  EXPECT_EQ(run, 1);  // one reset
  EXPECT_GT(compared, 23 * 1000);
  EXPECT_GT(compared_cmp, 23 * 500);
  std::filesystem::remove_all(dir);
}

TEST(ExperimentTest, ASessionFromAnExperimentReplaysItLiveAndShowsItsNotes) {
  TestServer s;
  const std::string body = R"({"label": "lesson", "experiment": {"format": "usv-heading-lab experiment", "version": 1,
      "title": "t", "params": {"chi": 0.01}, "time_scale": 5,
      "events": [{"k": 0, "note": {"title": "Start", "text": "watch the rudder"}},
                 {"k": 500, "params": {"chi": 0}},
                 {"k": 900, "note": {"title": "Stop here", "text": "the channel is quiet", "pause": true}}]}})";
  auto r = s.client().Post("/api/sessions", body, "application/json");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 201) << r->body;
  const json created = json::parse(r->body);
  EXPECT_EQ(created["note"]["title"], "Start");
  EXPECT_EQ(created["params"]["chi"], 0.01);
  EXPECT_EQ(created["time_scale"], 5);
  const std::string id = created["id"];
  SseReader reader(s, "/api/sessions/" + id + "/stream");
  SseReader::Event ev;
  ASSERT_TRUE(reader.wait_for([](const json& e) { return e["status"] == "paused"; }, 5000ms, &ev));
  EXPECT_EQ(ev.data["note"]["title"], "Stop here");
  EXPECT_EQ(ev.data["note"]["k"], 900);
  const json d = json::parse(s.client().Get("/api/sessions/" + id)->body);
  EXPECT_EQ(d["sample"]["k"], 900);
  EXPECT_EQ(d["params"]["chi"], 0);
  EXPECT_FALSE(d.contains("script_left"));
  // Its own experiment is the one it played.
  const json x = json::parse(s.client().Get("/api/sessions/" + id + "/experiment")->body);
  ASSERT_EQ(x["events"].size(), 3u);
  EXPECT_EQ(x["events"][1]["k"], 500);
  EXPECT_EQ(x["end_k"], 900);
}

TEST(ExperimentTest, BadExperimentsAreRefusedNamingTheEventAndNothingRuns) {
  TestServer s;
  const std::pair<const char*, const char*> bad[] = {
      {R"({"version": 2, "params": {}})", "version"},
      {R"({"version": 1, "params": {"chii": 1}})", "chii"},
      {R"({"version": 1, "bogus": 1})", "bogus"},
      {R"({"version": 1, "events": [{"k": 10, "params": {"c1": 2}}, {"k": 5, "params": {"c1": 3}}]})", "events"},
      {R"({"version": 1, "events": [{"k": 10, "params": {"c1": -2}}]})", "events"},
      {R"({"version": 1, "events": [{"k": 10, "action": "explode"}]})", "events"},
      {R"({"version": 1, "events": [{"k": 10, "compare_change": {"chi": 0}}]})", "events"},
      {R"({"version": 1, "events": [{"k": 10, "time_scale": 500}]})", "time_scale"},
      {R"({"version": 1, "events": [{"k": 10}]})", "events"},
      {R"({"version": 1, "events": [{"k": 10, "note": {"text": "no title"}}]})", "events"}};
  for (const auto& [x, key] : bad) {
    auto r = s.client().Post("/api/sessions", std::string(R"({"experiment": )") + x + "}", "application/json");
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 400) << x << " " << r->body;
    const json e = json::parse(r->body);
    EXPECT_EQ(e["key"], key) << x << " " << e.dump();
    if (std::string(key) == "events") {
      EXPECT_NE(e["error"].get<std::string>().find("events["), std::string::npos) << e.dump();
    }
  }
  EXPECT_EQ(s.server().sessions().size(), 0u);
  auto r = s.client().Post("/api/sessions", R"({"experiment": {"version": 1}, "chi": 0.1})", "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 400);
}

}  // namespace
}  // namespace usv::server::testing
