// The service: every operation the API offers on sessions, comparisons,
// experiments, lessons, batch runs and sweeps, typed, each giving back its
// result or an Error (server/outcome.hpp). It knows nothing of HTTP: the
// routes (server/routes.cpp) parse a request into the types here, call one
// operation and render what it gives. It owns the sessions, their pacer and
// the batch workers; the streams' sockets belong to the transport's hub.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "server/batch.hpp"
#include "server/classes.hpp"
#include "server/journal.hpp"
#include "server/outcome.hpp"
#include "server/pacer.hpp"
#include "server/session_manager.hpp"
#include "sim/sweep.hpp"

namespace usv::server {

// What a frame shows of a session (its sample, parameters and trail), and
// at what size.
struct FrameRequest : Session::FrameState {
  int width_px;
  int height_px;
};
// Renders a frame as PNG bytes; empty on failure with the reason in `error`.
// Supplied by main() (the render thread), so this library needs no GL.
using FrameFunction = std::function<std::vector<std::uint8_t>(const FrameRequest&, std::string& error)>;

struct ServiceOptions {
  std::string lessons_dir;  // experiment files listed by GET /api/lessons; empty: none
  std::size_t max_sessions = 256;
  std::size_t max_streams = 256;
  std::chrono::seconds idle_timeout{300};
  Params defaults;      // what a new session starts from before its own keys
  FrameFunction frame;  // optional
  BatchOptions batch;   // sweeps
  std::size_t max_batch_runs = 2;  // complete runs answered at once; beyond: busy
  // Behind a reverse proxy (deploy/): this server's id, 0..255, the first two
  // hex digits of every session and sweep id it makes (-1: none).
  int server_id = -1;
  long long max_batch_samples = 2000000;  // samples of one complete run or of one run of a sweep
  // false: no pacer thread; the caller advances the sessions with
  // manager().tick(now) on a clock of its own (the service's tests).
  bool pace = true;
  // The journal (server/journal.hpp): the state directory (empty: none), its
  // bound, and how often the sessions' positions are kept (0: only by
  // checkpoint(), for tests) with a snapshot every `snapshot_after` samples
  // on (or 32 changes made).
  std::string state_dir;
  std::int64_t state_max_bytes = 256ll << 20;
  std::chrono::milliseconds checkpoint_every{500};
  long long snapshot_after = 5000;
  ClassOptions classes;  // classes and their joins (server/classes.hpp)
};

// What a start on a state directory restored.
struct RestoreReport {
  std::size_t sessions = 0, classes = 0;
  double seconds = 0;
  std::vector<std::string> notes;  // what was skipped or dropped, and why
};

// A new session: from parameters (and a comparison), or replaying an experiment.
struct NewSession {
  std::string label;
  Params params;
  std::optional<Overrides> compare;
  std::optional<Experiment> experiment;
};

// A note typed into a live run: it appears on every screen of the session
// at once (owner and followers) and is recorded in its experiment.
inline constexpr std::size_t kMaxNoteTitle = 200, kMaxNoteText = 4000;
struct NoteRequest {
  std::string title, text;
  bool pause = false;
};

struct ControlRequest {
  Action action = Action::kNone;
  std::optional<double> time_scale;
};

// One complete run, answered at once: its summary and its trajectory at
// `points` points of `columns` (indices into kSampleColumns). The requests
// come checked (server/requests.hpp).
struct RunRequest {
  Params params;
  std::optional<Overrides> compare;
  long long points = 0;
  std::vector<std::size_t> columns;
};

struct SweepRequest {
  std::optional<Overrides> compare;
  std::vector<SweepAxis> axes;
  nlohmann::json axes_json;  // as requested, for the job's answers
  std::vector<Params> runs;  // every run's parameters (sweep_params)
};

// A stream's place among the server's max_streams: held while the stream
// is open, released when the last copy goes.
struct StreamPlace {
  std::shared_ptr<Session> session;  // null for a sweep's stream
  std::shared_ptr<void> place;
};

struct Health {
  std::size_t sessions = 0, streams = 0;
  double uptime_s = 0;
  int server_id = -1;
  std::optional<JournalStats> journal;  // none without a state directory
  std::size_t restored = 0;
};

// An edit of a copy of a session's requested parameters or a comparison's
// overrides; its problems refuse it.
using ParamsEdit = std::function<std::vector<ParamError>(Params&)>;
using OverridesEdit = std::function<std::vector<ParamError>(Overrides&)>;

class Service;

// A session whose token the service has checked. Only the service makes one,
// so no change can be reached without the check.
class Authorized {
 public:
  Session& session() const { return *session_; }

