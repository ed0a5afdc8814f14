// The HTTP API on loopback, in process: every endpoint and bad-input class,
// end to end with the wall clock (sleeps and tolerances here test the wiring;
// the pacing logic itself is driven by hand in pacer_test.cpp).
#include "server_test_util.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "io/io.hpp"

namespace usv::server::testing {
namespace {

using nlohmann::json;
using namespace std::chrono_literals;

json get_json(const TestServer& s, const std::string& path, int* status = nullptr) {
  auto r = s.client().Get(path);
  if (!r) return json();
  if (status) *status = r->status;
  return json::parse(r->body, nullptr, false);
}

TEST(HttpServerTest, HealthAndSchemaDescribeTheServer) {
  TestServer s;
  int status = 0;
  const json health = get_json(s, "/api/health", &status);
  EXPECT_EQ(status, 200);
  EXPECT_EQ(health["status"], "ok");
  const json schema = get_json(s, "/api/schema", &status);
  EXPECT_EQ(status, 200);
  ASSERT_EQ(schema["params"].size(), param_table().size());
  bool found_chi = false;
  for (const json& row : schema["params"]) {
    if (row["key"] == "chi") {
      found_chi = true;
      EXPECT_EQ(row["apply"], "live");
      EXPECT_EQ(row["default"], 0.002);
    }
    if (row["key"] == "dt") {
      EXPECT_EQ(row["apply"], "on-reset");
    }
  }
  EXPECT_TRUE(found_chi);
}

TEST(HttpServerTest, TheServersDefaultsStartEverySessionAndTheSchemaSaysSo) {
  ServerOptions o = test_options();
  find_param("chi")->set(o.defaults, 0.01);
  o.defaults.c1 = 2.5;
  TestServer s(o);
  const Created plain = create_session(s);
  EXPECT_EQ(plain.body["params"]["chi"], 0.01);
  EXPECT_EQ(plain.body["params"]["chi_tau"], 0.01);
  EXPECT_EQ(plain.body["params"]["c1"], 2.5);
  const Created own = create_session(s, R"({"chi": 0.002})");
  EXPECT_EQ(own.body["params"]["chi"], 0.002);  // the request's keys win
  EXPECT_EQ(own.body["params"]["c1"], 2.5);
  const json schema = get_json(s, "/api/schema");  // kept: a loop over a temporary's member dangles
  for (const json& row : schema["params"]) {
    if (row["key"] == "chi") {
      EXPECT_EQ(row["default"], 0.01);
    }
  }
}

TEST(HttpServerTest, SchemaServesTheColumnsTheLimitsAndTheShip) {
  TestServer s;
  const json schema = get_json(s, "/api/schema");
  ASSERT_EQ(schema["columns"].size(), kSampleColumns.size() + kLinkColumns.size());
  EXPECT_EQ(schema["stream"]["fields"].size(), kStreamColumnCount);
  EXPECT_EQ(schema["stream"]["link_fields"], json::array({"rx_psi", "rx_r", "rx_tau"}));
  EXPECT_EQ(schema["stream"]["samples_per_s_max"], 2000);
  EXPECT_EQ(schema["time_scale"]["min"], 0.1);
  EXPECT_EQ(schema["time_scale"]["max"], 50);
  EXPECT_EQ(schema["ship"]["rudder_limit_default"], 35);
  EXPECT_EQ(schema["ship"]["trail_count"], 20);
  EXPECT_FALSE(schema["ship"]["picture"]["elements"].empty());
  // Every streamed field is a column of the table, and a stream event carries exactly those.
  const Created c = create_session(s);
  SseReader reader(s, "/api/sessions/" + c.id + "/stream");
  SseReader::Event ev;
  ASSERT_TRUE(reader.wait_for([](const json& e) { return !e["samples"]["k"].empty(); }, 3000ms, &ev));
  for (const json& f : schema["stream"]["fields"]) EXPECT_TRUE(ev.data["samples"].contains(f.get<std::string>())) << f;
  EXPECT_EQ(ev.data["samples"].size(), kStreamColumnCount + 1);  // and k: on the ideal link, no receivers' columns
}

// With the link on, a stream carries the receivers' columns too: what the
// controller and the ship hold, against what was sent.
TEST(HttpServerTest, AStreamCarriesTheReceiversValuesWhileTheLinkIsOn) {
  TestServer s;
  const Created c = create_session(s, R"({"delay_tau": 5})");
  SseReader reader(s, "/api/sessions/" + c.id + "/stream?samples_per_s=1000");
  SseReader::Event ev;
  // An event of consecutive samples with more than five pairs five apart
  // past k = 0 (the first one brings the history before the stream opened,
  // thinned; a slow build may thin more of them; one that starts at k = 0
  // needs twelve samples for six such pairs).
  ASSERT_TRUE(reader.wait_for([](const json& e) {
    const json& k = e["samples"]["k"];
    return k.size() >= 12 && k.back().get<long long>() - k.front().get<long long>() == static_cast<long long>(k.size()) - 1;
  }, 10000ms, &ev));
  const json& smp = ev.data["samples"];
  EXPECT_EQ(smp.size(), kStreamColumnCount + 1 + kLinkColumns.size());
  // Q(tau) arrives 5 samples late: the ship's receiver holds what was sent 5 samples before.
  const auto& k = smp["k"];
  long long checked = 0;
  for (std::size_t i = 0; i < k.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      if (k[j].get<long long>() + 5 == k[i].get<long long>() && k[j].get<long long>() > 0) {
        EXPECT_EQ(smp["rx_tau"][i], smp["q_tau"][j]) << "sample " << k[i];
        ++checked;
      }
    }
    EXPECT_EQ(smp["rx_psi"][i], smp["q_psi"][i]);  // its own link is ideal
  }
  EXPECT_GT(checked, 5);
}

TEST(HttpServerTest, CreateAnswersIdTokenAndParamsAndListHidesTokens) {
  TestServer s;
  const Created c = create_session(s, R"({"label": "teacher", "chi": 0.01})");
  ASSERT_FALSE(c.id.empty());
  EXPECT_GE(c.token.size(), 32u);  // 128 bits or more, hex
  EXPECT_EQ(c.body["params"]["chi"], 0.01);
  EXPECT_EQ(c.body["label"], "teacher");
  EXPECT_EQ(c.body["status"], "running");
  const Created other = create_session(s);
  EXPECT_NE(other.token, c.token);
  auto r = s.client().Get("/api/sessions");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->body.find(c.token), std::string::npos);
  const json list = json::parse(r->body);
  ASSERT_EQ(list["sessions"].size(), 2u);
  for (const json& row : list["sessions"]) {
    EXPECT_FALSE(row.contains("token"));
    EXPECT_TRUE(row.contains("created"));
    EXPECT_TRUE(row.contains("params"));
  }
}

