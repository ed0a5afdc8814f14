// Classes (server/classes.hpp) through the service, on a clock of the
// test's own: joining by code, what the code and the teacher's token allow,
// the teacher's operations reaching every student's run, the challenge, the
// spotlight, the join limit, the exports and the journal across a restart.
#include "server/classes.hpp"

#include <archive.h>
#include <archive_entry.h>
#include <gtest/gtest.h>
#include <stdlib.h>

#include <filesystem>
#include <map>
#include <sstream>

#include "io/experiment.hpp"
#include "server/requests.hpp"
#include "server/service.hpp"
#include "temp_dir.hpp"
#include "server/views.hpp"

namespace usv::server {
namespace {

using namespace std::chrono_literals;
using nlohmann::json;
namespace fs = std::filesystem;

ServiceOptions class_options(const std::string& state_dir = "") {
  ServiceOptions o;
  o.pace = false;
  o.batch.workers = 1;
  o.state_dir = state_dir;
  o.checkpoint_every = 0ms;
  o.classes.join_burst = 1000;
  return o;
}

class ClassTest : public ::testing::Test {
 protected:
  CreatedClass create(const json& body) {
    auto r = parse_new_class(body, service.options().defaults);
    EXPECT_TRUE(r) << (r ? "" : r.error().message);
    auto c = service.classes().create(std::move(*r));
    EXPECT_TRUE(c) << (c ? "" : c.error().message);
    return *c;
  }
  Joined join(const std::string& code, const std::string& name = "", const std::string& client = "10.0.0.1") {
    auto j = service.classes().join({code, name}, client, t0);
    EXPECT_TRUE(j) << (j ? "" : j.error().message);
    return *j;
  }
  Params requested(const std::string& session) { return (*service.session(session))->view().requested; }