 private:
  friend class Service;
  friend class Classes;  // a class's teacher token authorizes its students' sessions
  explicit Authorized(std::shared_ptr<Session> s) : session_(std::move(s)) {}
  std::shared_ptr<Session> session_;
};

class Service {
 public:
  explicit Service(ServiceOptions options);
  ~Service();
  Service(const Service&) = delete;
  Service& operator=(const Service&) = delete;
  // Ends the pacer and the batch workers; safe to call twice.
  void stop();

  const ServiceOptions& options() const { return options_; }
  Health health(Clock::time_point now) const;
  // Why the state directory could not be used (the server should not
  // start then); empty when it could, or there is none.
  const std::string& journal_error() const { return journal_error_; }
  const RestoreReport& restored() const { return restored_; }
  // Keeps every session's position (and its snapshot when due; every changed
  // session's with `force`) in the journal now.
  void checkpoint(bool force);

  // Sessions. `token` is the one the creator got (empty: none was sent).
  Outcome<std::shared_ptr<Session>> create_session(NewSession request, Clock::time_point now);
  std::vector<std::shared_ptr<Session>> sessions() const;
  Outcome<std::shared_ptr<Session>> session(const std::string& id) const;
  // The session `id`, touched, if `token` is its own: the handle every
  // change takes (one lookup, one check per request).
  Outcome<Authorized> authorize(const std::string& id, const std::string& token, Clock::time_point now);
  Outcome<Done> delete_session(const Authorized& a);
  Outcome<SessionView> patch_params(const Authorized& a, const ParamsEdit& edit);
  Outcome<SessionView> control(const Authorized& a, const ControlRequest& request, Clock::time_point now);
  Outcome<SessionView> add_note(const Authorized& a, const NoteRequest& request, Clock::time_point now);
  Outcome<SessionView> set_comparison(const Authorized& a, const Overrides& o);
  Outcome<SessionView> edit_comparison(const Authorized& a, const OverridesEdit& edit);
  Outcome<Done> clear_comparison(const Authorized& a);
  Outcome<SessionView> swap_comparison(const Authorized& a);
  // The session as an experiment file's content.
  Outcome<Experiment> experiment(const std::string& id) const;
  // A frame of the session at width x height (checked by the caller's parse).
  Outcome<std::vector<std::uint8_t>> frame(Session& s, int width_px, int height_px, Clock::time_point now);

  // The lessons folder's experiments, by file name without .json, in name
  // order (read at each call: a teacher may add one while it runs).
  std::vector<std::pair<std::string, Experiment>> lessons() const;
  Outcome<Experiment> lesson(const std::string& id) const;

  // One complete run: the answer of POST /api/runs (summary, trajectory,
  // points, samples).
  Outcome<nlohmann::json> run(const RunRequest& request);
  // A sweep job for the batch workers, on behalf of `client`.
  Outcome<SubmittedJob> submit_sweep(const SweepRequest& request, const std::string& client);
  Outcome<SweepJobView> sweep(const std::string& id, long long rows_from = 0) const;
  Outcome<SweepJobView> cancel_sweep(const std::string& id, const std::string& token);

  // A place for a session's stream (or a sweep's), busy beyond max_streams.
  Outcome<StreamPlace> open_session_stream(std::shared_ptr<Session> s);
  Outcome<StreamPlace> open_sweep_stream(const std::string& id);

  SessionManager& manager() { return manager_; }
  Classes& classes() { return *classes_; }
  BatchRunner& batch() { return batch_; }

 private:
  std::optional<Error> take_stream_place(std::shared_ptr<void>& place, const char* advice);
  EventSink make_sink();  // to the journal, or none without one
  void open_journal();
  void restore_sessions(Clock::time_point now);
  void checkpoint_loop();

  const ServiceOptions options_;
  std::unique_ptr<Journal> journal_;
  std::string journal_error_;
  RestoreReport restored_;
  SessionManager manager_;
  std::optional<Pacer> pacer_;
  BatchRunner batch_;
  std::atomic<std::size_t> batch_runs_{0};  // complete runs in progress
  std::atomic<std::size_t> streams_{0};
  const Clock::time_point started_ = Clock::now();
  std::mutex checkpoint_m_;
  std::condition_variable checkpoint_cv_;
  bool stopping_ = false;
  std::thread checkpointer_;
  std::unique_ptr<Classes> classes_;
};

// The id prefix of a server's sessions and sweeps: its server id as two hex
// digits, or none.
std::string server_id_prefix(int server_id);

}  // namespace usv::server