TEST(HttpServerTest, SessionRunsInRealTime) {
  TestServer s;
  const Created c = create_session(s);
  const double t0 = get_json(s, "/api/sessions/" + c.id)["t"];
  std::this_thread::sleep_for(500ms);  // wall-clock pacing is what this tests
  const json d = get_json(s, "/api/sessions/" + c.id);
  const double advanced = d["t"].get<double>() - t0;
  EXPECT_NEAR(advanced, 0.5, 0.15);
  EXPECT_TRUE(d["sample"].contains("q_tau"));
  EXPECT_GT(d["metrics"]["samples"].get<long long>(), 100);
}

struct BadBody {
  const char* name;
  std::string body;
  int status;
  const char* key;  // "" when no key is at fault
};

class BadCreateTest : public ::testing::TestWithParam<BadBody> {};

TEST_P(BadCreateTest, IsRefusedWithAClearError) {
  TestServer s;
  const BadBody& b = GetParam();
  auto r = s.client().Post("/api/sessions", b.body, "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, b.status) << r->body;
  const json e = json::parse(r->body, nullptr, false);
  ASSERT_TRUE(e.is_object()) << r->body;
  EXPECT_FALSE(e["error"].get<std::string>().empty());
  if (*b.key) {
    EXPECT_EQ(e["key"], b.key);
  }
  EXPECT_EQ(s.server().sessions().size(), 0u);  // nothing was created
}

INSTANTIATE_TEST_SUITE_P(
    Classes, BadCreateTest,
    ::testing::Values(BadBody{"malformed", "{\"chi\": ", 400, ""},
                      BadBody{"not_object", "[1, 2]", 400, ""},
                      BadBody{"unknown_key", R"({"chii": 0.1})", 400, "chii"},
                      BadBody{"wrong_type", R"({"chi": "0.1"})", 400, "chi"},
                      BadBody{"bool", R"({"c1": true})", 400, "c1"},
                      BadBody{"null_nan", R"({"c1": null})", 400, "c1"},
                      BadBody{"out_of_range", R"({"chi": 5})", 400, "chi"},
                      BadBody{"huge", R"({"c2": 1e400})", 400, ""},
                      BadBody{"cross_field", R"({"varsigma": 0.0001})", 400, "varsigma"},
                      BadBody{"bad_label", R"({"label": 7})", 400, "label"},
                      BadBody{"duplicate", R"({"chi": 0.1, "chi": 0.2})", 400, ""},
                      BadBody{"too_large", std::string(17 * 1024, ' '), 413, ""}),
    [](const auto& info) { return info.param.name; });

TEST(HttpServerTest, UnknownSessionIs404WithJson) {
  TestServer s;
  for (const char* path : {"/api/sessions/0123abcd", "/api/sessions/0123abcd/stream"}) {
    int status = 0;
    const json e = get_json(s, path, &status);
    EXPECT_EQ(status, 404) << path;
    EXPECT_TRUE(e.contains("error")) << path;
  }
  auto r = s.client().Patch("/api/sessions/0123abcd/params", bearer("x"), "{}", "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 404);
}

TEST(HttpServerTest, ChangesNeedTheSessionsToken) {
  TestServer s;
  const Created a = create_session(s), b = create_session(s);
  auto c = s.client();
  const std::string params = "/api/sessions/" + a.id + "/params";
  auto r = c.Patch(params, R"({"chi": 0.05})", "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 401);
  r = c.Patch(params, bearer(b.token), R"({"chi": 0.05})", "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 403);
  r = c.Post("/api/sessions/" + a.id + "/control", bearer(b.token), R"({"action": "pause"})", "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 403);
  r = c.Delete("/api/sessions/" + a.id);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 401);
  const json d = get_json(s, "/api/sessions/" + a.id);
  EXPECT_EQ(d["params"]["chi"], 0.002);
  EXPECT_EQ(d["status"], "running");
  EXPECT_EQ(d["params_version"], 1);
}

TEST(HttpServerTest, PatchAppliesLiveKeysNowAndOnResetKeysOnReset) {
  TestServer s;
  const Created a = create_session(s);
  ASSERT_TRUE(eventually([&] { return get_json(s, "/api/sessions/" + a.id)["t"].get<double>() > 0.05; }));
  auto c = s.client();
  auto r = c.Patch("/api/sessions/" + a.id + "/params", bearer(a.token), R"({"chi": 0.05, "dt": 0.002})",
                   "application/json");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200) << r->body;
  json ans = json::parse(r->body);
  EXPECT_EQ(ans["params"]["chi"], 0.05);
  EXPECT_EQ(ans["params"]["dt"], 0.001);  // in force until reset
  EXPECT_EQ(ans["pending_on_reset"]["dt"], 0.002);
  EXPECT_EQ(ans["params_version"], 2);
  EXPECT_GT(ans["t"].get<double>(), 0.0);  // not restarted
  r = c.Post("/api/sessions/" + a.id + "/control", bearer(a.token), R"({"action": "reset"})", "application/json");
  ASSERT_TRUE(r);
  ans = json::parse(r->body);
  EXPECT_EQ(ans["params"]["dt"], 0.002);
  EXPECT_TRUE(ans["pending_on_reset"].empty());
  EXPECT_EQ(ans["params_version"], 3);
}

class BadPatchTest : public ::testing::TestWithParam<BadBody> {};

TEST_P(BadPatchTest, IsRefusedAndChangesNothing) {
  TestServer s;
  const Created a = create_session(s);
  const BadBody& b = GetParam();
  auto r = s.client().Patch("/api/sessions/" + a.id + "/params", bearer(a.token), b.body, "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, b.status) << r->body;
  const json e = json::parse(r->body, nullptr, false);
  ASSERT_TRUE(e.is_object());
  if (*b.key) {
    EXPECT_EQ(e["key"], b.key);
  }
  const json d = get_json(s, "/api/sessions/" + a.id);
  EXPECT_EQ(d["params_version"], 1);
  EXPECT_EQ(d["params"], a.body["params"]);
}

INSTANTIATE_TEST_SUITE_P(
    Classes, BadPatchTest,
    ::testing::Values(BadBody{"malformed", "{", 400, ""}, BadBody{"empty", "", 400, ""},
                      BadBody{"not_object", "\"chi\"", 400, ""},
                      BadBody{"unknown_key", R"({"label": "x"})", 400, "label"},
                      BadBody{"wrong_type", R"({"scenario": 2})", 400, "scenario"},
                      BadBody{"out_of_range", R"({"c1": -1})", 400, "c1"},
                      BadBody{"partly_bad", R"({"chi": 0.01, "epsilon": 0})", 400, "epsilon"},
                      BadBody{"tiny_step", R"({"chi": 1e-300})", 400, "chi"},
                      BadBody{"tiny_channel_step", R"({"chi_r": 1e-320})", 400, "chi_r"},
                      BadBody{"too_large", "{\"chi\":" + std::string(20000, ' ') + "0.1}", 413, ""}),
    [](const auto& info) { return info.param.name; });

TEST(HttpServerTest, PerChannelKeysWinOverChiAndNegativeZeroIsEchoed) {
  TestServer s;
  const Created a = create_session(s);
  auto c = s.client();
  const std::string path = "/api/sessions/" + a.id + "/params";
  auto r = c.Patch(path, bearer(a.token), R"({"chi_psi": 0.004, "chi": 0.01})", "application/json");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200) << r->body;
  json p = json::parse(r->body)["params"];
  EXPECT_EQ(p["chi"], 0.01);
  EXPECT_EQ(p["chi_psi"], 0.004);
  EXPECT_EQ(p["chi_r"], 0.01);
  EXPECT_EQ(p["chi_tau"], 0.01);
  r = c.Patch(path, bearer(a.token), R"({"chi_tau": -0.0})", "application/json");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200) << r->body;
  EXPECT_NE(r->body.find("\"chi_tau\":-0.0"), std::string::npos) << r->body;
  // The schema says that chi sets the three.
  const json schema = get_json(s, "/api/schema");  // kept: a loop over a temporary's member dangles
  for (const json& row : schema["params"]) {
    if (row["key"] == "chi") {
      EXPECT_EQ(row["sets"], (json{"chi_psi", "chi_r", "chi_tau"}));
    }
  }
  // The answer carries the sensitivity of tau with the steps in force.
  const json sens = json::parse(r->body)["sensitivity"];
  EXPECT_NEAR(sens["tau_per_level_psi"].get<double>(), 1.5 * 0.004 / (0.01 * (0.71 / 0.32)), 1e-12);
}

TEST(HttpServerTest, ControlPausesResumesStepsResetsAndScalesTime) {
  TestServer s;
  const Created a = create_session(s);
  auto c = s.client();
  const std::string ctl = "/api/sessions/" + a.id + "/control";
  auto post = [&](const std::string& body) {
    auto r = c.Post(ctl, bearer(a.token), body, "application/json");
    return r ? std::make_pair(r->status, json::parse(r->body, nullptr, false)) : std::make_pair(0, json());
  };
  ASSERT_TRUE(eventually([&] { return get_json(s, "/api/sessions/" + a.id)["t"].get<double>() > 0.05; }));
  auto [st, paused] = post(R"({"action": "pause"})");
  ASSERT_EQ(st, 200);
  EXPECT_EQ(paused["status"], "paused");
  const double t_paused = paused["t"];
  std::this_thread::sleep_for(200ms);  // the wall clock goes on; a paused run must not
  EXPECT_EQ(get_json(s, "/api/sessions/" + a.id)["t"], t_paused);
  auto [st2, stepped] = post(R"({"action": "step"})");
  EXPECT_NEAR(stepped["t"].get<double>() - t_paused, 0.001, 1e-12);
  auto [st3, resumed] = post(R"({"action": "resume", "time_scale": 5})");
  EXPECT_EQ(resumed["status"], "running");
  const double t_resumed = resumed["t"];
  std::this_thread::sleep_for(400ms);  // wall-clock pacing at 5x is what this tests
  const double fast = get_json(s, "/api/sessions/" + a.id)["t"].get<double>() - t_resumed;
  EXPECT_NEAR(fast, 2.0, 0.5);  // 5x for 0.4 s
  auto [st4, reset] = post(R"({"action": "reset"})");
  EXPECT_LT(reset["t"].get<double>(), 0.05);
  EXPECT_EQ(post(R"({"action": "jump"})").first, 400);
  EXPECT_EQ(post(R"({"action": "jump", "time_scale": 2})").second["key"], "action");
  EXPECT_EQ(post(R"({"action": "pause", "time_scale": 100})").second["key"], "time_scale");
  EXPECT_EQ(post(R"({"time_scale": 100})").first, 400);
  EXPECT_EQ(post(R"({"time_scale": "fast"})").first, 400);
  EXPECT_EQ(post(R"({"action": "pause", "extra": 1})").first, 400);
  EXPECT_EQ(post(R"({})").first, 400);
}

TEST(HttpServerTest, DeleteRemovesTheSessionAndEndsItsStream) {
  TestServer s;
  const Created a = create_session(s);
  SseReader reader(s, "/api/sessions/" + a.id + "/stream");
  ASSERT_TRUE(reader.wait_for([](const json&) { return true; }, 2s));
  auto r = s.client().Delete("/api/sessions/" + a.id, bearer(a.token));
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 204);
  int status = 0;
  get_json(s, "/api/sessions/" + a.id, &status);
  EXPECT_EQ(status, 404);
  EXPECT_TRUE(eventually([&] { return reader.done(); }, 1000ms));
}

TEST(StreamTest, EventsCarrySamplesMetricsStatusAndParamsVersion) {
  TestServer s;
  const Created a = create_session(s);
  SseReader reader(s, "/api/sessions/" + a.id + "/stream");
  std::this_thread::sleep_for(1100ms);  // a second of the stream's real rate is what this tests
  reader.close();
  const auto events = reader.events();
  ASSERT_GE(events.size(), 25u);  // ~30 a second
  EXPECT_LE(events.size(), 40u);
  long long rows = 0, prev_k = -1;
  double prev_t = -1;
  for (const auto& e : events) {
    const json& d = e.data;
    ASSERT_TRUE(d.contains("t") && d.contains("status") && d.contains("params_version") && d.contains("metrics"));
    const json& smp = d["samples"];
    ASSERT_EQ(smp["k"].size(), smp["psi"].size());
    ASSERT_EQ(smp["k"].size(), smp["q_tau"].size());
    for (std::size_t i = 0; i < smp["k"].size(); ++i) {
      const long long k = smp["k"][i];
      ASSERT_GT(k, prev_k);  // never repeats, never goes back
      prev_k = k;
      ASSERT_GT(smp["t"][i].get<double>(), prev_t);
      prev_t = smp["t"][i];
    }
    rows += static_cast<long long>(smp["k"].size());
    // The event's time is its newest sample's: the latest is never dropped.
    if (!smp["t"].empty()) {
      EXPECT_EQ(d["t"], smp["t"].back());
    }
  }
  // 1000 samples a second are decimated to the ~250/s cap.
  EXPECT_GT(rows, 150);
  EXPECT_LT(rows, 400);
}

TEST(StreamTest, ClientCanAskForEverySampleUpToItsCap) {
  TestServer s;
  const Created a = create_session(s, R"({"dt": 0.01, "varsigma": 0.05, "epsilon": 0.05})");
  SseReader reader(s, "/api/sessions/" + a.id + "/stream?rate=20&samples_per_s=500");
  std::this_thread::sleep_for(800ms);  // samples a real second delivers: what this tests
  reader.close();
  long long prev = -1, gaps = 0, rows = 0;
  for (const auto& e : reader.events()) {
    for (const auto& k : e.data["samples"]["k"]) {
      if (prev >= 0 && k.get<long long>() != prev + 1) ++gaps;
      prev = k;
      ++rows;
    }
  }
  EXPECT_GT(rows, 50);  // 100 samples/s under a 500/s cap: every one of them
  EXPECT_LE(gaps, 1);   // at most the jump from the history to live
}

// A reconnect with the id of the last event it got continues with the next
// sample: nothing missing, nothing twice (within what the session's ring
// still holds; the sleeps are the real stream's timing under test).
TEST(StreamTest, AReconnectWithLastEventIdContinuesWithTheNextSample) {
  TestServer s;
  const Created a = create_session(s, R"({"dt": 0.01, "varsigma": 0.05, "epsilon": 0.05})");
  const std::string path = "/api/sessions/" + a.id + "/stream?rate=20&samples_per_s=500";
  SseReader first(s, path);
  std::this_thread::sleep_for(500ms);
  first.close();
  const auto before = first.events();
  ASSERT_FALSE(before.empty());
  // Every event's id is the sample index of its last row.
  for (const auto& e : before) {
    if (!e.data["samples"]["k"].empty()) {
      EXPECT_EQ(e.id, std::to_string(e.data["samples"]["k"].back().get<long long>()));
    }
  }
  const std::string last = before.back().id;
  ASSERT_FALSE(last.empty());
  // The session runs on while the client is away: about 10 samples, fewer
  // than one event's 25 rows, so the first event after the reconnect holds
  // them all (a longer backlog is thinned like any event's rows).
  std::this_thread::sleep_for(100ms);
  SseReader again(s, path, last);
  std::this_thread::sleep_for(400ms);
  again.close();
  // 100 samples a second under a 500/s cap: the stream sends every one, so
  // the resumed stream's first row is the sample after the last one seen.
  long long prev = std::stoll(last);
  long long rows = 0;
  for (const auto& e : again.events()) {
    for (const auto& k : e.data["samples"]["k"]) {
      ASSERT_EQ(k.get<long long>(), prev + 1) << "after " << prev;
      prev = k;
      ++rows;
    }
  }
  EXPECT_GT(rows, 30);  // the missed samples and the live ones after them
  // The same through the query (a client that opens a new stream), and a bad id is refused.
  SseReader by_query(s, path + "&last_event_id=" + last);
  std::this_thread::sleep_for(200ms);
  by_query.close();
  // It sends nothing the client had (a longer backlog is thinned, so no
  // claim of every sample here).
  long long after = std::stoll(last), query_rows = 0;
  for (const auto& e : by_query.events()) {
    for (const auto& k : e.data["samples"]["k"]) {
      ASSERT_GT(k.get<long long>(), after);
      after = k;
      ++query_rows;
    }
  }
  EXPECT_GT(query_rows, 0);
  int status = 0;
  get_json(s, path + "&last_event_id=x", &status);
  EXPECT_EQ(status, 400);
}

TEST(StreamTest, BadStreamQueriesAreRefused) {
  TestServer s;
  const Created a = create_session(s);
  for (const char* q : {"?rate=0", "?rate=61", "?rate=abc", "?samples_per_s=0"}) {
    int status = 0;
    const json e = get_json(s, "/api/sessions/" + a.id + "/stream" + q, &status);
    EXPECT_EQ(status, 400) << q;
    EXPECT_TRUE(e.contains("key")) << q;
  }
}

TEST(StreamTest, ParameterChangeReachesTheStreamWithoutRestart) {
  TestServer s;
  const Created a = create_session(s);
  SseReader reader(s, "/api/sessions/" + a.id + "/stream");
  ASSERT_TRUE(reader.wait_for([](const json& d) { return d["t"].get<double>() > 0.3; }, 3s));
  auto r = s.client().Patch("/api/sessions/" + a.id + "/params", bearer(a.token), R"({"chi": 0.1})",
                            "application/json");
  ASSERT_TRUE(r);
  const auto patched_at = std::chrono::steady_clock::now();
  SseReader::Event ev;
  ASSERT_TRUE(reader.wait_for([](const json& d) { return d["params_version"] == 2; }, 2s, &ev));
  EXPECT_LT(ev.at - patched_at, 100ms);
  // Later samples sit on the new, coarse grid, and time went on (no restart).
  SseReader::Event later;
  ASSERT_TRUE(reader.wait_for(
      [](const json& d) { return d["params_version"] == 2 && d["samples"]["k"].size() > 2; }, 2s, &later));
  // That event may still carry rows from before the change; every row after
  // it was made after the change.
  const long long later_k = later.data["samples"]["k"].back();
  SseReader::Event after;
  ASSERT_TRUE(reader.wait_for([later_k](const json& d) {
    return !d["samples"]["k"].empty() && d["samples"]["k"].front().get<long long>() > later_k;
  }, 2s, &after));
  const json& last = after.data["samples"];
  ASSERT_FALSE(last["q_psi"].empty());
  for (const auto& q : last["q_psi"]) {
    const double level = q.get<double>() / 0.1;
    EXPECT_NEAR(level, std::round(level), 1e-9);
  }
  EXPECT_GT(after.data["t"].get<double>(), 0.3);
}

TEST(StreamTest, DivergenceIsReportedOnceAndTheRunStops) {
  TestServer s;
  const Created a = create_session(s, R"({"dt": 0.01})");  // unstable for the paper's gains
  SseReader reader(s, "/api/sessions/" + a.id + "/stream");
  SseReader::Event ev;
  ASSERT_TRUE(reader.wait_for([](const json& d) { return d["status"] == "diverged"; }, 5s, &ev));
  EXPECT_NE(ev.data["reason"].get<std::string>().find("unstable"), std::string::npos);
  const double t_div = ev.data["t"];
  std::this_thread::sleep_for(1200ms);  // what a stopped run says over a real second: what this tests
  int diverged_events = 0;
  for (const auto& e : reader.events()) {
    diverged_events += e.data["status"] == "diverged";
    for (const auto& col : e.data["samples"].items()) {
      for (const auto& v : col.value()) ASSERT_TRUE(v.is_number());  // never null (non-finite)
    }
  }
  EXPECT_EQ(diverged_events, 1);
  EXPECT_GE(reader.heartbeats(), 1);  // the stream stays open
  EXPECT_EQ(get_json(s, "/api/sessions/" + a.id)["t"], t_div);
  // Reset after fixing dt recovers the session.
  auto c = s.client();
  c.Patch("/api/sessions/" + a.id + "/params", bearer(a.token), R"({"dt": 0.001})", "application/json");
  auto r = c.Post("/api/sessions/" + a.id + "/control", bearer(a.token), R"({"action": "reset"})", "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(json::parse(r->body)["status"], "running");
  EXPECT_TRUE(reader.wait_for([](const json& d) { return d["status"] == "running"; }, 2s));
}

TEST(StreamTest, PausedSessionSendsHeartbeats) {
  TestServer s;
  const Created a = create_session(s);
  auto r = s.client().Post("/api/sessions/" + a.id + "/control", bearer(a.token), R"({"action": "pause"})",
                           "application/json");
  ASSERT_TRUE(r);
  SseReader reader(s, "/api/sessions/" + a.id + "/stream");
  std::this_thread::sleep_for(2300ms);  // heartbeats a second on a real socket: what this tests
  EXPECT_GE(reader.heartbeats(), 2);
  EXPECT_LE(reader.events().size(), 2u);  // the first event only: nothing new to say
}

TEST(LimitsTest, StreamsBeyondTheCapGet503AtOnce) {
  ServerOptions o = test_options();
  o.max_streams = 2;
  TestServer s(o);
  const Created a = create_session(s);
  SseReader r1(s, "/api/sessions/" + a.id + "/stream"), r2(s, "/api/sessions/" + a.id + "/stream");
  ASSERT_TRUE(r1.wait_for([](const json&) { return true; }, 2s));
  ASSERT_TRUE(r2.wait_for([](const json&) { return true; }, 2s));
  const auto t0 = std::chrono::steady_clock::now();
  int status = 0;
  const json e = get_json(s, "/api/sessions/" + a.id + "/stream", &status);
  EXPECT_EQ(status, 503);
  EXPECT_NE(e["error"].get<std::string>().find("maximum"), std::string::npos);
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 1s);
  // Other requests are still served while the streams are open.
  EXPECT_EQ(get_json(s, "/api/health", &status)["streams"], 2);
  EXPECT_EQ(status, 200);
}

TEST(LimitsTest, SessionsBeyondTheCapGet503) {
  ServerOptions o = test_options();
  o.max_sessions = 2;
  TestServer s(o);
  create_session(s);
  create_session(s);
  auto r = s.client().Post("/api/sessions", "{}", "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 503);
  EXPECT_TRUE(json::parse(r->body).contains("error"));
}

TEST(LimitsTest, IdleSessionsAreReclaimed) {
  ServerOptions o = test_options();
  o.idle_timeout = std::chrono::seconds(1);
  TestServer s(o);
  const Created a = create_session(s);
  const Created watched = create_session(s);
  SseReader reader(s, "/api/sessions/" + watched.id + "/stream");
  // The real pacer's reclaim, a second after the idle timeout, with a real
  // stream holding the other session (SessionManagerTest covers the rule).
  std::this_thread::sleep_for(2600ms);
  int status = 0;
  get_json(s, "/api/sessions/" + a.id, &status);
  EXPECT_EQ(status, 404);
  get_json(s, "/api/sessions/" + watched.id, &status);
  EXPECT_EQ(status, 200);  // a session with an open stream stays
}

TEST(FrameTest, FrameShowsTheSessionsCurrentStateAtTheAskedSize) {
  ServerOptions o = test_options();
  std::atomic<int> calls{0};
  FrameRequest seen{};
  std::mutex m;
  o.frame = [&](const FrameRequest& f, std::string&) {
    std::lock_guard lock(m);
    seen = f;
    ++calls;
    return std::vector<std::uint8_t>{0x89, 'P', 'N', 'G'};
  };
  TestServer s(o);
  const Created a = create_session(s, R"({"chi": 0.01})");
  ASSERT_TRUE(eventually([&] { return get_json(s, "/api/sessions/" + a.id)["t"].get<double>() > 0.3; }));
  auto r = s.client().Get("/api/sessions/" + a.id + "/frame.png?width=320&height=200");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
  EXPECT_EQ(r->get_header_value("Content-Type"), "image/png");
  EXPECT_EQ(r->body.substr(1, 3), "PNG");
  std::lock_guard lock(m);
  EXPECT_EQ(seen.width_px, 320);
  EXPECT_EQ(seen.height_px, 200);
  EXPECT_EQ(seen.params.chi, 0.01);
  EXPECT_GT(seen.sample.t, 0.2);
  EXPECT_FALSE(seen.trail_psi.empty());
  EXPECT_LE(seen.trail_psi.size(), 20u);
}

TEST(FrameTest, BadSizesAndUnknownSessionsAreRefused) {
  ServerOptions o = test_options();
  o.frame = [](const FrameRequest&, std::string&) { return std::vector<std::uint8_t>{1}; };
  TestServer s(o);
  const Created a = create_session(s);
  for (const char* q : {"?width=8", "?height=99999", "?width=abc"}) {
    int status = 0;
    const json e = get_json(s, "/api/sessions/" + a.id + "/frame.png" + q, &status);
    EXPECT_EQ(status, 400) << q;
    EXPECT_TRUE(e.contains("key")) << q;
  }
  int status = 0;
  get_json(s, "/api/sessions/00ff/frame.png", &status);
  EXPECT_EQ(status, 404);
}

TEST(FrameTest, WithoutARendererTheAnswerIs503) {
  TestServer s;
  const Created a = create_session(s);
  int status = 0;
  const json e = get_json(s, "/api/sessions/" + a.id + "/frame.png", &status);
  EXPECT_EQ(status, 503);
  EXPECT_TRUE(e.contains("error"));
}

TEST(ShutdownTest, StopWithStreamsOpenIsPrompt) {
  auto s = std::make_unique<TestServer>();
  std::vector<std::unique_ptr<SseReader>> readers;
  for (int i = 0; i < 8; ++i) {
    const Created a = create_session(*s);
    readers.push_back(std::make_unique<SseReader>(*s, "/api/sessions/" + a.id + "/stream"));
  }
  for (auto& r : readers) ASSERT_TRUE(r->wait_for([](const json&) { return true; }, 2s));
  EXPECT_LT(s->stop_and_join(), 500ms);
  for (auto& r : readers) {
    EXPECT_TRUE(eventually([&] { return r->done(); }, 1000ms));
  }
}

}  // namespace
}  // namespace usv::server::testing

