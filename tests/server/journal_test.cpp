// The journal (server/journal.hpp) and the service's restore on it, on a
// clock of the test's own: a crash is the state directory's files copied
// while the first service still runs (what a kill -9 leaves: the committed
// transactions, no final checkpoint), restored by a second service.
#include "server/journal.hpp"

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "io/experiment.hpp"
#include "io/io.hpp"
#include "server/ids.hpp"
#include "server/requests.hpp"
#include "server/service.hpp"
#include "temp_dir.hpp"

namespace usv::server {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using nlohmann::json;

using testing::TempDir;

ServiceOptions journal_options(const std::string& dir) {
  ServiceOptions o;
  o.pace = false;
  o.state_dir = dir;
  o.checkpoint_every = 0ms;  // positions only when the test says
  o.batch.workers = 1;
  return o;
}

// What a kill -9 leaves: the database and its WAL as they are on disk now.
void crash_image(const std::string& from, const std::string& to) {
  fs::create_directories(to);
  for (const char* f : {"journal.sqlite", "journal.sqlite-wal"}) {
    if (fs::exists(from + "/" + f)) fs::copy_file(from + "/" + f, to + "/" + f);
  }
}

std::shared_ptr<Session> create(Service& service, const json& body, Clock::time_point now) {
  auto request = parse_new_session(body, service.options().defaults);
  EXPECT_TRUE(request);
  auto s = service.create_session(std::move(*request), now);
  EXPECT_TRUE(s) << (s ? "" : s.error().message);
  return s ? *s : nullptr;
}

ParamsEdit edit(const json& j) {
  return [j](Params& p) { return io::apply_json(j, p); };
}

// The rows of both sessions at the samples both rings hold, bit for bit;
// how many there were.
long long expect_same_rows(const Session& a, const Session& b) {
  const StreamBatch ra = a.stream_batch(-1, 100000), rb = b.stream_batch(-1, 100000);
  long long same = 0;
  for (std::size_t i = 0, j = 0; i < ra.ks.size() && j < rb.ks.size();) {
    if (ra.ks[i] < rb.ks[j]) {
      ++i;
    } else if (rb.ks[j] < ra.ks[i]) {
      ++j;
    } else {
      EXPECT_EQ(std::memcmp(ra.rows[i].data(), rb.rows[j].data(), sizeof(StreamRow)), 0) << "sample " << ra.ks[i];
      EXPECT_EQ(ra.cmp_rows.empty(), rb.cmp_rows.empty());
      if (!ra.cmp_rows.empty() && !rb.cmp_rows.empty() && ra.cmp_has[i] && rb.cmp_has[j]) {
        EXPECT_EQ(std::memcmp(ra.cmp_rows[i].data(), rb.cmp_rows[j].data(), sizeof(StreamRow)), 0) << "comparison, sample " << ra.ks[i];
      }
      ++same, ++i, ++j;
    }
  }
  return same;
}

// Runs SQL on a journal file from outside (the damage a test does).
void damage(const std::string& file, const char* sql) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(file.c_str(), &db), SQLITE_OK);
  char* err = nullptr;
  EXPECT_EQ(sqlite3_exec(db, sql, nullptr, nullptr, &err), SQLITE_OK) << (err ? err : "");
  sqlite3_free(err);
  sqlite3_close(db);
}

