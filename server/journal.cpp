#include "server/journal.hpp"

#include <fcntl.h>
#include <sqlite3.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <ctime>
#include <algorithm>
#include <filesystem>

namespace usv::server {
namespace {

namespace fs = std::filesystem;

constexpr const char* kFile = "journal.sqlite";
constexpr const char* kSchema =
    "CREATE TABLE IF NOT EXISTS sessions(id TEXT PRIMARY KEY, token_hash TEXT NOT NULL, label TEXT NOT NULL,"
    " created_ms INTEGER NOT NULL, start TEXT NOT NULL, pos_events INTEGER NOT NULL DEFAULT 0,"
    " pos_k INTEGER NOT NULL DEFAULT 0, snap_events INTEGER NOT NULL DEFAULT 0, snapshot BLOB);"
    "CREATE TABLE IF NOT EXISTS events(session TEXT NOT NULL, seq INTEGER NOT NULL, script_next INTEGER NOT NULL,"
    " body TEXT NOT NULL, PRIMARY KEY(session, seq)) WITHOUT ROWID;"
    "CREATE TABLE IF NOT EXISTS classes(class TEXT NOT NULL, seq INTEGER NOT NULL, body TEXT NOT NULL,"
    " PRIMARY KEY(class, seq)) WITHOUT ROWID;";

// A statement's single text answer (PRAGMA quick_check, journal_mode), or
// the error it met.
bool query_text(sqlite3* db, const char* sql, std::string& out) {
  sqlite3_stmt* st = nullptr;
  if (sqlite3_prepare_v2(db, sql, -1, &st, nullptr) != SQLITE_OK) {
    out = sqlite3_errmsg(db);
    return false;
  }
  const int rc = sqlite3_step(st);
  if (rc == SQLITE_ROW) {
    const unsigned char* t = sqlite3_column_text(st, 0);
    out = t != nullptr ? reinterpret_cast<const char*>(t) : "";
  } else {
    out = rc == SQLITE_DONE ? "" : sqlite3_errmsg(db);
  }
  sqlite3_finalize(st);
  return rc == SQLITE_ROW || rc == SQLITE_DONE;
}

// Opens the file and checks it; nullptr with the reason it is no database.
sqlite3* open_checked(const std::string& path, std::string& why) {
  sqlite3* db = nullptr;
  if (sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX, nullptr) != SQLITE_OK) {
    why = db != nullptr ? sqlite3_errmsg(db) : "out of memory";
    sqlite3_close(db);
    return nullptr;
  }
  sqlite3_busy_timeout(db, 2000);
  std::string answer;
  if (!query_text(db, "PRAGMA quick_check", answer) || answer != "ok") {
    why = answer.empty() ? "it fails SQLite's check" : answer;
    sqlite3_close(db);
    return nullptr;
  }
  return db;
}

std::string stamp() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y%m%dT%H%M%SZ", &tm);
  return buf;
}

std::string column_text(sqlite3_stmt* st, int i) {
  const unsigned char* t = sqlite3_column_text(st, i);
  return t != nullptr ? std::string(reinterpret_cast<const char*>(t), static_cast<std::size_t>(sqlite3_column_bytes(st, i))) : "";
}

void bind_text(sqlite3_stmt* st, int i, const std::string& s) {
  sqlite3_bind_text(st, i, s.data(), static_cast<int>(s.size()), SQLITE_TRANSIENT);
}

}  // namespace