namespace usv::server::testing {
namespace {

// The comparison lane over HTTP: set, change, remove, swap; the token rule;
// bad overrides; what the stream, its followers and the schema carry.
TEST(HttpComparisonTest, SetChangeSwapAndRemoveWithTheToken) {
  TestServer s;
  const Created a = create_session(s), b = create_session(s);
  auto c = s.client();
  const std::string cmp = "/api/sessions/" + a.id + "/comparison";
  auto r = c.Put(cmp, "", "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 401);
  r = c.Put(cmp, bearer(b.token), "", "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 403);
  EXPECT_TRUE(get_json(s, "/api/sessions/" + a.id)["comparison"].is_null());

  r = c.Put(cmp, bearer(a.token), "", "application/json");  // empty body: the default
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200) << r->body;
  json state = json::parse(r->body);
  EXPECT_EQ(state["comparison"]["overrides"], json::parse(R"({"chi": 0})"));
  EXPECT_EQ(state["comparison"]["params"]["chi_tau"], 0);
  EXPECT_EQ(state["params"]["chi_tau"], 0.002);

  r = c.Patch(cmp, bearer(a.token), R"({"chi": null, "epsilon": 0.02, "scenario": "paper-2", "psi0": 9})",
              "application/json");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200) << r->body;
  state = json::parse(r->body);
  EXPECT_EQ(state["comparison"]["overrides"], json::parse(R"({"scenario": "paper-2", "epsilon": 0.02, "psi0": 9})"));
  EXPECT_EQ(state["comparison"]["params"]["epsilon"], 0.02);
  EXPECT_EQ(state["comparison"]["params"]["scenario"], "paper-2");
  EXPECT_EQ(state["comparison"]["pending_on_reset"], json::parse(R"({"psi0": 9})"));  // psi0 waits for a reset

  const json detail = get_json(s, "/api/sessions/" + a.id);
  EXPECT_EQ(detail["comparison"]["overrides"], state["comparison"]["overrides"]);
  EXPECT_TRUE(detail["comparison"]["sample"].contains("psi"));
  EXPECT_TRUE(detail["comparison"]["metrics"].contains("executions_q_tau"));

  r = c.Post(cmp + "/swap", bearer(a.token), "", "application/json");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200) << r->body;
  state = json::parse(r->body);
  EXPECT_EQ(state["params"]["epsilon"], 0.02);
  EXPECT_EQ(state["params"]["scenario"], "paper-2");
  EXPECT_EQ(state["comparison"]["overrides"]["epsilon"], 0.01);