  Service service{class_options()};
  const Clock::time_point t0 = Clock::now();
};

TEST_F(ClassTest, StudentsJoinByCodeOnSessionsOfTheirOwnFromTheClassSetup) {
  const CreatedClass c = create({{"title", "Quantization"}, {"params", {{"chi", 0.01}, {"c1", 2.0}}}});
  EXPECT_EQ(c.view.code.size(), kJoinCodeLength);
  EXPECT_FALSE(c.token.empty());
  // Typed as a student might: lower case, with a space.
  std::string typed = c.view.code;
  for (char& ch : typed) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  auto parsed = parse_join({{"code", typed.substr(0, 3) + " " + typed.substr(3)}, {"name", "  Ada  "}});
  ASSERT_TRUE(parsed);
  auto a = service.classes().join(*parsed, "10.0.0.1", t0);
  ASSERT_TRUE(a) << a.error().message;
  EXPECT_EQ(a->name, "Ada");
  const Joined b = join(c.view.code);
  EXPECT_EQ(b.name, "Student 2");  // anonymous
  EXPECT_NE(a->session->id(), b.session->id());
  const Joined& first = *a;
  for (const Joined* j : {&first, &b}) {
    EXPECT_EQ(requested(j->session->id()).chi, 0.01);
    EXPECT_EQ(requested(j->session->id()).c1, 2.0);
    EXPECT_FALSE(j->token.empty());  // a free class: the student may change their own run
    EXPECT_TRUE(service.authorize(j->session->id(), j->token, t0));
  }
  // A followed class: the student watches, only the teacher changes.
  const CreatedClass f = create({{"title", "Follow me"}, {"mode", "follow"}});
  EXPECT_TRUE(join(f.view.code).token.empty());
  const auto v = service.classes().view(c.view.id, c.token);
  ASSERT_TRUE(v);
  ASSERT_EQ(v->students.size(), 2u);
  EXPECT_EQ(v->students[0].name, "Ada");
  EXPECT_TRUE(v->students[0].present);
}

TEST_F(ClassTest, AClassFromALessonTakesItsChallengeUnlessItGivesOne) {
  const json lesson = {{"format", "usv-heading-lab experiment"}, {"version", 1}, {"title", "L"},
                       {"params", {{"chi", 0.01}}},
                       {"challenge", {{"title", "cheap"}, {"goals", {{{"metric", "messages_q_tau"}, {"below", 5}}}}}},
                       {"events", json::array()}};
  const CreatedClass c = create({{"title", "From a lesson"}, {"experiment", lesson}});
  ASSERT_TRUE(c.view.challenge);
  EXPECT_EQ(c.view.challenge->title, "cheap");
  EXPECT_EQ(c.view.challenge->goals[0].metric, "messages_q_tau");
  EXPECT_EQ(requested(join(c.view.code).session->id()).chi, 0.01);
  const CreatedClass own = create({{"title", "Own"}, {"experiment", lesson},
                                   {"challenge", {{"goals", {{{"metric", "rms_heading_error"}, {"below", 1}}}}}}});
  EXPECT_EQ(own.view.challenge->goals[0].metric, "rms_heading_error");
  // A bad class is refused with the field at fault.
  for (const json& bad : {json{{"title", ""}}, json{{"title", "x"}, {"mode", "watch"}}, json{{"title", "x"}, {"study", "nope"}},
                          json{{"title", "x"}, {"params", {{"chi", -1}}}}, json{{"title", "x"}, {"lesson", "a"}, {"params", json::object()}},
                          json{{"title", "x\n"}}, json{{"title", "x"}, {"colour", 1}}}) {
    EXPECT_FALSE(parse_new_class(bad, service.options().defaults)) << bad.dump();
  }
  EXPECT_FALSE(parse_join({{"code", "ABC"}, {"name", "a\tb"}}));
  EXPECT_FALSE(parse_join({{"code", "ABC"}, {"name", std::string(41, 'a')}}));
  EXPECT_FALSE(parse_join({{"name", "a"}}));
  EXPECT_EQ(service.classes().size(), 2u);  // none of them made a class
}

TEST_F(ClassTest, TheCodeGivesOnlyAJoinAndTheTeachersTokenTheClass) {
  const CreatedClass c = create({{"title", "T"}});
  const Joined s = join(c.view.code);
  Classes& cl = service.classes();
  EXPECT_EQ(cl.view(c.view.id, "").error().kind, ErrorKind::kUnauthorized);
  EXPECT_EQ(cl.view(c.view.id, c.view.code).error().kind, ErrorKind::kForbidden);
  EXPECT_EQ(cl.view(c.view.id, s.token).error().kind, ErrorKind::kForbidden);  // a student's session token
  EXPECT_EQ(cl.push(c.view.id, s.token, {{"chi", 0.5}}).error().kind, ErrorKind::kForbidden);
  EXPECT_EQ(cl.end(c.view.id, c.view.code).error().kind, ErrorKind::kForbidden);
  EXPECT_EQ(requested(s.session->id()).chi, Params{}.chi);  // nothing changed
  EXPECT_EQ(cl.view("0123456789abcdef", c.token).error().kind, ErrorKind::kNotFound);
  // A student controls only their own session.
  const Joined other = join(c.view.code);
  EXPECT_EQ(service.authorize(other.session->id(), s.token, t0).error().kind, ErrorKind::kForbidden);
}

TEST_F(ClassTest, PushNoteAndControlReachEveryStudentAndABadPushChangesNothing) {
  const CreatedClass c = create({{"title", "T"}});
  const Joined a = join(c.view.code), b = join(c.view.code);
  Classes& cl = service.classes();
  service.manager().tick(t0 + 200ms);
  const auto bad = cl.push(c.view.id, c.token, {{"chi", -1.0}});
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().kind, ErrorKind::kInvalid);
  EXPECT_EQ(requested(a.session->id()).chi, Params{}.chi);
  ASSERT_TRUE(cl.push(c.view.id, c.token, {{"chi", 0.05}}));
  EXPECT_EQ(requested(a.session->id()).chi, 0.05);
  EXPECT_EQ(requested(b.session->id()).chi, 0.05);
  EXPECT_EQ(requested(join(c.view.code).session->id()).chi, 0.05);  // a student who comes later
  ASSERT_TRUE(cl.note(c.view.id, c.token, {.title = "Watch the rudder", .text = "now", .pause = false}, t0 + 200ms));
  for (const Joined* j : {&a, &b}) {
    const auto x = service.experiment(j->session->id());
    ASSERT_TRUE(x);
    const bool noted = std::any_of(x->events.begin(), x->events.end(),
                                   [](const ExperimentEvent& e) { return e.kind == EventKind::kNote && e.title == "Watch the rudder"; });
    EXPECT_TRUE(noted);
    EXPECT_EQ(j->session->view().note.title, "Watch the rudder");
  }
  ASSERT_TRUE(cl.control(c.view.id, c.token, {.action = Action::kPause, .time_scale = std::nullopt}, t0 + 200ms));
  const long long k = a.session->view().sample.k;
  service.manager().tick(t0 + 400ms);
  EXPECT_EQ(a.session->view().status, SessionStatus::kPaused);
  EXPECT_EQ(b.session->view().status, SessionStatus::kPaused);
  EXPECT_EQ(a.session->view().sample.k, k);
  ASSERT_TRUE(cl.control(c.view.id, c.token, {.action = Action::kResume, .time_scale = std::nullopt}, t0 + 400ms));
  service.manager().tick(t0 + 500ms);
  EXPECT_EQ(a.session->view().sample.k, k + 100);
}

TEST(Challenge, MetOnlyWhenEveryGoalHoldsAndTheErrorWasCounted) {
  auto c = parse_challenge({{"title", "small and cheap"},
                            {"goals", {{{"metric", "rms_heading_error"}, {"below", 0.01}},
                                       {{"metric", "messages_q_tau"}, {"below", 100}}}}});
  ASSERT_TRUE(c);
  Metrics m;
  m.rms_heading_error = 0.005;
  m.q_tau.messages = 50;
  EXPECT_FALSE(challenge_met(*c, m));  // no sample after settle_time yet: an RMS of 0 means nothing
  m.error_samples = 10;
  EXPECT_TRUE(challenge_met(*c, m));
  m.q_tau.messages = 100;  // "below" is strict
  EXPECT_FALSE(challenge_met(*c, m));
  m.q_tau.messages = 10;
  m.rms_heading_error = 0.02;
  EXPECT_FALSE(challenge_met(*c, m));
  // The total of the three channels' bits a second (fixed code), as a sweep names it.
  m.duration_s = 2;
  m.q_psi.bits_fixed = 1000, m.q_r.bits_fixed = 2000, m.q_tau.bits_fixed = 1000;
  EXPECT_EQ(*metric_value("bits_per_s_fixed", m), 2000.0);
  EXPECT_EQ(*metric_value("bits_per_s_fixed_q_r", m), 1000.0);
  EXPECT_FALSE(metric_value("bits_per_s_fixed_q_x", m));
  EXPECT_FALSE(parse_challenge({{"goals", {{{"metric", "speed"}, {"below", 1}}}}}));
  EXPECT_FALSE(parse_challenge({{"goals", {{{"metric", "rms_heading_error"}, {"below", 1}, {"above", 0}}}}}));
  EXPECT_FALSE(parse_challenge({{"goals", json::array()}}));
}

TEST_F(ClassTest, TheSpotlightPutsOneStudentsSettingOnEveryOtherScreen) {
  const CreatedClass c = create({{"title", "T"}});
  const Joined a = join(c.view.code), b = join(c.view.code), d = join(c.view.code);
  ASSERT_TRUE(service.patch_params(*service.authorize(a.session->id(), a.token, t0), params_edit({{"chi", 0.08}, {"c1", 3.0}})));
  Classes& cl = service.classes();
  EXPECT_EQ(cl.spotlight(c.view.id, c.token, "s9").error().kind, ErrorKind::kNotFound);
  ASSERT_TRUE(cl.spotlight(c.view.id, c.token, a.student));
  EXPECT_FALSE(a.session->view().comparison);  // the spotlit run itself is left alone
  for (const Joined* j : {&b, &d}) {
    const SessionView v = j->session->view();
    ASSERT_TRUE(v.comparison);
    EXPECT_EQ(v.cmp_requested.chi, 0.08);
    EXPECT_EQ(v.cmp_requested.c1, 3.0);
    EXPECT_EQ(v.requested.chi, Params{}.chi);  // their own run unchanged
  }
  EXPECT_TRUE(join(c.view.code).session->view().comparison);  // a later student sees it too
  ASSERT_TRUE(cl.spotlight(c.view.id, c.token, ""));
  EXPECT_FALSE(b.session->view().comparison);
}

TEST(ClassJoins, AreLimitedPerClientAndAWrongCodeCostsMore) {
  ServiceOptions o = class_options();
  o.classes.join_burst = 12;
  o.classes.join_per_s = 1;
  Service service(o);
  auto r = parse_new_class({{"title", "T"}}, o.defaults);
  const auto c = service.classes().create(std::move(*r));
  ASSERT_TRUE(c);
  const Clock::time_point t = Clock::now();
  Classes& cl = service.classes();
  EXPECT_EQ(cl.join({"WRONG1", ""}, "10.0.0.1", t).error().kind, ErrorKind::kNotFound);  // 10 of 12
  EXPECT_TRUE(cl.join({c->view.code, ""}, "10.0.0.1", t));                              // 11
  EXPECT_TRUE(cl.join({c->view.code, ""}, "10.0.0.1", t));                              // 12
  const auto limited = cl.join({c->view.code, ""}, "10.0.0.1", t);
  ASSERT_FALSE(limited);
  EXPECT_EQ(limited.error().kind, ErrorKind::kClientLimit);
  EXPECT_TRUE(cl.join({c->view.code, ""}, "10.0.0.2", t));  // another client
  EXPECT_TRUE(cl.join({c->view.code, ""}, "10.0.0.1", t + 1100ms));  // refilled by one a second
  EXPECT_EQ(service.classes().view(c->view.id, c->token)->students.size(), 4u);
}

TEST_F(ClassTest, EndingTheClassEndsItsSessionsAndItsCode) {
  const CreatedClass c = create({{"title", "T"}});
  const Joined a = join(c.view.code);
  ASSERT_TRUE(service.classes().end(c.view.id, c.token));
  EXPECT_FALSE(service.session(a.session->id()));
  EXPECT_EQ(service.classes().join({c.view.code, ""}, "10.0.0.1", t0).error().kind, ErrorKind::kNotFound);
  EXPECT_EQ(service.classes().view(c.view.id, c.token).error().kind, ErrorKind::kNotFound);
}

TEST_F(ClassTest, TheTeachersViewIsJsonWithATileAStudentAndNamesAsText) {
  const CreatedClass c = create({{"title", "T"}});
  const std::string name = "\"quote\" \\ </script> é";
  const Joined a = join(c.view.code, name);
  join(c.view.code, "Bo");
  service.manager().tick(t0 + 11s);
  const auto v = service.classes().view(c.view.id, c.token);
  ASSERT_TRUE(v);
  const json j = json::parse(class_view_text(*v));
  ASSERT_EQ(j["students"].size(), 2u);
  const json& t = j["students"][0];
  EXPECT_EQ(t["name"], name);
  EXPECT_EQ(t["session"], a.session->id());
  EXPECT_EQ(t["present"], true);
  EXPECT_EQ(t["status"], "running");
  EXPECT_EQ(t["settled"], true);
  const SessionView sv = a.session->view();
  EXPECT_EQ(t["rms_heading_error"].get<double>(), sv.metrics.rms_heading_error);  // to the bit
  EXPECT_EQ(t["psi"].get<double>(), sv.sample.psi);
  EXPECT_EQ(t["t"].get<double>(), sv.t);
  EXPECT_EQ(t["value"].get<double>(), sv.requested.chi);
  EXPECT_EQ(j["code"], c.view.code);
  EXPECT_EQ(j["size"], 2);
  EXPECT_EQ(class_json(*v, true), j);
}

// A CSV line split into fields by RFC 4180's rules.
std::vector<std::string> csv_fields(const std::string& line) {
  std::vector<std::string> out(1);
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char ch = line[i];
    if (quoted && ch == '"' && i + 1 < line.size() && line[i + 1] == '"') out.back() += '"', ++i;
    else if (ch == '"') quoted = !quoted;
    else if (ch == ',' && !quoted) out.emplace_back();
    else out.back() += ch;
  }
  return out;
}

