// An experiment: the parameters a run starts from and everything that
// happened to it, sample by sample (docs/EXPERIMENTS.md). Replaying the
// timeline against the same Lockstep calls a live session makes gives the
// same samples, bit for bit: a live session records its timeline as it goes,
// and the server, usv-sim and usv-snapshot replay one.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "sim/challenge.hpp"
#include "sim/comparison.hpp"
#include "sim/params.hpp"

namespace usv {

enum class EventKind {
  kParams,         // parameter changes (live keys at once, the others on reset)
  kReset,          // a new run from the requested parameters (and the comparison)
  kCompareSet,     // the comparison set or replaced, with these overrides
  kCompareChange,  // the comparison's overrides changed (to these)
  kCompareRemove,
  kSwap,
  kPause,          // pacing only: the samples do not change
  kResume,
  kTimeScale,
  kNote,           // an annotation for the class, optionally pausing there
};

struct ExperimentEvent {
  long long k = 0;  // taking effect between samples k and k + 1 of the run in progress
  EventKind kind = EventKind::kParams;
  std::vector<ParamValue> params;  // kParams, rows that set others (chi) first
  Overrides overrides;             // kCompareSet, kCompareChange
  double time_scale = 1;           // kTimeScale
  std::string title, text;         // kNote
  bool pause = false;              // kNote: pause there
};

struct Experiment {
  std::string title, description;
  Params params;                     // where the run starts
  std::optional<Overrides> compare;  // its comparison from sample 0
  double time_scale = 1;
  std::vector<ExperimentEvent> events;
  long long end_k = -1;              // the sample the last run reached when it was saved; -1: its duration
  // A lesson's challenge for a class that starts from it (the replay leaves it alone).
  std::optional<Challenge> challenge;
};

// The live state a timeline acts on: the parameters requested (including
// on-reset values not yet in force) and the two loops.
struct RunState {
  Params requested;
  std::unique_ptr<Lockstep> run;
  explicit RunState(const Params& p, const std::optional<Overrides>& compare = std::nullopt)
      : requested(p), run(std::make_unique<Lockstep>(p, compare)) {}
};

// The values of `next` that differ from `prev`, in table order (what a
// parameter event records).
std::vector<ParamValue> changed_values(const Params& prev, const Params& next);

// What an event does to the samples; pacing events (pause, resume, time
// scale, notes) do nothing here. Precondition: the event is valid for `s`
// (check_event), and the run is at the event's sample.
void apply_sample_event(RunState& s, const ExperimentEvent& e);

// Every problem with `e` applied to `s` (the parameters and comparison it
// would leave), without changing `s`.
std::vector<ParamError> check_event(const RunState& s, const ExperimentEvent& e);

// Every problem with an experiment: its parameters and comparison, and each
// event in turn (its sample after the one before, or from 0 after a reset;
// what it leaves valid), the first bad event named as events[i]. Empty: it
// can be replayed.
std::vector<ParamError> validate_experiment(const Experiment& x);

// Replays `x` headless: calls on_sample(main, cmp, segment) for every sample
// (cmp null without a comparison or once it diverged; segment counts the
// resets), applying each event when its run reaches its sample, and stops
// at end_k of the last run (or its duration, or when the main loop
// diverges). Returns the last run's result. Precondition: validated.
struct ReplayResult {
  RunResult main;
  std::optional<RunResult> comparison;
  int segments = 1;
};
ReplayResult replay(const Experiment& x,
                    const std::function<void(const Sample&, const Sample*, int segment, const Params&, const Params*)>& on_sample);

}  // namespace usv