TEST(JournalTest, ARestoredSessionContinuesTheSameRunBitForBit) {
  TempDir dir;
  const Clock::time_point t0 = Clock::now();
  Service a(journal_options(dir.path("a")));
  ASSERT_EQ(a.journal_error(), "");
  auto s = create(a, json{{"chi", 0.01}}, t0);
  a.manager().tick(t0);
  ASSERT_TRUE(s);
  auto owner = a.authorize(s->id(), s->token(), t0);
  ASSERT_TRUE(owner);
  a.manager().tick(t0 + 2s);
  ASSERT_TRUE(a.patch_params(*owner, edit({{"c1", 0.8}})));
  ASSERT_TRUE(a.set_comparison(*owner, *parse_comparison(json{{"chi", 0}}, true)));
  a.manager().tick(t0 + 3s);
  a.checkpoint(false);  // a position and the first snapshot
  a.manager().tick(t0 + 3500ms);
  ASSERT_TRUE(a.patch_params(*owner, edit({{"chi", 0.02}})));
  ASSERT_TRUE(a.control(*owner, {Action::kPause, std::nullopt}, t0 + 3500ms));
  ASSERT_TRUE(a.control(*owner, {Action::kResume, std::nullopt}, t0 + 3600ms));
  a.manager().tick(t0 + 4s);
  a.checkpoint(false);  // a position, no snapshot (fewer than 5000 samples since)
  a.manager().tick(t0 + 4200ms);
  ASSERT_TRUE(a.patch_params(*owner, edit({{"c2", 2.5}})));  // after the last position
  ASSERT_TRUE(a.patch_params(*owner, edit({{"dt", 0.002}})));  // on reset: pending
  ASSERT_FALSE(a.patch_params(*owner, edit({{"c2", -1}})));  // refused: never kept
  const long long k_crash = s->view().sample.k;
  const Experiment before = *a.experiment(s->id());
  crash_image(dir.path("a"), dir.path("b"));

  const Clock::time_point t1 = t0 + 10s;
  Service b(journal_options(dir.path("b")));
  ASSERT_EQ(b.journal_error(), "");
  EXPECT_EQ(b.restored().sessions, 1u);
  EXPECT_TRUE(b.restored().notes.empty()) << b.restored().notes.front();
  auto r = b.session(s->id());
  ASSERT_TRUE(r);
  // At the last change (it came after the last position), with everything it had.
  const SessionView v = (*r)->view();
  EXPECT_EQ(v.sample.k, k_crash);
  EXPECT_EQ(v.requested.c2, 2.5);
  EXPECT_EQ(v.requested.chi, 0.02);
  EXPECT_EQ(v.requested.dt, 0.002);  // still pending: the run in force keeps its own
  EXPECT_EQ(v.in_force.dt, 0.001);
  ASSERT_TRUE(v.comparison.has_value());
  EXPECT_EQ(v.status, SessionStatus::kRunning);
  const Experiment after = *b.experiment(s->id());
  EXPECT_EQ(io::experiment_to_json(after)["events"], io::experiment_to_json(before)["events"]);
  // The token still works, and only it: the journal holds its hash.
  EXPECT_TRUE(b.authorize(s->id(), s->token(), t1));
  EXPECT_FALSE(b.authorize(s->id(), std::string(s->token().size(), '0'), t1));
  std::ifstream db(dir.path("b") + "/journal.sqlite", std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(db)), std::istreambuf_iterator<char>());
  EXPECT_EQ(bytes.find(s->token()), std::string::npos);
  // The replayed samples since the snapshot fill the ring as the first run did...
  EXPECT_GT(expect_same_rows(*s, **r), 1000);
  // ...and both go on the same: about 1.5 s more of each (the restored one
  // paced from its restore, on the real clock).
  b.manager().tick(Clock::now() + 1500ms);
  a.manager().tick(t0 + 4200ms + 1500ms);
  const long long kb = (*r)->view().sample.k, ka = s->view().sample.k;
  EXPECT_GE(kb, k_crash + 1500);
  // Every sample from the snapshot's (at 3 s: k = 3000) to the newest both have.
  EXPECT_EQ(expect_same_rows(*s, **r), std::min(ka, kb) - 3000 + 1);
  EXPECT_TRUE(b.authorize(s->id(), s->token(), t1));
}

TEST(JournalTest, AStopKeepsEverySessionWhereItStoodAndARestartReplaysNothing) {
  TempDir dir;
  const Clock::time_point t0 = Clock::now();
  std::string id;
  long long k = 0;
  {
    Service a(journal_options(dir.path()));
    auto s = create(a, json{{"label", "kept"}}, t0);
    id = s->id();
    a.manager().tick(t0 + 1234ms);
    k = s->view().sample.k;
  }  // stop(): a snapshot of every changed session
  Service b(journal_options(dir.path()));
  auto r = b.session(id);
  ASSERT_TRUE(r);
  EXPECT_EQ((*r)->view().sample.k, k);
  EXPECT_EQ((*r)->label(), "kept");
  EXPECT_EQ((*r)->changes_made(), 0);
}

TEST(JournalTest, DeletedAndReclaimedSessionsLeaveTheJournal) {
  TempDir dir;
  const Clock::time_point t0 = Clock::now();
  ServiceOptions o = journal_options(dir.path());
  o.idle_timeout = 5s;
  Service a(o);
  auto s1 = create(a, json::object(), t0), s2 = create(a, json::object(), t0);
  auto owner = a.authorize(s1->id(), s1->token(), t0);
  ASSERT_TRUE(a.patch_params(*owner, edit({{"c1", 0.9}})));
  EXPECT_EQ(a.health(t0).journal->sessions, 2);
  EXPECT_EQ(a.health(t0).journal->events, 1);
  ASSERT_TRUE(a.delete_session(*owner));
  EXPECT_EQ(a.health(t0).journal->sessions, 1);
  EXPECT_EQ(a.health(t0).journal->events, 0);
  a.manager().tick(t0 + 10s);  // s2 idle for longer than 5 s
  EXPECT_EQ(a.manager().size(), 0u);
  EXPECT_EQ(a.health(t0).journal->sessions, 0);
  EXPECT_GT(a.health(t0).journal->bytes, 0);
  EXPECT_EQ(a.health(t0).journal->dir, dir.path());
}