TEST_F(ClassTest, TheResultsAreARowAStudentWithHostileNamesKeptAsText) {
  const CreatedClass c = create({{"title", "T"}, {"params", {{"chi", 0.01}}}});
  const Joined a = join(c.view.code, "=HYPERLINK(\"x\"),\"Bob\"");
  const Joined b = join(c.view.code, "Cy");
  ASSERT_TRUE(service.patch_params(*service.authorize(b.session->id(), b.token, t0), params_edit({{"c2", 3.0}})));
  service.manager().tick(t0 + 12s);
  const auto v = service.classes().view(c.view.id, c.token, true);
  ASSERT_TRUE(v);
  std::istringstream csv(class_results_csv(*v));
  std::string header, row1, row2;
  std::getline(csv, header), std::getline(csv, row1), std::getline(csv, row2);
  const auto h = csv_fields(header), r1 = csv_fields(row1), r2 = csv_fields(row2);
  ASSERT_EQ(r1.size(), h.size());
  ASSERT_EQ(r2.size(), h.size());
  const auto col = [&](const std::string& name) { return std::find(h.begin(), h.end(), name) - h.begin(); };
  EXPECT_EQ(r1[col("name")], "'=HYPERLINK(\"x\"),\"Bob\"");  // a formula's lead made text
  EXPECT_EQ(r2[col("name")], "Cy");
  EXPECT_EQ(r1[col("chi")], "0.01");
  EXPECT_EQ(r1[col("c2")], "2");  // c2: a student differs from the setup in it
  EXPECT_EQ(r2[col("c2")], "3");
  EXPECT_EQ(col("c1"), static_cast<long>(h.size()));  // nobody changed c1: no column
  EXPECT_GT(std::stod(r1[col("rms_heading_error")]), 0.0);
  EXPECT_EQ(r1[col("rms_heading_error")], format_number(a.session->view().metrics.rms_heading_error));
}

