// What the journal costs and what a restore takes (docs/BENCHMARKS.md,
// "The journal"): N sessions run M minutes of simulated time each on the
// service's own clock (no pacer, as fast as the machine goes), with a
// parameter change a minute each and a checkpoint every simulated second as
// the server's thread makes them; then the state directory is copied as a
// kill -9 leaves it and a second service restores it, timed. Also: the
// journal's bytes per change and per snapshot.
//
//   build/bin/usv-restore-bench [--sessions 1000] [--minutes 10] [--dir /tmp/usv-restore-bench]
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include <sqlite3.h>

#include "io/io.hpp"
#include "server/requests.hpp"
#include "server/service.hpp"

namespace {

namespace fs = std::filesystem;
using namespace usv;
using namespace usv::server;
using Steady = std::chrono::steady_clock;

double seconds_since(Steady::time_point t0) { return std::chrono::duration<double>(Steady::now() - t0).count(); }

std::int64_t dir_bytes(const std::string& dir) {
  std::int64_t n = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.is_regular_file()) n += static_cast<std::int64_t>(e.file_size());
  }
  return n;
}

ServiceOptions options(const std::string& dir, std::size_t sessions) {
  ServiceOptions o;
  o.pace = false;
  o.state_dir = dir;
  o.state_max_bytes = 8ll << 30;
  o.checkpoint_every = std::chrono::milliseconds(0);  // the bench says when, on its clock
  o.max_sessions = sessions;
  o.idle_timeout = std::chrono::hours(24);
  o.batch.workers = 1;
  return o;
}

}  // namespace

int main(int argc, char** argv) {
  long sessions = 1000, minutes = 10;
  std::string dir = "/tmp/usv-restore-bench";
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--sessions") sessions = std::atol(argv[i + 1]);
    else if (a == "--minutes") minutes = std::atol(argv[i + 1]);
    else if (a == "--dir") dir = argv[i + 1];
    else {
      std::fprintf(stderr, "usage: usv-restore-bench [--sessions N] [--minutes M] [--dir DIR]\n");
      return 2;
    }
  }
  if (sessions < 1 || minutes < 1) return 2;
  fs::remove_all(dir);
  const std::string live = dir + "/live", crashed = dir + "/crashed";
  std::vector<std::shared_ptr<Session>> made;
  std::vector<Authorized> owners;
  const Clock::time_point t0 = Clock::now();
  long long changes = 0;
  {
    Service a(options(live, static_cast<std::size_t>(sessions)));
    if (!a.journal_error().empty()) {
      std::fprintf(stderr, "usv-restore-bench: %s\n", a.journal_error().c_str());
      return 1;
    }
    const auto made_at = Steady::now();
    for (long i = 0; i < sessions; ++i) {
      auto s = a.create_session(*parse_new_session(nlohmann::json::object(), a.options().defaults), t0);
      if (!s) return 1;
      owners.push_back(*a.authorize((*s)->id(), (*s)->token(), t0));
      made.push_back(*s);
    }
    const std::int64_t empty = dir_bytes(live);
    a.checkpoint(false);  // every session's first snapshot
    const std::int64_t with_snapshots = dir_bytes(live);
    std::printf("journal: %ld new sessions and their first snapshots: %.0f bytes a session with its snapshot (%.0f without)\n",
                sessions, static_cast<double>(with_snapshots) / static_cast<double>(sessions),
                static_cast<double>(empty) / static_cast<double>(sessions));
    // One simulated second a tick, for `minutes` minutes; a change a minute
    // a session; the server's checkpoint after every second.
    const auto run_at = Steady::now();
    for (long second = 1; second <= minutes * 60; ++second) {
      const Clock::time_point now = t0 + std::chrono::seconds(second);
      a.manager().tick(now);
      if (second % 60 == 30) {
        for (long i = 0; i < sessions; ++i) {
          const double c1 = 1.6 + 0.001 * static_cast<double>(second / 60);
          if (a.patch_params(owners[static_cast<std::size_t>(i)], [c1](Params& p) { return io::apply_json({{"c1", c1}}, p); })) {
            ++changes;
          }
        }
      }
      a.checkpoint(false);
    }
    const double ran = seconds_since(run_at);
    std::printf("run: %ld sessions x %ld simulated minutes in %.1f s (%.0f ns a sample, with the checkpoints); %lld changes\n",
                sessions, minutes, ran, ran * 1e9 / (static_cast<double>(sessions) * static_cast<double>(minutes) * 60000.0),
                changes);
    // A second's positions more, after the last snapshot: what a kill leaves.
    a.manager().tick(t0 + std::chrono::seconds(minutes * 60) + std::chrono::milliseconds(700));
    a.checkpoint(false);
    const JournalStats st = a.health(t0).journal.value();
    std::printf("journal: %lld sessions, %lld changes, %.1f MB on disk (database and WAL)\n", st.sessions, st.events,
                static_cast<double>(st.bytes) / 1e6);
    fs::create_directories(crashed);
    for (const char* f : {"journal.sqlite", "journal.sqlite-wal"}) {
      if (fs::exists(live + "/" + f)) fs::copy_file(live + "/" + f, crashed + "/" + f);
    }
    std::printf("(made in %.1f s)\n", seconds_since(made_at));
  }
  // What the records hold, read from the copy: bytes of a change's record and
  // of a snapshot, and the database's pages for all of it.
  {
    sqlite3* db = nullptr;
    sqlite3_open_v2((crashed + "/journal.sqlite").c_str(), &db, SQLITE_OPEN_READONLY, nullptr);
    auto number = [&](const char* sql) {
      sqlite3_stmt* st = nullptr;
      double v = 0;
      if (sqlite3_prepare_v2(db, sql, -1, &st, nullptr) == SQLITE_OK && sqlite3_step(st) == SQLITE_ROW) v = sqlite3_column_double(st, 0);
      sqlite3_finalize(st);
      return v;
    };
    const double change = number("SELECT avg(length(body) + length(session) + 16) FROM events");
    const double snapshot = number("SELECT avg(length(snapshot)) FROM sessions");
    const double pages = number("PRAGMA page_count") * number("PRAGMA page_size");
    std::printf("journal: a change's record %.0f bytes (its JSON, the session id, seq and script position); a snapshot %.0f bytes; "
                "the database %.1f MB for %lld changes and %ld sessions (WAL not counted)\n",
                change, snapshot, pages / 1e6, changes, sessions);
    sqlite3_close(db);
  }
  // The restore, as a server's start on the crashed directory does it.
  const auto restore_at = Steady::now();
  Service b(options(crashed, static_cast<std::size_t>(sessions)));
  const double took = seconds_since(restore_at);
  std::printf("restore: %zu of %ld sessions in %.2f s (the service's own count: %.2f s)%s\n", b.restored().sessions, sessions, took,
              b.restored().seconds, b.restored().notes.empty() ? "" : "; with notes");
  for (const std::string& n : b.restored().notes) std::printf("  note: %s\n", n.c_str());
  // Each restored session stands where the first one stood at its last position.
  long at_position = 0;
  for (const auto& s : made) {
    auto r = b.session(s->id());
    if (r && (*r)->view().sample.k == s->view().sample.k) ++at_position;
  }
  std::printf("restore: %ld of %ld sessions at the sample the first server had reached\n", at_position, sessions);
  fs::remove_all(dir);
  return b.restored().sessions == static_cast<std::size_t>(sessions) && at_position == sessions ? 0 : 1;
}