std::unique_ptr<Journal> Journal::open(const JournalOptions& options, std::string& error, std::vector<std::string>& notes) {
  std::error_code ec;
  fs::create_directories(options.dir, ec);
  if (ec) {
    error = "cannot make the state directory " + options.dir + ": " + ec.message();
    return nullptr;
  }
  const std::string lock_path = (fs::path(options.dir) / "lock").string();
  const int fd = ::open(lock_path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0600);
  if (fd < 0) {
    error = "cannot use the state directory " + options.dir + ": " + std::strerror(errno);
    return nullptr;
  }
  if (flock(fd, LOCK_EX | LOCK_NB) != 0) {
    error = "another usv-server uses the state directory " + options.dir + " (give each its own --state-dir)";
    ::close(fd);
    return nullptr;
  }
  const fs::path path = fs::path(options.dir) / kFile;
  std::string why;
  sqlite3* db = open_checked(path.string(), why);
  if (db == nullptr) {
    // Kept aside, never deleted: someone may want to look at it.
    const std::string aside = path.string() + ".broken-" + stamp();
    for (const char* suffix : {"", "-wal", "-shm"}) {
      fs::rename(path.string() + suffix, aside + suffix, ec);
    }
    notes.push_back("the journal " + path.string() + " was unreadable (" + why + "): kept it as " + aside +
                    " and started an empty one; its sessions are lost");
    db = open_checked(path.string(), why);
    if (db == nullptr) {
      error = "cannot start a journal at " + path.string() + ": " + why;
      ::close(fd);
      return nullptr;
    }
  }
  std::unique_ptr<Journal> j(new Journal(options.dir, db, fd, options.max_bytes));
  std::string mode, page_size;
  if (!query_text(db, "PRAGMA journal_mode=WAL", mode) || mode != "wal" || j->exec("PRAGMA synchronous=FULL") ||
      !query_text(db, "PRAGMA page_size", page_size) || j->exec(kSchema)) {
    error = "cannot start a journal at " + path.string() + ": " + (j->last_error_.empty() ? mode : j->last_error_);
    return nullptr;
  }
  const std::string limit = "PRAGMA max_page_count=" + std::to_string(std::max<std::int64_t>(1, options.max_bytes / std::stoll(page_size)));
  if (auto e = j->exec(limit.c_str())) {
    error = "cannot bound the journal: " + *e;
    return nullptr;
  }
  struct Prepared {
    sqlite3_stmt** st;
    const char* sql;
  };
  const Prepared statements[] = {
      {&j->insert_session_, "INSERT INTO sessions(id, token_hash, label, created_ms, start) VALUES(?, ?, ?, ?, ?)"},
      {&j->insert_event_, "INSERT INTO events(session, seq, script_next, body) VALUES(?, ?, ?, ?)"},
      {&j->delete_session_, "DELETE FROM sessions WHERE id = ?"},
      {&j->delete_events_, "DELETE FROM events WHERE session = ?"},
      {&j->update_position_, "UPDATE sessions SET pos_events = ?, pos_k = ? WHERE id = ?"},
      {&j->update_snapshot_, "UPDATE sessions SET snapshot = ?, snap_events = ? WHERE id = ?"},
      {&j->drop_events_, "DELETE FROM events WHERE session = ? AND seq >= ?"},
      {&j->put_class_, "INSERT OR REPLACE INTO classes(class, seq, body) VALUES(?, ?, ?)"},
      {&j->delete_class_, "DELETE FROM classes WHERE class = ?"},
  };
  for (const Prepared& p : statements) {
    if (sqlite3_prepare_v2(db, p.sql, -1, p.st, nullptr) != SQLITE_OK) {
      error = std::string("cannot prepare the journal's statements: ") + sqlite3_errmsg(db);
      return nullptr;
    }
  }
  return j;
}

Journal::Journal(std::string dir, sqlite3* db, int lock_fd, std::int64_t max_bytes)
    : dir_(std::move(dir)), db_(db), lock_fd_(lock_fd), max_bytes_(max_bytes) {}

Journal::~Journal() {
  for (sqlite3_stmt* st :
       {insert_session_, insert_event_, delete_session_, delete_events_, update_position_, update_snapshot_, drop_events_,
        put_class_, delete_class_}) {
    sqlite3_finalize(st);
  }
  sqlite3_close(db_);
  ::close(lock_fd_);  // and with it the directory's lock
}

std::optional<std::string> Journal::fail(const char* what) {
  last_error_ = std::string(what) + ": " + sqlite3_errmsg(db_);
  if (sqlite3_errcode(db_) == SQLITE_FULL) last_error_ += " (the journal at " + dir_ + " is full)";
  return last_error_;
}