// The files of a zip, read back with libarchive.
std::map<std::string, std::string> unzip(const std::string& zip) {
  std::map<std::string, std::string> out;
  struct archive* a = archive_read_new();
  archive_read_support_format_zip(a);
  EXPECT_EQ(archive_read_open_memory(a, zip.data(), zip.size()), ARCHIVE_OK);
  struct archive_entry* e = nullptr;
  while (archive_read_next_header(a, &e) == ARCHIVE_OK) {
    std::string content(static_cast<std::size_t>(archive_entry_size(e)), '\0');
    archive_read_data(a, content.data(), content.size());
    out[archive_entry_pathname(e)] = content;
  }
  archive_read_free(a);
  return out;
}

TEST_F(ClassTest, TheArchiveHoldsEveryStudentsExperimentAsAFileThatReplays) {
  const CreatedClass c = create({{"title", "T"}});
  const Joined a = join(c.view.code, "Ada Lovelace"), b = join(c.view.code, "../../etc/passwd");
  ASSERT_TRUE(service.classes().note(c.view.id, c.token, {.title = "n", .text = "", .pause = false}, t0));
  service.manager().tick(t0 + 300ms);
  const auto xs = service.classes().experiments(c.view.id, c.token);
  ASSERT_TRUE(xs);
  std::string error;
  const auto files = unzip(zip_of(class_archive_files(*xs), error));
  ASSERT_TRUE(error.empty()) << error;
  ASSERT_EQ(files.size(), 3u);
  const json index = json::parse(files.at("students.json"));
  ASSERT_EQ(index.size(), 2u);
  EXPECT_EQ(index[0]["name"], "Ada Lovelace");
  EXPECT_EQ(index[0]["file"], "s1-Ada-Lovelace.json");
  EXPECT_EQ(index[1]["file"], "s2-etc-passwd.json");  // no path out of the archive's folder
  for (const Joined* j : {&a, &b}) {
    Experiment x;
    const std::string file = index[j == &a ? 0 : 1]["file"];
    ASSERT_FALSE(io::experiment_from_text(files.at(file), x)) << file;
    EXPECT_EQ(x.end_k, j->session->view().sample.k);
    EXPECT_EQ(x.events.back().kind, EventKind::kNote);
  }
}