  r = c.Delete(cmp, bearer(a.token));
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 204);
  EXPECT_TRUE(get_json(s, "/api/sessions/" + a.id)["comparison"].is_null());
  r = c.Delete(cmp, bearer(a.token));
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 404);
  r = c.Patch(cmp, bearer(a.token), R"({"chi": 0})", "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 409);
  r = c.Post(cmp + "/swap", bearer(a.token), "", "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 409);
}

TEST(HttpComparisonTest, BadOverridesAreRefusedAndChangeNothing) {
  TestServer s;
  const Created a = create_session(s, R"({"compare": {"epsilon": 0.02}})");
  ASSERT_FALSE(a.id.empty());
  auto c = s.client();
  const std::string cmp = "/api/sessions/" + a.id + "/comparison";
  const std::pair<const char*, const char*> bad[] = {
      {R"({"dt": 0.002})", "dt"},          {R"({"duration": 5})", "duration"}, {R"({"nope": 1})", "nope"},
      {R"({"chi": "0"})", "chi"},          {R"({"chi": 2})", "chi"},           {R"({"epsilon": 0.0001})", "epsilon"},
      {R"({"scenario": 1})", "scenario"}, {R"({"c1": null})", "c1"},         {R"([1])", ""},
      {R"({"chi": 0, "chi": 1})", ""}};
  for (const auto& [body, key] : bad) {
    for (const bool put : {true, false}) {
      if (!put && std::string(key) == "c1") continue;  // null removes an override in a PATCH
      auto r = put ? c.Put(cmp, bearer(a.token), body, "application/json")
                   : c.Patch(cmp, bearer(a.token), body, "application/json");
      ASSERT_TRUE(r);
      EXPECT_EQ(r->status, 400) << body << " " << r->body;
      const json e = json::parse(r->body, nullptr, false);
      EXPECT_FALSE(e["error"].get<std::string>().empty()) << body;
      if (*key) {
        EXPECT_EQ(e["key"], key) << body;
      }
    }
  }
  const json d = get_json(s, "/api/sessions/" + a.id);
  EXPECT_EQ(d["comparison"]["overrides"], json::parse(R"({"epsilon": 0.02})"));
  EXPECT_EQ(d["params_version"], 1);
  // At creation too: nothing is created.
  auto r = c.Post("/api/sessions", R"({"compare": {"dt": 0.01}})", "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 400);
  r = c.Post("/api/sessions", R"({"compare": 3})", "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 400);
  EXPECT_EQ(s.server().sessions().size(), 1u);
  // A main change the main loop can run with and the comparison cannot.
  const Created b = create_session(s, R"({"compare": {"epsilon": 0.003}})");
  r = c.Patch("/api/sessions/" + b.id + "/params", bearer(b.token), R"({"dt": 0.005})", "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 400) << r->body;
  EXPECT_EQ(json::parse(r->body)["key"], "epsilon");
  EXPECT_EQ(get_json(s, "/api/sessions/" + b.id)["params_version"], 1);
}

TEST(HttpComparisonTest, StreamsAndFollowersCarryTheComparisonsColumnsAndMetrics) {
  TestServer s;
  const json schema = get_json(s, "/api/schema");
  EXPECT_EQ(schema["comparison"]["prefix"], "cmp_");
  EXPECT_EQ(schema["comparison"]["fields"].size(), kStreamColumnCount);
  EXPECT_EQ(schema["comparison"]["default_overrides"], json::parse(R"({"chi": 0})"));
  EXPECT_EQ(schema["comparison"]["shared_keys"], json::parse(R"(["dt", "duration"])"));
  for (const json& col : schema["columns"]) {
    if (col["streamed"]) {
      EXPECT_EQ(col["comparison"], "cmp_" + col["name"].get<std::string>());
    }
  }
  const Created a = create_session(s, R"({"compare": {"chi": 0}})");
  SseReader owner(s, "/api/sessions/" + a.id + "/stream"), follower(s, "/api/sessions/" + a.id + "/stream?rate=10");
  for (SseReader* reader : {&owner, &follower}) {
    SseReader::Event ev;
    ASSERT_TRUE(reader->wait_for([](const json& e) { return e["samples"]["k"].size() > 1; }, 3000ms, &ev));
    const json& smp = ev.data["samples"];
    EXPECT_EQ(smp.size(), 2 * kStreamColumnCount + 1);
    for (const json& f : schema["comparison"]["fields"]) {
      ASSERT_TRUE(smp.contains(f.get<std::string>())) << f;
      EXPECT_EQ(smp[f.get<std::string>()].size(), smp["k"].size());
    }
    // Unquantized, the comparison's Q(psi) is its psi; the main loop's is rounded.
    EXPECT_EQ(smp["cmp_q_psi"].back(), smp["cmp_psi"].back());
    EXPECT_NE(smp["q_psi"].back(), smp["psi"].back());
    EXPECT_EQ(ev.data["comparison"]["status"], "running");
    EXPECT_TRUE(ev.data["comparison"]["metrics"].contains("bits_per_s_delta_q_tau"));
  }
}

}  // namespace
}  // namespace usv::server::testing

namespace usv::server::testing {
namespace {

// Batch runs and sweeps: the answers, the limits, cancelling.
json post_json(const TestServer& s, const std::string& path, const std::string& body, int* status,
               const httplib::Headers& headers = {}) {
  auto r = s.client().Post(path, headers, body, "application/json");
  if (!r) return json();
  *status = r->status;
  return json::parse(r->body, nullptr, false);
}

TEST(BatchTest, ARunAnswersItsSummaryAndATrajectoryOfAtMostNPointsAColumn) {
  TestServer s;
  int status = 0;
  const json a = post_json(s, "/api/runs", R"({"duration": 20, "chi": 0.01, "points": 400, "columns": ["psi", "q_tau"]})", &status);
  ASSERT_EQ(status, 200) << a.dump();
  Params p;
  p.duration = 20;
  find_param("chi")->set(p, 0.01);
  EXPECT_EQ(a["summary"], io::summary_to_json(p, run(p)));  // the CLI's summary, exactly
  const json& t = a["trajectory"];
  EXPECT_EQ(t.size(), 3u);  // t, psi, q_tau
  ASSERT_EQ(t["t"].size(), 400u);
  EXPECT_EQ(t["psi"].size(), 400u);
  // Min and max per bucket of equal counts: each bucket's pair brackets every sample in it.
  std::vector<double> q;
  run(p, [&](const Sample& smp) { q.push_back(smp.q_tau); });
  // Sample k belongs to bucket floor(k B / n): equal counts to within one.
  const std::size_t buckets = 200, n = q.size();
  std::vector<double> lo(buckets, 1e300), hi(buckets, -1e300);
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t b = k * buckets / n;
    lo[b] = std::min(lo[b], q[k]);
    hi[b] = std::max(hi[b], q[k]);
  }
  for (std::size_t b = 0; b < buckets; ++b) {
    ASSERT_EQ(t["q_tau"][2 * b], lo[b]) << b;
    ASSERT_EQ(t["q_tau"][2 * b + 1], hi[b]) << b;
  }
  EXPECT_EQ(t["t"][0], 0.0);
  EXPECT_EQ(t["t"].back(), 20.0);
  // With a comparison: its summary and its columns.
  const json c = post_json(s, "/api/runs", R"({"duration": 5, "compare": {"chi": 0}, "points": 100, "columns": ["psi"]})", &status);
  ASSERT_EQ(status, 200) << c.dump();
  Params q5;
  q5.duration = 5;
  const ComparedResult r = run(q5, Overrides::unquantized(), [](const Sample&, const Sample*) {});
  EXPECT_EQ(c["summary"]["compare"], io::comparison_summary_to_json(q5, Overrides::unquantized(), r.comparison));
  EXPECT_EQ(c["trajectory"]["cmp_psi"].size(), 100u);
}

TEST(BatchTest, BadRunsAreRefusedWithAClearError) {
  TestServer s;
  const std::pair<const char*, const char*> bad[] = {
      {R"({"points": 1})", "points"},        {R"({"points": 100000})", "points"}, {R"({"points": 10.5})", "points"},
      {R"({"columns": ["nope"]})", "columns"}, {R"({"columns": []})", "columns"},  {R"({"chi": -1})", "chi"},
      {R"({"duration": 36000})", "duration"}, {R"({"compare": {"dt": 0.1}})", "dt"}, {R"({"nope": 1})", "nope"}};
  for (const auto& [body, key] : bad) {
    int status = 0;
    const json e = post_json(s, "/api/runs", body, &status);
    EXPECT_EQ(status, 400) << body;
    EXPECT_EQ(e["key"], key) << body << " " << e.dump();
  }
}

TEST(BatchTest, ASweepEndsWithTheRowsOfTheCliSweep) {
  TestServer s;
  int status = 0;
  const json sub = post_json(s, "/api/sweeps",
                             R"({"duration": 2, "axes": [{"key": "chi", "start": 0.001, "stop": 0.05, "count": 3, "spacing": "log"},
                                                         {"key": "epsilon", "start": 0.01, "stop": 0.02, "count": 2}]})",
                             &status);
  ASSERT_EQ(status, 202) << sub.dump();
  const std::string id = sub["id"];
  EXPECT_EQ(sub["total"], 6);
  // Progress over SSE, up to the end.
  SseReader reader(s, "/api/sweeps/" + id + "/events");
  SseReader::Event ev;
  ASSERT_TRUE(reader.wait_for([](const json& e) { return e["status"] == "done"; }, 20000ms, &ev));
  EXPECT_EQ(ev.data["done"], 6);
  const json result = get_json(s, "/api/sweeps/" + id);
  ASSERT_EQ(result["rows"].size(), 6u);
  // Row by row what the library gives for the same grid (first axis outermost).
  Params base;
  base.duration = 2;
  const double chis[] = {0.001, std::exp(std::log(0.001) + (std::log(0.05) - std::log(0.001)) * 0.5), 0.05};
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 2; ++j) {
      Params p = base;
      find_param("chi")->set(p, chis[i]);
      p.epsilon = j == 0 ? 0.01 : 0.02;
      const double values[] = {chis[i], p.epsilon};
      EXPECT_EQ(result["rows"][2 * i + j], io::sweep_row(values, run(p), nullptr)) << i << "," << j;
    }
  }
  EXPECT_EQ(result["columns"][0], "chi");
  EXPECT_EQ(result["columns"][1], "epsilon");
  EXPECT_EQ(result["columns"][2], "steps");
  auto csv = s.client().Get("/api/sweeps/" + id + "?format=csv");
  ASSERT_TRUE(csv);
  EXPECT_EQ(std::count(csv->body.begin(), csv->body.end(), '\n'), 7);
}

