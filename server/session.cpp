#include "server/session.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "scene/scene_builder.hpp"
#include "server/ids.hpp"
#include "sim/snapshot.hpp"

namespace usv::server {
const char* status_name(SessionStatus s) {
  switch (s) {
    case SessionStatus::kRunning: return "running";
    case SessionStatus::kPaused: return "paused";
    case SessionStatus::kDiverged: return "diverged";
  }
  return "unknown";
}

std::optional<Action> parse_action(const std::string& text) {
  if (text == "pause") return Action::kPause;
  if (text == "resume") return Action::kResume;
  if (text == "reset") return Action::kReset;
  if (text == "step") return Action::kStep;
  return std::nullopt;
}

Session::Session(std::string id, std::string token, std::string label, const Params& params,
                 Clock::time_point now, const std::optional<Overrides>& comparison, EventSink sink)
    : id_(std::move(id)),
      token_(std::move(token)),
      token_hash_(token_hash(token_)),
      label_(std::move(label)),
      created_(std::chrono::system_clock::now()),
      state_(params, comparison),
      ring_(kRingCapacity),
      last_used_(now),
      sink_(std::move(sink)) {
  if (comparison) cmp_ring_ = SampleRing(kRingCapacity);
  start_.params = params;
  start_.compare = comparison;
  record_latest();
  reanchor(now);
}

Session::Session(std::string id, std::string token, std::string label, const Experiment& x, Clock::time_point now,
                 EventSink sink)
    : Session(std::move(id), std::move(token), std::move(label), x.params, now, x.compare, std::move(sink)) {
  std::lock_guard lock(m_);
  start_.title = x.title;
  start_.description = x.description;
  start_.time_scale = time_scale_ = x.time_scale;  // validated: time_scale_ok
  script_ = x.events;
  play_script_locked(now);
}

std::optional<Experiment> Session::experiment() const {
  std::lock_guard lock(m_);
  if (timeline_full_) return std::nullopt;
  Experiment x = start_;
  x.events = timeline_;
  x.end_k = state_.run->main().sample().k;
  return x;
}

void Session::keep_changes(EventSink sink) {
  std::lock_guard lock(m_);
  sink_ = std::move(sink);
}

void Session::pace_from(Clock::time_point now) {
  std::lock_guard lock(m_);
  reanchor(now);
}

SessionRecord Session::record() const {
  std::lock_guard lock(m_);
  SessionRecord r;
  r.id = id_;
  r.token_hash = token_hash_;
  r.label = label_;
  r.created = created_;
  r.start = start_;
  r.start.events = script_;
  return r;
}

long long Session::changes_made() const {
  std::lock_guard lock(m_);
  return seq_;
}

namespace {
// What a session's snapshot starts with (the loops' own have theirs).
constexpr char kSessionSnapshotTag[8] = {'U', 'S', 'V', 'S', 'E', 'S', 'S', '1'};
}  // namespace

template <class Archive>
void Session::fields_locked(Archive& ar) {
  ar.raw(state_.requested), ar.raw(status_), ar.raw(time_scale_), ar.raw(params_version_);
  ar.raw(note_.index), ar.raw(note_.k), ar.str(note_.title), ar.str(note_.text), ar.raw(note_.pause);
  ar.raw(notes_seen_), ar.raw(seq_), ar.raw(stream_base_);
}

std::vector<std::uint8_t> Session::snapshot_locked() const {
  SnapshotWriter w;
  char tag[8];
  std::memcpy(tag, kSessionSnapshotTag, sizeof tag);
  w.raw(tag);
  std::vector<std::uint8_t> loops = state_.run->snapshot();
  w.vec(loops);
  const_cast<Session*>(this)->fields_locked(w);  // fields_locked only reads in a writer
  return w.take();
}

bool Session::restore_snapshot_locked(const std::vector<std::uint8_t>& bytes) {
  SnapshotReader r(bytes);
  char tag[8] = {};
  r.raw(tag);
  std::vector<std::uint8_t> loops;
  r.vec(loops);
  if (!r.ok() || std::memcmp(tag, kSessionSnapshotTag, sizeof tag) != 0) return false;
  std::optional<Lockstep> run = Lockstep::restore(loops);
  if (!run) return false;
  fields_locked(r);  // a damaged tail leaves them half read: the caller then drops this session
  if (!r.done() || static_cast<int>(status_) < 0 || static_cast<int>(status_) > static_cast<int>(SessionStatus::kDiverged)) {
    return false;
  }
  state_.run = std::make_unique<Lockstep>(std::move(*run));
  ring_.clear();
  if (state_.run->has_comparison() && cmp_ring_.capacity() == 0) cmp_ring_ = SampleRing(kRingCapacity);
  cmp_ring_.clear();
  record_latest();
  return true;
}

std::optional<SessionCheckpoint> Session::checkpoint(long long snapshot_after, bool force) {
  std::lock_guard lock(m_);
  SessionCheckpoint c;
  if (lost_) {
    lost_ = false;  // said once; without a sink it is no longer kept
    c.lost = true;
    return c;
  }
  if (!sink_) return std::nullopt;
  const long long position = position_locked();
  const bool moved = seq_ != checkpoint_seq_ || position != checkpoint_position_;
  const bool since_snapshot = seq_ != snapshot_seq_ || position != snapshot_position_;
  if (!moved && !(force && since_snapshot)) return std::nullopt;
  c.events = seq_;
  c.k = state_.run->main().sample().k;
  if (snapshot_seq_ < 0 || position - snapshot_position_ >= snapshot_after || seq_ - snapshot_seq_ >= 32 ||
      (force && since_snapshot)) {
    c.snapshot = snapshot_locked();
    c.snapshot_events = seq_;
    snapshot_seq_ = seq_;
    snapshot_position_ = position;
  }
  checkpoint_seq_ = seq_;
  checkpoint_position_ = position;
  return c;
}

std::shared_ptr<Session> Session::restore(const SessionRecord& r, Clock::time_point now, std::vector<std::string>& problems) {
  // The session as it started; its snapshot read into it (or, when that
  // fails, into none: a fresh one replays from the start).
  auto fresh = [&] {
    auto s = std::make_shared<Session>(r.id, "", r.label, r.start.params, now, r.start.compare);
    std::lock_guard lock(s->m_);
    s->token_hash_ = r.token_hash;
    s->created_ = r.created;
    s->start_ = r.start;
    s->start_.events.clear();
    s->time_scale_ = r.start.time_scale;
    s->script_ = r.start.events;
    return s;
  };
  std::shared_ptr<Session> s = fresh();
  std::size_t i = 0, n = r.events.size();
  if (!r.snapshot.empty()) {
    std::unique_lock lock(s->m_);
    if (r.snapshot_events >= 0 && static_cast<std::size_t>(r.snapshot_events) <= n && s->restore_snapshot_locked(r.snapshot) &&
        s->seq_ == r.snapshot_events) {
      i = static_cast<std::size_t>(r.snapshot_events);
      s->timeline_.assign(r.events.begin(), r.events.begin() + static_cast<std::ptrdiff_t>(std::min(i, kMaxTimelineEvents)));
      s->timeline_full_ = i > kMaxTimelineEvents;
      s->snapshot_seq_ = s->seq_;
      s->snapshot_position_ = s->position_locked();
    } else {
      lock.unlock();
      s = fresh();
      problems.push_back("its snapshot is damaged or of another build: replayed from its start");
    }
  }
  std::lock_guard lock(s->m_);
  s->restoring_ = true;
  // Its changes since, each at its sample, stepping between them; then on to
  // the position of its last checkpoint if no change came after that.
  const long long target_k = r.position_events == static_cast<long long>(n) ? r.position_k : -1;
  constexpr long long kMaxReplaySteps = 100000000;
  for (long long steps = 0;; ++steps) {
    const long long k = s->state_.run->main().sample().k;
    while (i < n && r.events[i].k == k) {
      if (std::vector<ParamError> errors = check_event(s->state_, r.events[i]); !errors.empty()) {
        problems.push_back("its change " + std::to_string(i) + " does not apply (" + errors.front().message +
                           "): it and the " + std::to_string(n - i - 1) + " after it are dropped");
        n = i;
        break;
      }
      s->apply_event_locked(r.events[i++], now);
    }
    if (i >= n && (target_k < 0 || k >= target_k || i < r.events.size())) break;
    if (i >= n && s->status_ == SessionStatus::kDiverged) break;  // it diverged there before, too
    if ((i < n && r.events[i].k < k) || s->status_ == SessionStatus::kDiverged || steps >= kMaxReplaySteps) {
      problems.push_back("its change " + std::to_string(i) + " was never reached (at sample " + std::to_string(k) +
                         "): it and those after it are dropped");
      n = i;
      break;
    }
    s->step_locked();
  }
  s->restoring_ = false;
  s->script_next_ = std::min<std::size_t>(static_cast<std::size_t>(std::max(0LL, r.script_next)), s->script_.size());
  s->reanchor(now);
  return s;
}

bool Session::play_script_locked(Clock::time_point now) {
  while (script_next_ < script_.size() && script_[script_next_].k == state_.run->main().sample().k) {
    apply_event_locked(script_[script_next_++], now, /*from_script=*/true);
    if (status_ == SessionStatus::kPaused) return false;
  }
  return true;
}

void Session::set_paused_locked(bool paused, Clock::time_point now) {
  if (paused && status_ == SessionStatus::kRunning) status_ = SessionStatus::kPaused;
  if (!paused && status_ == SessionStatus::kPaused) {
    status_ = SessionStatus::kRunning;
    reanchor(now);
  }
}

void Session::apply_event_locked(ExperimentEvent e, std::optional<Clock::time_point> now, bool from_script) {
  e.k = state_.run->main().sample().k;  // where it takes effect: between this sample and the next
  if (sink_ && !restoring_) {
    if (auto why = sink_(id_, e, seq_, static_cast<long long>(script_next_))) {
      if (!from_script) throw JournalRefusal{std::move(*why)};
      sink_ = nullptr;  // the lesson goes on; the journal will forget the session
      lost_ = true;
    }
  }
  ++seq_;
  switch (e.kind) {
    case EventKind::kParams:
      apply_sample_event(state_, e);
      ++params_version_;
      break;
    case EventKind::kReset: {
      const Simulation* cmp = state_.run->comparison();
      const bool pending = state_.requested != state_.run->main().params() ||
                           (cmp != nullptr && state_.run->overrides()->apply(state_.requested) != cmp->params());
      stream_base_ += e.k + 1;  // the new run's sample 0 comes after the old run's last one
      apply_sample_event(state_, e);
      if (pending) ++params_version_;
      ring_.clear();
      cmp_ring_.clear();
      record_latest();
      status_ = SessionStatus::kRunning;
      resyncs_ = 0;
      reanchor(now.value());
      break;
    }
    case EventKind::kCompareSet:
      apply_sample_event(state_, e);
      // Set mid-run, the comparison is the main loop up to here: so is its history.
      if (state_.run->comparison_from_k() > 0) {
        cmp_ring_ = ring_;
      } else {
        if (cmp_ring_.capacity() == 0) cmp_ring_ = SampleRing(kRingCapacity);
        cmp_ring_.clear();
        const Simulation& c = *state_.run->comparison();
        cmp_ring_.push(0, stream_row(c.sample(), c.params()));
      }
      ++params_version_;
      break;
    case EventKind::kCompareChange:
      apply_sample_event(state_, e);
      ++params_version_;
      break;
    case EventKind::kCompareRemove:
      apply_sample_event(state_, e);
      cmp_ring_.clear();
      ++params_version_;
      break;
    case EventKind::kSwap:
      apply_sample_event(state_, e);
      std::swap(ring_, cmp_ring_);
      ++params_version_;
      break;
    case EventKind::kPause: set_paused_locked(true, now.value()); break;
    case EventKind::kResume: set_paused_locked(false, now.value()); break;
    case EventKind::kTimeScale:
      time_scale_ = e.time_scale;
      reanchor(now.value());
      break;
    case EventKind::kNote:
      note_ = NoteView{notes_seen_++, e.k, e.title, e.text, e.pause};
      if (e.pause) set_paused_locked(true, now.value());
      break;
  }
  if (timeline_.size() < kMaxTimelineEvents) {
    timeline_.push_back(std::move(e));
  } else {
    timeline_full_ = true;
  }
  changed();
}

bool Session::token_matches(const std::string& token) const { return same_token(token_hash(token), token_hash_); }

void Session::reanchor(Clock::time_point now) {
  anchor_wall_ = now;
  anchor_k_ = state_.run->main().sample().k;
  lag_s_ = 0;
}

void Session::record_latest() {
  const Simulation& main = state_.run->main();
  ring_.push(main.sample().k, main.sample(), main.params());
  const Simulation* cmp = state_.run->comparison();
  if (cmp != nullptr && cmp->status() == RunStatus::kRunning) cmp_ring_.push(cmp->sample().k, cmp->sample(), cmp->params());
}

void Session::step_locked() {
  const Simulation* cmp = state_.run->comparison();
  const bool cmp_was_running = cmp != nullptr && cmp->status() == RunStatus::kRunning;
  state_.run->step();
  if (state_.run->main().status() == RunStatus::kDiverged) {
    status_ = SessionStatus::kDiverged;
    return;
  }
  record_latest();
  if (cmp_was_running && cmp->status() == RunStatus::kDiverged) changed();  // it says so at once
}

void Session::advance(Clock::time_point now, long long max_steps) {
  std::lock_guard lock(m_);
  if (status_ != SessionStatus::kRunning) return;
  const double dt = state_.run->main().params().dt;
  const double elapsed_s = std::chrono::duration<double>(now - anchor_wall_).count();
  // A sample is due once its time has come; the millionth of a sample keeps
  // float rounding (1.0 / 0.001 = 999.99...) from holding it back a tick.
  const long long target_k = anchor_k_ + static_cast<long long>(elapsed_s * time_scale_ / dt + 1e-6);
  for (long long budget = std::min(target_k - state_.run->main().sample().k, max_steps); budget > 0; --budget) {
    if (!play_script_locked(now)) return;  // the experiment paused here
    step_locked();
    if (status_ == SessionStatus::kDiverged) {
      changed();
      return;
    }
  }
  if (!play_script_locked(now)) return;  // what is due at the newest sample shows at once
  lag_s_ = std::max(0.0, static_cast<double>(target_k - state_.run->main().sample().k) * dt / time_scale_);
  if (lag_s_ > kResyncLag_s) {  // fell behind: resync rather than burst
    ++resyncs_;
    reanchor(now);
  }
}

std::vector<ParamError> Session::patch_params(const std::function<std::vector<ParamError>(Params&)>& edit) {
  std::lock_guard lock(m_);
  Params next = state_.requested;
  std::vector<ParamError> errors = edit(next);
  if (errors.empty() && state_.run->has_comparison()) errors = validate_comparison(next, *state_.run->overrides());
  if (!errors.empty()) return errors;
  // Between two steps: the pacer holds this lock while stepping.
  ExperimentEvent e;
  e.kind = EventKind::kParams;
  e.params = changed_values(state_.requested, next);
  if (e.params.empty()) {  // nothing changes: an answer, and nothing to record
    ++params_version_;
    changed();
    return {};
  }
  apply_event_locked(std::move(e), std::nullopt);
  return {};
}

std::optional<Error> Session::control(Action action, std::optional<double> time_scale, Clock::time_point now) {
  std::lock_guard lock(m_);
  if (time_scale && !time_scale_ok(*time_scale)) {
    return Error::invalid("time_scale must be a number from " + format_number(kMinTimeScale) + " to " +
                              format_number(kMaxTimeScale) + ".",
                          "time_scale");
  }
  auto event = [](EventKind kind) {
    ExperimentEvent e;
    e.kind = kind;
    return e;
  };
  if (time_scale) {
    ExperimentEvent e = event(EventKind::kTimeScale);
    e.time_scale = *time_scale;
    apply_event_locked(std::move(e), now);
  }
  switch (action) {
    case Action::kNone: break;
    case Action::kPause:
      if (status_ == SessionStatus::kRunning) apply_event_locked(event(EventKind::kPause), now);
      break;
    case Action::kResume:
      if (status_ == SessionStatus::kPaused) apply_event_locked(event(EventKind::kResume), now);
      break;
    case Action::kReset: {
      // A reset by hand ends an experiment's replay: the session carries on
      // (and so does the journal's record of how far the script played).
      const std::size_t before = script_next_;
      script_next_ = script_.size();
      try {
        apply_event_locked(event(EventKind::kReset), now);
      } catch (const JournalRefusal&) {
        script_next_ = before;
        throw;
      }
      break;
    }
    case Action::kStep:
      if (status_ == SessionStatus::kDiverged) break;
      if (status_ == SessionStatus::kRunning) apply_event_locked(event(EventKind::kPause), now);
      play_script_locked(now);  // what is due before this step
      step_locked();
      play_script_locked(now);
      break;
  }
  changed();
  return {};
}

void Session::add_note(std::string title, std::string text, bool pause, Clock::time_point now) {
  std::lock_guard lock(m_);
  ExperimentEvent e;
  e.kind = EventKind::kNote;
  e.title = std::move(title);
  e.text = std::move(text);
  e.pause = pause;
  apply_event_locked(std::move(e), now);
}

std::vector<ParamError> Session::set_comparison(const Overrides& o) {
  std::lock_guard lock(m_);
  if (auto errors = validate_comparison(state_.requested, o); !errors.empty()) return errors;
  ExperimentEvent e;
  e.kind = EventKind::kCompareSet;
  e.overrides = o;
  apply_event_locked(std::move(e), std::nullopt);
  return {};
}

std::optional<std::vector<ParamError>> Session::edit_comparison(
    const std::function<std::vector<ParamError>(Overrides&)>& edit) {
  std::lock_guard lock(m_);
  if (!state_.run->has_comparison()) return std::nullopt;
  Overrides next = *state_.run->overrides();
  std::vector<ParamError> errors = edit(next);
  if (errors.empty()) errors = validate_comparison(state_.requested, next);
  if (!errors.empty()) return errors;
  ExperimentEvent e;
  e.kind = EventKind::kCompareChange;
  e.overrides = next;
  apply_event_locked(std::move(e), std::nullopt);
  return std::vector<ParamError>{};
}

bool Session::clear_comparison() {
  std::lock_guard lock(m_);
  if (!state_.run->has_comparison()) return false;
  ExperimentEvent e;
  e.kind = EventKind::kCompareRemove;
  apply_event_locked(std::move(e), std::nullopt);
  return true;
}

std::optional<Error> Session::swap_comparison() {
  std::lock_guard lock(m_);
  if (!state_.run->has_comparison()) return Error::of(ErrorKind::kConflict, "This session has no comparison to swap with.");
  if (state_.run->comparison()->status() != RunStatus::kRunning) {
    return Error::of(ErrorKind::kConflict, "The comparison has diverged: reset the session, then swap.");
  }
  if (status_ == SessionStatus::kDiverged) return Error::of(ErrorKind::kConflict, "The main loop has diverged: reset the session, then swap.");
  ExperimentEvent e;
  e.kind = EventKind::kSwap;
  apply_event_locked(std::move(e), std::nullopt);
  return {};
}

void Session::copy_status_locked(SessionStatusView& v) const {
  v.status = status_;
  const Simulation& main = state_.run->main();
  if (status_ == SessionStatus::kDiverged) v.reason = main.divergence_reason();
  v.params_version = params_version_;
  v.time_scale = time_scale_;
  v.t = main.sample().t;
  v.metrics = main.metrics();
  v.lag_s = lag_s_;
  v.resyncs = resyncs_;
  if (const Simulation* cmp = state_.run->comparison()) {
    v.comparison = ComparisonStatus{*state_.run->overrides(), cmp->status(), cmp->divergence_reason(),
                                    state_.run->comparison_from_k(), cmp->metrics()};
  }
  v.note = note_;
  v.script_left = static_cast<long long>(script_.size() - script_next_);
}

SessionView Session::view() const {
  std::lock_guard lock(m_);
  SessionView v;
  copy_status_locked(v);
  v.id = id_;
  v.label = label_;
  v.created = created_;
  v.in_force = state_.run->main().params();
  v.requested = state_.requested;
  v.sample = state_.run->main().sample();
  if (const Simulation* cmp = state_.run->comparison()) {
    v.cmp_in_force = cmp->params();
    v.cmp_requested = state_.run->overrides()->apply(state_.requested);
    v.cmp_sample = cmp->sample();
  }
  return v;
}

Session::Tile Session::tile(const ParamSpec* key) const {
  std::lock_guard lock(m_);
  const Simulation& main = state_.run->main();
  const Sample& s = main.sample();
  return {.status = status_, .t = s.t, .value = key != nullptr ? key->get(state_.requested) : 0, .psi = s.psi,
          .psi_d = s.psi_d, .rudder = s.u, .metrics = main.metrics()};
}

Params Session::requested() const {
  std::lock_guard lock(m_);
  return state_.requested;
}

StreamBatch Session::stream_batch(long long after, std::size_t max_rows, long long up_to) const {
  std::lock_guard lock(m_);
  StreamBatch b;
  copy_status_locked(b);
  b.link = state_.run->main().link_on();
  // In this run's samples: a position before it is its start (-1).
  const long long after_k = after < 0 ? -1 : std::max(-1LL, after - stream_base_);
  const long long first = std::max(after_k + 1, ring_.first_k());
  const long long last = up_to < 0 ? ring_.last_k() : std::min(up_to - stream_base_, ring_.last_k());
  b.skipped = ring_.first_k() > after_k + 1 && after_k >= 0 ? ring_.first_k() - after_k - 1 : 0;
  // Newest first, evenly spaced, then back to time order.
  if (last >= first && max_rows > 0) {
    const long long n = last - first + 1;
    const long long rows = static_cast<long long>(max_rows);
    const long long stride = std::max<long long>(1, (n + rows - 1) / rows);
    for (long long k = last; k >= first && b.ks.size() < max_rows; k -= stride) b.ks.push_back(k);
    std::reverse(b.ks.begin(), b.ks.end());
    b.rows.reserve(b.ks.size());
    for (long long k : b.ks) b.rows.push_back(ring_.at(k));
    if (state_.run->has_comparison()) {
      b.cmp_rows.resize(b.ks.size());
      b.cmp_has.resize(b.ks.size());
      for (std::size_t i = 0; i < b.ks.size(); ++i) {
        const long long k = b.ks[i];
        b.cmp_has[i] = !cmp_ring_.empty() && k >= cmp_ring_.first_k() && k <= cmp_ring_.last_k();
        if (b.cmp_has[i]) b.cmp_rows[i] = cmp_ring_.at(k);
      }
    }
  }
  // Nothing new: the client is at the newest sample, or ahead of it (it saw
  // further before a restart, and the run will get there again).
  b.last_k = stream_base_ + (b.ks.empty() ? std::max(last, after_k) : b.ks.back());
  b.changed = !b.ks.empty();
  return b;
}

Session::FrameState Session::frame_state() const {
  std::lock_guard lock(m_);
  const Simulation& main = state_.run->main();
  FrameState f{main.sample(), main.params(), {}, std::nullopt};
  if (const Simulation* cmp = state_.run->comparison()) f.ghost = cmp->sample();
  if (ring_.empty()) return f;
  static constexpr std::size_t kPsi = stream_column("psi");
  static_assert(kPsi < kStreamColumnCount);
  for (long long k : scene::trail_samples(ring_.first_k(), ring_.last_k(), main.params().dt)) {
    f.trail_psi.push_back(ring_.at(k)[kPsi]);
  }
  return f;
}

void Session::touch(Clock::time_point now) {
  std::lock_guard lock(m_);
  last_used_ = now;
}

Clock::time_point Session::last_used() const {
  std::lock_guard lock(m_);
  return last_used_;
}

}  // namespace usv::server
