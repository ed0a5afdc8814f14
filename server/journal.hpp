// The journal: what a server keeps of its sessions across a stop, a crash
// or a reboot (docs/ARCHITECTURE.md, "The journal"), in an SQLite database
// in WAL mode in the state directory. Per session: a row with its id, its
// token's SHA-256 (never the token), its label, its start (an experiment:
// where it started and the script it replays) and its latest position and
// snapshot; and every accepted change, one record each, in order.
//
// "Written" means committed: every change's record is its own transaction,
// committed with synchronous=FULL (the WAL fsynced) before the change takes
// effect and before its request is answered; a record that cannot be
// committed refuses the change. Positions and snapshots are committed in one
// transaction every half second by the service's checkpoint thread.
//
// One connection, used under one lock; two servers cannot share a directory
// (a lock file says so).
#pragma once

#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

struct sqlite3;
struct sqlite3_stmt;

namespace usv::server {

struct JournalOptions {
  std::string dir;
  std::int64_t max_bytes = 256ll << 20;  // the database's bound (pages); beyond: changes refused
};

// A session as the journal has it.
struct JournaledSession {
  std::string id, token_hash, label;
  std::int64_t created_ms = 0;  // system clock, ms since the epoch
  std::string start;            // experiment JSON (io/experiment.hpp)
  std::vector<std::string> events;  // event JSON, seq 0, 1, ...
  long long script_next = 0;    // after the last event: how far its script had played
  long long position_events = 0, position_k = 0;  // where it was at its last checkpoint
  std::vector<std::uint8_t> snapshot;  // empty: none
  long long snapshot_events = 0;       // the events it had applied at its snapshot
  std::vector<std::string> problems;   // what was broken in its records (the events after a bad one are dropped)
};

// A class as the journal has it: its records by sequence number (0: the
// class itself, rewritten at each change; 1, 2, ...: its students).
struct JournaledClass {
  std::string id;
  std::vector<std::pair<long long, std::string>> records;
};

// What a checkpoint writes of one session: its position, and perhaps a snapshot.
struct Checkpoint {
  std::string id;
  long long events = 0, k = 0;
  std::vector<std::uint8_t> snapshot;  // empty: keep the last one
  long long snapshot_events = 0;
};

struct JournalStats {
  std::string dir;
  std::int64_t bytes = 0;  // database and WAL files
  std::int64_t max_bytes = 0;
  long long sessions = 0, events = 0;
  std::string last_error;  // the latest write that failed, empty if none did
};

class Journal {
 public:
  // Opens (or makes) DIR/journal.sqlite. A file that is not an SQLite
  // database, or fails its check, is kept aside as journal.sqlite.broken-<time>
  // and a new one is started; `notes` says so. nullptr with `error` when the
  // directory cannot be used (not writable, or another server holds it).
  static std::unique_ptr<Journal> open(const JournalOptions& options, std::string& error, std::vector<std::string>& notes);
  ~Journal();
  Journal(const Journal&) = delete;
  Journal& operator=(const Journal&) = delete;

  // Each answers the reason it could not commit (nothing of it is kept then).
  std::optional<std::string> add_session(const JournaledSession& s);
  std::optional<std::string> add_event(const std::string& id, long long seq, long long script_next, const std::string& event);
  std::optional<std::string> remove_session(const std::string& id);
  // Forgets a session's changes from `seq` on (a restore could not use them).
  std::optional<std::string> drop_events(const std::string& id, long long seq);
  std::optional<std::string> checkpoint(const std::vector<Checkpoint>& points);

  // A class's record `seq` (replacing an older one of that number), and the
  // class with all its records gone.
  std::optional<std::string> put_class(const std::string& id, long long seq, const std::string& body);
  std::optional<std::string> remove_class(const std::string& id);
  std::vector<JournaledClass> load_classes();  // by id, each record in order

  // Every session, oldest first, with its events.
  std::vector<JournaledSession> load();
  JournalStats stats();

 private:
  Journal(std::string dir, sqlite3* db, int lock_fd, std::int64_t max_bytes);
  std::optional<std::string> fail(const char* what);  // the connection's error, remembered
  std::optional<std::string> exec(const char* sql);

  const std::string dir_;
  sqlite3* db_;
  int lock_fd_;
  const std::int64_t max_bytes_;
  std::mutex m_;
  sqlite3_stmt* insert_session_ = nullptr;
  sqlite3_stmt* insert_event_ = nullptr;
  sqlite3_stmt* delete_session_ = nullptr;
  sqlite3_stmt* delete_events_ = nullptr;
  sqlite3_stmt* update_position_ = nullptr;
  sqlite3_stmt* update_snapshot_ = nullptr;
  sqlite3_stmt* drop_events_ = nullptr;
  sqlite3_stmt* put_class_ = nullptr;
  sqlite3_stmt* delete_class_ = nullptr;
  std::string last_error_;
  long long sessions_ = 0, events_ = 0;  // rows, counted as they come and go
};

}  // namespace usv::server
