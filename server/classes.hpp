// Classes: a teacher's class of students, each on a session of their own
// started from the class's setup (docs/ARCHITECTURE.md, "Classes"). The
// teacher's token controls the class: its view (a tile a student), pause,
// resume and reset of every run, a setting pushed to every run, a note on
// every screen, a challenge, the spotlight (one student's run as everyone's
// comparison), the exports, and its end (which ends its sessions). The join
// code gives nothing but a join: a session of one's own (its token too, in a
// free class; in a followed class only the teacher changes it). Joins are
// limited per client. Kept in the service's journal like the sessions.
#pragma once

#include <chrono>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "server/outcome.hpp"
#include "server/session.hpp"
#include "sim/challenge.hpp"
#include "sim/experiment.hpp"

namespace usv::server {

class Service;
class Authorized;
class Journal;
struct NoteRequest;
struct ControlRequest;
using ParamsEdit = std::function<std::vector<ParamError>(Params&)>;

enum class ClassMode { kFree, kFollow };

inline constexpr std::size_t kMaxClassTitle = 120, kMaxStudentName = 40;
inline constexpr std::size_t kJoinCodeLength = 6;

// A new class: its setup (parameters, or an experiment every student's
// session replays), whether students may change their own runs, the
// parameter under study (what a tile shows), and perhaps a challenge.
struct NewClass {
  std::string title;
  ClassMode mode = ClassMode::kFree;
  std::string study = "chi";
  Experiment setup;
  std::optional<Challenge> challenge;
};

struct JoinRequest {
  std::string code, name;  // an empty name: anonymous ("Student N")
};

// One student's tile.
struct StudentTile {
  std::string id, name, session;
  bool present = false;  // the session still exists
  Session::Tile run;     // what its run shows (when present)
  bool met = false;
  Params requested;  // only in a view asked for with it
};

struct ClassView {
  std::string id, code, title, study;
  ClassMode mode = ClassMode::kFree;
  Params params;  // the setup's, with every pushed setting
  std::optional<Challenge> challenge;
  std::string spotlight;  // a student's id, or empty
  std::vector<StudentTile> students;
  std::optional<bool> met;  // of_session: whether that student's run meets the challenge
};

struct Joined {
  std::shared_ptr<Session> session;
  std::string student, name;
  ClassView student_view;  // the class as the student sees it (of_session)
  std::string token;  // the session's token in a free class; empty in a followed one
};

struct CreatedClass {
  ClassView view;
  std::string token;
};

struct ClassOptions {
  std::size_t max_classes = 32;
  // Join attempts per client: a bucket of `join_burst`, refilled at
  // `join_per_s`; a wrong code costs kWrongCodeCost.
  double join_burst = 60, join_per_s = 5;
};
inline constexpr double kWrongCodeCost = 10;

class Classes {
 public:
  Classes(Service& service, Journal* journal, ClassOptions options);
  Classes(const Classes&) = delete;
  Classes& operator=(const Classes&) = delete;

  // Makes again the classes the journal holds (after the sessions were
  // restored), how many; `notes` says what was dropped.
  std::size_t restore(std::vector<std::string>& notes);

  Outcome<CreatedClass> create(NewClass request);
  Outcome<Joined> join(const JoinRequest& request, const std::string& client, Clock::time_point now);
  // The student's class as that student sees it (its title and challenge),
  // from their session's id; not found when it is in no class.
  Outcome<ClassView> of_session(const std::string& session_id) const;

  // The teacher's operations: each checks `token` first.
  // `with_requested`: every tile with its run's requested parameters too (the results' export).
  Outcome<ClassView> view(const std::string& id, const std::string& token, bool with_requested = false) const;
  Outcome<ClassView> control(const std::string& id, const std::string& token, const ControlRequest& r, Clock::time_point now);
  Outcome<ClassView> push(const std::string& id, const std::string& token, const nlohmann::json& values);
  Outcome<ClassView> note(const std::string& id, const std::string& token, const NoteRequest& r, Clock::time_point now);
  Outcome<ClassView> set_challenge(const std::string& id, const std::string& token, std::optional<Challenge> c);
  Outcome<ClassView> spotlight(const std::string& id, const std::string& token, const std::string& student);
  Outcome<Done> end(const std::string& id, const std::string& token);
  // Every student's experiment, by the student's id and name.
  struct StudentExperiment {
    std::string student, name;
    Experiment experiment;
  };
  Outcome<std::vector<StudentExperiment>> experiments(const std::string& id, const std::string& token) const;

  std::size_t size() const;

 private:
  struct Student {
    std::string id, name, session;
    std::chrono::system_clock::time_point joined;
  };
  struct Class {
    std::string id, code, token_hash, title, study;
    ClassMode mode = ClassMode::kFree;
    Experiment setup;
    nlohmann::json pushed = nlohmann::json::object();  // every pushed key's latest value
    std::optional<Challenge> challenge;
    std::string spotlight;
    std::vector<Student> students;
    std::chrono::system_clock::time_point created;
    mutable std::mutex m;  // the students and the settings above
  };
  Outcome<std::shared_ptr<Class>> find(const std::string& id, const std::string& token) const;
  ClassView view_of(const Class& c, bool with_requested = false) const;
  // What a student sees of the class (no code, no other student), and
  // whether the run of `session_id` meets its challenge.
  ClassView student_view(const Class& c, const std::string& session_id) const;
  // The class's setup's parameters with every pushed setting.
  static Params params_of(const Class& c);
  std::optional<Error> keep(const Class& c);  // the class's own record, to the journal
  bool allow_join(const std::string& client, double cost, Clock::time_point now);
  // Every present student's session, authorized by the class.
  std::vector<Authorized> sessions_of(const Class& c) const;
  // Sets the spotlight's comparison on every other student's session.
  void apply_spotlight(const Class& c) const;

  Service& service_;
  Journal* journal_;
  const ClassOptions options_;
  mutable std::mutex m_;
  std::map<std::string, std::shared_ptr<Class>> classes_;  // by id
  std::map<std::string, std::string> codes_;               // join code -> class id
  std::map<std::string, std::string> session_class_;      // session id -> class id
  struct Bucket {
    double tokens = 0;
    Clock::time_point at;
  };
  std::map<std::string, Bucket> joins_;  // by client
};

const char* class_mode_name(ClassMode m);

}  // namespace usv::server