TEST(BatchTest, ARunThatDivergesIsARowThatSaysSo) {
  TestServer s;
  int status = 0;
  const json sub = post_json(s, "/api/sweeps", R"({"dt": 0.005, "duration": 5, "axes": [{"key": "epsilon", "start": 0.005, "stop": 0.05, "count": 2}]})", &status);
  ASSERT_EQ(status, 202) << sub.dump();
  SseReader reader(s, "/api/sweeps/" + sub["id"].get<std::string>() + "/events");
  ASSERT_TRUE(reader.wait_for([](const json& e) { return e["status"] == "done"; }, 20000ms));
  const json r = get_json(s, "/api/sweeps/" + sub["id"].get<std::string>());
  const auto col = [&](const char* name) { return std::find(r["columns"].begin(), r["columns"].end(), name) - r["columns"].begin(); };
  EXPECT_EQ(r["rows"][0][col("diverged")], true);  // epsilon = dt: the observer's RK4 blows up
  EXPECT_FALSE(r["rows"][0][col("reason")].get<std::string>().empty());
  EXPECT_EQ(r["rows"][1][col("diverged")], false);
  EXPECT_EQ(r["rows"][1][col("steps")], 1000);
}

TEST(BatchTest, SweepLimitsAndBadAxesAreRefused) {
  ServerOptions o = test_options();
  o.batch.workers = 1;
  o.batch.max_jobs = 2;
  o.batch.max_jobs_per_client = 1;
  o.batch.max_runs_per_job = 500;
  TestServer s(o);
  const std::pair<const char*, const char*> bad[] = {
      {R"({})", "axes"},
      {R"({"axes": []})", "axes"},
      {R"({"axes": [{"key": "chi", "start": 0, "stop": 1}]})", "axes"},
      {R"({"axes": [{"key": "scenario", "start": 0, "stop": 1, "count": 2}]})", "axes"},
      {R"({"axes": [{"key": "chi", "start": 0, "stop": 0.05, "count": 4, "spacing": "log"}]})", "axes"},
      {R"({"axes": [{"key": "chi", "start": 0, "stop": 0.05, "count": 0}]})", "axes"},
      {R"({"axes": [{"key": "chi", "start": 0, "stop": 0.05, "count": 501}]})", "axes"},
      {R"({"axes": [{"key": "chi", "start": 0, "stop": 0.05, "count": 30}, {"key": "c1", "start": 1, "stop": 2, "count": 30}]})", "axes"},
      {R"({"axes": [{"key": "chi", "start": 0, "stop": 5, "count": 3}]})", "chi"},
      {R"({"axes": [{"key": "chi", "start": 0, "stop": 0.05, "count": 3}, {"key": "chi", "start": 0, "stop": 1, "count": 2}]})", "axes"},
      {R"({"axes": [{"key": "chi", "start": 0, "stop": 0.05, "count": 3, "step": 1}]})", "axes"}};
  for (const auto& [body, key] : bad) {
    int status = 0;
    const json e = post_json(s, "/api/sweeps", body, &status);
    EXPECT_EQ(status, 400) << body << " " << e.dump();
    EXPECT_EQ(e["key"], key) << body << " " << e.dump();
  }
  EXPECT_EQ(s.server().batch().active_jobs(), 0u);
  // A long job; the same client's second is refused (429), and cancel stops the first.
  const std::string long_job = R"({"axes": [{"key": "chi", "start": 0, "stop": 0.05, "count": 400}]})";
  int status = 0;
  const json a = post_json(s, "/api/sweeps", long_job, &status);
  ASSERT_EQ(status, 202);
  post_json(s, "/api/sweeps", long_job, &status);
  EXPECT_EQ(status, 429);
  const std::string path = "/api/sweeps/" + a["id"].get<std::string>();
  auto r = s.client().Delete(path);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 401);
  r = s.client().Delete(path, bearer("0123"));
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 403);
  r = s.client().Delete(path, bearer(a["token"]));
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200);
  EXPECT_EQ(json::parse(r->body)["status"], "cancelled");
  const long long done = get_json(s, path)["done"];
  EXPECT_LT(done, 400);
  std::this_thread::sleep_for(300ms);  // time for a run that should not happen: nothing to wait on
  EXPECT_EQ(get_json(s, path)["done"], done);  // nothing runs after the cancel
  EXPECT_EQ(get_json(s, path)["status"], "cancelled");
  EXPECT_EQ(s.server().batch().active_jobs(), 0u);
  int missing = 0;
  get_json(s, "/api/sweeps/0123abcd", &missing);
  EXPECT_EQ(missing, 404);
}

TEST(BatchTest, TheServerWideJobLimitAnswers503) {
  ServerOptions o = test_options();
  o.batch.workers = 1;
  o.batch.max_jobs = 1;
  o.batch.max_jobs_per_client = 5;
  TestServer s(o);
  const std::string long_job = R"({"axes": [{"key": "chi", "start": 0, "stop": 0.05, "count": 400}]})";
  int status = 0;
  const json a = post_json(s, "/api/sweeps", long_job, &status);
  ASSERT_EQ(status, 202);
  const json e = post_json(s, "/api/sweeps", long_job, &status);
  EXPECT_EQ(status, 503);
  EXPECT_FALSE(e["error"].get<std::string>().empty());
  auto r = s.client().Delete("/api/sweeps/" + a["id"].get<std::string>(), bearer(a["token"]));
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
}

}  // namespace
}  // namespace usv::server::testing
