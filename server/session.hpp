// One live session, the live run: the main loop and its comparison advanced
// to where a clock says they should be, the pause/step/reset state machine,
// live parameter changes applied between two steps, the timeline it records,
// and the rings of recent samples its streams read (written at every step,
// so under the run's one lock). What its streams share beyond that (the
// change version and the hub's waiters, the events the hub made, the
// streams open) is its channel (server/stream_channel.hpp), with locks of
// its own. Every method that depends on time takes the time: the caller
// (the pacer thread, an HTTP handler, or a test) supplies the clock.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "server/outcome.hpp"
#include "server/sample_ring.hpp"
#include "server/stream_channel.hpp"
#include "sim/comparison.hpp"
#include "sim/experiment.hpp"
#include "sim/simulation.hpp"

namespace usv::server {

enum class SessionStatus { kRunning, kPaused, kDiverged };
const char* status_name(SessionStatus s);

// The time-scale range a session accepts (sim seconds per wall second).
inline constexpr double kMinTimeScale = 0.1, kMaxTimeScale = 50.0, kDefaultTimeScale = 1.0;
// True for a time scale a session accepts (finite, within the range).
inline bool time_scale_ok(double v) { return v >= kMinTimeScale && v <= kMaxTimeScale; }
// Samples a session keeps for its streams: 4 s at 1x and dt = 1 ms; 80 ms at 50x.
inline constexpr std::size_t kRingCapacity = 4096;
static_assert((kRingCapacity & (kRingCapacity - 1)) == 0, "a ring masks k: a power of two");
// Behind real time by more than this, a session drops the backlog (resyncs).
inline constexpr double kResyncLag_s = 0.2;

// Where the comparison lane stands (sim/comparison.hpp).
struct ComparisonStatus {
  Overrides overrides;
  RunStatus status = RunStatus::kRunning;
  std::string reason;  // why it diverged
  long long from_k = 0;  // the sample it was set at
  Metrics metrics;
};

// The latest annotation the run has reached (an experiment's note).
struct NoteView {
  long long index = -1;  // which note of the timeline; -1: none yet
  long long k = 0;
  std::string title, text;
  bool pause = false;
};

// What every answer about a session starts from (a stream event, a detail),
// copied under its lock.
struct SessionStatusView {
  SessionStatus status = SessionStatus::kRunning;
  std::string reason;  // why it diverged
  std::uint64_t params_version = 0;
  double time_scale = kDefaultTimeScale;
  double t = 0;  // sim time of the newest sample
  Metrics metrics;
  double lag_s = 0;
  long long resyncs = 0;
  std::optional<ComparisonStatus> comparison;
  NoteView note;
  long long script_left = 0;  // events of the experiment it replays still to come
};

// A consistent copy of a session's state.
struct SessionView : SessionStatusView {
  std::string id, label;
  std::chrono::system_clock::time_point created;
  Params in_force, requested;  // requested includes on-reset values not yet in force
  Sample sample;
  // With a comparison: its parameters in force, requested (the requested
  // main parameters with its overrides) and its newest sample.
  Params cmp_in_force, cmp_requested;
  Sample cmp_sample;
};

// The rows a stream client gets next, with the state they belong to.
struct StreamBatch : SessionStatusView {
  std::vector<long long> ks;     // sample numbers, oldest first
  std::vector<StreamRow> rows;   // their streamed columns
  // With a comparison, its row at each k, and whether it has one there (not
  // before it was set with a history, nor after it diverged).
  std::vector<StreamRow> cmp_rows;
  std::vector<char> cmp_has;
  bool link = false;             // the main loop's link is on: its rows' receivers' columns are streamed
  long long skipped = 0;         // samples after the cursor the ring no longer held
  long long last_k = -1;         // the client's new cursor (a stream position: stream_batch)
  bool changed = false;          // false: nothing new since the cursor (heartbeat)
};

enum class Action { kNone, kPause, kResume, kReset, kStep };

// Where a session keeps its changes (the service's journal): called with
// every change before it takes effect, with the session's id, the change's
// sequence number and how far the session's script will have played; an
// answer is the reason it could not be kept, and the change is then not
// made (a client's is refused with JournalRefusal; a script's goes on
// unkept, and the session is lost to the journal).
using EventSink = std::function<std::optional<std::string>(const std::string& id, const ExperimentEvent& e, long long seq,
                                                           long long script_next)>;
// Thrown out of a change a session could not keep; nothing of it was made.
struct JournalRefusal {
  std::string reason;
};

// What a session is made again from after a restart (the journal's record
// of it, read back): where it started, every change it accepted, its last
// snapshot and the position it had reached at its last checkpoint.
struct SessionRecord {
  std::string id, token_hash, label;
  std::chrono::system_clock::time_point created;
  Experiment start;  // its events: the script it replays
  std::vector<ExperimentEvent> events;
  long long script_next = 0;
  std::vector<std::uint8_t> snapshot;  // Session::checkpoint()'s bytes, or empty
  long long snapshot_events = 0;
  long long position_events = 0, position_k = 0;
};

// A session's position (and perhaps its snapshot) for the journal.
struct SessionCheckpoint {
  long long events = 0, k = 0;
  std::vector<std::uint8_t> snapshot;  // empty: none this time
  long long snapshot_events = 0;
  bool lost = false;  // a script's change could not be kept: the journal should forget it
};
// The action named `text` ("pause", "resume", "reset", "step"), if it is one.
std::optional<Action> parse_action(const std::string& text);

class Session {
 public:
  Session(std::string id, std::string token, std::string label, const Params& params, Clock::time_point now,
          const std::optional<Overrides>& comparison = std::nullopt, EventSink sink = nullptr);
  // A session that replays `x` live (at its time scale, pausing where it
  // says), then carries on as any other. Precondition: validated, every
  // time scale time_scale_ok().
  Session(std::string id, std::string token, std::string label, const Experiment& x, Clock::time_point now,
          EventSink sink = nullptr);
  // A session made again from its record, at the position it had reached
  // (its snapshot, then its changes since replayed at once); then paced from
  // `now` on, as the outage were a pause. `problems` says what of the record
  // could not be used: a change that does not apply ends the replay there.
  static std::shared_ptr<Session> restore(const SessionRecord& r, Clock::time_point now, std::vector<std::string>& problems);
  // Every later change goes to `sink` first (the journal).
  void keep_changes(EventSink sink);
  // Paced from `now` on, from the sample it is at (a restored session once
  // every session is restored: the outage and the restore are a pause).
  void pace_from(Clock::time_point now);

