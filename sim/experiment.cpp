#include "sim/experiment.hpp"

#include <algorithm>
#include <cmath>

namespace usv {

std::vector<ParamValue> changed_values(const Params& prev, const Params& next) {
  // A changed row that sets others (chi) is applied first on replay and sets
  // them too: they are then recorded with it, so that with_values(prev, ...)
  // gives `next` exactly.
  std::vector<const ParamSpec*> keys;
  for (const ParamSpec& spec : param_table()) {
    if (spec.get(prev) == spec.get(next)) continue;
    keys.push_back(&spec);
    for (std::string_view k : spec.sets) keys.push_back(find_param(k));
  }
  std::vector<ParamValue> out;
  for (const ParamSpec& spec : param_table()) {
    if (std::find(keys.begin(), keys.end(), &spec) != keys.end()) out.push_back({&spec, spec.get(next)});
  }
  return out;
}

void apply_sample_event(RunState& s, const ExperimentEvent& e) {
  Lockstep& run = *s.run;
  switch (e.kind) {
    case EventKind::kParams:
      s.requested = with_values(s.requested, e.params);
      run.apply_live(s.requested);
      break;
    case EventKind::kReset: {
      std::optional<Overrides> o;
      if (run.has_comparison()) o = *run.overrides();
      s.run = std::make_unique<Lockstep>(s.requested, o);
      break;
    }
    case EventKind::kCompareSet: run.set_comparison(e.overrides, s.requested); break;
    case EventKind::kCompareChange: run.change_comparison(e.overrides, s.requested); break;
    case EventKind::kCompareRemove: run.clear_comparison(); break;
    case EventKind::kSwap:
      // A live session refuses to swap with a comparison that diverged.
      if (run.has_comparison() && run.comparison()->status() == RunStatus::kRunning) run.swap(s.requested);
      break;
    case EventKind::kPause:
    case EventKind::kResume:
    case EventKind::kTimeScale:
    case EventKind::kNote: break;
  }
}

std::vector<ParamError> check_event(const RunState& s, const ExperimentEvent& e) {
  const Lockstep& run = *s.run;
  switch (e.kind) {
    case EventKind::kParams: {
      const Params next = with_values(s.requested, e.params);
      std::vector<ParamError> errors = validate(next);
      if (errors.empty() && run.has_comparison()) errors = validate_comparison(next, *run.overrides());
      return errors;
    }
    case EventKind::kCompareSet: return validate_comparison(s.requested, e.overrides);
    case EventKind::kCompareChange:
      if (!run.has_comparison()) return {{"compare", "there is no comparison to change here"}};
      return validate_comparison(s.requested, e.overrides);
    case EventKind::kCompareRemove:
    case EventKind::kSwap:
      if (!run.has_comparison()) return {{"compare", "there is no comparison here"}};
      return {};
    case EventKind::kTimeScale:
      if (!(e.time_scale > 0) || !std::isfinite(e.time_scale)) return {{"time_scale", "time_scale must be a positive number"}};
      return {};
    case EventKind::kNote:
      if (e.title.size() > 200 || e.text.size() > 4000) {
        return {{"note", "a note has a title of at most 200 bytes and a text of at most 4000"}};
      }
      return {};
    case EventKind::kReset:
    case EventKind::kPause:
    case EventKind::kResume: return {};
  }
  return {};
}

std::vector<ParamError> validate_experiment(const Experiment& x) {
  std::vector<ParamError> errors = validate(x.params);
  for (auto& e : errors) e.message = "params: " + e.message;
  if (errors.empty() && x.compare) {
    errors = validate_comparison(x.params, *x.compare);
    for (auto& e : errors) e.message = "compare: " + e.message;
  }
  if (!errors.empty()) return errors;
  // Walk the timeline on a run that does not step: the parameters and the
  // comparison each event leaves, and the order of the samples.
  RunState s(x.params, x.compare);
  long long k = 0;
  for (std::size_t i = 0; i < x.events.size(); ++i) {
    const ExperimentEvent& e = x.events[i];
    const std::string where = "events[" + std::to_string(i) + "] (k = " + std::to_string(e.k) + ")";
    if (e.k < k) {
      return {{"events", where + ": out of order: an event must not come before the sample of the one before it (k = " +
                             std::to_string(k) + ") unless a reset came between."}};
    }
    if (auto problems = check_event(s, e); !problems.empty()) {
      return {{"events", where + ": " + problems.front().message}};
    }
    apply_sample_event(s, e);
    k = e.kind == EventKind::kReset ? 0 : e.k;
  }
  if (x.end_k >= 0 && x.end_k < k) {
    return {{"end_k", "end_k = " + std::to_string(x.end_k) + " comes before the last event (k = " + std::to_string(k) + ")."}};
  }
  return {};
}

ReplayResult replay(const Experiment& x,
                    const std::function<void(const Sample&, const Sample*, int, const Params&, const Params*)>& on_sample) {
  RunState s(x.params, x.compare);
  int segment = 0;
  auto emit = [&] {
    const Simulation* c = s.run->comparison();
    const bool has = c != nullptr && c->status() == RunStatus::kRunning;
    on_sample(s.run->main().sample(), has ? &c->sample() : nullptr, segment, s.run->main().params(),
              has ? &c->params() : nullptr);
  };
  emit();
  std::size_t next = 0;
  const std::size_t n = x.events.size();
  while (true) {
    while (next < n && x.events[next].k == s.run->main().sample().k) {
      const ExperimentEvent& e = x.events[next++];
      apply_sample_event(s, e);
      if (e.kind == EventKind::kReset) {
        ++segment;
        emit();
      }
    }
    const Simulation& main = s.run->main();
    const long long end = x.end_k >= 0 ? x.end_k : main.total_steps();
    if (next == n && main.sample().k >= end) break;
    if (main.status() != RunStatus::kRunning) break;
    if (next < n && x.events[next].k < main.sample().k) break;  // not reachable (a validated timeline has none)
    s.run->step();
    if (s.run->main().status() == RunStatus::kRunning) emit();
  }
  ReplayResult r;
  r.main = run_result(s.run->main());
  if (s.run->has_comparison()) r.comparison = run_result(*s.run->comparison());
  r.segments = segment + 1;
  return r;
}

}  // namespace usv