std::optional<std::string> Journal::exec(const char* sql) {
  if (sqlite3_exec(db_, sql, nullptr, nullptr, nullptr) != SQLITE_OK) return fail("the journal failed");
  return std::nullopt;
}

namespace {

// Runs a prepared statement to its end, then resets it for the next use.
bool run(sqlite3_stmt* st) {
  const int rc = sqlite3_step(st);
  sqlite3_reset(st);
  sqlite3_clear_bindings(st);
  return rc == SQLITE_DONE;
}

}  // namespace

std::optional<std::string> Journal::add_session(const JournaledSession& s) {
  std::lock_guard lock(m_);
  bind_text(insert_session_, 1, s.id);
  bind_text(insert_session_, 2, s.token_hash);
  bind_text(insert_session_, 3, s.label);
  sqlite3_bind_int64(insert_session_, 4, s.created_ms);
  bind_text(insert_session_, 5, s.start);
  if (!run(insert_session_)) return fail("the journal could not keep the new session");
  ++sessions_;
  return std::nullopt;
}

std::optional<std::string> Journal::add_event(const std::string& id, long long seq, long long script_next,
                                              const std::string& event) {
  std::lock_guard lock(m_);
  bind_text(insert_event_, 1, id);
  sqlite3_bind_int64(insert_event_, 2, seq);
  sqlite3_bind_int64(insert_event_, 3, script_next);
  bind_text(insert_event_, 4, event);
  if (!run(insert_event_)) return fail("the journal could not keep the change");
  ++events_;
  return std::nullopt;
}

std::optional<std::string> Journal::remove_session(const std::string& id) {
  std::lock_guard lock(m_);
  if (auto e = exec("BEGIN")) return e;
  bind_text(delete_events_, 1, id);
  bind_text(delete_session_, 1, id);
  long long events = 0, sessions = 0;
  bool ok = run(delete_events_);
  events = sqlite3_changes(db_);
  ok = ok && run(delete_session_);
  sessions = sqlite3_changes(db_);
  if (!ok) {
    auto e = fail("the journal could not forget a session");
    exec("ROLLBACK");
    return e;
  }
  if (auto e = exec("COMMIT")) return e;
  events_ -= events;
  sessions_ -= sessions;
  return std::nullopt;
}

std::optional<std::string> Journal::drop_events(const std::string& id, long long seq) {
  std::lock_guard lock(m_);
  bind_text(drop_events_, 1, id);
  sqlite3_bind_int64(drop_events_, 2, seq);
  if (!run(drop_events_)) return fail("the journal could not drop a session's broken changes");
  events_ -= sqlite3_changes(db_);
  return std::nullopt;
}

std::optional<std::string> Journal::checkpoint(const std::vector<Checkpoint>& points) {
  if (points.empty()) return std::nullopt;
  std::lock_guard lock(m_);
  if (auto e = exec("BEGIN")) return e;
  for (const Checkpoint& c : points) {
    sqlite3_bind_int64(update_position_, 1, c.events);
    sqlite3_bind_int64(update_position_, 2, c.k);
    bind_text(update_position_, 3, c.id);
    bool ok = run(update_position_);
    if (ok && !c.snapshot.empty()) {
      sqlite3_bind_blob(update_snapshot_, 1, c.snapshot.data(), static_cast<int>(c.snapshot.size()), SQLITE_TRANSIENT);
      sqlite3_bind_int64(update_snapshot_, 2, c.snapshot_events);
      bind_text(update_snapshot_, 3, c.id);
      ok = run(update_snapshot_);
    }
    if (!ok) {
      auto e = fail("the journal could not keep the sessions' positions");
      exec("ROLLBACK");
      return e;
    }
  }
  return exec("COMMIT");
}