  // The position, and a snapshot when its stream position moved
  // `snapshot_after` samples on (a reset counts one) or 32 changes were made
  // since the last one (any change at all when `force`): nullopt when nothing
  // moved since the last checkpoint, or the session is not kept (no sink);
  // `lost` once when a script's change could not be kept.
  std::optional<SessionCheckpoint> checkpoint(long long snapshot_after, bool force);
  // The session as the journal first keeps it (creation).
  SessionRecord record() const;
  long long changes_made() const;  // the next change's sequence number

  // The session as an experiment file's content: where it started, every
  // accepted change with the sample it took effect at, and the sample it has
  // reached now. nullopt once the timeline outgrew kMaxTimelineEvents.
  std::optional<Experiment> experiment() const;
  static constexpr std::size_t kMaxTimelineEvents = 100000;

  const std::string& id() const { return id_; }
  const std::string& label() const { return label_; }
  bool token_matches(const std::string& token) const;
  const std::string& token() const { return token_; }  // for the creator's answer only (empty once restored)

  // Advances to where the clock says the run should be, at most `max_steps`
  // steps; resyncs instead of bursting when it falls more than kResyncLag_s behind.
  void advance(Clock::time_point now, long long max_steps);

  // Applies `edit` to a copy of the requested parameters; when it reports no
  // problem the copy becomes the request: live keys apply between two steps,
  // the others on reset. On a problem nothing changes.
  std::vector<ParamError> patch_params(const std::function<std::vector<ParamError>(Params&)>& edit);
  // nullopt when done; an invalid time scale is refused and changes nothing.
  std::optional<Error> control(Action action, std::optional<double> time_scale, Clock::time_point now);

  // A note at the current sample, as an experiment's note (and pausing there
  // when `pause`): every stream of the session shows it.
  void add_note(std::string title, std::string text, bool pause, Clock::time_point now);

  // The comparison lane (sim/comparison.hpp). set_comparison starts or
  // replaces it (a copy of the main loop at this sample, or a new run at
  // sample 0); edit_comparison applies `edit` to a copy of its overrides
  // (live keys at once, the others on reset), nullopt when there is no
  // comparison; both refuse overrides the comparison cannot run with and
  // then change nothing.
  std::vector<ParamError> set_comparison(const Overrides& o);
  std::optional<std::vector<ParamError>> edit_comparison(
      const std::function<std::vector<ParamError>(Overrides&)>& edit);
  bool clear_comparison();  // false: there was none
  // The comparison becomes the main loop and the main loop the comparison;
  // a conflict without a comparison or with either loop diverged.
  std::optional<Error> swap_comparison();