using testing::TempDir;

TEST(ClassJournal, AClassComesBackAfterARestartWithItsStudentsTokenAndSettings) {
  TempDir dir;
  CreatedClass c;
  std::string session;
  {
    Service first(class_options(dir.path()));
    auto r = parse_new_class({{"title", "Kept"},
                              {"mode", "follow"},
                              {"challenge", {{"goals", {{{"metric", "rms_heading_error"}, {"below", 1}}}}}}},
                             first.options().defaults);
    c = *first.classes().create(std::move(*r));
    session = (*first.classes().join({c.view.code, "Ada"}, "10.0.0.1", Clock::now())).session->id();
    ASSERT_TRUE(first.classes().push(c.view.id, c.token, {{"chi", 0.04}}));
    first.stop();
  }
  Service second(class_options(dir.path()));
  EXPECT_EQ(second.restored().classes, 1u);
  const auto v = second.classes().view(c.view.id, c.token);
  ASSERT_TRUE(v) << v.error().message;
  EXPECT_EQ(v->title, "Kept");
  EXPECT_EQ(v->mode, ClassMode::kFollow);
  ASSERT_TRUE(v->challenge);
  ASSERT_EQ(v->students.size(), 1u);
  EXPECT_EQ(v->students[0].name, "Ada");
  EXPECT_TRUE(v->students[0].present);
  EXPECT_EQ(v->students[0].session, session);
  EXPECT_EQ(v->params.chi, 0.04);
  const auto later = second.classes().join({c.view.code, "Bo"}, "10.0.0.1", Clock::now());
  ASSERT_TRUE(later);
  EXPECT_EQ(later->student, "s2");
  EXPECT_EQ(later->session->view().requested.chi, 0.04);
  EXPECT_TRUE(second.classes().of_session(session));
  ASSERT_TRUE(second.classes().end(c.view.id, c.token));
  second.stop();
  Service third(class_options(dir.path()));
  EXPECT_EQ(third.restored().classes, 0u);
  EXPECT_EQ(third.restored().sessions, 0u);  // ending the class ended its sessions, in the journal too
}

}  // namespace
}  // namespace usv::server
