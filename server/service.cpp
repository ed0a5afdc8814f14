#include "server/service.hpp"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "io/experiment.hpp"
#include "io/io.hpp"
#include "io/trajectory.hpp"

namespace usv::server {
namespace {

// A change or a creation the journal could not keep (a full disk, say).
Error not_kept(const std::string& what, const std::string& why) {
  return Error::of(ErrorKind::kBusy, what + ": the server could not keep it in its journal (" + why +
                                         "). Nothing changed; the live runs go on. Try again later.");
}

Error session_not_found(const std::string& id) { return Error::of(ErrorKind::kNotFound, "No session with id '" + id + "'."); }

// A time scale of an experiment outside what a live session accepts.
std::optional<std::string> time_scale_problem(const Experiment& x) {
  bool any = !time_scale_ok(x.time_scale);
  for (const ExperimentEvent& e : x.events) any = any || (e.kind == EventKind::kTimeScale && !time_scale_ok(e.time_scale));
  if (!any) return std::nullopt;
  return "An experiment's time scales must be from " + format_number(kMinTimeScale) + " to " +
         format_number(kMaxTimeScale) + ".";
}

}  // namespace

std::string server_id_prefix(int server_id) {
  if (server_id < 0) return "";
  char hex[3];
  std::snprintf(hex, sizeof hex, "%02x", server_id & 0xff);
  return hex;
}

Service::Service(ServiceOptions options)
    : options_([&] {
        options.batch.id_prefix = server_id_prefix(options.server_id);
        return std::move(options);
      }()),
      manager_(ManagerOptions{
          .max_sessions = options_.max_sessions,
          .idle_timeout = options_.idle_timeout,
          .id_prefix = options_.batch.id_prefix,
          .sink = make_sink(),
          .on_removed = options_.state_dir.empty() ? std::function<void(const std::string&)>{}
                                                   : [this](const std::string& id) { journal_->remove_session(id); }}),
      batch_(options_.batch) {
  if (!options_.state_dir.empty()) {
    open_journal();
    if (!journal_) {  // journal_error() says why; the server does not start
      classes_ = std::make_unique<Classes>(*this, nullptr, options_.classes);
      return;
    }
    restore_sessions(Clock::now());
    classes_ = std::make_unique<Classes>(*this, journal_.get(), options_.classes);
    restored_.classes = classes_->restore(restored_.notes);
    if (options_.checkpoint_every.count() > 0) checkpointer_ = std::thread([this] { checkpoint_loop(); });
  }
  if (!classes_) classes_ = std::make_unique<Classes>(*this, journal_.get(), options_.classes);
  if (options_.pace) pacer_.emplace(manager_);
}

Service::~Service() { stop(); }

void Service::stop() {
  if (pacer_) pacer_->stop();
  batch_.stop();
  {
    std::lock_guard lock(checkpoint_m_);
    if (stopping_) return;
    stopping_ = true;
  }
  checkpoint_cv_.notify_all();
  if (checkpointer_.joinable()) checkpointer_.join();
  // The sessions stand still now: keep each exactly where it is, so that a
  // restart replays nothing.
  if (journal_) checkpoint(true);
}

EventSink Service::make_sink() {
  if (options_.state_dir.empty()) return nullptr;
  return [this](const std::string& id, const ExperimentEvent& e, long long seq, long long script_next) {
    return journal_->add_event(id, seq, script_next, io::event_to_json(e).dump());
  };
}

void Service::open_journal() {
  std::vector<std::string> notes;
  journal_ = Journal::open({.dir = options_.state_dir, .max_bytes = options_.state_max_bytes}, journal_error_, notes);
  restored_.notes = std::move(notes);
}

void Service::restore_sessions(Clock::time_point now) {
  const auto t0 = std::chrono::steady_clock::now();
  for (JournaledSession& j : journal_->load()) {
    auto note = [&](const std::string& what) { restored_.notes.push_back("session " + j.id + ": " + what); };
    SessionRecord r;
    r.id = j.id;
    r.token_hash = j.token_hash;
    r.label = j.label;
    r.created = std::chrono::system_clock::time_point(std::chrono::milliseconds(j.created_ms));
    if (auto why = io::experiment_from_text(j.start, r.start)) {
      note("its start is unreadable (" + *why + "): not restored");
      journal_->remove_session(j.id);
      continue;
    }
    for (std::size_t i = 0; i < j.events.size(); ++i) {
      io::ParsedJson e = io::parse_json_object(j.events[i]);
      ExperimentEvent event;
      std::optional<std::string> why = e.error.empty() ? io::event_from_json(e.value, event) : e.error;
      if (why) {
        j.problems.push_back("its change " + std::to_string(i) + " is unreadable (" + *why + "): it and the " +
                             std::to_string(j.events.size() - i - 1) + " after it are dropped");
        break;
      }
      r.events.push_back(std::move(event));
    }
    r.script_next = j.script_next;
    r.snapshot = std::move(j.snapshot);
    r.snapshot_events = j.snapshot_events;
    r.position_events = j.position_events;
    r.position_k = j.position_k;
    std::vector<std::string> problems = std::move(j.problems);
    std::shared_ptr<Session> s = Session::restore(r, now, problems);
    for (const std::string& p : problems) note(p);
    if (!problems.empty()) journal_->drop_events(j.id, s->changes_made());  // what it could not use goes
    s->keep_changes(make_sink());
    if (!manager_.adopt(s)) {
      note("beyond --max-sessions (or its id taken): not restored");
      continue;
    }
    ++restored_.sessions;
  }
  restored_.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  // Every restored session from now on: the time the others took is no lag of its own.
  const Clock::time_point paced = now + std::chrono::duration_cast<Clock::duration>(std::chrono::steady_clock::now() - t0);
  for (const auto& s : manager_.list()) s->pace_from(paced);
}

void Service::checkpoint(bool force) {
  if (!journal_) return;
  std::vector<Checkpoint> points;
  std::vector<std::string> lost;
  for (const auto& s : manager_.list()) {
    std::optional<SessionCheckpoint> c = s->checkpoint(options_.snapshot_after, force);
    if (!c) continue;
    if (c->lost) {
      lost.push_back(s->id());
      continue;
    }
    points.push_back({.id = s->id(), .events = c->events, .k = c->k, .snapshot = std::move(c->snapshot),
                      .snapshot_events = c->snapshot_events});
  }
  journal_->checkpoint(points);
  for (const std::string& id : lost) journal_->remove_session(id);
}

void Service::checkpoint_loop() {
  std::unique_lock lock(checkpoint_m_);
  while (!checkpoint_cv_.wait_for(lock, options_.checkpoint_every, [this] { return stopping_; })) {
    lock.unlock();
    checkpoint(false);
    lock.lock();
  }
}

Health Service::health(Clock::time_point now) const {
  return {.sessions = manager_.size(),
          .streams = streams_.load(),
          .uptime_s = std::chrono::duration<double>(now - started_).count(),
          .server_id = options_.server_id,
          .journal = journal_ ? std::optional<JournalStats>(journal_->stats()) : std::nullopt,
          .restored = restored_.sessions};
}

Outcome<std::shared_ptr<Session>> Service::create_session(NewSession r, Clock::time_point now) {
  std::shared_ptr<Session> s;
  if (r.experiment) {
    if (auto e = time_scale_problem(*r.experiment)) return Error::invalid(*e, "time_scale");
    s = manager_.create(*r.experiment, r.label, now);
  } else {
    s = manager_.create(r.params, r.label, now, r.compare);
  }
  if (!s) {
    return Error::of(ErrorKind::kBusy, "The server already runs its maximum of " + std::to_string(options_.max_sessions) +
                                           " sessions; delete one or try again later.");
  }
  if (journal_) {
    SessionRecord r = s->record();
    JournaledSession j;
    j.id = r.id;
    j.token_hash = r.token_hash;
    j.label = r.label;
    j.created_ms = std::chrono::duration_cast<std::chrono::milliseconds>(r.created.time_since_epoch()).count();
    j.start = io::experiment_to_json(r.start).dump();
    if (auto why = journal_->add_session(j)) {
      manager_.remove(s->id());  // and the journal forgets what its script kept
      return not_kept("The session was not started", *why);
    }
  }
  return s;
}

std::vector<std::shared_ptr<Session>> Service::sessions() const { return manager_.list(); }

Outcome<std::shared_ptr<Session>> Service::session(const std::string& id) const {
  auto s = manager_.find(id);
  if (!s) return session_not_found(id);
  return s;
}

Outcome<Authorized> Service::authorize(const std::string& id, const std::string& token, Clock::time_point now) {
  auto s = session(id);
  if (!s) return s.error();
  if (token.empty()) {
    return Error::of(ErrorKind::kUnauthorized,
                     "This request changes the session: it needs the token that the session's creation answered.");
  }
  if (!(*s)->token_matches(token)) return Error::of(ErrorKind::kForbidden, "The token does not belong to this session.");
  (*s)->touch(now);
  return Authorized(std::move(*s));
}

Outcome<Done> Service::delete_session(const Authorized& a) {
  manager_.remove(a.session().id());
  return Done{};
}

namespace {

// The answer of a change: its error, or the session's view after it.
Outcome<SessionView> changed(Session& s, std::optional<Error> e) {
  if (e) return *e;
  return s.view();
}

// A change the journal could not keep (JournalRefusal): not made, and said so.
template <class F>
auto kept(F&& change) -> decltype(change()) {
  try {
    return change();
  } catch (const JournalRefusal& r) {
    return not_kept("The change was not made", r.reason);
  }
}

}  // namespace

Outcome<SessionView> Service::patch_params(const Authorized& a, const ParamsEdit& edit) {
  return kept([&]() -> Outcome<SessionView> { return changed(a.session(), parameter_error(a.session().patch_params(edit))); });
}

Outcome<SessionView> Service::control(const Authorized& a, const ControlRequest& r, Clock::time_point now) {
  return kept([&]() -> Outcome<SessionView> { return changed(a.session(), a.session().control(r.action, r.time_scale, now)); });
}

Outcome<SessionView> Service::add_note(const Authorized& a, const NoteRequest& r, Clock::time_point now) {
  return kept([&]() -> Outcome<SessionView> {
    a.session().add_note(r.title, r.text, r.pause, now);
    return a.session().view();
  });
}

Outcome<SessionView> Service::set_comparison(const Authorized& a, const Overrides& o) {
  return kept([&]() -> Outcome<SessionView> { return changed(a.session(), parameter_error(a.session().set_comparison(o))); });
}

Outcome<SessionView> Service::edit_comparison(const Authorized& a, const OverridesEdit& edit) {
  return kept([&]() -> Outcome<SessionView> {
    auto errors = a.session().edit_comparison(edit);
    if (!errors) return Error::of(ErrorKind::kConflict, "This session has no comparison: set one first.");
    return changed(a.session(), parameter_error(std::move(*errors)));
  });
}

Outcome<Done> Service::clear_comparison(const Authorized& a) {
  return kept([&]() -> Outcome<Done> {
    if (!a.session().clear_comparison()) return Error::of(ErrorKind::kNotFound, "This session has no comparison.");
    return Done{};
  });
}

Outcome<SessionView> Service::swap_comparison(const Authorized& a) {
  return kept([&]() -> Outcome<SessionView> { return changed(a.session(), a.session().swap_comparison()); });
}

Outcome<Experiment> Service::experiment(const std::string& id) const {
  auto s = session(id);
  if (!s) return s.error();
  auto x = (*s)->experiment();
  if (!x) {
    return Error::of(ErrorKind::kConflict, "This session's timeline grew beyond " +
                                               std::to_string(Session::kMaxTimelineEvents) + " events and was not kept.");
  }
  return std::move(*x);
}

Outcome<std::vector<std::uint8_t>> Service::frame(Session& s, int width_px, int height_px, Clock::time_point now) {
  if (!options_.frame) return Error::of(ErrorKind::kBusy, "This server was started without a renderer.");
  s.touch(now);
  std::string error;
  std::vector<std::uint8_t> png = options_.frame(FrameRequest{s.frame_state(), width_px, height_px}, error);
  if (png.empty()) return Error::of(ErrorKind::kBusy, "No frame: " + error);
  return png;
}

std::vector<std::pair<std::string, Experiment>> Service::lessons() const {
  std::vector<std::pair<std::string, Experiment>> out;
  std::error_code ec;
  if (options_.lessons_dir.empty() || !std::filesystem::is_directory(options_.lessons_dir, ec)) return out;
  for (const auto& entry : std::filesystem::directory_iterator(options_.lessons_dir, ec)) {
    if (entry.path().extension() != ".json") continue;
    std::ifstream in(entry.path());
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    Experiment x;
    if (io::experiment_from_text(text, x)) continue;  // tests check every lesson loads
    out.emplace_back(entry.path().stem().string(), std::move(x));
  }
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  return out;
}

Outcome<Experiment> Service::lesson(const std::string& id) const {
  for (auto& [name, x] : lessons()) {
    if (name == id) return std::move(x);
  }
  return Error::of(ErrorKind::kNotFound, "No lesson '" + id + "'.");
}

Outcome<nlohmann::json> Service::run(const RunRequest& r) {
  if (batch_runs_.fetch_add(1) >= options_.max_batch_runs) {
    batch_runs_.fetch_sub(1);
    return Error::of(ErrorKind::kBusy, "The server is already answering " + std::to_string(options_.max_batch_runs) +
                                           " batch runs; try again in a moment.");
  }
  const Params& p = r.params;
  const long long samples = total_steps(p) + 1;
  io::Trajectory main_t(samples, r.points, r.columns), cmp_t(samples, r.points, r.columns);
  nlohmann::json answer;
  if (r.compare) {
    const Params cp = r.compare->apply(p);
    const ComparedResult result = usv::run(p, *r.compare, [&](const Sample& s, const Sample* c) {
      main_t.add(s, p);
      if (c != nullptr) cmp_t.add(*c, cp);
    });
    answer["summary"] = io::summary_to_json(p, result.main);
    answer["summary"]["compare"] = io::comparison_summary_to_json(p, *r.compare, result.comparison);
    answer["trajectory"] = main_t.to_json();
    answer["trajectory"].update(cmp_t.to_json(kComparisonPrefix));
  } else {
    const RunResult result = usv::run(p, [&](const Sample& s) { main_t.add(s, p); });
    answer["summary"] = io::summary_to_json(p, result);
    answer["trajectory"] = main_t.to_json();
  }
  batch_runs_.fetch_sub(1);
  answer["points"] = r.points;
  answer["samples"] = samples;
  return answer;
}

Outcome<SubmittedJob> Service::submit_sweep(const SweepRequest& r, const std::string& client) {
  std::vector<std::vector<double>> values;
  std::vector<std::string_view> keys;
  for (const SweepAxis& a : r.axes) keys.push_back(a.spec->key);
  for (const Params& p : r.runs) values.push_back(axis_values(r.axes, p));
  const bool with_link = runs_have_link(r.runs, r.compare);
  return batch_.submit(r.runs, std::move(values), r.compare, io::sweep_columns(keys, r.compare.has_value(), with_link),
                       with_link, r.axes_json, client);
}

Outcome<SweepJobView> Service::sweep(const std::string& id, long long rows_from) const {
  auto v = batch_.view(id, rows_from);
  if (!v) {
    return Error::of(ErrorKind::kNotFound, "No sweep with id '" + id + "' (finished sweeps are kept for a while).");
  }
  return std::move(*v);
}

Outcome<SweepJobView> Service::cancel_sweep(const std::string& id, const std::string& token) {
  if (auto e = batch_.cancel(id, token)) return *e;
  return sweep(id);
}

std::optional<Error> Service::take_stream_place(std::shared_ptr<void>& place, const char* advice) {
  if (streams_.fetch_add(1) >= options_.max_streams) {
    streams_.fetch_sub(1);
    return Error::of(ErrorKind::kBusy,
                     "The server already serves its maximum of " + std::to_string(options_.max_streams) + " streams" + advice);
  }
  place = std::shared_ptr<void>(nullptr, [this](void*) { streams_.fetch_sub(1); });
  return std::nullopt;
}

Outcome<StreamPlace> Service::open_session_stream(std::shared_ptr<Session> s) {
  std::shared_ptr<void> stream_place;
  if (auto e = take_stream_place(stream_place, "; close one or try again later.")) return *e;
  manager_.stream_opened(*s);
  // When the stream ends: the session's accounting, then the server's place.
  std::shared_ptr<void> place(nullptr, [this, session = s, stream_place](void*) mutable {
    manager_.stream_closed(*session, Clock::now());
    stream_place.reset();
  });
  return StreamPlace{std::move(s), std::move(place)};
}

Outcome<StreamPlace> Service::open_sweep_stream(const std::string& id) {
  if (!batch_.view(id)) return Error::of(ErrorKind::kNotFound, "No sweep with id '" + id + "'.");
  std::shared_ptr<void> place;
  if (auto e = take_stream_place(place, ".")) return *e;
  return StreamPlace{nullptr, std::move(place)};
}

}  // namespace usv::server