  SessionView view() const;
  // What a class's tile shows of the run (server/classes.hpp), copied under
  // its lock without the rest of a view: status, time, metrics, the newest
  // heading, desired heading and rudder, and the requested value of `key`.
  struct Tile {
    SessionStatus status = SessionStatus::kRunning;
    double t = 0, value = 0, psi = 0, psi_d = 0, rudder = 0;
    Metrics metrics;
  };
  Tile tile(const ParamSpec* key) const;
  // The requested parameters (including on-reset values not yet in force).
  Params requested() const;
  // The rows after the stream position `after` up to `up_to` (the newest
  // when negative), at most `max_rows` (decimated evenly, always ending with
  // the last of them). A stream position counts samples across resets (the
  // sample index until the first reset, then on from the run before's last
  // one), so that an event's id names one sample of the session's whole
  // history: a position before the current run means its start, one ahead
  // of the newest sample (a client that saw further before a restart) waits
  // there.
  StreamBatch stream_batch(long long after, std::size_t max_rows, long long up_to = -1) const;

  // What its streams share apart from the run: the change version and the
  // hub's waiters, the shared events, the streams open.
  StreamChannel& channel() const { return channel_; }
  // Removed from its manager (deleted or reclaimed): its streams end.
  void close() { channel_.close(); }

  // The current sample, the parameters in force and the trail's headings
  // (scene/scene_builder.hpp), for a frame.
  struct FrameState {
    Sample sample;
    Params params;
    std::vector<double> trail_psi;
    std::optional<Sample> ghost;  // the comparison's newest sample
  };
  FrameState frame_state() const;

  void touch(Clock::time_point now);  // a client used the session
  Clock::time_point last_used() const;

 private:
  void reanchor(Clock::time_point now);
  void copy_status_locked(SessionStatusView& v) const;
  void record_latest();
  void changed() { channel_.changed(); }  // bumps the change version and wakes the streams
  void step_locked();  // one sample of both loops; the status follows them
  // Every change goes through here, the session's own and an experiment's:
  // the event's effect on the loops (apply_sample_event) and on the rings,
  // status and pacing, then recorded on the timeline at the current sample.
  // `now`: the time of a pacing event (pause, resume, time scale, reset, a
  // pausing note); none for the others, which leave the pacing alone.
  // A change the sink cannot keep throws JournalRefusal before anything of
  // it is made, unless it comes from the script (`from_script`).
  void apply_event_locked(ExperimentEvent e, std::optional<Clock::time_point> now, bool from_script = false);
  template <class Archive>
  void fields_locked(Archive& ar);  // the session's own state beyond the loops, for a snapshot
  std::vector<std::uint8_t> snapshot_locked() const;
  // The newest sample's stream position (stream_batch): one more a step, and one more a reset.
  long long position_locked() const { return stream_base_ + state_.run->main().sample().k; }
  bool restore_snapshot_locked(const std::vector<std::uint8_t>& bytes);
  // Applies the script's events due at the current sample; false if one paused the run.
  bool play_script_locked(Clock::time_point now);
  void set_paused_locked(bool paused, Clock::time_point now);

  const std::string id_, token_;
  std::string token_hash_;
  const std::string label_;
  std::chrono::system_clock::time_point created_;
  mutable StreamChannel channel_;

  // The one lock of the live run: everything below.
  mutable std::mutex m_;
  RunState state_;  // the requested parameters and the two loops (main and comparison)
  Experiment start_;  // where the run started (params, comparison, time scale, title)
  std::vector<ExperimentEvent> timeline_;  // every accepted change since
  bool timeline_full_ = false;
  std::vector<ExperimentEvent> script_;  // an experiment being replayed
  std::size_t script_next_ = 0;
  NoteView note_;
  long long notes_seen_ = 0;
  SessionStatus status_ = SessionStatus::kRunning;
  double time_scale_ = kDefaultTimeScale;
  std::uint64_t params_version_ = 1;
  std::atomic<std::uint64_t> change_version_{0};  // bumps on any change a stream should notice
  SampleRing ring_;
  SampleRing cmp_ring_{0};  // sized when a comparison is first set
  Clock::time_point anchor_wall_{};
  long long anchor_k_ = 0;
  long long resyncs_ = 0;
  double lag_s_ = 0;
  Clock::time_point last_used_;
  // The journal's view: where changes go, how many were made, where the
  // session stood at its last checkpoint and snapshot.
  EventSink sink_;
  bool restoring_ = false;  // replaying its own record: nothing to keep again
  bool lost_ = false;          // a script's change was not kept: the next checkpoint says so, once
  long long seq_ = 0;          // changes made (the next one's sequence number)
  long long stream_base_ = 0;  // stream position of this run's sample 0
  // Changes made and stream position (position_locked) at the last checkpoint and snapshot.
  long long checkpoint_seq_ = -1, checkpoint_position_ = -1;
  long long snapshot_seq_ = -1, snapshot_position_ = 0;
};

}  // namespace usv::server