std::vector<JournaledSession> Journal::load() {
  std::lock_guard lock(m_);
  std::vector<JournaledSession> out;
  sqlite3_stmt* st = nullptr;
  sqlite3_prepare_v2(db_,
                     "SELECT id, token_hash, label, created_ms, start, pos_events, pos_k, snap_events, snapshot FROM sessions"
                     " ORDER BY created_ms, rowid",
                     -1, &st, nullptr);
  while (st != nullptr && sqlite3_step(st) == SQLITE_ROW) {
    JournaledSession s;
    s.id = column_text(st, 0);
    s.token_hash = column_text(st, 1);
    s.label = column_text(st, 2);
    s.created_ms = sqlite3_column_int64(st, 3);
    s.start = column_text(st, 4);
    s.position_events = sqlite3_column_int64(st, 5);
    s.position_k = sqlite3_column_int64(st, 6);
    s.snapshot_events = sqlite3_column_int64(st, 7);
    if (const void* blob = sqlite3_column_blob(st, 8)) {
      const auto* p = static_cast<const std::uint8_t*>(blob);
      s.snapshot.assign(p, p + sqlite3_column_bytes(st, 8));
    }
    out.push_back(std::move(s));
  }
  sqlite3_finalize(st);
  sqlite3_prepare_v2(db_, "SELECT seq, script_next, body FROM events WHERE session = ? ORDER BY seq", -1, &st, nullptr);
  for (JournaledSession& s : out) {
    bind_text(st, 1, s.id);
    while (sqlite3_step(st) == SQLITE_ROW) {
      const long long seq = sqlite3_column_int64(st, 0);
      if (seq != static_cast<long long>(s.events.size())) {
        s.problems.push_back("its change " + std::to_string(s.events.size()) + " is missing; the changes from there on are dropped");
        break;
      }
      s.script_next = sqlite3_column_int64(st, 1);
      s.events.push_back(column_text(st, 2));
    }
    sqlite3_reset(st);
    sqlite3_clear_bindings(st);
  }
  sqlite3_finalize(st);
  // Changes of a session whose creation was never committed (a crash between
  // the two) belong to nobody.
  exec("DELETE FROM events WHERE session NOT IN (SELECT id FROM sessions)");
  sessions_ = static_cast<long long>(out.size());
  events_ = 0;
  for (const JournaledSession& s : out) events_ += static_cast<long long>(s.events.size());
  return out;
}

std::optional<std::string> Journal::put_class(const std::string& id, long long seq, const std::string& body) {
  std::lock_guard lock(m_);
  bind_text(put_class_, 1, id);
  sqlite3_bind_int64(put_class_, 2, seq);
  bind_text(put_class_, 3, body);
  if (!run(put_class_)) return fail("the journal could not keep the class");
  return std::nullopt;
}

std::optional<std::string> Journal::remove_class(const std::string& id) {
  std::lock_guard lock(m_);
  bind_text(delete_class_, 1, id);
  if (!run(delete_class_)) return fail("the journal could not forget a class");
  return std::nullopt;
}

std::vector<JournaledClass> Journal::load_classes() {
  std::lock_guard lock(m_);
  std::vector<JournaledClass> out;
  sqlite3_stmt* st = nullptr;
  sqlite3_prepare_v2(db_, "SELECT class, seq, body FROM classes ORDER BY class, seq", -1, &st, nullptr);
  while (sqlite3_step(st) == SQLITE_ROW) {
    const std::string id = column_text(st, 0);
    if (out.empty() || out.back().id != id) out.push_back({.id = id, .records = {}});
    out.back().records.emplace_back(sqlite3_column_int64(st, 1), column_text(st, 2));
  }
  sqlite3_finalize(st);
  return out;
}

JournalStats Journal::stats() {
  JournalStats s;
  s.dir = dir_;
  s.max_bytes = max_bytes_;
  std::error_code ec;
  const fs::path path = fs::path(dir_) / kFile;
  for (const char* suffix : {"", "-wal"}) {
    const auto n = fs::file_size(path.string() + suffix, ec);
    if (!ec) s.bytes += static_cast<std::int64_t>(n);
  }
  std::lock_guard lock(m_);
  s.sessions = sessions_;
  s.events = events_;
  s.last_error = last_error_;
  return s;
}

}  // namespace usv::server