TEST(JournalTest, AFullJournalRefusesChangesAndLeavesTheRunsAlone) {
  TempDir dir;
  const Clock::time_point t0 = Clock::now();
  ServiceOptions o = journal_options(dir.path());
  o.state_max_bytes = 48 * 1024;  // a dozen pages
  Service a(o);
  auto s = create(a, json::object(), t0);
  ASSERT_TRUE(s);
  auto owner = a.authorize(s->id(), s->token(), t0);
  // Changes until the journal has no room: each is kept until one is not.
  std::optional<Error> refused;
  for (int i = 0; i < 20000 && !refused; ++i) {
    const SessionView before = s->view();
    auto r = a.patch_params(*owner, edit({{"c1", 0.5 + 1e-5 * i}}));
    if (!r) {
      refused = r.error();
      const SessionView after = s->view();
      EXPECT_EQ(after.requested, before.requested);  // nothing of it was made
      EXPECT_EQ(after.params_version, before.params_version);
    }
  }
  ASSERT_TRUE(refused.has_value());
  EXPECT_EQ(refused->kind, ErrorKind::kBusy);  // 503
  EXPECT_NE(refused->message.find("full"), std::string::npos) << refused->message;
  EXPECT_NE(refused->message.find("Nothing changed"), std::string::npos);
  EXPECT_NE(a.health(t0).journal->last_error, "");
  // New sessions are refused too once their rows find no room, and the
  // refused one is not left running.
  std::optional<Error> not_started;
  std::size_t started = 1;
  for (int i = 0; i < 200 && !not_started; ++i) {
    auto request = parse_new_session(json::object(), a.options().defaults);
    const auto more = a.create_session(std::move(*request), t0);
    if (more) ++started;
    else not_started = more.error();
  }
  ASSERT_TRUE(not_started.has_value());
  EXPECT_EQ(not_started->kind, ErrorKind::kBusy);
  EXPECT_NE(not_started->message.find("was not started"), std::string::npos);
  EXPECT_EQ(a.manager().size(), started);
  const long long k = s->view().sample.k;
  a.manager().tick(t0 + 2s);
  EXPECT_GT(s->view().sample.k, k);
  // What was kept is what the session made: a restart has the same timeline.
  const std::size_t kept = a.experiment(s->id())->events.size();
  crash_image(dir.path(), dir.path("copy"));
  ServiceOptions ob = journal_options(dir.path("copy"));
  Service b(ob);
  ASSERT_TRUE(b.session(s->id()));
  EXPECT_EQ(b.experiment(s->id())->events.size(), kept);
}

TEST(JournalTest, ACutShortLastRecordLosesOnlyThatRecord) {
  TempDir dir;
  const Clock::time_point t0 = Clock::now();
  Service a(journal_options(dir.path("a")));
  auto s = create(a, json::object(), t0);
  auto owner = a.authorize(s->id(), s->token(), t0);
  for (int i = 1; i <= 3; ++i) {
    a.manager().tick(t0 + i * 100ms);
    ASSERT_TRUE(a.patch_params(*owner, edit({{"c1", 0.5 + 0.1 * i}})));
  }
  crash_image(dir.path("a"), dir.path("b"));
  const std::string wal = dir.path("b") + "/journal.sqlite-wal";
  ASSERT_TRUE(fs::exists(wal));
  fs::resize_file(wal, fs::file_size(wal) - 100);  // the last write torn
  Service b(journal_options(dir.path("b")));
  ASSERT_EQ(b.journal_error(), "");
  auto r = b.session(s->id());
  ASSERT_TRUE(r);
  const auto events = b.experiment(s->id())->events;
  ASSERT_EQ(events.size(), 2u);  // the third change's record was the torn one
  EXPECT_EQ(events[1].params.front().value, 0.7);
  EXPECT_EQ((*r)->view().requested.c1, 0.7);
}

TEST(JournalTest, ADamagedRecordIsSkippedAndSaidAndWhatCameBeforeIsKept) {
  TempDir dir;
  const Clock::time_point t0 = Clock::now();
  std::string id, token;
  {
    Service a(journal_options(dir.path()));
    auto s = create(a, json::object(), t0);
    id = s->id();
    token = s->token();
    auto owner = a.authorize(id, token, t0);
    for (int i = 1; i <= 3; ++i) {
      a.manager().tick(t0 + i * 100ms);
      ASSERT_TRUE(a.patch_params(*owner, edit({{"c1", 0.5 + 0.1 * i}})));
    }
  }
  const std::string file = dir.path() + "/journal.sqlite";
  damage(file, "UPDATE events SET body = '{\"k\": 2' WHERE seq = 1; UPDATE sessions SET snapshot = x'00ff';");
  Service b(journal_options(dir.path()));
  ASSERT_EQ(b.journal_error(), "");
  const auto& notes = b.restored().notes;
  ASSERT_EQ(notes.size(), 2u);
  EXPECT_NE(notes[0].find("change 1 is unreadable"), std::string::npos) << notes[0];
  EXPECT_NE(notes[1].find("snapshot is damaged"), std::string::npos) << notes[1];
  auto r = b.session(id);
  ASSERT_TRUE(r);
  EXPECT_EQ(b.experiment(id)->events.size(), 1u);  // the change before the damage
  EXPECT_EQ((*r)->view().requested.c1, 0.6);
  EXPECT_EQ(b.health(t0).journal->events, 1);  // what it could not use is gone from the journal
  // and the session takes changes again, numbered on from what it kept
  auto owner = b.authorize(id, token, t0);
  ASSERT_TRUE(owner);
  ASSERT_TRUE(b.patch_params(*owner, edit({{"c1", 0.95}})));
  EXPECT_EQ(b.health(t0).journal->events, 2);
}

TEST(JournalTest, AFileThatIsNoDatabaseIsKeptAsideAndTheServerStartsEmpty) {
  TempDir dir;
  {
    std::ofstream f(dir.path("journal.sqlite"), std::ios::binary);
    for (int i = 0; i < 5000; ++i) f.put(static_cast<char>((i * 7919) & 0xff));
  }
  Service b(journal_options(dir.path()));
  ASSERT_EQ(b.journal_error(), "");
  ASSERT_EQ(b.restored().notes.size(), 1u);
  EXPECT_NE(b.restored().notes[0].find("unreadable"), std::string::npos) << b.restored().notes[0];
  EXPECT_EQ(b.restored().sessions, 0u);
  bool aside = false;
  for (const auto& e : fs::directory_iterator(dir.path())) {
    aside = aside || e.path().filename().string().rfind("journal.sqlite.broken-", 0) == 0;
  }
  EXPECT_TRUE(aside);
  EXPECT_TRUE(create(b, json::object(), Clock::now()));  // and it works
}

// What the journal keeps of a token: its SHA-256 (FIPS 180-2's example).
TEST(JournalTest, ATokenIsKeptAsItsSha256) {
  EXPECT_EQ(token_hash("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
}

TEST(JournalTest, TwoServersCannotShareAStateDirectory) {
  TempDir dir;
  Service a(journal_options(dir.path()));
  ASSERT_EQ(a.journal_error(), "");
  Service b(journal_options(dir.path()));
  EXPECT_NE(b.journal_error().find("another usv-server"), std::string::npos) << b.journal_error();
}

// Stream positions count samples across resets, and a client that saw
// further than a restored session has reached waits there.
TEST(JournalTest, StreamPositionsCountOnAcrossResetsAndWaitWhenAhead) {
  const Clock::time_point t0 = Clock::now();
  Session s("00000000000000aa", "t", "", Params{}, t0);
  s.advance(t0 + 100ms, 1000000);  // samples 0..100
  EXPECT_EQ(s.stream_batch(-1, 1000).last_k, 100);
  const StreamBatch ahead = s.stream_batch(150, 1000);  // saw up to 150 before a restart
  EXPECT_FALSE(ahead.changed);
  EXPECT_EQ(ahead.last_k, 150);
  ASSERT_FALSE(s.control(Action::kReset, std::nullopt, t0 + 100ms));
  s.advance(t0 + 110ms, 1000000);  // the new run's samples 0..10
  const StreamBatch after_reset = s.stream_batch(100, 1000);
  ASSERT_EQ(after_reset.ks.front(), 0);  // the new run from its start
  EXPECT_EQ(after_reset.last_k, 101 + 10);  // positions go on after the old run's last
  EXPECT_FALSE(s.stream_batch(111, 1000).changed);
}

}  // namespace
}  // namespace usv::server
